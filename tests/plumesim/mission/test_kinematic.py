"""The kinematic harness: the point vehicle, and whole missions in the real plume."""

import math

import numpy as np
import pytest

from plumesim.geometry import signed_offset
from plumesim.gnc.guidance import LineCommand, LineOfSightGuidance
from plumesim.mission.kinematic import KinematicVehicle, KinematicVehicleConfig
from plumesim.vehicle.config import SensorConfig


def vehicle(heading_deg=0.0, **kw):
    return KinematicVehicle(
        KinematicVehicleConfig(**kw), position_xy=(0.0, 0.0), heading_rad=math.radians(heading_deg), depth_m=10.0
    )


def test_full_rudder_flies_the_turning_circle():
    v = vehicle()
    points = []
    for _ in range(500):
        v.step(v.heading_rad + 3.0, (0.0, 0.0), 0.1)  # far ahead: the rate saturates at 2 V / D
        points.append(v.position_xy.copy())
    points = np.array(points)
    diameter = np.max(np.hypot(*(points[:, None, :] - points[None, :, :]).transpose(2, 0, 1)))
    assert diameter == pytest.approx(19.1, rel=0.01)
    # The turn-rate limit of the MuJoCo REMUS's autopilot (AutopilotConfig.max_turn_rate_deg_s).
    assert math.degrees(KinematicVehicleConfig().max_turn_rate_rps) == pytest.approx(12.0, abs=0.01)


def test_small_heading_errors_decay_with_the_time_constant():
    v = vehicle()
    ref = math.radians(5.0)  # 5 deg / 1 s is below the rate limit: first-order response
    for _ in range(10):
        v.step(ref, (0.0, 0.0), 0.1)
    assert (ref - v.heading_rad) / ref == pytest.approx(0.9**10, rel=1e-9)  # explicit Euler of tau = 1 s


def test_the_vehicle_drifts_with_the_current():
    v = vehicle(heading_deg=90.0)
    for _ in range(100):
        v.step(math.radians(90.0), (0.5, 0.0), 0.1)
    assert v.position_xy == pytest.approx((5.0, 20.0), abs=1e-9)
    assert v.velocity_xyz == pytest.approx((0.5, 2.0, 0.0))


def test_sensor_points_port_and_starboard():
    v = vehicle(heading_deg=90.0)  # heading +y: port is -x
    left, right = v.sensor_points(SensorConfig(nose_offset_m=0.0))
    assert v.sensor_points()[0] == pytest.approx((-0.1, 0.58, -10.0))  # on the nose, as the MJCF sites
    assert left == pytest.approx((-0.1, 0.0, -10.0))
    assert right == pytest.approx((0.1, 0.0, -10.0))


def test_guidance_holds_a_line_across_a_current():
    v = vehicle(heading_deg=0.0)
    guidance = LineOfSightGuidance()
    guidance.set_command(LineCommand(start_xy=(0.0, 10.0), direction_rad=0.0))
    for _ in range(900):
        ref = guidance.update(v.position_xy, 0.1, v.heading_rad)
        v.step(ref.heading_ref_rad, (0.0, 0.4), 0.1)
    assert abs(signed_offset(v.position_xy, (0.0, 10.0), 0.0)) < 0.3
    assert math.sin(v.heading_rad) < -0.15  # it crabs into the current


def test_bad_vehicle_config():
    with pytest.raises(ValueError, match="KinematicVehicleConfig.turning_diameter_m = 0.0: must be > 0"):
        KinematicVehicleConfig(turning_diameter_m=0.0)


# --- whole missions in the real Lagrangian plume (plumesim.fields.plume) ------------------------------

from plumesim.mission.kinematic import run_kinematic_mission  # noqa: E402
from plumesim.mission.log import SUMMARY_KEYS  # noqa: E402
from plumesim.mission.runners import kinematic_runner  # noqa: E402

EVERY_BEHAVIOUR = {"find_plume", "track_in", "track_out", "reacquire", "declare_source", "return"}


def test_one_straight_mission_declares_within_5_m_using_every_behaviour():
    summary, recorder = run_kinematic_mission("straight", "dual", seed=2)
    assert tuple(summary) == SUMMARY_KEYS
    assert summary["declared"] and summary["success"] and summary["error_m"] < 5.0
    assert set(recorder.planner_log.behaviours_used()) == EVERY_BEHAVIOUR
    # Find-Plume's first leg meets the plume near where the paper's did ((452.6, -21.3) at 120 s).
    assert 100.0 < summary["t_first_detection_s"] < 160.0
    assert 440.0 < summary["first_detection_xy"][0] < 470.0
    # Fig. 5: a regular zigzag along the centreline, declared in ten to thirteen minutes (paper: 572 s)
    assert len(recorder.planner_log.sub_transitions) >= 20
    assert summary["t_declared_s"] < 800.0


