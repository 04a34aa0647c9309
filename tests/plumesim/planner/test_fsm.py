"""The dual-sensor planner, one scripted test per transition of the paper's text (sections III.A-E)."""

import dataclasses
import math
import types

import numpy as np
import pytest

from plumesim.geometry import to_local, wrap_angle
from plumesim.gnc.guidance import LineCommand, PolygonCommand
from plumesim.planner import (
    DUAL_TRANSITIONS,
    Coordinator,
    DualSensorPlanner,
    PlannerConfig,
    PlannerInput,
    make_planner,
)
from plumesim.planner.context import Behaviour
from plumesim.planner.estimation import fit_centreline, source_estimate_eq56
from plumesim.validation import ConfigError

CL = math.pi  # a prior centreline pointing up-flow (-x), to test Track-In without mapping


def deg(rad):
    return math.degrees(rad) % 360.0


def known_cl_planner(**kw):
    return DualSensorPlanner(PlannerConfig(initial_cl_dir_deg=180.0, **kw))


def last_transition(planner):
    return planner.log.transitions[-1]


def into_track_in(driver):
    """Find-Plume from the start, then a detection by the port sensor."""
    driver.step()
    driver.run(10)
    return driver.step(left=True)


# --- the coordinator ------------------------------------------------------------------------


class _Stub(Behaviour):
    def __init__(self, name, outcomes):
        self.name, self.outcomes = name, outcomes


def test_coordinator_accepts_the_paper_table():
    planner = DualSensorPlanner()
    assert planner.coordinator.transitions == DUAL_TRANSITIONS


@pytest.mark.parametrize(
    "table, message",
    [
        ({("a", "x"): "b"}, "outcome 'y' of 'b' has no target"),
        ({("a", "x"): "b", ("b", "y"): "zz"}, "unknown behaviour 'zz'"),
        ({("a", "x"): "b", ("b", "y"): "a", ("b", "q"): "a"}, "is not an outcome"),
        ({("a", "x"): "a", ("b", "y"): "a"}, "'b' is unreachable"),
    ],
)
def test_coordinator_rejects_a_broken_table(table, message):
    with pytest.raises(ValueError, match=message):
        Coordinator([_Stub("a", ("x",)), _Stub("b", ("y",))], table, initial="a")


def test_make_planner_and_bad_input():
    assert make_planner("dual").strategy == "dual"
    assert make_planner("flow").strategy == "flow"
    with pytest.raises(ValueError, match="strategy = 'moth'"):
        make_planner("moth")
    with pytest.raises(TypeError, match="PlannerConfig"):
        DualSensorPlanner(object())
    with pytest.raises(ValueError, match="c_left"):
        PlannerInput(time_s=0, position_xy=(0, 0), heading_rad=0, c_left=math.nan, c_right=0, detect_left=0, detect_right=0)
    planner = DualSensorPlanner()
    planner.step(PlannerInput(time_s=1.0, position_xy=(0, 0), heading_rad=0, c_left=0, c_right=0, detect_left=0, detect_right=0))
    with pytest.raises(ValueError, match="must not go back"):
        planner.step(
            PlannerInput(time_s=0.5, position_xy=(0, 0), heading_rad=0, c_left=0, c_right=0, detect_left=0, detect_right=0)
        )


# --- Find-Plume (sections II, III.A) ---------------------------------------------------------


def test_find_plume_first_leg_heads_100_deg_from_the_paper_start(driver_for):
    driver = driver_for(DualSensorPlanner())
    out = driver.step()
    assert out.behaviour == "find_plume" and out.new_command
    assert isinstance(out.command, LineCommand)
    assert out.command.start_xy == (500.0, -250.0)
    assert deg(out.command.direction_rad) == pytest.approx(100.0)
    # The paper's first detection (452.6, -21.3) lies 101.7 deg from the start: this course, up
    # to the turn from the initial heading.
    paper = math.degrees(math.atan2(-21.3 + 250.0, 452.6 - 500.0))
    assert abs(paper - deg(out.command.direction_rad)) < 2.0
    outs = driver.run(1200)
    assert not any(o.new_command for o in outs)


