"""dual_robust (plumesim.planner.robust): one scripted test per rule past the paper."""

import math

import numpy as np
import pytest

from plumesim.geometry import signed_offset, to_local
from plumesim.gnc.guidance import PolygonCommand
from plumesim.planner import ROBUST_TRANSITIONS, PlannerConfig, RobustDualPlanner, RobustPlannerConfig, make_planner
from plumesim.planner.estimation import upflow_offset_posterior
from plumesim.planner.robust import peak_gain
from tests.plumesim.planner.test_fsm import into_track_in, last_transition, lcdp_s_cycle, mapped


def known_cl_robust(**kw):
    """A planner that knows CL_dir; its estimate is the tip of the scripted detections (rule 4's
    move of the tip by the clean samples has a test of its own), and its scripted readings, all
    alike, are not judged by rule 7 (which has tests of its own)."""
    return RobustDualPlanner(
        RobustPlannerConfig(initial_cl_dir_deg=180.0, **{"estimate_from_track": False, "source_gain": 0.0, **kw})
    )


def leg_flying(**kw):
    """A planner that flies the verification leg even where the scripted Reacquire swept it (rule 3)."""
    return known_cl_robust(verify_reuse_sweeps=False, **kw)


def test_the_robust_table_is_checked_and_named():
    planner = make_planner("dual_robust")
    assert isinstance(planner, RobustDualPlanner) and planner.coordinator.transitions == ROBUST_TRANSITIONS
    assert isinstance(planner.config, RobustPlannerConfig)
    with pytest.raises(TypeError, match="RobustPlannerConfig"):
        RobustDualPlanner(PlannerConfig())


# --- rule 2: a wrong CL_dir is spotted by switchless losses on one side, and the plume re-mapped ---


def spot_at_offset(driver, offset_m):
    """The point abreast of the vehicle ``offset_m`` to the port side of the estimated centreline."""
    ctx = driver.planner.context
    pos = driver.position
    e = signed_offset(pos, ctx.centreline_xy, ctx.reference_dir_rad)
    port = np.array([-math.sin(ctx.reference_dir_rad), math.cos(ctx.reference_dir_rad)])
    return pos + (offset_m - e) * port


def lose_at_offset(driver, offset_m, spot=None):
    """Detect once ``offset_m`` to the port side of the estimated centreline (teleported there), then lose the plume."""
    spot = spot_at_offset(driver, offset_m) if spot is None else spot
    driver.step(left=True, position=spot)
    out = driver.run_until(lambda o: o.behaviour != "track_in", max_steps=200)
    return tuple(spot), out


def test_four_switchless_losses_on_one_side_forget_the_plume_and_map_it_again(driver_for):
    driver = driver_for(make_planner("dual_robust"))
    assert mapped(driver).sub_behaviour == "right"
    ctx = driver.planner.context
    for k in range(4):
        spot, out = lose_at_offset(driver, 8.0)
        if k < 3:
            assert out.behaviour == "track_out"
            driver.step(left=True)  # Track-Out meets the plume again: Track-In, no side switch
    t = last_transition(driver.planner)
    assert (t["source"], t["target"], t["outcome"]) == ("track_in", "find_plume", "wrong_cl_dir")
    assert ctx.reference_dir_rad is None and ctx.lt_points == [] and ctx.lcdp_s == []
    assert driver.planner.log.forgets[-1]["reason"].startswith("4 losses without a side switch, all left")
    # Find-Plume heads back across the flow toward the plume just left, not by sign(eta), and
    # reverses 60 m to either side of it instead of at the area's edges.
    lcdp_y = ctx.lcdps[-1][1]
    direction = out.command.direction_rad
    assert math.copysign(1.0, math.sin(direction)) == math.copysign(1.0, lcdp_y - driver.position[1])
    assert ctx.find_y_window == pytest.approx((lcdp_y - 60.0, lcdp_y + 60.0))
    sign = math.copysign(1.0, math.sin(direction))
    out = driver.run_until(lambda o: o.new_command, max_steps=2000)
    assert out.behaviour == "find_plume" and math.copysign(1.0, math.sin(out.command.direction_rad)) == -sign
    assert abs(driver.position[1] - lcdp_y) == pytest.approx(60.0, abs=0.5)
    out = driver.step(left=True)
    assert (out.behaviour, out.sub_behaviour) == ("track_in", "mapping")
    assert len(driver.planner.log.mappings) == 2


