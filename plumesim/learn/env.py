"""A Gymnasium environment for learning agents: the kinematic point vehicle, steered by a heading.

:class:`KinematicPlumeEnv` flies a scenario's mission with the point vehicle of the kinematic harness
(plumesim.mission.kinematic): the same plume, current, chemical sensors and seeding as
``run_kinematic_mission(task, strategy, seed)``, so an episode of seed ``s`` flies the plume a
planner meets in the kinematic mission of seed ``s``.

- **Action**: ``Box([-1, -1], [1, 1], float32)``: ``action[0]`` the heading reference from up-flow
  of the brief's prior f_dir, in units of pi, held for ``decision_period_s``; ``action[1] > 0``
  declares the source at the midpoint of the two sensors and ends the episode.
- **Observations**: the ``tasks`` observations with the point vehicle's values, and ``chem_max`` and
  ``detected_fraction`` over the decision period.
- **Reward** (:data:`LEARNER_REWARDS`): ``"outcome"``, or the privileged ``"distance"`` and
  ``"progress"`` shapings, which read the true source.
- **End**: ``terminated`` on a declaration; ``truncated`` at the time limit or outside the area
  (``info["end_reason"]``).

The spaces, rewards and info in full: docs/guide/observations.md; why a heading relative to the
prior, and why the point vehicle: docs/guide/learning.md.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

try:
    import gymnasium
    from gymnasium import spaces
except ImportError as exc:  # the extra is not installed
    raise ImportError(f"plumesim.learn needs gymnasium: pip install 'plumesim[gym]' ({exc})") from exc

from plumesim.fields.protocol import FieldSet
from plumesim.geometry import wrap_angle
from plumesim.mission.brief import brief_array
from plumesim.mission.kinematic import KinematicVehicle, KinematicVehicleConfig
from plumesim.mission.log import MissionRecorder
from plumesim.mission.registry import get_scenario
from plumesim.mission.scenarios import Scenario, scenario_streams
from plumesim.planner import FlowSensor
from plumesim.planner.types import PlannerLog
from plumesim.validation import ConfigError, check_choice, check_positive, check_seed
from plumesim.vehicle.config import CONTROL_PERIOD_S
from plumesim.vehicle.sensors import ChemicalSensorPair

__all__ = ["KinematicPlumeEnv", "LEARNER_REWARDS", "AGENT_BEHAVIOUR", "OBSERVATION_KEYS"]

LEARNER_REWARDS = ("outcome", "distance", "progress")
"""The reward options of :class:`KinematicPlumeEnv` (module docstring)."""
DISTANCE_SCALE_M = 100.0
"""The ``"distance"`` reward's length scale, the tasks' (``tasks.plume_tracing.REWARD_DISTANCE_SCALE_M``)."""
AGENT_BEHAVIOUR = "agent"
"""The behaviour a learner's mission records at each step (``time_in_behaviour_s.agent`` in its row)."""
TASK_KEYS = ("chem_left", "chem_right", "chem_detected", "position", "heading", "velocity", "depth", "time", "current",
             "attitude", "angular_velocity", "speed", "area", "flow_dir_prior", "mission_speed", "mission_depth")  # fmt: skip
"""The ``tasks`` observation keys, in their order (tasks/plume_tracing.py)."""
_SHAPES = {"chem_left": 1, "chem_right": 1, "chem_detected": 2, "position": 3, "heading": 1, "velocity": 3, "depth": 1,
           "time": 1, "current": 3, "attitude": 2, "angular_velocity": 3, "speed": 1, "area": 5, "flow_dir_prior": 1,
           "mission_speed": 1, "mission_depth": 1, "chem_max": 2, "detected_fraction": 2}  # fmt: skip
OBSERVATION_KEYS = (*TASK_KEYS, "chem_max", "detected_fraction")
"""The observation keys of :class:`KinematicPlumeEnv`: the tasks' and the decision period's two."""