def test_find_plume_reverses_at_the_y_edges(driver_for):
    driver = driver_for(DualSensorPlanner(), start_xy=(300.0, 200.0))
    out = driver.step()
    # eta = 0 - 200 < 0: the leg heads -y and up-flow, -100 deg.
    assert deg(out.command.direction_rad) == pytest.approx(260.0)
    out = driver.run_until(lambda o: o.new_command, max_steps=5000)
    assert -250.2 < driver.position[1] <= -250.0
    assert deg(out.command.direction_rad) == pytest.approx(100.0)
    assert out.command.start_xy == pytest.approx(tuple(driver.position))
    out = driver.run_until(lambda o: o.new_command, max_steps=5000)
    assert 250.0 <= driver.position[1] < 250.2
    assert deg(out.command.direction_rad) == pytest.approx(260.0)


def test_find_plume_switches_to_down_flow_search_at_x_min_and_back_at_x_max(driver_for):
    driver = driver_for(DualSensorPlanner(), start_xy=(10.0, 0.0))
    driver.step()
    out = driver.run_until(lambda o: o.new_command, max_steps=5000)
    assert -0.2 < driver.position[0] <= 0.0
    # Down-flow search: 80 deg off the down-flow direction (+x), still toward +y.
    assert deg(out.command.direction_rad) == pytest.approx(80.0)
    assert driver.planner.context.find_mode == "down"
    driver = driver_for(DualSensorPlanner(PlannerConfig(find_start_mode="down")), start_xy=(495.0, 0.0))
    out = driver.step()
    assert deg(out.command.direction_rad) == pytest.approx(80.0)
    out = driver.run_until(lambda o: o.new_command, max_steps=5000)
    assert 500.0 <= driver.position[0] < 500.2
    assert deg(out.command.direction_rad) == pytest.approx(100.0)


def test_find_plume_to_track_in_on_either_sensor(driver_for):
    for flags in ((True, False), (False, True)):
        driver = driver_for(known_cl_planner())
        driver.step()
        out = driver.step(left=flags[0], right=flags[1])
        assert out.behaviour == "track_in" and out.new_command
        t = last_transition(driver.planner)
        assert (t["source"], t["target"], t["outcome"]) == ("find_plume", "track_in", "detected")
        assert ("left" if flags[0] else "right") in t["reason"]
        # The Find-Plume leg moved +y, to starboard of CL_dir = 180 deg: Track-In-to-Right at CL - 25 deg.
        assert out.sub_behaviour == "right"
        assert deg(out.command.direction_rad) == pytest.approx(155.0)


# --- Track-In: mapping (section III.B) -----------------------------------------------------


