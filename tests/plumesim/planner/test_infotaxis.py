"""The infotaxis strategy: its config's checks, a scripted mission in which the belief must converge on the
source and declare it with a radius that holds it, and determinism."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from plumesim.gnc.guidance import LineOfSightGuidance
from plumesim.mission.kinematic import KinematicVehicle, KinematicVehicleConfig, fly_mission
from plumesim.mission.log import MissionRecorder
from plumesim.planner import STRATEGIES, InfotaxisConfig, InfotaxisPlanner, config_class, make_planner
from plumesim.validation import ConfigError
from plumesim.vehicle.config import SensorConfig

SOURCE = (150.0, 30.0)
FLOW_DIR = math.radians(15.0)
AREA = dict(area_x_m=(0.0, 500.0), area_y_m=(-250.0, 250.0), assumed_flow_dir_deg=19.0)


@pytest.mark.parametrize(
    "field, value, message",
    [
        ("model_current_mps", 0.0, "InfotaxisConfig.model_current_mps = 0.0: must be > 0"),
        ("miss_floor", 0.5, "InfotaxisConfig.miss_floor = 0.5: must be in (0, 0.5)"),
        ("model_threshold_gpm3", 0.01, "InfotaxisConfig.model_threshold_gpm3 = 0.01: must be below one puff's peak"),
        ("leg_lengths_m", (40.0, 20.0), "InfotaxisConfig.leg_lengths_m = (40.0, 20.0): must increase"),
        ("leg_lengths_m", [20.0], "InfotaxisConfig.leg_lengths_m = [20.0]: must be a non-empty tuple"),
        ("score", "greedy", "InfotaxisConfig.score = 'greedy': must be one of 'infotaxis', 'space_aware'"),
        ("n_particles", 8, "InfotaxisConfig.n_particles = 8: must be an integer in [16, inf]"),
        ("declare_mass", 1.0, "InfotaxisConfig.declare_mass = 1.0: must be in (0, 1)"),
        ("direction_halfwidth_deg", 90.0, "InfotaxisConfig.direction_halfwidth_deg = 90.0: must be in [0, 90)"),
        ("verify_pattern", "spiral", "InfotaxisConfig.verify_pattern = 'spiral': must be one of 'line', 'crossflow'"),
        ("verify_passes_m", (), "InfotaxisConfig.verify_passes_m = (): must be a non-empty tuple"),
        ("verify_pass_halfwidth_m", 0.0, "InfotaxisConfig.verify_pass_halfwidth_m = 0.0: must be > 0"),
        ("redraw_scale_m", -1.0, "InfotaxisConfig.redraw_scale_m = -1.0: must be > 0"),
    ],
)
def test_bad_values_name_the_field_the_value_and_the_rule(field, value, message):
    with pytest.raises(ConfigError) as err:
        InfotaxisConfig(**{field: value})
    assert str(err.value).startswith(message)


def test_the_strategy_is_registered_with_its_config():
    assert "infotaxis" in STRATEGIES and config_class("infotaxis") is InfotaxisConfig
    planner = make_planner("infotaxis")
    assert isinstance(planner, InfotaxisPlanner) and not planner.uses_flow_sensor
    # The model's derived constants: one puff of 0.01 g reads above 1e-3 g/m^3 within 0.9 m; the turns are
    # the autopilot's 12 deg/s at 2 m/s.
    assert planner.config.detection_radius_m == pytest.approx(0.901, abs=1e-3)
    assert planner.config.turn_radius_m == pytest.approx(9.549, abs=1e-3)


class _Plume:
    """A steady mean plume (a Gaussian across the flow widening down it): a test geometry, not the missions' plume."""

    def read(self, t, points):
        rel = points[:, :2] - np.array(SOURCE)
        along = rel[:, 0] * math.cos(FLOW_DIR) + rel[:, 1] * math.sin(FLOW_DIR)
        cross = -rel[:, 0] * math.sin(FLOW_DIR) + rel[:, 1] * math.cos(FLOW_DIR)
        half_width = 1.5 + 0.05 * np.maximum(along, 0.0)
        hit = (along > -1.0) & (np.abs(cross) < half_width) & (along < 400.0)
        return float(hit[0]), float(hit[1]), bool(hit[0]), bool(hit[1])


