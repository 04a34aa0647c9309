"""Policies that fly the plume-tracing environment through its public interface.

:class:`PlannerPolicy` is the whole vehicle software stack of the seed paper (section III.A):
a moth-inspired planner (the dual-sensor strategy or the flow-sensor baseline) issues guidance
commands, integral line-of-sight guidance turns them into heading, speed and depth references,
and the autopilots turn those into actuator commands. It is a callable
``policy(time_step) -> action`` over a dm_env time step of the ``tasks`` domain (observation
keys and action layout documented in ``tasks/plume_tracing.py``); it reads only what a vehicle
has: its navigation, its speed log and its chemical sensors, plus, for the baseline only, the
flow sensor's ``current``.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from plumesim.gnc.config import AutopilotConfig, GuidanceConfig
from plumesim.gnc.control import Autopilot
from plumesim.gnc.guidance import GuidanceOutput, LineOfSightGuidance
from plumesim.mission.brief import brief_from_array, planner_config_for_scenario
from plumesim.mission.registry import get_scenario
from plumesim.mission.scenarios import Scenario
from plumesim.planner import PlannerInput, PlannerOutput, config_class, make_planner
from plumesim.vehicle.config import SensorConfig, VehicleConfig
from plumesim.vehicle.sensors import sensor_point_floats
from plumesim.vehicle.state import NavState

__all__ = ["PlannerPolicy", "nav_from_observation", "brief_from_observation"]


def nav_from_observation(obs) -> NavState:
    """The autopilots' navigation state from a ``tasks`` observation.

    Args:
        obs: a ``tasks`` observation.

    Returns:
        Position, heading, pitch, roll, depth, speed, rates, course and ground speed.
    """
    velocity = obs["velocity"]
    vx, vy = float(velocity[0]), float(velocity[1])
    angular = obs["angular_velocity"]
    attitude = obs["attitude"]
    return NavState(
        position_xyz=np.array(obs["position"], dtype=float),  # a copy
        heading_rad=float(obs["heading"][0]),
        pitch_rad=float(attitude[1]),
        roll_rad=float(attitude[0]),
        depth_m=float(obs["depth"][0]),
        speed_mps=float(obs["speed"][0]),
        yaw_rate_rad_s=float(angular[2]),
        pitch_rate_rad_s=-float(angular[1]),  # body y points to port: nose-up is -omega_y
        course_rad=math.atan2(vy, vx),
        ground_speed_mps=math.hypot(vx, vy),
    )


def brief_from_observation(obs) -> dict | None:
    """The mission brief a planner is told, from a ``tasks`` observation.

    Args:
        obs: a ``tasks`` observation, with ``area``, ``flow_dir_prior``, ``mission_speed`` and
            ``mission_depth``.

    Returns:
        The brief (plumesim.mission.brief.MISSION_FIELDS to values); None when the observation has
        no brief.
    """
    if "area" not in obs:
        return None
    return brief_from_array(obs["area"], obs["flow_dir_prior"][0], obs["mission_speed"][0], obs["mission_depth"][0])


class PlannerPolicy:
    """Planner -> guidance -> autopilots, as ``policy(time_step) -> action``.

    At the first time step of each episode the planner takes the mission brief of the observation
    (area, prior f_dir, speed, depth: :func:`brief_from_observation`), as a learning agent would:
    a random task's episodes each brief their own.

    Args:
        strategy: one of plumesim.planner.STRATEGIES: 'dual' (Tian et al. 2015), 'dual_robust'
            (past the paper, plumesim.planner.robust), 'flow' (Li et al. 2006) or 'blind'.
        planner_config: the planner's config (the strategy's config class); None for the paper's.
        guidance_config: the line-of-sight guidance's; None for the default.
        autopilot_config: the autopilots'; None for the default.
        vehicle_config: the vehicle's (the autopilots' actuator limits); None for the default.
        control_timestep_s: the environment's control step (``env.control_timestep()``),
            default the vehicle's control period (VehicleConfig.control_period_s, the paper's 0.1 s).
        sensor_config: the chemical sensors' mounting (nose offset, separation) from which the
            sensors' positions are computed from the navigation pose, as a vehicle does;
            default the scenario's (``scenario.chem_sensor``).
        scenario: the mission's scenario (``env.task.scenario``): its chemical sensors' mounting, and
            the planner's brief until an episode starts; default the ``straight`` scenario's values.

    Raises:
        ValueError: an unknown strategy or a bad control step.
        TypeError: ``scenario`` is not a Scenario.
        ConfigError: ``planner_config`` sets a brief field to another value than the scenario's.
    """

    def __init__(
        self,
        strategy: str = "dual",
        planner_config=None,
        *,
        guidance_config: GuidanceConfig | None = None,
        autopilot_config: AutopilotConfig | None = None,
        vehicle_config: VehicleConfig | None = None,
        control_timestep_s: float | None = None,
        sensor_config: SensorConfig | None = None,
        scenario: Scenario | None = None,
    ):
        config_class(strategy)  # the planner's check of the name, before anything is built
        if scenario is not None and not isinstance(scenario, Scenario):
            raise TypeError(f"scenario = {scenario!r}: must be a plumesim.mission.scenarios.Scenario (or None)")
        scenario = scenario if scenario is not None else get_scenario("straight")
        if control_timestep_s is None:
            control_timestep_s = (vehicle_config or VehicleConfig()).control_period_s
        if not (math.isfinite(control_timestep_s) and control_timestep_s > 0):
            raise ValueError(f"control_timestep_s = {control_timestep_s!r}: must be finite and > 0")
        self.strategy = strategy
        """The planner's strategy, one of ``plumesim.planner.STRATEGIES``."""
        self.scenario = scenario
        """The scenario the policy was made for (its sensors' mounting, the first brief)."""
        self.planner = make_planner(strategy, planner_config_for_scenario(scenario, strategy, planner_config))
        """The planner; its ``log`` records every decision."""
        self.guidance = LineOfSightGuidance(guidance_config)
        """The line-of-sight guidance that follows the planner's commands."""
        self.autopilot = Autopilot(autopilot_config, vehicle_config)
        """The speed, heading and depth autopilots that turn the guidance's references into actuator commands."""
        self.dt = float(control_timestep_s)
        """The control step (s)."""
        self.sensor_config = sensor_config if sensor_config is not None else scenario.chem_sensor
        """The chemical sensors' mounting the sensors' positions are computed from."""
        self.reset()

    def reset(self) -> None:
        """Forget the last mission (call at each episode start; a FIRST time step does it too)."""
        self.planner.reset()
        self.guidance = LineOfSightGuidance(self.guidance.config)
        self.autopilot.reset()
        self.last_output: PlannerOutput | None = None
        self.last_guidance: GuidanceOutput | None = None
        self._declared = False

    @property
    def behaviour(self) -> str | None:
        """The planner's behaviour at the last step (``"find_plume"``, ...); None before the first."""
        return None if self.last_output is None else self.last_output.behaviour

    def planner_input(self, obs) -> PlannerInput:
        """What the planner sees of an observation: no plume, no true flow, no true source.

        Args:
            obs: a ``tasks`` observation (``time_step.observation``).

        Returns:
            The planner's input: time, position, heading, the two readings and flags, the sensors'
            positions (from the navigation pose and ``sensor_config``), and for the baseline the
            flow sensor's current.
        """
        position = obs["position"]
        detected = obs["chem_detected"]
        flow_xy = (float(obs["current"][0]), float(obs["current"][1])) if self.planner.uses_flow_sensor else None
        heading = float(obs["heading"][0])
        left, right = sensor_point_floats(position, heading, self.sensor_config)
        return PlannerInput(
            time_s=float(obs["time"][0]),
            position_xy=(float(position[0]), float(position[1])),
            heading_rad=heading,
            c_left=float(obs["chem_left"][0]),
            c_right=float(obs["chem_right"][0]),
            detect_left=bool(detected[0] > 0.5),
            detect_right=bool(detected[1] > 0.5),
            flow_xy=flow_xy,
            left_xy=(left[0], left[1]),
            right_xy=(right[0], right[1]),
        )

    def take_brief(self, obs) -> None:
        """Fly the planner on the mission brief of an observation; a new config only when it changed.

        Args:
            obs: a ``tasks`` observation; one without a brief changes nothing.
        """
        brief = brief_from_observation(obs)
        if brief is None:
            return
        current = self.planner.config
        changes = {name: value for name, value in brief.items() if getattr(current, name) != value}
        if changes:
            self.planner.configure(dataclasses.replace(current, **changes))

    def __call__(self, time_step) -> np.ndarray:
        """One control step: the planner, the guidance and the autopilots on a dm_env time step.

        A FIRST time step resets the policy and takes the episode's brief.

        Args:
            time_step: a dm_env ``TimeStep`` of the ``tasks`` domain.

        Returns:
            The action: propeller, rudder and stern planes in [-1, 1], then the declaration flag
            and the declared x, y (the flag is 1 on the one step that declares).
        """
        if time_step.first():
            self.reset()
            self.take_brief(time_step.observation)
        obs = time_step.observation
        out = self.planner.step(self.planner_input(obs))
        self.last_output = out
        if out.new_command:
            self.guidance.set_command(out.command)
        nav = nav_from_observation(obs)
        ref = self.guidance.update(nav.position_xyz[:2], self.dt, nav.heading_rad)
        self.last_guidance = ref
        cmd = self.autopilot.update(nav, ref.speed_ref_mps, ref.heading_ref_rad, ref.depth_ref_m, self.dt)
        flag, x, y = 0.0, 0.0, 0.0
        if out.declared and out.source_estimate_xy is not None and not self._declared:
            self._declared = True
            flag, x, y = 1.0, out.source_estimate_xy[0], out.source_estimate_xy[1]
        # cmd.as_ctrl() then the declaration channel (one array, not three).
        return np.array([cmd.propeller, cmd.rudder, cmd.stern_planes, flag, x, y], dtype=np.float64)
