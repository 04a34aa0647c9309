"""The kinematic harness: a whole plume-tracing mission with a point vehicle instead of MuJoCo.

A fast stand-in for the REMUS 100 dynamics, for tests and Monte Carlo sweeps: the planner,
the guidance, the plume, the current and the sensor models are the real ones; only the
vehicle is kinematic. Each 0.1 s control step (the paper's planning and control cycle):

1. the two chemical sensors sample the plume at their positions (10 Hz);
2. the planner steps on time, navigation position and heading, the readings and flags
   (and, for the baseline, a flow-sensor measurement of the current at the vehicle);
3. a new command goes to :class:`~plumesim.gnc.guidance.LineOfSightGuidance`, which gives the
   heading reference;
4. the step is recorded (:class:`~plumesim.mission.log.MissionRecorder`);
5. the vehicle turns toward the reference and moves at its speed through the water plus the
   local current;
6. the current and the plume advance by the step.

The vehicle (:class:`KinematicVehicleConfig`) turns through a first-order response limited to
the MuJoCo vehicle's 12 deg/s and holds its depth exactly (docs/guide/vehicle.md, "The point vehicle").
"""

from __future__ import annotations

import math
import time
from typing import Callable

import numpy as np

from plumesim.fields.protocol import FieldSet
from plumesim.geometry import wrap_angle
from plumesim.gnc.config import AutopilotConfig, GuidanceConfig
from plumesim.gnc.guidance import LineOfSightGuidance
from plumesim.mission.brief import planner_config_for_scenario
from plumesim.mission.log import MissionRecorder
from plumesim.mission.missions import Stopwatch, drive
from plumesim.mission.registry import get_scenario
from plumesim.mission.scenarios import Scenario, scenario_streams
from plumesim.planner import FlowSensor, PlannerInput, make_planner
from plumesim.planner.fsm import BasePlanner
from plumesim.validation import check_positive, check_seed, config
from plumesim.vehicle.config import CONTROL_PERIOD_S, SensorConfig
from plumesim.vehicle.sensors import ChemicalSensorPair, sensor_points

__all__ = [
    "KinematicVehicleConfig",
    "KinematicVehicle",
    "fly_mission",
    "flight_steps",
    "run_kinematic_mission",
    "kinematic_flight",
]


@config
class KinematicVehicleConfig:
    """The point vehicle of the kinematic harness (docs/guide/vehicle.md, "The point vehicle")."""

    speed_mps: float = 2.0
    """Speed through the water V (m/s): the paper's 2.0 m/s (section IV)."""
    turning_diameter_m: float = 2.0 * 2.0 / math.radians(AutopilotConfig().max_turn_rate_deg_s)
    """Tightest turning circle D (m) at that speed; the turn rate is limited to 2 V / D: by default
    the MuJoCo vehicle's autopilot limit at 2 m/s (12 deg/s, D = 19.1 m)."""
    heading_time_constant_s: float = 1.0
    """tau of the first-order heading response (s)."""

    def validate(self):
        """Check every field; called when the config is built.

        Raises:
            ConfigError: a value out of range, naming the field, the value and what is allowed.
        """
        check_positive(self, "speed_mps", self.speed_mps)
        check_positive(self, "turning_diameter_m", self.turning_diameter_m)
        check_positive(self, "heading_time_constant_s", self.heading_time_constant_s)

    @property
    def max_turn_rate_rps(self) -> float:
        """The turn-rate limit 2 V / D (rad/s)."""
        return 2.0 * self.speed_mps / self.turning_diameter_m