@pytest.mark.parametrize("offsets", [(8.0, -8.0, 8.0, 8.0), (8.0, 1.0, 8.0, 8.0)])
def test_losses_on_both_sides_or_on_the_centreline_keep_cl_dir(driver_for, offsets):
    driver = driver_for(make_planner("dual_robust"))
    mapped(driver)
    for offset in offsets:
        _, out = lose_at_offset(driver, offset)
        assert out.behaviour == "track_out"
        driver.step(left=True)
    assert driver.planner.context.reference_dir_rad is not None and driver.planner.log.forgets == []


def test_a_side_switch_clears_the_count_of_losses(driver_for):
    driver = driver_for(make_planner("dual_robust"))
    mapped(driver)
    for _ in range(3):
        lose_at_offset(driver, 8.0)
        driver.step(left=True)
    track_in = driver.planner.coordinator.behaviours["track_in"]
    assert track_in.loss_sides == ["left", "left", "left"]
    high_left = driver.out.sub_behaviour == "right"
    driver.run(50, left=True, right=True, c_left=0.9 if high_left else 0.1, c_right=0.1 if high_left else 0.9)
    assert track_in.loss_sides == []
    _, out = lose_at_offset(driver, 8.0)
    assert out.behaviour == "track_out"


# --- rule 3: the declaration guard and the verification leg ----------------------------------

COMPACT = [(53.0, 2.0), (50.0, 1.0), (52.0, 0.0), (51.0, -1.0)]


def to_candidate(driver, spots=COMPACT):
    into_track_in(driver)
    for spot in spots:
        out = lcdp_s_cycle(driver, spot)
    return out


def test_an_lcdp_s_cluster_spread_across_the_plume_is_not_declared(driver_for):
    driver = driver_for(known_cl_robust())
    out = to_candidate(driver, [(53.0, 6.0), (50.0, -6.0), (52.0, 0.0), (51.0, 1.0)])  # 12 m across
    assert out.behaviour == "track_in" and not out.declared
    assert "spread 12.0 m across the plume > 10 m" in last_transition(driver.planner)["reason"]


def test_a_compact_cluster_is_verified_up_flow_then_declared_with_its_radius(driver_for):
    driver = driver_for(leg_flying())
    out = to_candidate(driver)
    assert out.behaviour == "verify" and not out.declared
    assert isinstance(out.command, PolygonCommand) and not out.command.closed
    estimate = driver.planner.context.candidate["estimate_xy"]
    # The scripted detections are the LCDP-S themselves: the tip (50, 1), across the mid-range
    # of those within 5 m down-flow of it, (2 + -1) / 2.
    assert estimate == pytest.approx((50.0, 0.5))
    leg = to_local(np.array(out.command.vertices_xy[1:]), estimate, 0.0)  # local x down the plume (+x)
    assert leg[:, 0] == pytest.approx([-4.0, -4.0]) and sorted(leg[:, 1]) == pytest.approx([-10.0, 10.0])
    out = driver.run_until(lambda o: o.behaviour != "verify", max_steps=2000)
    assert out.behaviour == "return" and out.declared and out.source_estimate_xy == pytest.approx(estimate)
    declaration = driver.planner.log.declaration
    assert declaration["estimator"] == "robust" and declaration["cl_dir_deg"] == pytest.approx(180.0)
    assert declaration["radius_m"] == pytest.approx(2.0 + 0.5 * (5.0 - 3.0))  # the band saw 3 m of the 5 m plume
    assert last_transition(driver.planner)["outcome"] == "confirmed"


