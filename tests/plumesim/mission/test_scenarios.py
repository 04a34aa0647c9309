"""The three mission scenarios of section IV: their plumes, currents and sensors, as the table says."""

import dataclasses

import numpy as np
import pytest

from plumesim.fields.config import PlumeConfig
from plumesim.fields.flow import FrozenFlow, MeanderingFlow, UniformFlow
from plumesim.mission.registry import SCENARIOS, get_scenario
from plumesim.mission.scenarios import scenario_streams
from plumesim.validation import ConfigError


@pytest.mark.parametrize("name", ["straight", "meander", "dynamic"])
def test_each_plume_is_spun_up_past_x_460_m_at_t_0(name):
    scn = get_scenario(name)
    plume = scn.build_plume(0)
    assert plume.time == pytest.approx(scn.spin_up_time_s) == 1200.0
    pos = plume.positions
    mission_depth = np.abs(pos[:, 2] + scn.depth_m) < 2.0
    # the plume reaches the far end of the area at the mission depth, and the source is still releasing
    assert np.count_nonzero(mission_depth & (pos[:, 0] > 460.0)) > 100
    assert np.count_nonzero(np.hypot(pos[:, 0] - 50.0, pos[:, 1]) < 5.0) > 10
    flow = {"straight": UniformFlow, "meander": FrozenFlow, "dynamic": MeanderingFlow}[name]
    assert isinstance(plume.flow, flow) if name != "meander" else plume.frozen


def test_the_meander_plume_is_static_and_the_dynamic_one_moves():
    meander, dynamic = get_scenario("meander").build_plume(1), get_scenario("dynamic").build_plume(1)
    before = meander.positions.copy(), dynamic.positions[:1000].copy()
    for _ in range(20):
        meander.step(0.5)
        dynamic.step(0.5)
    np.testing.assert_array_equal(meander.positions, before[0])
    assert not np.array_equal(dynamic.positions[:1000], before[1])


def test_the_seed_changes_the_realisation_and_the_same_seed_repeats_it():
    scn = get_scenario("dynamic")
    a, b, c = scn.build_plume(3), scn.build_plume(3), scn.build_plume(4)
    np.testing.assert_array_equal(a.positions, b.positions)
    assert a.n_particles != c.n_particles or not np.array_equal(a.positions, c.positions)
    chem, flow = scenario_streams(3)
    assert chem.entropy == flow.entropy == 3 and chem.spawn_key != flow.spawn_key


def test_the_scenarios_share_one_sensor_model_and_the_paper_set_up():
    sensors = {s.chem_sensor for s in SCENARIOS.values()}
    assert len(sensors) == 1  # the same vehicle and sensors in every mission
    for scn in SCENARIOS.values():
        assert scn.start_xy == (500.0, -250.0) and scn.speed_mps == 2.0 and scn.source_xy == (50.0, 0.0)
        assert scn.area_x_m == (0.0, 500.0) and scn.area_y_m == (-250.0, 250.0)
    with pytest.raises(ConfigError, match="scenario = 'wavy': must be one of 'straight', 'meander', 'dynamic'"):
        get_scenario("wavy")


@pytest.mark.parametrize(
    "changes, match",
    [
        (dict(depth_m=-50.0), r"Scenario.depth_m = -50.0: must be in \(0, 30\) m: between the surface"),
        (dict(depth_m=0.0), r"Scenario.depth_m = 0.0: must be in \(0, 30\)"),
        (dict(depth_m=30.0), r"Scenario.depth_m = 30.0: must be in \(0, 30\)"),
        (dict(depth_m=float("nan")), r"Scenario.depth_m = nan: must be finite"),
        (dict(time_limit_s=float("nan")), r"Scenario.time_limit_s = nan: must be finite"),
        (dict(time_limit_s=float("inf")), r"Scenario.time_limit_s = inf: must be finite"),
        (dict(time_limit_s=0.0), r"Scenario.time_limit_s = 0.0: must be in \[0.1, 86400\]"),
        (dict(time_limit_s=-1.0), r"Scenario.time_limit_s = -1.0: must be in \[0.1, 86400\]"),
        (dict(time_limit_s=0.05), r"Scenario.time_limit_s = 0.05: must be in \[0.1, 86400\]"),  # under one control step
        (dict(time_limit_s=86400.5), r"Scenario.time_limit_s = 86400.5: must be in \[0.1, 86400\]"),  # --time-limit-s's day
        (dict(time_limit_s="1800"), r"Scenario.time_limit_s = '1800': must be a real number"),
        (dict(speed_mps=0.0), r"Scenario.speed_mps = 0.0: must be in \(0, 2.57\]"),
        (dict(speed_mps=3.0), r"Scenario.speed_mps = 3.0: must be in \(0, 2.57\]"),
        (dict(area_x_m=(500.0, 0.0)), r"Scenario.area_x_m = \(500.0, 0.0\): must be \(low, high\) with low < high"),
        (dict(area_y_m=(0.0, float("inf"))), r"Scenario.area_y_m = .*: must be finite"),
        (dict(start_xy=(600.0, 0.0)), r"Scenario.start_xy = \(600.0, 0.0\): must lie in the area \[0, 500\] x \[-250, 250\] m"),
        (dict(start_xy=(1.0,)), r"Scenario.start_xy = \(1.0,\): must be 2 real numbers"),
        (dict(start_heading_deg=float("nan")), r"Scenario.start_heading_deg = nan: must be finite"),
        (dict(success_radius_m=0.0), r"Scenario.success_radius_m = 0.0: must be in \(0, 100\]"),
        (dict(success_radius_m=1e300), r"Scenario.success_radius_m = 1e\+300: must be in \(0, 100\]"),
        (dict(current_mps=-0.5), r"Scenario.current_mps = -0.5: must be in \[0, 10\]"),
        (dict(current_mps=11.0), r"Scenario.current_mps = 11.0: must be in \[0, 10\]"),
        (dict(spin_up_s=-1.0), r"Scenario.spin_up_s = -1.0: must be in \[0, 21600\]"),
        (dict(spin_up_s=1e12), r"Scenario.spin_up_s = 1000000000000.0: must be in \[0, 21600\]"),  # six hours at most
        (dict(spin_up_step_s=1e-9), r"Scenario.spin_up_step_s = 1e-09: must be in \[0.1, 21600\]"),  # 1e12 moves otherwise
        (dict(area_margin_m=-1.0), r"Scenario.area_margin_m = -1.0: must be >= 0"),
        (dict(area_margin_m=float("inf")), r"Scenario.area_margin_m = inf: must be finite"),
        (dict(name=""), r"Scenario.name = '': must be a non-empty string"),
        (dict(plume=PlumeConfig(release_rate=1e12)), r"Scenario.plume.release_rate = 1000000000000.0: must be in \(0, 10000\]"),
        (
            dict(plume=PlumeConfig(max_particles=2**31 - 1)),
            r"Scenario.plume.max_particles = 2147483647: must be an integer in \[1, 10000000\]",
        ),
        (dict(plume=None), r"Scenario.plume = None: must be a PlumeConfig"),
        (dict(flow="meander"), r"Scenario.flow = 'meander': must be None or a MeanderingFlowConfig"),
    ],
)
def test_scenario_values_are_validated(changes, match):
    with pytest.raises(ConfigError, match=match):
        dataclasses.replace(SCENARIOS["straight"], **changes)