def _fly(planner, steps=9000):
    vehicle = KinematicVehicle(KinematicVehicleConfig(), position_xy=(400.0, 60.0), heading_rad=2.5, depth_m=10.0)
    recorder = MissionRecorder(task="synthetic", strategy="infotaxis", seed=0, source_true_xy=SOURCE, success_radius_m=5.0,
                               planner_log=planner.log)  # fmt: skip
    inputs = []

    class Recording:
        def __init__(self, inner):
            self.inner = inner

        def step(self, inp):
            inputs.append(inp)
            return self.inner.step(inp)

        def __getattr__(self, name):
            return getattr(self.inner, name)

    plume = _Plume()
    fly_mission(
        planner=Recording(planner), vehicle=vehicle, read_chemicals=plume.read, current_at=lambda p: np.array([0.2, 0.05, 0.0]),
        advance_fields=lambda t, dt: None, recorder=recorder, guidance=LineOfSightGuidance(), sensor_config=SensorConfig(),
        time_limit_s=steps * 0.1,
    )  # fmt: skip
    return recorder.summary(), inputs


@pytest.fixture(scope="module")
def mission():
    planner = make_planner("infotaxis", dataclasses.replace(InfotaxisConfig(), **AREA))
    spreads = []
    step = planner.search.step

    def recording_step(ctx, inp):
        spreads.append((inp.time_s, planner.search.belief.spread_m(), planner.search.belief.n_hits))
        return step(ctx, inp)

    planner.search.step = recording_step
    summary, inputs = _fly(planner)
    return planner, summary, inputs, spreads


def test_the_belief_converges_on_the_source_and_declares_it_with_a_radius_that_holds_it(mission):
    planner, summary, inputs, spreads = mission
    assert summary["declared"] and summary["error_m"] < 3.0, summary
    radius = summary["evidence"]["radius_m"]
    cfg = planner.config
    # The stated radius: the posterior's 90 % radius (within the declaration's) and the model's error in quadrature.
    assert summary["error_m"] <= radius <= math.hypot(cfg.declare_radius_m, cfg.stated_model_error_m)
    assert radius >= cfg.stated_model_error_m
    assert summary["evidence"]["estimator"] == "posterior"
    # The belief spread over the area before the first detection and shrank to metres by the declaration.
    first_hit = next(s for t, s, hits in spreads if hits > 0)
    assert spreads[0][1] > 100.0 and first_hit > 20.0 and spreads[-1][1] < 3.0
    decisions = planner.search.decisions
    assert len(decisions) >= 5 and {"plume entered", "plume left"} <= {d.reason for d in decisions}


def test_the_same_inputs_give_the_same_decisions_and_a_seed_draws_another_belief(mission):
    planner, summary, inputs, _ = mission
    again = make_planner("infotaxis", planner.config)
    outputs = [again.step(inp) for inp in inputs]
    assert outputs[-1].declared and again.source_estimate_xy == planner.source_estimate_xy
    assert again.log.to_dict() == planner.log.to_dict()
    np.testing.assert_array_equal(again.belief.x, planner.belief.x)
    other = make_planner("infotaxis", dataclasses.replace(planner.config, seed=1))
    assert not np.array_equal(other.belief.x, make_planner("infotaxis", planner.config).belief.x)


def _concentrated_at_the_last_hit(driver_for, **changes):
    """A planner whose belief sits at (200, 0) after hits from 214 m down to 205 m, none up-flow of it, the
    vehicle at 215 m on the plume's axis."""
    cfg = InfotaxisConfig(area_x_m=(0.0, 500.0), area_y_m=(-250.0, 250.0), n_particles=200, explore_fraction=0.0, **changes)
    planner = make_planner("infotaxis", cfg)
    driver = driver_for(planner, start_xy=(215.0, 0.0))
    driver.step()
    belief = planner.belief
    rng = np.random.default_rng(0)
    belief.set_particles(200.0 + rng.normal(0.0, 0.3, 200), rng.normal(0.0, 0.3, 200), np.zeros(200))
    belief.windows = [(x, 0.0, True) for x in np.arange(205.0, 215.0)]
    belief.n_hits = 10
    return planner, driver