def test_mapping_two_tracklines_four_points_then_track_in(driver_for):
    driver = driver_for(DualSensorPlanner())
    driver.step()
    driver.run(10)
    out = driver.step(left=True)
    assert (out.behaviour, out.sub_behaviour) == ("track_in", "mapping")
    assert deg(out.command.direction_rad) == pytest.approx(100.0)  # trackline 1 continues the leg
    log = driver.planner.log
    assert [p["kind"] for p in log.lt_points] == ["boundary"]
    driver.run(60, left=True, right=True)  # 12 m inside the plume
    exit1 = tuple(driver.position)
    out = driver.run_until(lambda o: o.new_command, max_steps=60)
    # Reversed D_F = 10 m after the last detection: the course mirrored about the x axis.
    assert deg(out.command.direction_rad) == pytest.approx(260.0)
    assert out.command.start_xy is None  # the trackline starts where the U-turn ends
    assert log.lt_points[1]["position_xy"] == pytest.approx(exit1)
    driver.run(40)  # back toward the plume
    driver.run(60, left=True, right=True)
    exit2 = tuple(driver.position)
    out = driver.run_until(lambda o: o.new_command, max_steps=60)
    assert deg(out.command.direction_rad) == pytest.approx(100.0)  # the return leg
    assert out.command.start_xy is None
    assert [p["kind"] for p in log.lt_points] == ["boundary"] * 4
    assert log.lt_points[3]["position_xy"] == pytest.approx(exit2)
    fit = fit_centreline([p["position_xy"] for p in log.lt_points], 4)
    assert log.cl_estimates[-1]["source"] == "mapping"
    assert log.cl_estimates[-1]["cl_dir_deg"] == pytest.approx(math.degrees(fit.cl_dir_rad))
    assert log.cl_estimates[-1]["cl_angle_deg"] == pytest.approx(fit.cl_angle_deg)
    assert math.cos(fit.cl_dir_rad) < -0.9  # up-flow within 25 deg
    driver.run(20)
    out = driver.step(right=True)
    # Re-entering on the return leg (moving +y, to starboard of CL_dir) starts Track-In-to-Right.
    assert (out.behaviour, out.sub_behaviour, out.new_command) == ("track_in", "right", True)
    # III.B, literally: Track-In's line starts "where the AUV switches to this behavior"
    assert out.command.start_xy == pytest.approx(tuple(driver.position))
    assert wrap_angle(out.command.direction_rad - fit.cl_dir_rad + math.radians(25.0)) == pytest.approx(0.0, abs=1e-9)
    assert log.sub_transitions[-1]["source"] == "mapping" and log.sub_transitions[-1]["target"] == "right"


def test_mapping_that_never_re_enters_goes_back_to_find_plume(driver_for):
    driver = driver_for(DualSensorPlanner())
    into_track_in(driver)
    driver.run(10, left=True)
    driver.run_until(lambda o: o.new_command, max_steps=100)  # trackline 2 begins
    out = driver.run_until(lambda o: o.behaviour != "track_in", max_steps=1000)
    assert out.behaviour == "find_plume" and out.new_command
    t = last_transition(driver.planner)
    assert (t["source"], t["outcome"]) == ("track_in", "mapping_failed")
    assert driver.planner.config.mapping_reentry_limit_m <= 0.2 * 1000


# --- Track-In-to-Right / -Left: the side test and refits (section III.B) --------------------


def test_side_test_can_wait_for_a_full_window_of_fifty(driver_for):
    # PlannerConfig.partial_window='wait': a part-filled window decides nothing.
    driver = driver_for(known_cl_planner(partial_window="wait"))
    assert into_track_in(driver).sub_behaviour == "right"
    outs = driver.run(49, left=True, right=True, c_left=0.9, c_right=0.5)
    assert not any(o.new_command for o in outs)  # 49 > 30, but only 49 of the s f = 50 readings
    out = driver.step(left=True, right=True, c_left=0.9, c_right=0.5)
    assert (out.sub_behaviour, out.new_command) == ("left", True)
    assert "50 of 50 > 30" in driver.planner.log.sub_transitions[-1]["reason"]


def test_a_part_filled_window_counts_against_the_full_windows_threshold(driver_for):
    # The default: the first 30 readings after an activation cannot decide (30 is not > 30),
    # the 31st agreeing one does, 6.2 m into the 10 m Tr_s.
    driver = driver_for(known_cl_planner())
    assert into_track_in(driver).sub_behaviour == "right"
    outs = driver.run(30, left=True, right=True, c_left=0.9, c_right=0.5)
    assert not any(o.new_command for o in outs)
    out = driver.step(left=True, right=True, c_left=0.9, c_right=0.5)
    assert (out.sub_behaviour, out.new_command) == ("left", True)
    assert "31 of 31 > 30" in driver.planner.log.sub_transitions[-1]["reason"]
    with pytest.raises(ConfigError, match="PlannerConfig.partial_window = 'half'"):
        PlannerConfig(partial_window="half")