class KinematicVehicle:
    """A point that turns at a limited rate and moves at constant speed through a current.

    Args:
        config: the vehicle's speed, turning circle and heading response.
        position_xy: the start (m).
        heading_rad: the start heading (rad, counter-clockwise from +x).
        depth_m: the depth it holds (m).
    """

    def __init__(self, config: KinematicVehicleConfig, *, position_xy, heading_rad: float, depth_m: float):
        self.config = config
        """The vehicle's speed, turning circle and heading response."""
        self.position_xy = np.array(position_xy, dtype=float)
        """Where the point is (m, world frame)."""
        self.heading_rad = float(heading_rad)
        """Its heading (rad, counter-clockwise from +x)."""
        self.depth_m = float(depth_m)
        """The depth it holds (m)."""
        self.velocity_xyz = np.zeros(3)
        """Its velocity over ground in the last step (m/s, world frame)."""

    @property
    def position_xyz(self) -> np.ndarray:
        """The position (x, y, z) in the world (m, z up)."""
        return np.array([self.position_xy[0], self.position_xy[1], -self.depth_m])

    def sensor_points(self, sensor_config: SensorConfig | None = None) -> np.ndarray:
        """The world positions of the port (left) and starboard (right) sensors on the nose.

        The same geometry as the MJCF sites ``chem_left`` / ``chem_right``
        (plumesim.vehicle.sensors.sensor_points).

        Args:
            sensor_config: the sensors' mounting; None for the default.

        Returns:
            A (2, 3) array: the left sensor's position, then the right's (m).
        """
        return sensor_points(self.position_xyz, self.heading_rad, sensor_config)

    def step(self, heading_ref_rad: float, current_xy, dt: float) -> None:
        """Advance one step: turn toward the reference, move through the water and with the current.

        Args:
            heading_ref_rad: the guidance's heading reference (rad).
            current_xy: the current at the vehicle (m/s).
            dt: the step (s).
        """
        cfg = self.config
        rate = wrap_angle(heading_ref_rad - self.heading_rad) / cfg.heading_time_constant_s
        limit = cfg.max_turn_rate_rps
        rate = min(max(rate, -limit), limit)
        # Exact position over the step for a constant turn rate (an arc), plus the drift.
        psi0 = self.heading_rad
        psi1 = psi0 + rate * dt
        if abs(rate) > 1e-9:
            dx = cfg.speed_mps * (math.sin(psi1) - math.sin(psi0)) / rate
            dy = -cfg.speed_mps * (math.cos(psi1) - math.cos(psi0)) / rate
        else:
            dx, dy = cfg.speed_mps * math.cos(psi0) * dt, cfg.speed_mps * math.sin(psi0) * dt
        dx += float(current_xy[0]) * dt
        dy += float(current_xy[1]) * dt
        self.position_xy = self.position_xy + (dx, dy)
        self.heading_rad = wrap_angle(psi1)
        self.velocity_xyz = np.array([dx / dt, dy / dt, 0.0])


ChemicalReader = Callable[[float, np.ndarray], tuple[float, float, bool, bool]]
"""``read(time_s, sensor_points (2, 3)) -> (c_left, c_right, detect_left, detect_right)``."""