# --- rule 7: a source is where the plume is strongest -----------------------------------------


def test_peak_gain_is_the_highest_reading_near_the_points_over_the_reference():
    track = [(0.0, 0.0), (10.0, 0.0), (3.0, 4.0), (100.0, 0.0)]
    readings = [2.0, 9.0, 6.0, 50.0]
    assert peak_gain(track, readings, [(0.0, 0.0)], 5.0, 2.0) == pytest.approx(3.0)  # (3, 4) is 5 m off: in
    assert peak_gain(track, readings, [(0.0, 0.0), (12.0, 0.0)], 5.0, 2.0) == pytest.approx(4.5)
    assert peak_gain(track, readings, [(0.0, 0.0)], 4.9, 2.0) == pytest.approx(1.0)
    assert peak_gain(track, readings, [(50.0, 50.0)], 5.0, 2.0) == 0.0  # nothing read there
    assert peak_gain(track, readings, [(0.0, 0.0)], 5.0, 0.0) == 0.0  # no reference yet
    assert peak_gain([], [], [(0.0, 0.0)], 5.0, 2.0) == 0.0


def test_the_reference_is_the_first_minute_after_the_first_detection(driver_for):
    driver = driver_for(known_cl_robust(source_gain=5.0))
    driver.run(20)
    ctx = driver.planner.context
    assert ctx.first_detection_s is None and ctx.reference_reading() == 0.0  # readings before it do not count
    driver.step(left=True, c_left=2.0)
    t0 = ctx.first_detection_s
    driver.run(100, left=True, c_left=3.0)  # 10 s later: inside the window
    assert ctx.reference_reading() == 3.0
    while driver.time_s <= t0 + 60.0:
        driver.step()
    driver.step(left=True, c_left=9.0)  # past the window: not the far plume
    assert ctx.first_detection_s == t0 and ctx.reference_reading() == 3.0


@pytest.mark.parametrize("reading, verified", [(4.0, False), (6.0, True)])
def test_a_cluster_no_stronger_than_the_far_plume_is_refused_and_the_plume_mapped_again(driver_for, reading, verified):
    # Every scripted reading is 1.0 (the first detection's too), but one at the last LCDP-S.
    driver = driver_for(leg_flying(source_gain=5.0))
    out = to_candidate(driver, COMPACT[:3])
    ctx = driver.planner.context
    assert driver.time_s > ctx.first_detection_s + 60.0 and ctx.reference_reading() == 1.0
    driver.step(left=True, c_left=reading, position=COMPACT[3])
    out = lcdp_s_cycle(driver, COMPACT[3])
    t = last_transition(driver.planner)
    if verified:
        assert out.behaviour == "verify" and ctx.candidate["peak_gain"] == pytest.approx(reading)
        out = driver.run_until(lambda o: o.behaviour != "verify", max_steps=2000)
        assert out.declared and driver.planner.log.declaration["peak_gain"] == pytest.approx(reading)
    else:
        assert (t["source"], t["target"], t["outcome"]) == ("declare_source", "find_plume", "weak_plume")
        assert not out.declared and ctx.lcdp_s == [] and ctx.candidate is None
        assert driver.planner.log.forgets[-1]["reason"].startswith("readings near the LCDP-S at most 4.0 times")


@pytest.mark.parametrize("start_xy, refused", [((500.0, -250.0), True), ((90.0, -20.0), False)])
def test_rule_7_compares_a_candidate_with_the_plume_met_far_down_flow_of_it_only(driver_for, start_xy, refused):
    # Every scripted reading is 1.0: the cluster reads no more than where the plume was first met.
    # First met 450 m down-flow, that is the far plume: refused. First met 40 m down-flow of the
    # cluster, within reference_min_distance_m (50 m): nothing to compare with, the rule does not apply.
    driver = driver_for(leg_flying(source_gain=5.0), start_xy=start_xy)
    out = to_candidate(driver)
    ctx = driver.planner.context
    assert ctx.reference_reading() == 1.0 and ctx.reference_samples[0][0] == pytest.approx(start_xy[0], abs=5.0)
    t = last_transition(driver.planner)
    if refused:
        assert (t["source"], t["target"], t["outcome"]) == ("declare_source", "find_plume", "weak_plume")
        assert not out.declared and ctx.candidate is None
    else:
        assert out.behaviour == "verify" and ctx.candidate["peak_gain"] is None
        out = driver.run_until(lambda o: o.behaviour != "verify", max_steps=2000)
        assert out.declared and driver.planner.log.declaration["peak_gain"] is None