def test_side_test_switches_above_thirty_of_fifty_not_at_thirty(driver_for):
    driver = driver_for(known_cl_planner())
    assert into_track_in(driver).sub_behaviour == "right"
    outs = driver.run(20, left=True, right=True, c_left=0.5, c_right=0.5)  # ties count for neither side
    outs += driver.run(30, left=True, right=True, c_left=0.9, c_right=0.5)
    assert not any(o.new_command for o in outs)  # a full window, count 30 is not > 30
    out = driver.step(left=True, right=True, c_left=0.9, c_right=0.5)  # 31 of the last 50 > 30
    assert (out.sub_behaviour, out.new_command) == ("left", True)
    assert deg(out.command.direction_rad) == pytest.approx(205.0)  # CL + 25 deg
    assert out.command.start_xy == pytest.approx(tuple(driver.position))
    log = driver.planner.log
    assert log.lt_points[-1] == {"time_s": pytest.approx(driver.time_s), "position_xy": list(driver.position), "kind": "switch"}
    assert log.cl_estimates[-1]["status"] == "not_enough_points"  # one point in L_T: CL_dir kept
    assert log.sub_transitions[-1]["source"] == "right" and "31 of 50 > 30" in log.sub_transitions[-1]["reason"]


def test_side_test_in_left_needs_the_right_sensor_to_dominate(driver_for):
    driver = driver_for(known_cl_planner())
    into_track_in(driver)
    driver.run(50, left=True, right=True, c_left=0.9, c_right=0.5)
    assert driver.out.sub_behaviour == "left"
    # Port still higher: no switch however long, as long as the plume is detected.
    outs = driver.run(100, left=True, right=True, c_left=0.9, c_right=0.5)
    assert not any(o.new_command for o in outs)
    # The window is full already: the 31st starboard-higher reading of the last 50 switches.
    outs = driver.run(31, left=True, right=True, c_left=0.2, c_right=0.6)
    assert not any(o.new_command for o in outs[:-1])
    assert outs[-1].sub_behaviour == "right" and outs[-1].new_command
    assert deg(outs[-1].command.direction_rad) == pytest.approx(155.0)


def test_centreline_refit_on_the_most_recent_four_switch_points(driver_for):
    driver = driver_for(known_cl_planner())
    into_track_in(driver)
    for i in range(4):
        high_left = driver.out.sub_behaviour == "right"
        driver.run(50, left=True, right=True, c_left=0.9 if high_left else 0.1, c_right=0.1 if high_left else 0.9)
    log = driver.planner.log
    points = [p["position_xy"] for p in log.lt_points]
    assert len(points) == 4 and log.cl_estimates[-1]["status"] == "ok"
    fit = fit_centreline(points, 4)
    assert log.cl_estimates[-1]["cl_dir_deg"] == pytest.approx(math.degrees(fit.cl_dir_rad))
    assert wrap_angle(driver.out.command.direction_rad - fit.cl_dir_rad + math.radians(25.0)) == pytest.approx(0.0, abs=1e-9)


# --- Track-In -> Track-Out -> Reacquire (sections III.B-D) ----------------------------------


def lose_plume(driver):
    """From Track-In-to-Right: detect for 1 m, then fly on until Track-Out starts."""
    driver.run(5, left=True)
    last = tuple(driver.position)
    out = driver.run_until(lambda o: o.behaviour != "track_in", max_steps=40)
    return last, out


def test_track_in_to_track_out_after_d_t_saves_the_lcdp(driver_for):
    driver = driver_for(known_cl_planner())
    into_track_in(driver)
    last, out = lose_plume(driver)
    assert out.behaviour == "track_out" and out.new_command
    assert driver.planner.log.lcdps[-1]["position_xy"] == pytest.approx(last)
    assert math.dist(driver.position, last) == pytest.approx(5.0, abs=0.25)
    # The last Track-In crossed to the right: Track-Out crosses back to the left, CL + 90 deg.
    assert deg(out.command.direction_rad) == pytest.approx(270.0)
    t = last_transition(driver.planner)
    assert (t["source"], t["target"], t["outcome"]) == ("track_in", "track_out", "lost")