def flight_steps(
    *,
    planner: BasePlanner,
    vehicle: KinematicVehicle,
    read_chemicals: ChemicalReader,
    current_at: Callable[[np.ndarray], np.ndarray],
    advance_fields: Callable[[float, float], None],
    recorder: MissionRecorder,
    guidance: LineOfSightGuidance | None = None,
    measure_flow: Callable[[np.ndarray], tuple[float, float]] | None = None,
    sensor_config: SensorConfig | None = None,
    time_limit_s: float = 1800.0,
    dt_s: float = CONTROL_PERIOD_S,
    stop_on_declaration: bool = True,
    wall_start_s: float | None = None,
):
    """The control loop of the harness over any fields and sensors, as a generator.

    It yields after each control step's vehicle move, before the fields advance, so that missions
    flown in turn (plumesim.mission.missions.fly_together) read a plume shared in lockstep at the
    same move. The mission ends at the declaration (recorded) or at ``time_limit_s``.

    Args:
        planner: the planner (``make_planner(...)``).
        vehicle: the point vehicle, at its start.
        read_chemicals: ``read_chemicals(t, points (2, 3)) -> (c_left, c_right, detect_left,
            detect_right)``.
        current_at: ``current_at(point (3,)) -> (3,)``, the current at the vehicle.
        advance_fields: ``advance_fields(t, dt)`` steps the fields.
        recorder: the mission's recorder.
        guidance: the line-of-sight guidance; None for the default.
        measure_flow: ``measure_flow(true_current_xy) -> (u, v)``, the baseline's flow measurement;
            None for none.
        sensor_config: the sensors' mounting; None for the default.
        time_limit_s: the mission's time limit (s).
        dt_s: the control step (s).
        stop_on_declaration: end the mission at the declaration.
        wall_start_s: the ``time.perf_counter()`` reading the recorded wall time counts from;
            None for now. Only the time spent inside the generator counts.

    Yields:
        None, after each control step's vehicle move.

    Returns:
        The recorder, finished.

    Raises:
        ConfigError: ``dt_s`` or ``time_limit_s`` is not positive.
    """
    check_positive("fly_mission", "dt_s", dt_s)
    check_positive("fly_mission", "time_limit_s", time_limit_s)
    guidance = guidance if guidance is not None else LineOfSightGuidance(GuidanceConfig())
    watch = Stopwatch(wall_start_s)
    n_steps = int(round(time_limit_s / dt_s))
    t = 0.0
    for k in range(n_steps):
        t = k * dt_s
        sensors = vehicle.sensor_points(sensor_config)
        c_left, c_right, det_left, det_right = read_chemicals(t, sensors)
        current = np.asarray(current_at(vehicle.position_xyz), dtype=float).reshape(-1)
        flow_xy = measure_flow(current[:2]) if measure_flow is not None else None
        out = planner.step(
            PlannerInput(
                time_s=t,
                position_xy=tuple(vehicle.position_xy),
                heading_rad=vehicle.heading_rad,
                c_left=c_left,
                c_right=c_right,
                detect_left=det_left,
                detect_right=det_right,
                flow_xy=flow_xy,
                left_xy=(float(sensors[0, 0]), float(sensors[0, 1])),
                right_xy=(float(sensors[1, 0]), float(sensors[1, 1])),
            )
        )
        if out.new_command:
            guidance.set_command(out.command)
        ref = guidance.update(vehicle.position_xy, dt_s, vehicle.heading_rad)
        recorder.record(
            time_s=t,
            position_xy=vehicle.position_xy,
            heading_rad=vehicle.heading_rad,
            velocity_xyz=vehicle.velocity_xyz,
            depth_m=vehicle.depth_m,
            c_left=c_left,
            c_right=c_right,
            detect_left=det_left,
            detect_right=det_right,
            behaviour=out.behaviour,
            sub_behaviour=out.sub_behaviour,
        )
        if out.declared and stop_on_declaration:
            recorder.finish(sim_time_s=t, wall_time_s=watch.elapsed(), end_reason="declared")
            return recorder
        vehicle.step(ref.heading_ref_rad, current[:2], dt_s)
        watch.pause()
        yield
        watch.resume()
        advance_fields(t, dt_s)
    end = "declared" if planner.declared else "time_limit"
    recorder.finish(sim_time_s=n_steps * dt_s, wall_time_s=watch.elapsed(), end_reason=end)
    return recorder


def fly_mission(**kwargs) -> MissionRecorder:
    """:func:`flight_steps` run to its end.

    Args:
        **kwargs: the keyword arguments of :func:`flight_steps`.

    Returns:
        The recorder, finished.
    """
    return drive(flight_steps(**kwargs))


