"""The plume-tracing domain: a REMUS 100 finds a chemical plume, traces it and declares its source.

dm_control suite style. The tasks are the scenarios of :mod:`plumesim.mission.scenarios`, one per
entry of its registry: the seed paper's three missions of section IV (``straight``, ``meander``,
``dynamic``; Tian, Li and Zhang 2015), the stress test ``dynamic_strong``, and their random twins
(``random_straight`` ...), whose every episode draws its geometry from its seed.

The :class:`Physics` hosts the environmental fields as plug-ins (plumesim.fields.protocol): the
current and the plume advance on the physics clock after each control step; the hydrodynamics act
before every physics substep with the current at the vehicle; the two chemical sensors sample the
plume at the MJCF sites ``chem_left`` / ``chem_right`` at 10 Hz. Any object with the field protocol
may replace the built-in current or plume (``tasks.load("straight", plume=my_field)``). The
:class:`Physics` is ``tasks._physics``'s, re-exported here.

The observations (the vehicle's navigation, its two chemical sensors, the flow sensor's current
and the mission brief), the six-channel action (propeller, rudder, stern planes, and the
declaration flag with its x, y), the reward options (:data:`REWARDS`) and the episode's end are
described, key by key, in docs/guide/observations.md.
"""

from __future__ import annotations

import collections
import functools
import math

import numpy as np
from dm_control import mujoco
from dm_control.rl import control
from dm_control.suite import base
from dm_control.utils import containers
from dm_env import specs

from plumesim.fields.protocol import CheckedPlume, Field, FieldSet, check_field
from plumesim.mission.brief import brief_array
from plumesim.mission.registry import PAPER_TASKS, RANDOM_TASKS, SCENARIOS, STRESS_TASKS, get_scenario
from plumesim.mission.scenarios import MAX_CURRENT_MPS, Scenario, scenario_streams
from plumesim.planner import FlowSensor
from plumesim.validation import ConfigError, check_positive, check_seed_argument
from plumesim.vehicle import remus100 as remus
from plumesim.vehicle.config import CONTROL_PERIOD_S, SENSOR_SEPARATION_M, VehicleConfig
from plumesim.vehicle.sensors import ChemicalSensorPair
from tasks._arguments import REWARDS, check_arguments, check_reward
from tasks._physics import ACTUATORS as ACTUATORS
from tasks._physics import N_ACTUATORS, Physics

__all__ = ["SUITE", "Physics", "PlumeTracing", "get_model_and_assets", "episode_seed", "REWARDS", "TASK_TAGS"]

CONTROL_TIMESTEP_S = CONTROL_PERIOD_S
"""The paper's planning and control cycle (section IV), plumesim.vehicle.config.CONTROL_PERIOD_S."""
REWARD_DISTANCE_SCALE_M = 100.0
"""The privileged shaping's length scale (``reward="distance"``)."""

SUITE = containers.TaggedTasks()


def get_model_and_assets(
    sensor_separation_m: float = SENSOR_SEPARATION_M,
    hydrodynamics: str = "prestero",
    timestep_s: float = VehicleConfig.timestep_s,
):
    """The scene MJCF (vehicle, seabed, light, cameras) and its mesh assets; ``timestep_s`` its physics step."""
    config = VehicleConfig(sensor_separation_m=sensor_separation_m, hydrodynamics=hydrodynamics, timestep_s=timestep_s)
    return remus.get_model_xml_and_assets(config=config, scene=True)


@functools.lru_cache(maxsize=8)
def _compiled_scene(sensor_separation_m: float, hydrodynamics: str, timestep_s: float) -> mujoco.wrapper.MjModel:
    """The scene of :func:`get_model_and_assets` compiled once per (separation, hydrodynamics, step), about 80
    of a ``tasks.load``'s 95 ms, paid by a batch's every mission; copied for each environment."""
    xml, assets = get_model_and_assets(sensor_separation_m, hydrodynamics, timestep_s)
    return mujoco.wrapper.MjModel.from_xml_string(xml, assets)