def test_track_out_to_track_in_keeps_its_cross_direction(driver_for):
    driver = driver_for(known_cl_planner())
    into_track_in(driver)
    lose_plume(driver)
    driver.run(20)
    out = driver.step(right=True)
    assert (out.behaviour, out.sub_behaviour) == ("track_in", "left")
    assert deg(out.command.direction_rad) == pytest.approx(205.0)
    assert last_transition(driver.planner)["outcome"] == "detected"


def reacquire(driver):
    into_track_in(driver)
    lcdp, _ = lose_plume(driver)
    out = driver.run_until(lambda o: o.behaviour != "track_out", max_steps=100)
    return lcdp, out


def test_track_out_to_reacquire_after_d_o_flies_the_rectangle(driver_for):
    driver = driver_for(known_cl_planner())
    lcdp, out = reacquire(driver)
    assert out.behaviour == "reacquire" and isinstance(out.command, PolygonCommand)
    t = last_transition(driver.planner)
    assert (t["source"], t["outcome"]) == ("track_out", "exhausted")
    local = to_local(out.command.vertices_xy, lcdp, 0.0)  # local x axis: CL_dir - 180 deg = +x
    # Start D_T cos 25 up-flow of the LCDP, D_O - D_T sin 25 to its left; D_R = 20 m along.
    x_up = -5.0 * math.cos(math.radians(25))
    half = 15.0 - 5.0 * math.sin(math.radians(25))
    expected = [(x_up, -half), (x_up, half), (x_up + 20.0, half), (x_up + 20.0, -half)]
    assert local.ravel() == pytest.approx(np.ravel(expected), abs=0.3)


def test_reacquire_up_flow_detection_is_not_an_lcdp_s(driver_for):
    driver = driver_for(known_cl_planner())
    lcdp, _ = reacquire(driver)
    # First leg: the up-flow edge, crossing the LCDP line; detect 3 m right of it.
    driver.run_until(lambda o: to_local(driver.position, lcdp, 0.0)[1] > 3.0, max_steps=400)
    out = driver.step(left=True)
    assert (out.behaviour, out.sub_behaviour) == ("track_in", "right")
    assert driver.planner.log.lcdp_s == []
    t = last_transition(driver.planner)
    assert (t["source"], t["target"], t["outcome"]) == ("reacquire", "track_in", "detected")


def test_reacquire_left_detection_starts_track_in_to_left(driver_for):
    driver = driver_for(known_cl_planner())
    lcdp, _ = reacquire(driver)
    driver.run_until(lambda o: to_local(driver.position, lcdp, 0.0)[1] > -8.0, max_steps=400)
    out = driver.step(right=True)
    assert (out.behaviour, out.sub_behaviour) == ("track_in", "left")
    assert deg(out.command.direction_rad) == pytest.approx(205.0)


def test_reacquire_down_flow_detection_is_an_lcdp_s_and_activates_declare_source(driver_for):
    driver = driver_for(known_cl_planner())
    lcdp, _ = reacquire(driver)
    # Fly the up-flow edge and the far side without a detection, then detect down-flow.
    driver.run_until(lambda o: to_local(driver.position, lcdp, 0.0)[0] > 5.0, max_steps=800)
    out = driver.step(left=True)
    log = driver.planner.log
    assert log.lcdp_s[-1]["position_xy"] == pytest.approx(lcdp)
    ends = [(t["source"], t["target"], t["outcome"]) for t in log.transitions[-2:]]
    assert ends == [("reacquire", "declare_source", "detected_lcdp_s"), ("declare_source", "track_in", "not_declared")]
    assert "not_enough_points" in log.transitions[-1]["reason"]
    assert out.behaviour == "track_in" and out.new_command and not out.declared


def test_reacquire_to_find_plume_after_n_r_rectangles(driver_for):
    driver = driver_for(known_cl_planner())
    _, out = reacquire(driver)
    vertices = np.array(out.command.vertices_xy)
    perimeter = np.sum(np.hypot(*(np.roll(vertices, -1, axis=0) - vertices).T))
    mark = driver.planner.context.odometer_m
    out = driver.run_until(lambda o: o.behaviour != "reacquire", max_steps=3000)
    assert out.behaviour == "find_plume" and out.new_command
    assert driver.planner.context.odometer_m - mark == pytest.approx(2 * perimeter, abs=0.25)
    assert last_transition(driver.planner)["outcome"] == "exhausted"