def test_scenario_defaults_are_valid_and_the_outside_distance():
    for scn in SCENARIOS.values():
        scn.validate()
    scn = SCENARIOS["straight"]
    assert scn.outside_area_m((250.0, 0.0)) == 0.0 and scn.outside_area_m((500.0, -250.0)) == 0.0
    assert scn.outside_area_m((503.0, -254.0)) == pytest.approx(5.0)
    assert scn.outside_area_m((-10.0, 100.0)) == pytest.approx(10.0)
    # the seabed follows the plume's water column
    deep = dataclasses.replace(scn, plume=dataclasses.replace(scn.plume, domain=((-50.0, 550.0), (-300.0, 300.0), (-60.0, 0.0))))
    assert dataclasses.replace(deep, depth_m=50.0).depth_m == 50.0


def test_the_planner_config_takes_the_missions_quantities_from_the_scenario():
    from plumesim.mission.brief import planner_config_for_scenario
    from plumesim.mission.runners import planner_config_for, split_overrides
    from plumesim.planner import RobustPlannerConfig

    scn = dataclasses.replace(SCENARIOS["straight"], speed_mps=1.2, depth_m=4.0, area_x_m=(-10.0, 520.0))
    for strategy in ("dual", "dual_robust", "flow"):
        cfg = planner_config_for_scenario(scn, strategy)
        assert (cfg.speed_mps, cfg.depth_m, cfg.area_x_m, cfg.area_y_m) == (1.2, 4.0, (-10.0, 520.0), (-250.0, 250.0))
    kept = planner_config_for_scenario(scn, "dual_robust", RobustPlannerConfig(theta_tr_deg=30.0))
    assert kept.theta_tr_deg == 30.0 and kept.speed_mps == 1.2
    sections = split_overrides({"planner.theta_tr_deg": 20.0})
    assert planner_config_for("dual", sections, scn).depth_m == 4.0
    with pytest.raises(ConfigError, match=r"planner.speed_mps = 1.5: is the scenario's: set scenario.speed_mps instead"):
        planner_config_for("dual", split_overrides({"planner.speed_mps": 1.5}), scn)
    # a config of its own that contradicts the scenario is refused, not silently overwritten
    from plumesim.mission.policy import PlannerPolicy
    from plumesim.planner import PlannerConfig

    with pytest.raises(
        ConfigError, match=r"PlannerConfig.depth_m = 7.0: is the scenario's \(10.0\): set Scenario.depth_m instead"
    ):
        PlannerPolicy("dual", PlannerConfig(depth_m=7.0))
    assert PlannerPolicy("dual", PlannerConfig(depth_m=4.0), scenario=scn).planner.config.depth_m == 4.0


def test_the_speed_limit_is_full_thrust_against_the_drag_and_the_freeze_flag_is_checked():
    from plumesim.mission.scenarios import MAX_SPEED_MPS
    from plumesim.vehicle.config import PresteroConfig, VehicleConfig

    assert MAX_SPEED_MPS == 2.57
    assert -PresteroConfig().Xuu * MAX_SPEED_MPS**2 == pytest.approx(VehicleConfig().max_thrust_n, rel=1e-5)
    with pytest.raises(ConfigError, match=r"Scenario.freeze_after_spin_up = 1: must be True or False"):
        dataclasses.replace(SCENARIOS["straight"], freeze_after_spin_up=1)
    assert SCENARIOS["meander"].freeze_after_spin_up and not SCENARIOS["dynamic"].freeze_after_spin_up