@pytest.mark.parametrize("scenario, seed", [("meander", 0), ("dynamic", 1)])
def test_one_mission_in_the_meandering_and_the_dynamic_plume(scenario, seed):
    summary, recorder = run_kinematic_mission(scenario, "dual", seed=seed)
    assert summary["success"] and summary["error_m"] < 5.0 and summary["t_declared_s"] < 1000.0
    assert len(recorder.planner_log.sub_transitions) >= 10


def test_the_mapping_finds_the_straight_plumes_direction():
    """Section III.B / IV: the four boundary points give a centreline near the true 0 deg (paper: 4.96 deg).

    With the reversed tracklines anchored at the reversal points, the U-turns pulled trackline 2
    back across the plume on a skewed course and the fit tilted by -19 to -53 deg (seeds 0-9).
    """
    angles, boundaries = [], []
    for seed in range(4):
        _, recorder = run_kinematic_mission("straight", "dual", seed=seed, time_limit_s=230.0)
        mapping = [c for c in recorder.planner_log.cl_estimates if c["source"] == "mapping"]
        assert len(mapping) == 1
        angles.append(mapping[0]["cl_angle_deg"])
        boundaries.append([p["position_xy"][0] for p in recorder.planner_log.lt_points if p["kind"] == "boundary"])
    assert max(map(abs, angles)) < 15.0 and np.mean(np.abs(angles)) < 12.0, angles
    # the tracklines cross on mirrored courses: the two -y points bracket the two +y points along x
    assert all(x[0] > x[1] > x[2] > x[3] for x in boundaries), boundaries


def test_a_mission_is_the_same_for_the_same_seed():
    a, rec_a = run_kinematic_mission("straight", "flow", seed=4, time_limit_s=300.0)
    b, rec_b = run_kinematic_mission("straight", "flow", seed=4, time_limit_s=300.0)
    np.testing.assert_array_equal(rec_a.arrays()["position_xy"], rec_b.arrays()["position_xy"])
    assert a["t_first_detection_s"] == b["t_first_detection_s"]


def test_the_monte_carlo_runner_applies_overrides():
    from plumesim.evaluation.batch import MissionSpec

    with pytest.raises(ValueError, match="planner.bogus"):
        kinematic_runner(MissionSpec(task="straight", strategy="dual", seed=0, overrides=(("planner.bogus", 1),)))
    with pytest.raises(ValueError, match="PlumeConfig.sensing_kernel = 'cube': must be one of 'sphere', 'gaussian'"):
        kinematic_runner(MissionSpec(task="straight", strategy="dual", seed=0, overrides=(("plume.sensing_kernel", "cube"),)))
    with pytest.raises(
        ValueError,
        match="must be section.field with a section in planner, sensor, plume, flow_sensor, scenario, geometry, vehicle, guidance, autopilot",
    ):
        kinematic_runner(MissionSpec(task="straight", strategy="dual", seed=0, overrides=(("flow.noise_gain", 1.0),)))
    with pytest.raises(ValueError, match="scenario"):
        run_kinematic_mission("nowhere")
    # A steeper search (60 deg off up-flow) meets the plume later and farther up-flow.
    spec = MissionSpec(
        task="straight", strategy="flow", seed=2, vehicle="kinematic", overrides=(("planner.find_offset_up_deg", 60.0),)
    )
    steep = kinematic_runner(spec)
    plain, _ = run_kinematic_mission("straight", "flow", seed=2)
    assert steep["first_detection_xy"][0] < plain["first_detection_xy"][0] - 50.0


# The targets for the dual-sensor strategy over seeds 0-9 (declared within 5 m of the source).
DUAL_TARGETS = {"straight": 9, "meander": 9, "dynamic": 8}


@pytest.mark.slow
@pytest.mark.parametrize("scenario", ["straight", "meander", "dynamic"])
def test_ten_seeds_of_each_scenario_dual(scenario):
    summaries = [run_kinematic_mission(scenario, "dual", seed=s) for s in range(10)]
    successes = sum(s["success"] for s, _ in summaries)
    assert successes >= DUAL_TARGETS[scenario], [round(s["error_m"] or -1, 1) for s, _ in summaries]
    used = set().union(*(set(r.planner_log.behaviours_used()) for _, r in summaries))
    assert used == EVERY_BEHAVIOUR


@pytest.mark.slow
@pytest.mark.parametrize("scenario", ["straight", "meander", "dynamic"])
def test_ten_seeds_of_each_scenario_flow_baseline(scenario):
    summaries = [run_kinematic_mission(scenario, "flow", seed=s) for s in range(10)]
    assert sum(s["success"] for s, _ in summaries) >= 9, [round(s["error_m"] or -1, 1) for s, _ in summaries]