def mapped(driver):
    """The mapping of test_mapping_two_tracklines_four_points_then_track_in, to Track-In-to-Right."""
    driver.step()
    driver.run(10)
    driver.step(left=True)
    driver.run(60, left=True, right=True)
    driver.run_until(lambda o: o.new_command, max_steps=60)
    driver.run(40)
    driver.run(60, left=True, right=True)
    driver.run_until(lambda o: o.new_command, max_steps=60)
    driver.run(20)
    return driver.step(right=True)


def test_reacquire_exhausted_forgets_the_plume_and_maps_it_again(driver_for):
    # III.D: after N_R rectangles "the plume shape and location has changed dramatically".
    driver = driver_for(DualSensorPlanner())
    assert mapped(driver).sub_behaviour == "right"
    ctx = driver.planner.context
    x, y = driver.position
    lcdp_s_cycle(driver, (x - 3.0, y))  # one LCDP-S under the mapped CL_dir
    assert len(ctx.lcdp_s) == 1 and len(ctx.lt_points) == 4 and ctx.reference_dir_rad is not None
    lose_plume(driver)
    driver.run_until(lambda o: o.behaviour == "reacquire", max_steps=200)
    out = driver.run_until(lambda o: o.behaviour != "reacquire", max_steps=3000)
    assert out.behaviour == "find_plume"
    assert ctx.reference_dir_rad is None and ctx.lt_points == [] and ctx.lcdp_s == [] and ctx.cross_to is None
    assert len(driver.planner.log.forgets) == 1 and "forgotten" in last_transition(driver.planner)["reason"]
    driver.run(5)
    out = driver.step(left=True)
    assert (out.behaviour, out.sub_behaviour) == ("track_in", "mapping")  # a new plume mapping (III.B)
    assert len(driver.planner.log.mappings) == 2


def test_forgetting_keeps_a_prior_cl_dir(driver_for):
    driver = driver_for(known_cl_planner())
    reacquire(driver)
    driver.run_until(lambda o: o.behaviour != "reacquire", max_steps=3000)
    assert driver.planner.context.reference_dir_rad == pytest.approx(CL)
    out = driver.step(left=True)
    assert out.behaviour == "track_in" and out.sub_behaviour in ("left", "right")


def test_detections_and_lt_points_are_where_the_sensors_are(driver_for):
    # The LCDP is the detecting (port) sensor's position, 0.58 m ahead of and 0.1 m to port of
    # the navigation centre; a switch point of L_T is midway between the two sensors.
    driver = driver_for(known_cl_planner(), nose_offset_m=0.58)
    into_track_in(driver)
    driver.run(5, left=True)
    port_xy, nav_xy = driver.sensors_xy[0], tuple(driver.position)
    driver.run_until(lambda o: o.behaviour != "track_in", max_steps=40)
    lcdp = driver.planner.context.lcdps[-1]
    assert lcdp == pytest.approx(port_xy, abs=1e-9)
    assert math.dist(lcdp, nav_xy) == pytest.approx(math.hypot(0.58, 0.1), abs=1e-9)
    assert driver.step(left=True, right=True).sub_behaviour == "left"  # Track-Out meets the plume: Track-In again
    driver.run(31, left=True, right=True, c_left=0.5, c_right=0.9)
    left_xy, right_xy = driver.sensors_xy
    switch = driver.planner.log.lt_points[-1]
    assert switch["kind"] == "switch"
    assert switch["position_xy"] == pytest.approx(np.mean([left_xy, right_xy], axis=0), abs=1e-9)