# --- rule 8: a D_T that bridges the gaps of a moving plume ----------------------------------


@pytest.mark.parametrize("d_t_m", [None, 5.0])
def test_track_in_loses_the_plume_after_d_t_8_m_not_the_papers_5(driver_for, d_t_m):
    driver = driver_for(known_cl_robust(**({} if d_t_m is None else {"d_t_m": d_t_m})))
    into_track_in(driver)
    driver.run(5, left=True)
    last = tuple(driver.position)
    out = driver.run_until(lambda o: o.behaviour != "track_in", max_steps=60)
    assert out.behaviour == "track_out"
    assert math.dist(driver.position, last) == pytest.approx(8.0 if d_t_m is None else 5.0, abs=0.25)
    assert RobustPlannerConfig().d_t_m == 8.0 and PlannerConfig().d_t_m == 5.0  # dual keeps the paper's


def test_losses_near_an_lcdp_s_do_not_count(driver_for):
    # Near the source the plume is left past its end; a centreline fitted down-flow may pass off it.
    driver = driver_for(make_planner("dual_robust"))
    mapped(driver)
    ctx = driver.planner.context
    for _ in range(4):
        spot = spot_at_offset(driver, 8.0)
        ctx.lcdp_s.append(tuple(spot + (3.0, 0.0)))  # an LCDP-S 3 m from where the plume will be lost
        _, out = lose_at_offset(driver, 8.0, spot)
        assert out.behaviour == "track_out"
        driver.step(left=True)
    assert driver.planner.coordinator.behaviours["track_in"].loss_sides == []


def test_plume_up_flow_of_the_candidate_refutes_it_and_tracking_goes_on(driver_for):
    driver = driver_for(leg_flying())
    to_candidate(driver)
    estimate = driver.planner.context.candidate["estimate_xy"]
    out = driver.step(left=True, position=estimate)  # plume at the candidate itself: no verdict
    assert out.behaviour == "verify"
    driver.run_until(lambda o: to_local(driver.position, estimate, 0.0)[0] < -3.0, max_steps=2000)
    out = driver.step(right=True)
    assert out.behaviour == "track_in" and not out.declared and out.new_command
    t = last_transition(driver.planner)
    assert (t["source"], t["target"], t["outcome"]) == ("verify", "track_in", "refuted")
    assert len(driver.planner.context.lcdp_s) == 4 and driver.planner.log.declaration is None
    assert driver.planner.context.candidate is None


def test_a_candidate_under_a_cl_dir_far_from_up_flow_re_maps_the_plume(driver_for):
    # CL_dir 70 deg from the assumed up-flow (180 deg): a plume edge, not a source (rule 5 off: it would hold CL_dir nearer).
    driver = driver_for(RobustDualPlanner(RobustPlannerConfig(initial_cl_dir_deg=110.0, max_track_offset_deg=90.0)))
    into_track_in(driver)
    ctx = driver.planner.context
    ctx.lcdp_s.extend(COMPACT)
    out = driver.planner.coordinator.behaviours["declare_source"].enter(ctx, _input(driver))
    assert out.outcome == "wrong_cl_dir" and "70 deg from the assumed up-flow > 60 deg" in out.reason
    assert ctx.lcdp_s == [] and ctx.reference_dir_rad == pytest.approx(math.radians(110.0))  # back to the prior