def kinematic_flight(
    scenario: str | Scenario = "straight",
    strategy: str = "dual",
    seed: int = 0,
    planner_config=None,
    time_limit_s: float | None = None,
    *,
    vehicle_config: KinematicVehicleConfig | None = None,
    guidance_config: GuidanceConfig | None = None,
    dt_s: float = CONTROL_PERIOD_S,
):
    """One whole mission with the point vehicle, as a generator (:func:`run_kinematic_mission` runs it).

    The scenario's plume is built and spun up for ``seed``; the vehicle starts at the scenario's
    start on its first Find-Plume course. The mission ends at the declaration or at the time limit.

    Args:
        scenario: a name of plumesim.mission.registry.SCENARIOS or a
            :class:`~plumesim.mission.scenarios.Scenario`.
        strategy: one of plumesim.planner.STRATEGIES.
        seed: the mission's seed, in [0, 2**32 - 1].
        planner_config: the strategy's planner config; None for the paper's.
        time_limit_s: the time limit (s); None for the scenario's (1800 s).
        vehicle_config: the point vehicle; None for one at the scenario's speed.
        guidance_config: the line-of-sight guidance; None for the default.
        dt_s: the control step (s).

    Yields:
        None, after each control step's vehicle move (as :func:`flight_steps`).

    Returns:
        ``(summary, recorder)``: :meth:`MissionRecorder.summary` (its ``wall_time_s`` includes
        the spin-up) and the recorder, which holds every step and the planner log.

    Raises:
        ConfigError: an unknown scenario, a bad seed, or a planner config that contradicts the scenario.
        ValueError: an unknown strategy.
    """
    wall_start = time.perf_counter()
    scn = get_scenario(scenario) if isinstance(scenario, str) else scenario
    check_seed("run_kinematic_mission", "seed", seed)
    scn = scn.for_seed(seed)
    limit = scn.time_limit_s if time_limit_s is None else time_limit_s
    planner = make_planner(strategy, planner_config_for_scenario(scn, strategy, planner_config))
    plume = scn.build_plume(seed)
    fields = FieldSet(plume.flow, plume)
    chem_stream, flow_stream = scenario_streams(seed)
    sensors = ChemicalSensorPair(scn.chem_sensor, plume, seed=chem_stream)
    flow_sensor = FlowSensor(scn.flow_sensor, np.random.default_rng(flow_stream))
    vehicle = KinematicVehicle(
        vehicle_config if vehicle_config is not None else KinematicVehicleConfig(speed_mps=scn.speed_mps),
        position_xy=scn.start_xy,
        heading_rad=math.radians(scn.start_heading_deg),
        depth_m=scn.depth_m,
    )
    recorder = MissionRecorder(
        task=scn.name,
        strategy=strategy,
        seed=seed,
        source_true_xy=scn.source_xy,
        success_radius_m=scn.success_radius_m,
        planner_log=planner.log,
    )

    def read(t, points):
        r = sensors.update(t, points)
        return r.left, r.right, r.left_detected, r.right_detected

    yield from flight_steps(
        planner=planner,
        vehicle=vehicle,
        read_chemicals=read,
        current_at=fields.current,
        advance_fields=lambda t, dt: fields.step(t=t, dt=dt),
        recorder=recorder,
        guidance=LineOfSightGuidance(guidance_config or GuidanceConfig()),
        measure_flow=flow_sensor.measure if planner.uses_flow_sensor else None,
        sensor_config=scn.chem_sensor,
        time_limit_s=limit,
        dt_s=dt_s,
        wall_start_s=wall_start,  # the summary's wall time includes the spin-up
    )
    return recorder.summary(), recorder


def run_kinematic_mission(
    scenario: str | Scenario = "straight",
    strategy: str = "dual",
    seed: int = 0,
    planner_config=None,
    time_limit_s: float | None = None,
    *,
    vehicle_config: KinematicVehicleConfig | None = None,
    guidance_config: GuidanceConfig | None = None,
    dt_s: float = CONTROL_PERIOD_S,
) -> tuple[dict, MissionRecorder]:
    """One whole mission with the point vehicle: :func:`kinematic_flight` run to its end.

    Args:
        scenario: a name of plumesim.mission.registry.SCENARIOS or a Scenario.
        strategy: one of plumesim.planner.STRATEGIES.
        seed: the mission's seed, in [0, 2**32 - 1].
        planner_config: the strategy's planner config; None for the paper's.
        time_limit_s: the time limit (s); None for the scenario's.
        vehicle_config: the point vehicle; None for one at the scenario's speed.
        guidance_config: the line-of-sight guidance; None for the default.
        dt_s: the control step (s).

    Returns:
        ``(summary, recorder)``, as :func:`kinematic_flight`.

    Raises:
        ConfigError: an unknown scenario, a bad seed, or a planner config that contradicts the scenario.
        ValueError: an unknown strategy.
    """
    return drive(
        kinematic_flight(
            scenario,
            strategy,
            seed,
            planner_config,
            time_limit_s,
            vehicle_config=vehicle_config,
            guidance_config=guidance_config,
            dt_s=dt_s,
        )
    )