def test_planner_input_detection_point():
    base = dict(time_s=0.0, position_xy=(0.0, 0.0), heading_rad=0.0, c_left=1.0, c_right=1.0)
    sensors = dict(left_xy=(0.6, 0.1), right_xy=(0.6, -0.1))
    assert PlannerInput(**base, detect_left=True, detect_right=False, **sensors).detection_xy == (0.6, 0.1)
    assert PlannerInput(**base, detect_left=False, detect_right=True, **sensors).detection_xy == (0.6, -0.1)
    assert PlannerInput(**base, detect_left=True, detect_right=True, **sensors).detection_xy == pytest.approx((0.6, 0.0))
    assert PlannerInput(**base, detect_left=True, detect_right=False).detection_xy == (0.0, 0.0)  # no sensors given
    with pytest.raises(ValueError, match="both sensor positions"):
        PlannerInput(**base, detect_left=True, detect_right=False, left_xy=(0.6, 0.1))


# --- Declare-Source and Return (section III.E, eq. 5-6) --------------------------------------


def lcdp_s_cycle(driver, lcdp_xy):
    """From Track-In: a detection at ``lcdp_xy``, lose it, Track-Out, Reacquire, detect down-flow."""
    driver.step(left=True, position=lcdp_xy)
    driver.run_until(lambda o: o.behaviour == "reacquire", max_steps=200)
    driver.run_until(lambda o: to_local(driver.position, lcdp_xy, 0.0)[0] > 5.0, max_steps=800)
    return driver.step(right=True)


def test_four_clustered_lcdp_s_declare_by_eq56_then_return(driver_for):
    driver = driver_for(known_cl_planner())
    into_track_in(driver)
    spots = [(53.0, 2.0), (50.0, 1.0), (52.0, 0.0), (51.0, -1.0)]
    for spot in spots[:3]:
        out = lcdp_s_cycle(driver, spot)
        assert out.behaviour == "track_in" and not out.declared
    out = lcdp_s_cycle(driver, spots[3])
    assert out.declared and out.behaviour == "return"
    expected = source_estimate_eq56(spots, CL).xy
    assert expected == pytest.approx((50.0, 0.5))
    assert out.source_estimate_xy == pytest.approx(expected)
    declaration = driver.planner.log.declaration
    assert declaration["estimate_xy"] == pytest.approx(expected)
    assert declaration["span_m"] == pytest.approx(3.0, abs=1e-9)
    # Return: a line from here toward (0, 0).
    x, y = driver.position
    assert out.command.start_xy == pytest.approx((x, y))
    assert out.command.direction_rad == pytest.approx(math.atan2(-y, -x))
    t = last_transition(driver.planner)
    assert (t["source"], t["target"], t["outcome"]) == ("declare_source", "return", "declared")
    # The Return leg is final.
    assert not any(o.new_command for o in driver.run(50, left=True))


def test_most_left_estimator_declares_the_most_up_flow_lcdp_s(driver_for):
    # III.E's alternative: "the most left of the LCDP-S in the local coordinate system".
    driver = driver_for(known_cl_planner(source_estimator="most_left"))
    into_track_in(driver)
    spots = [(53.0, 2.0), (50.0, 1.0), (52.0, 0.0), (51.0, -1.0)]
    for spot in spots:
        out = lcdp_s_cycle(driver, spot)
    assert out.declared and out.source_estimate_xy == pytest.approx((50.0, 1.0))
    declaration = driver.planner.log.declaration
    assert declaration["estimator"] == "most_left" and declaration["cl_dir_deg"] == pytest.approx(180.0)
    with pytest.raises(ConfigError, match="PlannerConfig.source_estimator = 'median'"):
        PlannerConfig(source_estimator="median")


def test_scattered_lcdp_s_do_not_declare(driver_for):
    driver = driver_for(known_cl_planner())
    into_track_in(driver)
    for spot in [(50.0, 1.0), (65.0, 0.0), (80.0, 1.0), (95.0, -1.0)]:
        out = lcdp_s_cycle(driver, spot)
    assert not out.declared and out.behaviour == "track_in"
    assert "not_clustered" in driver.planner.log.transitions[-1]["reason"]