def test_a_candidate_whose_up_flow_was_just_swept_clean_is_declared_without_the_leg(driver_for):
    # The scripted Reacquire rectangles crossed the plume 4.5 m up-flow of each LCDP-S, from
    # side to side, without a detection: the leg would fly the same ground again.
    driver = driver_for(known_cl_robust())
    out = to_candidate(driver)
    assert out.behaviour == "return" and out.declared
    assert out.source_estimate_xy == pytest.approx((50.0, 0.5))
    t = last_transition(driver.planner)
    assert (t["source"], t["outcome"]) == ("verify", "confirmed") and "swept clean" in t["reason"]


def _sweep(y_values, upflow_m=4.0):
    """Sensor midpoints on a line across the plume ``upflow_m`` up-flow of (50, 0.5), CL_dir 180 deg (up-flow is -x)."""
    return np.array([(50.0 - upflow_m, 0.5 + y) for y in y_values])


@pytest.mark.parametrize(
    "track, detected, left",
    [
        (_sweep(np.arange(-15.0, 15.01, 0.5)), None, (0.0, 0.0)),  # all swept: no leg
        (_sweep(np.r_[np.arange(-15.0, -2.0, 0.5), np.arange(2.0, 15.01, 0.5)]), None, (-2.5, 2.0)),  # a 4.5 m gap
        (_sweep(np.arange(-15.0, 3.01, 0.5)), None, (3.0, 15.0)),  # Reacquire's edge, ended at the plume
        (_sweep(np.arange(-15.0, 15.01, 0.5), upflow_m=1.0), None, (-15.0, 15.0)),  # nearer than the margin
        (_sweep(np.arange(-15.0, 15.01, 0.5), upflow_m=9.0), None, (-15.0, 15.0)),  # past the band
        (_sweep(np.arange(-15.0, 15.01, 0.5)), 20, (-15.0, 15.0)),  # a detection up-flow: the whole leg
        (np.zeros((0, 2)), None, (-15.0, 15.0)),
    ],
)
def test_the_leg_is_cut_to_what_was_not_just_swept(track, detected, left):
    from plumesim.planner.robust import unswept_span

    flags = np.zeros(len(track), dtype=bool)
    if detected is not None:
        flags[detected] = True
    # CL_dir 180 deg: the local frame runs down the plume (+x), across it is world y - 0.5.
    got = unswept_span(track, flags, (50.0, 0.5), math.pi, near_m=2.0, far_m=8.0, half_width_m=15.0, gap_m=3.0)
    assert got == pytest.approx(left)


def test_a_half_swept_width_gets_half_a_leg(driver_for):
    driver = driver_for(known_cl_robust())
    into_track_in(driver)
    ctx = driver.planner.context
    ctx.lcdp_s.extend(COMPACT)
    for k, y in enumerate(np.arange(-10.0, 3.01, 0.5)):  # across from -10 to 3 m, 4 m up-flow of (50, 0.5)
        ctx._track.append((driver.time_s - 10.0 + 0.01 * k, 46.0, 0.5 + y, False, 0.0))  # the sweep, as observe() keeps it
    ctx.detections.extend(COMPACT)
    out = driver.planner.coordinator.behaviours["declare_source"].enter(ctx, _input(driver))
    assert out.outcome == "candidate"
    out = driver.planner.coordinator.behaviours["verify"].enter(ctx, _input(driver))
    leg = to_local(np.array(out.command.vertices_xy[1:]), ctx.candidate["estimate_xy"], 0.0)
    assert leg[:, 0] == pytest.approx([-4.0, -4.0]) and sorted(leg[:, 1]) == pytest.approx([3.0, 10.0])


def test_cl_dir_is_held_within_the_bound_of_the_assumed_up_flow(driver_for):
    # Rule 5: a CL_dir 70 deg off the up-flow (180 deg) is held at 180 - 30 deg; the Track-In line follows it.
    for bound, expected in ((30.0, 150.0), (90.0, 110.0)):
        driver = driver_for(RobustDualPlanner(RobustPlannerConfig(initial_cl_dir_deg=110.0, max_track_offset_deg=bound)))
        out = into_track_in(driver)
        ctx = driver.planner.context
        assert math.degrees(ctx.reference_dir_rad) == pytest.approx(expected)
        side = out.sub_behaviour
        offset = 25.0 if side == "left" else -25.0
        assert math.degrees(out.command.direction_rad) == pytest.approx(expected + offset)
    held = [e for e in driver.planner.log.cl_estimates if e["status"] == "clamped"]
    assert held == []  # bound 90 deg: nothing held