def _scene_physics(sensor_separation_m: float, hydrodynamics: str, timestep_s: float) -> Physics:
    """A :class:`Physics` of its own (a copy of the compiled model: the MuJoCo fluid model's
    hydrodynamics rescales the model's coefficients at the surface) on the scene."""
    return Physics.from_model(_compiled_scene(float(sensor_separation_m), hydrodynamics, float(timestep_s)).copy())


def episode_seed(seed: int, episode: int):
    """The seed of an environment's ``episode``-th reset: ``seed`` itself first, then ``[seed, episode]``.

    So episode 0 of seed N flies exactly the plume, flow and sensor noise of the kinematic
    harness's seed N (both read plumesim.mission.scenarios).
    """
    return seed if episode == 0 else [seed, episode]


class PlumeTracing(base.Task):
    """Find the plume, trace it to its source and declare the source (one of the scenarios).

    Args:
        scenario: a :class:`plumesim.mission.scenarios.Scenario` (its plume, sensors, area, start, limits);
            one with a random geometry draws each episode's (:meth:`Scenario.for_seed`).
        flow: a current field replacing the scenario's (field protocol); None for the scenario's.
        plume: a plume field replacing the scenario's (field protocol, ``sample(points)`` gives
            concentrations); None for the scenario's Lagrangian plume. User fields are reset
            with the episode's streams and spun up for the scenario's spin-up when they have
            ``spin_up(duration)``.
        random: the seed (int in [0, 2**32 - 1]) of the first episode; None draws one.
        max_current_mps: the fastest current the vehicle may meet (m/s); a field's sample above it
            is refused (``ValueError`` naming the field).
        reward: one of :data:`REWARDS` (module docstring).

    Raises:
        TypeError: a wrong type.
        ConfigError: a value out of range.
    """

    def __init__(
        self,
        scenario: Scenario,
        *,
        flow: Field | None = None,
        plume: Field | None = None,
        random=None,
        max_current_mps: float = MAX_CURRENT_MPS,
        reward: str = "outcome",
    ):
        if not isinstance(scenario, Scenario):
            raise TypeError(f"scenario = {scenario!r}: must be a plumesim.mission.scenarios.Scenario")
        check_field("flow", flow, optional=True)
        check_field("plume", plume, optional=True)
        if random is None:
            random = int(np.random.SeedSequence().entropy % (2**31))
        check_seed_argument("tasks.load", "random", random)
        check_positive("PlumeTracing", "max_current_mps", max_current_mps)
        check_reward(reward)
        super().__init__(random=int(random))
        self.task_scenario = scenario
        """The task's scenario as given (with a random geometry, undrawn)."""
        self.scenario = scenario
        """The episode's scenario (the task's own before the first reset; its draw for the seed after)."""
        self.reward = reward
        self.seed = int(random)
        self.max_current_mps = float(max_current_mps)
        self._user_flow = flow
        self._user_plume = plume
        self._episode = 0
        self.declared_xy: tuple[float, float] | None = None
        self.declared_time_s: float | None = None
        self.end_reason: str | None = None
        """Why the episode ended: 'declared', 'left_area', 'time_limit', or None (still running)."""
        self.end_detail: str | None = None
        self._brief = brief_array(scenario)

    # --------------------------------------------------------------------- episode
    @property
    def source_xy(self) -> tuple[float, float]:
        return self.scenario.source_xy

    @property
    def success_radius_m(self) -> float:
        return self.scenario.success_radius_m

    @property
    def success(self) -> bool:
        return self.declared_xy is not None and math.dist(self.declared_xy, self.source_xy) <= self.success_radius_m

    def _build_fields(self, seed) -> FieldSet:
        scn = self.scenario
        if self._user_plume is None:
            plume = scn.build_plume(seed, flow=self._user_flow)
            return FieldSet(plume.flow, plume)
        flow_seq, plume_seq = np.random.SeedSequence(seed).spawn(2)
        if self._user_flow is not None:
            flow = self._user_flow
            flow.reset(np.random.default_rng(flow_seq))
        else:
            flow = scn.build_flow(flow_seq)
        plume = self._user_plume
        plume.reset(np.random.default_rng(plume_seq))
        if callable(getattr(plume, "spin_up", None)) and scn.spin_up_time_s > 0:
            plume.spin_up(scn.spin_up_time_s)
        return FieldSet(flow, plume)

    def reseed(self, seed) -> None:
        """Make the next reset the first episode of ``seed``: the episode ``tasks.load(name, seed=seed)``
        flies first (later resets then go on as that environment's would)."""
        check_seed_argument("tasks.load", "seed", seed)
        self.seed = int(seed)
        self._episode = 0

    def initialize_episode(self, physics: Physics) -> None:
        seed = episode_seed(self.seed, self._episode)
        self.scenario = scn = self.task_scenario.for_seed(seed)
        self._brief = brief_array(scn)
        self._episode += 1
        fields = self._build_fields(seed)
        chem_stream, flow_stream = scenario_streams(seed)
        sensors = ChemicalSensorPair(scn.chem_sensor, CheckedPlume(fields.plume), seed=chem_stream)
        flow_sensor = FlowSensor(scn.flow_sensor, np.random.default_rng(flow_stream))
        physics.host(fields, sensors, flow_sensor, self.max_current_mps)
        start = (scn.start_xy[0], scn.start_xy[1], -scn.depth_m)
        physics.place_vehicle(start, math.radians(scn.start_heading_deg), scn.speed_mps)
        self.declared_xy = None
        self.declared_time_s = None
        self.end_reason = None
        self.end_detail = None
        super().initialize_episode(physics)

    # ---------------------------------------------------------------------- action
    def action_spec(self, physics: Physics) -> specs.BoundedArray:
        (x0, x1), (y0, y1) = self.task_scenario.area.bounds
        low = np.array([-1.0] * N_ACTUATORS + [0.0, x0, y0])
        high = np.array([1.0] * N_ACTUATORS + [1.0, x1, y1])
        return specs.BoundedArray(
            shape=(N_ACTUATORS + 3,),
            dtype=np.float64,
            minimum=low,
            maximum=high,
            name="propeller,rudder,stern_planes,declare,declare_x,declare_y",
        )

    def before_step(self, action, physics: Physics) -> None:
        action = np.asarray(action, dtype=np.float64)
        values = action.tolist()  # plain floats: the checks and the clip without temporary arrays
        if action.shape != (N_ACTUATORS + 3,) or not all(map(math.isfinite, values)):
            raise ValueError(f"action = {action!r}: must be 6 finite numbers (propeller, rudder, stern_planes, declare, x, y)")
        physics.set_actuators([min(max(a, -1.0), 1.0) for a in values[:N_ACTUATORS]])  # np.clip's numbers, finite
        if values[N_ACTUATORS] > 0.5 and self.declared_xy is None:
            self.declared_xy = (values[N_ACTUATORS + 1], values[N_ACTUATORS + 2])
            self.declared_time_s = float(physics.data.time)

    # ------------------------------------------------------------------ observation
    def get_observation(self, physics: Physics) -> collections.OrderedDict:
        reading = physics.chemical_reading()
        k = physics.kinematics()  # the accessors' numbers, from one rotation matrix
        obs = collections.OrderedDict()
        obs["chem_left"] = reading[0:1]
        obs["chem_right"] = reading[1:2]
        obs["chem_detected"] = reading[2:4]
        # The physics clock sums 0.01 s steps; rounding to 1 us removes the float dust.
        time_s = round(float(physics.data.time), 6)
        scalars = np.array([k.heading, k.depth, time_s, k.roll, k.pitch, k.water_speed])  # one array, viewed below
        obs["position"] = k.position
        obs["heading"] = scalars[0:1]
        obs["velocity"] = k.velocity_world
        obs["depth"] = scalars[1:2]
        obs["time"] = scalars[2:3]
        obs["current"] = physics.measured_current()
        obs["attitude"] = scalars[3:5]
        obs["angular_velocity"] = k.angular_body
        obs["speed"] = scalars[5:6]
        brief = self._brief.copy()
        obs["area"] = brief[0:5]
        obs["flow_dir_prior"] = brief[5:6]
        obs["mission_speed"] = brief[6:7]
        obs["mission_depth"] = brief[7:8]
        return obs

    def get_reward(self, physics: Physics) -> float:
        if self.declared_xy is not None:
            return 1.0 if self.success else 0.0
        if self.reward == "outcome":
            return 0.0
        distance = math.dist(physics.vehicle_xy(), self.source_xy)
        return float(math.exp(-distance / REWARD_DISTANCE_SCALE_M))

    def get_termination(self, physics: Physics):
        """0 (a termination) on a declaration; 1 (a truncation) once the vehicle is more than
        ``area_margin_m`` outside the operational area; None otherwise."""
        if self.declared_xy is not None:
            self.end_reason = "declared"
            return 0.0
        scn = self.scenario
        x, y = physics.vehicle_xy()
        outside = scn.outside_area_m((x, y))
        if outside > scn.area_margin_m:
            self.end_reason = "left_area"
            self.end_detail = (
                f"left the operational area by {outside:.1f} m (more than area_margin_m = {scn.area_margin_m:g} m) "
                f"at ({x:.1f}, {y:.1f}) m, t = {float(physics.data.time):.1f} s"
            )
            return 1.0
        return None