def test_reset_forgets_the_mission(driver_for):
    driver = driver_for(known_cl_planner())
    into_track_in(driver)
    driver.planner.reset()
    assert driver.planner.behaviour is None and driver.planner.log.transitions == []
    out = driver.planner.step(
        PlannerInput(time_s=0.0, position_xy=(500, -250), heading_rad=0, c_left=0, c_right=0, detect_left=0, detect_right=0)
    )
    assert out.behaviour == "find_plume" and out.new_command


def test_log_is_json_ready(driver_for):
    import json

    driver = driver_for(known_cl_planner())
    into_track_in(driver)
    lose_plume(driver)
    data = json.loads(json.dumps(driver.planner.log.to_dict()))
    assert [t["target"] for t in data["transitions"]] == ["find_plume", "track_in", "track_out"]
    assert data["commands"][0]["command"]["kind"] == "line"


def test_planner_input_plain_fast_path_is_the_checked_one(rng):
    # A host's input (floats, bools, tuples of two floats) skips the conversions: the same fields as
    # the same numbers given as numpy scalars, lists and 0/1 (which go through every check).
    def fields(inp):
        return [(f.name, getattr(inp, f.name)) for f in dataclasses.fields(inp)]

    for i in range(200):
        v = rng.normal(size=12) * 10.0 ** rng.integers(-5, 300, size=12)
        plain = dict(
            time_s=float(v[0]),
            position_xy=(float(v[1]), float(v[2])),
            heading_rad=float(v[3]),
            c_left=float(v[4]),
            c_right=float(v[5]),
            detect_left=bool(i % 2),
            detect_right=bool(i % 3 == 0),
            flow_xy=None if i % 4 else (float(v[6]), float(v[7])),
            left_xy=None if i % 5 == 0 else (float(v[8]), float(v[9])),
            right_xy=None if i % 5 == 0 else (float(v[10]), float(v[11])),
        )
        mixed = {
            k: (
                np.float64(x)
                if isinstance(x, float)
                else int(x)
                if isinstance(x, bool)
                else None
                if x is None
                else list(map(np.float64, x))
            )
            for k, x in plain.items()
        }
        a, b = PlannerInput(**plain), PlannerInput(**mixed)
        assert a._is_plain() and not PlannerInput._is_plain(types.SimpleNamespace(**mixed))
        assert fields(a) == fields(b) and all(type(x) is type(y) for (_, x), (_, y) in zip(fields(a), fields(b)))
    # Bad input keeps its errors on the fast path's types, each naming the field and the value.
    good = dict(
        time_s=0.0,
        position_xy=(1.0, 2.0),
        heading_rad=0.0,
        c_left=0.0,
        c_right=0.0,
        detect_left=False,
        detect_right=False,
        flow_xy=(0.1, 0.2),
        left_xy=(1.0, 2.0),
        right_xy=(1.0, 2.0),
    )
    for name in ("time_s", "heading_rad", "c_left", "c_right"):
        for bad in (math.nan, math.inf, -math.inf):
            with pytest.raises(ValueError, match=rf"PlannerInput\.{name} = {bad!r}: must be finite"):
                PlannerInput(**{**good, name: bad})
    for name in ("position_xy", "flow_xy", "left_xy", "right_xy"):
        with pytest.raises(ValueError, match=rf"PlannerInput\.{name}\[1\] = nan: must be finite"):
            PlannerInput(**{**good, name: (1.0, math.nan)})
        with pytest.raises(ValueError, match=rf"PlannerInput\.{name} = \(1.0, 2.0, 3.0\): must be two finite numbers"):
            PlannerInput(**{**good, name: (1.0, 2.0, 3.0)})
    with pytest.raises(ValueError, match="both sensor positions"):
        PlannerInput(**{**good, "right_xy": None})
    big = PlannerInput(**{**good, "time_s": 1e308, "heading_rad": 1e308})  # a sum that overflows: still accepted
    assert (big.time_s, big.heading_rad) == (1e308, 1e308)