def test_a_fit_far_from_up_flow_is_held_too(driver_for):
    # The mapping's eq. 3-4 fit, as the switches' refits, passes through rule 5.
    # The scripted mapping fits CL_dir = 162 deg; under a 10 deg bound it is held at 170 deg.
    free = driver_for(RobustDualPlanner(RobustPlannerConfig(max_track_offset_deg=90.0)))
    mapped(free)
    assert math.degrees(free.planner.context.reference_dir_rad) == pytest.approx(162.1, abs=0.1)
    driver = driver_for(RobustDualPlanner(RobustPlannerConfig(max_track_offset_deg=10.0)))
    mapped(driver)
    assert math.degrees(driver.planner.context.reference_dir_rad) == pytest.approx(170.0)
    last = driver.planner.log.cl_estimates[-1]
    assert (last["status"], last["source"], last["cl_dir_deg"]) == ("clamped", "mapping", pytest.approx(170.0))


def test_a_candidate_outside_the_area_is_refused(driver_for):
    driver = driver_for(known_cl_robust())
    into_track_in(driver)
    ctx = driver.planner.context
    ctx.lcdp_s.extend([(-8.0, 2.0), (-10.0, 1.0), (-9.0, 0.0), (-7.0, -1.0)])
    out = driver.planner.coordinator.behaviours["declare_source"].enter(ctx, _input(driver))
    assert out.outcome == "not_declared" and "outside the operational area" in out.reason


def _input(driver):
    from plumesim.planner import PlannerInput

    return PlannerInput(time_s=driver.time_s, position_xy=tuple(driver.position), heading_rad=0.0, c_left=0.0, c_right=0.0,
                        detect_left=False, detect_right=False)  # fmt: skip


def test_robust_config_names_bad_values():
    from plumesim.validation import ConfigError

    with pytest.raises(ConfigError, match="RobustPlannerConfig.max_track_offset_deg = 0.0"):
        RobustPlannerConfig(max_track_offset_deg=0.0)
    with pytest.raises(ConfigError, match="RobustPlannerConfig.verify_gap_m = 0.0"):
        RobustPlannerConfig(verify_gap_m=0.0)
    with pytest.raises(ConfigError, match="RobustPlannerConfig.verify_half_width_m = -1.0"):
        RobustPlannerConfig(verify_half_width_m=-1.0)
    with pytest.raises(ConfigError, match="RobustPlannerConfig.source_estimator = 'x'"):
        RobustPlannerConfig(source_estimator="x")
    with pytest.raises(ConfigError, match="RobustPlannerConfig.drift_points = 1: must be 0 .off. or at least 2"):
        RobustPlannerConfig(drift_points=1)
    with pytest.raises(ConfigError, match="RobustPlannerConfig.drift_step_m = 0.0"):
        RobustPlannerConfig(drift_step_m=0.0)
    assert RobustPlannerConfig(source_estimator="most_left").source_estimator == "most_left"


def test_only_dual_robust_keeps_the_sensors_track_and_only_its_memory(driver_for):
    # Rule 3 reads the last verify_memory_s of the track; the paper's planner keeps none.
    paper = driver_for(make_planner("dual"))
    paper.run(50)
    assert len(paper.planner.context._track) == 0
    robust = driver_for(RobustDualPlanner(RobustPlannerConfig(verify_memory_s=2.0, estimate_memory_s=3.0)))
    robust.run(100)  # 10 s at 10 Hz
    track_xy, detected = robust.planner.context.recent_track()
    assert len(track_xy) == 31 and not detected.any()  # the samples of the last 3 s, both ends included
    assert len(robust.planner.context.recent_track(2.0)[0]) == 21  # Verify's 2 s of them
    # Rules 4 and 7 off: only the verification's memory is kept.
    off = driver_for(RobustDualPlanner(RobustPlannerConfig(verify_memory_s=2.0, estimate_from_track=False, source_gain=0.0)))
    off.run(100)
    assert len(off.planner.context.recent_track()[0]) == 21