class KinematicPlumeEnv(gymnasium.Env):
    """A scenario's mission with the point vehicle, for learning agents (see the module docstring).

    Args:
        task: a scenario name of :data:`plumesim.mission.registry.SCENARIOS` (``"random_straight"``, ...).
        scenario: a :class:`~plumesim.mission.scenarios.Scenario` replacing the named one's values.
        seed: the first episode's seed when ``reset`` is given none (None: 0).
        decision_period_s: how long each action is held (s), a whole number of 0.1 s control steps.
        time_limit_s: the episode's limit (s); None: the scenario's (1800 s).
        reward: one of :data:`LEARNER_REWARDS`.
        progress_scale_m: the ``"progress"`` reward's length (m): each metre made good toward the
            source pays ``1 / progress_scale_m``.
        freeze_plume: fly a snapshot of the developed plume (``Scenario.freeze_after_spin_up``): the
            same statistics in space without moving a particle (the particles' moves are most of a
            step's cost in a large plume), for training; the benchmark's missions fly the plume as it moves.
        vehicle_config: the point vehicle (default :class:`KinematicVehicleConfig` at the scenario's speed).
        record: keep a :class:`~plumesim.mission.log.MissionRecorder` of every control step; an ended
            episode's ``info["summary"]`` is then its mission summary, as the kinematic harness's.
        strategy: the name the recorder gives the agent (the results rows' ``strategy``).

    Raises:
        ConfigError: a value out of range, an unknown task or reward.
        TypeError: ``scenario`` is not a Scenario.
    """

    metadata = {"render_modes": []}

    def __init__(self, task: str = "random_straight", *, scenario: Scenario | None = None, seed: int | None = None,
                 decision_period_s: float = 1.0, time_limit_s: float | None = None, reward: str = "outcome",
                 progress_scale_m: float = 100.0, freeze_plume: bool = False,
                 vehicle_config: KinematicVehicleConfig | None = None, record: bool = False, strategy: str = "agent"):  # fmt: skip
        if scenario is not None and not isinstance(scenario, Scenario):
            raise TypeError(f"scenario = {scenario!r}: must be a plumesim.mission.scenarios.Scenario (or None)")
        scn = scenario if scenario is not None else get_scenario(task)
        check_choice("KinematicPlumeEnv", "reward", reward, LEARNER_REWARDS)
        check_positive("KinematicPlumeEnv", "decision_period_s", decision_period_s)
        steps = round(decision_period_s / CONTROL_PERIOD_S)
        if steps < 1 or abs(steps * CONTROL_PERIOD_S - decision_period_s) > 1e-9:
            raise ConfigError("KinematicPlumeEnv.decision_period_s", decision_period_s,
                              f"must be a whole number of {CONTROL_PERIOD_S:g} s control steps")  # fmt: skip
        if time_limit_s is not None:
            check_positive("KinematicPlumeEnv", "time_limit_s", time_limit_s)
        check_positive("KinematicPlumeEnv", "progress_scale_m", progress_scale_m)
        if seed is not None:
            check_seed("KinematicPlumeEnv", "seed", seed)
        if freeze_plume:
            scn = dataclasses.replace(scn, freeze_after_spin_up=True)
        self.task = task
        self.task_scenario = scn
        """The scenario as given (a random one undrawn); :attr:`scenario` is the episode's draw."""
        self.scenario = scn
        self.strategy = str(strategy)
        self.reward_name = reward
        self.progress_scale_m = float(progress_scale_m)
        self.record = bool(record)
        self.vehicle_config = vehicle_config
        self.steps_per_decision = int(steps)
        self.time_limit_s = float(scn.time_limit_s if time_limit_s is None else time_limit_s)
        self._n_steps = int(round(self.time_limit_s / CONTROL_PERIOD_S))
        self._seed = 0 if seed is None else int(seed)
        self._episode = 0
        self.action_space = spaces.Box(low=-1.0, high=1.0, shape=(2,), dtype=np.float32)
        bounds = {**dict.fromkeys(("chem_left", "chem_right", "chem_max"), (0.0, np.inf)),
                  **dict.fromkeys(("chem_detected", "detected_fraction"), (0.0, 1.0)),
                  "heading": (-math.pi, math.pi), "time": (0.0, self.time_limit_s)}  # fmt: skip
        self.observation_space = spaces.Dict(
            {k: spaces.Box(*bounds.get(k, (-np.inf, np.inf)), shape=(_SHAPES[k],), dtype=np.float64) for k in OBSERVATION_KEYS}
        )
        self.recorder: MissionRecorder | None = None
        self._vehicle: KinematicVehicle | None = None
        self._done = True

    # ------------------------------------------------------------------ episodes
    @property
    def episode_seed(self):
        """The seed the current episode was drawn from: the seed itself, then ``[seed, k]`` (the tasks' rule)."""
        return self._seed if self._episode <= 1 else [self._seed, self._episode - 1]

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if options:
            raise ValueError(f"options = {options!r}: this environment takes no reset options")
        if seed is not None:
            check_seed("KinematicPlumeEnv.reset", "seed", seed)
            self._seed, self._episode = int(seed), 0
        self._episode += 1
        episode_seed = self.episode_seed
        self.scenario = scn = self.task_scenario.for_seed(episode_seed)
        plume = scn.build_plume(episode_seed)
        self._fields = FieldSet(plume.flow, plume)
        chem_stream, flow_stream = scenario_streams(episode_seed)
        self._sensors = ChemicalSensorPair(scn.chem_sensor, plume, seed=chem_stream)
        self._flow_sensor = FlowSensor(scn.flow_sensor, np.random.default_rng(flow_stream))
        self._vehicle = KinematicVehicle(
            self.vehicle_config if self.vehicle_config is not None else KinematicVehicleConfig(speed_mps=scn.speed_mps),
            position_xy=scn.start_xy,
            heading_rad=math.radians(scn.start_heading_deg),
            depth_m=scn.depth_m,
        )
        self._brief = brief_array(scn)
        self._upflow_rad = float(self._brief[5]) + math.pi
        self._k = 0
        self._yaw_rate = 0.0
        self._current = np.zeros(3)
        self._measured = np.zeros(3)
        self.declared_xy = None
        self.end_reason: str | None = None
        self.end_detail: str | None = None
        self._distance = self._closest = self.distance_to_source_m()
        self._log = PlannerLog()
        self.recorder = None
        if self.record:
            self.recorder = MissionRecorder(task=self.task, strategy=self.strategy, seed=episode_seed,
                                            source_true_xy=scn.source_xy, success_radius_m=scn.success_radius_m,
                                            planner_log=self._log)  # fmt: skip
        self._done = False
        self._period = []
        self._sense()
        return self._observation(), self._info()

    def _sense(self) -> None:
        """The sensors at the vehicle's pose now (10 Hz), the current there, and the record of the step."""
        v, t = self._vehicle, self._k * CONTROL_PERIOD_S
        r = self._sensors.update(t, v.sensor_points(self.scenario.chem_sensor))
        self._reading = r
        self._period.append(r)
        self._current = np.asarray(self._fields.current(v.position_xyz), dtype=float).reshape(-1)
        self._measured[:2] = self._flow_sensor.measure(self._current[:2])
        self._measured[2] = self._current[2]
        if self.recorder is not None:
            self.recorder.record(time_s=t, position_xy=v.position_xy, heading_rad=v.heading_rad, velocity_xyz=v.velocity_xyz,
                                 depth_m=v.depth_m, c_left=r.left, c_right=r.right, detect_left=r.left_detected,
                                 detect_right=r.right_detected, behaviour=AGENT_BEHAVIOUR)  # fmt: skip

    def step(self, action):
        if self._done:
            raise RuntimeError("step() after the episode ended (or before the first reset): call reset()")
        a = np.asarray(action, dtype=np.float64).reshape(-1)
        if a.shape != (2,) or not np.all(np.isfinite(a)):
            raise ValueError(f"action = {action!r}: must be 2 finite numbers (heading in [-1, 1], declare)")
        heading_ref = float(wrap_angle(self._upflow_rad + math.pi * min(max(float(a[0]), -1.0), 1.0)))
        scn, d_before = self.scenario, self._distance
        terminated = truncated = False
        if a[1] > 0.0:
            self.declared_xy = self.sensor_midpoint()
            self.end_reason, terminated = "declared", True
            t = self._k * CONTROL_PERIOD_S
            self._log.declaration = {"time_s": t, "estimate_xy": list(self.declared_xy), "rule": self.strategy}
            self._finish(t, "declared")
        else:
            self._period = []
            for _ in range(self.steps_per_decision):
                v, t = self._vehicle, self._k * CONTROL_PERIOD_S
                heading_before = v.heading_rad
                v.step(heading_ref, self._current[:2], CONTROL_PERIOD_S)
                self._yaw_rate = float(wrap_angle(v.heading_rad - heading_before)) / CONTROL_PERIOD_S
                self._fields.step(t=t, dt=CONTROL_PERIOD_S)
                self._k += 1
                self._sense()
                outside = scn.outside_area_m(v.position_xy)
                if outside > scn.area_margin_m:
                    x, y = v.position_xy
                    self.end_reason, truncated = "left_area", True
                    self.end_detail = (f"left the operational area by {outside:.1f} m (more than area_margin_m = "
                                       f"{scn.area_margin_m:g} m) at ({x:.1f}, {y:.1f}) m, t = {self._k * CONTROL_PERIOD_S:.1f} s")  # fmt: skip
                    self._finish(self._k * CONTROL_PERIOD_S, f"left_area: {self.end_detail}")
                    break
                if self._k >= self._n_steps:
                    self.end_reason, truncated = "time_limit", True
                    self._finish(self._k * CONTROL_PERIOD_S, "time_limit")
                    break
            self._distance = self.distance_to_source_m()
            self._closest = min(self._closest, self._distance)
        self._done = terminated or truncated
        return self._observation(), self._reward(d_before), terminated, truncated, self._info()

    def _finish(self, sim_time_s: float, end_reason: str) -> None:
        if self.recorder is not None:
            self.recorder.finish(sim_time_s=sim_time_s, end_reason=end_reason)

    # ------------------------------------------------------------------ what the agent gets
    def sensor_midpoint(self) -> tuple[float, float]:
        """The horizontal midpoint of the two sensors now: where a declaration is made.

        Returns:
            (x, y) in m, world frame.
        """
        pts = self._vehicle.sensor_points(self.scenario.chem_sensor)
        return (float(0.5 * (pts[0, 0] + pts[1, 0])), float(0.5 * (pts[0, 1] + pts[1, 1])))

    def distance_to_source_m(self) -> float:
        """The vehicle's true horizontal distance to the source: privileged, for rewards and curves.

        Returns:
            The distance in m.
        """
        return math.dist(self._vehicle.position_xy, self.scenario.source_xy)

    @property
    def success(self) -> bool:
        return (
            self.declared_xy is not None
            and math.dist(self.declared_xy, self.scenario.source_xy) <= self.scenario.success_radius_m
        )

    def _reward(self, d_before: float) -> float:
        if self.declared_xy is not None:
            return 1.0 if self.success else 0.0
        if self.reward_name == "distance":
            return float(math.exp(-self._distance / DISTANCE_SCALE_M))
        if self.reward_name == "progress":
            return float((d_before - self._distance) / self.progress_scale_m)
        return 0.0

    def _observation(self) -> dict:
        v, r, period = self._vehicle, self._reading, self._period
        n = len(period)
        vel = v.velocity_xyz
        obs = {
            "chem_left": np.array([r.left]),
            "chem_right": np.array([r.right]),
            "chem_detected": np.array([float(r.left_detected), float(r.right_detected)]),
            "position": v.position_xyz,
            "heading": np.array([v.heading_rad]),
            "velocity": np.array(vel, dtype=np.float64),
            "depth": np.array([v.depth_m]),
            "time": np.array([round(self._k * CONTROL_PERIOD_S, 6)]),
            "current": self._measured.copy(),
            "attitude": np.zeros(2),
            "angular_velocity": np.array([0.0, 0.0, self._yaw_rate]),
            "speed": np.array([v.config.speed_mps]),
            "area": self._brief[0:5].copy(),
            "flow_dir_prior": self._brief[5:6].copy(),
            "mission_speed": self._brief[6:7].copy(),
            "mission_depth": self._brief[7:8].copy(),
            "chem_max": np.array([max(p.left for p in period), max(p.right for p in period)]),
            "detected_fraction": np.array([sum(p.left_detected for p in period) / n, sum(p.right_detected for p in period) / n]),
        }
        return obs

    def _info(self) -> dict:
        info = {
            "time_s": round(self._k * CONTROL_PERIOD_S, 6),
            "end_reason": self.end_reason,
            "end_detail": self.end_detail,
            "declared_xy": self.declared_xy,
            "success": self.success,
            "seed": self.episode_seed,
            "source_distance_m": self._distance,
            "closest_source_distance_m": self._closest,
        }
        if self._done and self.recorder is not None:
            info["summary"] = self.recorder.summary()
        return info