class _Environment(control.Environment):
    """dm_control's environment, whose time limit ends an episode without asking the task: it says so
    in ``task.end_reason`` ('time_limit')."""

    def step(self, action):
        time_step = super().step(action)
        if time_step.last() and self.task.end_reason is None:
            self.task.end_reason = "time_limit"
        return time_step


def _load(
    scenario_name: str,
    *,
    time_limit: float | None,
    random,
    environment_kwargs,
    flow,
    plume,
    hydrodynamics: str,
    scenario: Scenario | None,
    max_current_mps: float,
    timestep_s: float,
    reward: str = "outcome",
):
    check_arguments(time_limit, environment_kwargs, hydrodynamics, scenario, max_current_mps, timestep_s)
    if random is not None:
        check_seed_argument("tasks.load", "random", random)
    check_field("flow", flow, optional=True)
    check_field("plume", plume, optional=True)
    scn = scenario if scenario is not None else get_scenario(scenario_name)
    if scn.chem_sensor.nose_offset_m != remus.SENSOR_X_M:  # the sites are on the hull: only the separation is free
        raise ConfigError(
            "SensorConfig.nose_offset_m",
            scn.chem_sensor.nose_offset_m,
            f"must be {remus.SENSOR_X_M:g} m for the MuJoCo REMUS 100 (its chem_left/chem_right sites; the kinematic vehicle takes any)",
        )
    physics = _scene_physics(scn.chem_sensor.separation_m, hydrodynamics, timestep_s)
    check_reward(reward)
    task = PlumeTracing(scn, flow=flow, plume=plume, random=random, max_current_mps=max_current_mps, reward=reward)
    return _Environment(
        physics,
        task,
        time_limit=scn.time_limit_s if time_limit is None else time_limit,
        control_timestep=CONTROL_TIMESTEP_S,
        **(environment_kwargs or {}),
    )


def _make_task(name: str):
    def task(
        time_limit=None,
        random=None,
        environment_kwargs=None,
        *,
        flow=None,
        plume=None,
        hydrodynamics="prestero",
        scenario=None,
        max_current_mps=MAX_CURRENT_MPS,
        timestep_s=VehicleConfig.timestep_s,
        reward="outcome",
    ):
        """The named scenario (see the module docstring); ``scenario`` replaces its values."""
        return _load(
            name,
            time_limit=time_limit,
            random=random,
            environment_kwargs=environment_kwargs,
            flow=flow,
            plume=plume,
            hydrodynamics=hydrodynamics,
            scenario=scenario,
            max_current_mps=max_current_mps,
            timestep_s=timestep_s,
            reward=reward,
        )

    task.__name__ = name
    return task


TASK_TAGS = {
    **dict.fromkeys(PAPER_TASKS, "paper"),
    **dict.fromkeys(STRESS_TASKS, "stress"),
    **dict.fromkeys(RANDOM_TASKS, "random"),
}
"""The suite's tag of each scenario of the registry (plumesim.mission.registry.SCENARIOS)."""
for _name in SCENARIOS:
    SUITE.add(TASK_TAGS[_name])(_make_task(_name))