def test_a_belief_concentrated_at_its_last_hit_is_tested_up_flow_before_it_is_declared(driver_for):
    planner, driver = _concentrated_at_the_last_hit(driver_for, verify_pattern="line")
    out = driver.run_until(lambda o: o.new_command, max_steps=40)
    assert not out.declared and planner.search.decisions[-1].reason == "verify"
    assert math.cos(out.command.direction_rad) < -0.99  # up-flow, through the estimate
    out = driver.run_until(lambda o: o.declared, max_steps=400)  # misses up-flow of the estimate: declared
    assert math.dist(out.source_estimate_xy, (200.0, 0.0)) < 1.0
    assert 185.0 < driver.position[0] < 196.0  # three windows past the band's start
    # Without the test the same belief is declared at once, from 15 m down-flow of it.
    planner, driver = _concentrated_at_the_last_hit(driver_for, verify_pattern="line", verify_misses=0)
    out = driver.run_until(lambda o: o.declared, max_steps=40)
    assert driver.position[0] > 210.0


def _on_the_passes(planner, driver, plume=lambda xy: False, max_steps=1500):
    """Step the scripted driver, reading ``plume`` at its position, and put it on each pass's line as the pass is
    commanded (the driver flies a line's direction, not to its start); the outputs until a declaration or a
    belief drawn again."""
    outs = []
    for _ in range(max_steps):
        out = driver.out
        start = None
        if out.new_command and planner.search.decisions[-1].reason.startswith("verify: cross-flow pass"):
            start = out.command.start_xy
        hit = plume(driver.position if start is None else start)
        outs.append(driver.step(left=hit, right=hit, position=start))
        if outs[-1].declared or planner.belief.n_redraws:
            return outs
    raise AssertionError("neither declared nor drawn again")


def test_crossflow_passes_test_a_concentrated_belief_up_flow_before_it_is_declared(driver_for):
    planner, driver = _concentrated_at_the_last_hit(driver_for, verify_pattern="crossflow")
    outs = _on_the_passes(planner, driver)
    passes = [(o.command, d) for o, d in zip([o for o in outs if o.new_command], planner.search.decisions[1:])]
    reasons = [d.reason for d in planner.search.decisions[1:]]
    assert reasons == ["verify: cross-flow pass 2 m up-flow", "verify: cross-flow pass 8 m up-flow"]
    for (command, _), upflow in zip(passes, (2.0, 8.0)):
        assert abs(math.cos(command.direction_rad)) < 0.03  # across the belief's flow direction (0 here)
        assert command.start_xy[0] == pytest.approx(200.0 - upflow, abs=0.5)
        assert abs(command.start_xy[1]) == pytest.approx(planner.config.verify_pass_halfwidth_m, abs=0.5)
    assert outs[-1].declared and math.dist(outs[-1].source_estimate_xy, (200.0, 0.0)) < 1.0
    assert driver.position[0] == pytest.approx(192.0, abs=0.5)  # declared on the second pass, at its far end
    assert abs(driver.position[1]) >= planner.config.verify_pass_halfwidth_m - 0.5


def test_a_hit_up_flow_on_a_pass_draws_the_belief_again_instead_of_declaring(driver_for):
    planner, driver = _concentrated_at_the_last_hit(driver_for, verify_pattern="crossflow")
    hits = planner.belief.n_hits
    outs = _on_the_passes(planner, driver, plume=lambda xy: 190.0 < xy[0] < 215.0 and abs(xy[1]) < 1.0)
    assert not any(o.declared for o in outs) and planner.belief.n_redraws == 1
    assert planner.search.decisions[-1].reason.startswith("passes flown, a hit up-flow of the estimate")
    assert planner.belief.n_hits > hits  # the 8 m pass crossed the plume of a source at (190, 0)