def test_the_tip_moves_down_flow_by_the_clean_samples_up_flow_of_it(driver_for):
    # Rule 4 with the track: the scripted Reacquire rectangles swept the plume 4.5 m up-flow of
    # each LCDP-S and detected nothing there; the estimate moves from the tip (50, 0.5) down-flow
    # (+x), by what upflow_offset_posterior gives for the planner's own track.
    driver = driver_for(known_cl_robust(estimate_from_track=True))
    out = to_candidate(driver)
    assert out.declared
    ctx = driver.planner.context
    cfg = driver.planner.config
    shift = upflow_offset_posterior(
        *ctx.recent_track(cfg.estimate_memory_s), (50.0, 0.5), math.pi, reach_m=cfg.tip_reach_m,
        half_width_m=cfg.tip_half_width_m, limit_m=cfg.verify_upflow_m, band_m=cfg.estimate_band_m,
    )  # fmt: skip
    assert -cfg.tip_reach_m <= shift < 0.0
    assert out.source_estimate_xy == pytest.approx((50.0 - shift, 0.5))


# --- rule 6: a plume end that drifts down the flow is not a source -----------------------------

DRIFTING = [(160.0, 50.0), (171.0, 48.0), (185.0, 51.0)]  # gathered in this order, 11 and 14 m down-flow (+x)


def test_lcdp_s_marching_down_flow_forget_the_plume_and_search_again(driver_for):
    driver = driver_for(known_cl_robust())
    into_track_in(driver)
    ctx = driver.planner.context
    ctx.lcdp_s.extend(DRIFTING)
    out = driver.planner.coordinator.behaviours["declare_source"].enter(ctx, _input(driver))
    assert out.outcome == "drifting" and "each 11.0 m or more down-flow" in out.reason
    assert ctx.lcdp_s == [] and ctx.find_toward_xy == DRIFTING[-1]
    assert ctx.find_y_window == pytest.approx((51.0 - 60.0, 51.0 + 60.0))
    assert ROBUST_TRANSITIONS[("declare_source", "drifting")] == "find_plume"


@pytest.mark.parametrize(
    "points, kw",
    [
        (DRIFTING[::-1], {}),  # the same points gathered up the flow: the normal approach to a source
        ([(160.0, 50.0), (167.0, 48.0), (185.0, 51.0)], {}),  # one step of 7 m < 8 m
        ([(150.0, 0.0), *DRIFTING[1:]], {"drift_points": 4}),  # four asked for, three in the chain
        (DRIFTING, {"drift_points": 0}),  # the rule off
    ],
)
def test_lcdp_s_that_do_not_march_down_flow_keep_the_plume(driver_for, points, kw):
    driver = driver_for(known_cl_robust(**kw))
    into_track_in(driver)
    ctx = driver.planner.context
    ctx.lcdp_s.extend(points)
    out = driver.planner.coordinator.behaviours["declare_source"].enter(ctx, _input(driver))
    assert out.outcome == "not_declared" and len(ctx.lcdp_s) == len(points)


# --- rule 9: a failed mapping searches again where the plume was ----------------------------


@pytest.mark.parametrize("rule", [True, False])
def test_a_mapping_that_never_re_enters_searches_again_down_flow_near_the_detection(driver_for, rule):
    driver = driver_for(
        make_planner("dual_robust", RobustPlannerConfig(remap_after_failed_mapping=rule)), start_xy=(300.0, -40.0)
    )
    driver.step()
    driver.run(10)
    out = driver.step(left=True)  # the plume's tip: the mapping's second trackline meets nothing
    assert (out.behaviour, out.sub_behaviour) == ("track_in", "mapping")
    detection = driver.planner.context.last_detection_xy
    out = driver.run_until(lambda o: o.behaviour != "track_in", max_steps=3000)
    t = last_transition(driver.planner)
    assert (t["source"], t["target"], t["outcome"]) == ("track_in", "find_plume", "mapping_failed")
    ctx = driver.planner.context
    assert driver.position[0] < detection[0]  # the mapping's tracklines carried the vehicle up-flow of it
    if rule:
        assert ctx.find_mode == "down" and ctx.find_y_window == pytest.approx((detection[1] - 60.0, detection[1] + 60.0))
        assert "search down-flow within 60 m across the flow of the last detection" in t["reason"]
    else:
        assert ctx.find_mode == "up" and ctx.find_y_window is None


def test_the_re_mapping_search_reverses_at_the_area_edge_when_it_comes_before_its_window(driver_for):
    planner = make_planner("dual_robust")
    driver = driver_for(planner, start_xy=(300.0, 200.0))
    planner.context.find_toward_xy, planner.context.find_y_window = (300.0, 260.0), (200.0, 320.0)
    out = driver.step()
    assert out.behaviour == "find_plume" and math.sin(out.command.direction_rad) > 0.0  # toward the plume, +y
    out = driver.run_until(lambda o: o.new_command, max_steps=2000)
    assert math.sin(out.command.direction_rad) < 0.0  # reversed
    assert driver.position[1] == pytest.approx(250.0, abs=0.5)  # at the area's edge, not the window's 320 m


def test_legs_shorter_than_find_min_leg_m_turn_the_search_along_the_flow(driver_for):
    # A re-mapping window 30 m across: the legs between reversals make no way along the flow.
    planner = make_planner("dual_robust")
    driver = driver_for(planner, start_xy=(300.0, 5.0))
    planner.context.find_toward_xy, planner.context.find_y_window = (300.0, 20.0), (0.0, 30.0)
    driver.step()
    driver.run_until(lambda o: o.new_command, max_steps=2000)  # the first reversal: nothing to compare with yet
    assert planner.context.find_mode == "up"
    driver.run_until(lambda o: o.new_command, max_steps=2000)
    t = [c for c in planner.log.commands if c["behaviour"] == "find_plume"]
    assert planner.context.find_mode == "down" and len(t) == 3
    assert math.cos(driver.out.command.direction_rad) > 0.0  # heading down-flow now


# --- rule 10: a plume lost near the source is searched for near where it was lost -------------


@pytest.mark.parametrize("rule", [True, False])
def test_after_n_r_rectangles_the_search_sweeps_up_flow_near_the_last_lcdp_first(driver_for, rule):
    driver = driver_for(known_cl_robust(remap_after_reacquire=rule), start_xy=(300.0, -40.0))
    into_track_in(driver)
    driver.run(5, left=True)
    driver.run_until(lambda o: o.behaviour == "reacquire", max_steps=300)
    lcdp = driver.planner.context.lcdps[-1]
    out = driver.run_until(lambda o: o.behaviour != "reacquire", max_steps=4000)
    t = last_transition(driver.planner)
    assert out.behaviour == "find_plume" and (t["source"], t["outcome"]) == ("reacquire", "exhausted")
    ctx = driver.planner.context
    assert len(driver.planner.log.forgets) == 1 and ctx.lcdp_s == []  # III.D's forgetting, either way
    if rule:
        assert ctx.find_mode == "up" and ctx.find_y_window == pytest.approx((lcdp[1] - 60.0, lcdp[1] + 60.0))
        assert "search up-flow within 60 m across the flow of the last LCDP first" in t["reason"]
        # The band is swept up-flow to the area's end; then the whole area takes over.
        out = driver.run_until(lambda o: ctx.find_mode == "down", max_steps=20000)
        assert ctx.find_y_window is None and driver.position[0] <= 0.5
    else:
        assert ctx.find_y_window is None
