"""The flow-sensor baseline (Li et al. 2006), one scripted test per transition, and its flow sensor."""

import math

import numpy as np
import pytest

from plumesim.geometry import to_local
from plumesim.gnc.guidance import PolygonCommand
from plumesim.planner import FLOW_TRANSITIONS, FlowMothConfig, FlowSensor, FlowSensorConfig, FlowSensorPlanner, PlannerInput


def deg(rad):
    return math.degrees(rad) % 360.0


def last(planner, n=1):
    return [(t["source"], t["target"], t["outcome"]) for t in planner.log.transitions[-n:]]


def into_track_in(driver):
    driver.step()
    driver.run(10)
    return driver.step(left=True)


def lose_plume(driver):
    driver.run(5, right=True)
    lcdp = tuple(driver.position)
    out = driver.run_until(lambda o: o.behaviour != "track_in", max_steps=40)
    return lcdp, out


def test_the_table_and_no_lcdp_s_outcome():
    planner = FlowSensorPlanner()
    assert planner.coordinator.transitions == FLOW_TRANSITIONS
    assert "detected_lcdp_s" not in planner.coordinator.behaviours["reacquire"].outcomes


def test_needs_a_flow_measurement():
    planner = FlowSensorPlanner()
    with pytest.raises(ValueError, match="flow_xy"):
        planner.step(
            PlannerInput(time_s=0, position_xy=(0, 0), heading_rad=0, c_left=0, c_right=0, detect_left=0, detect_right=0)
        )


def test_find_plume_searches_across_the_measured_flow(driver_for):
    # Flow toward +y: up-flow is -y; the first leg is f_dir + 100 deg = 190 deg.
    driver = driver_for(FlowSensorPlanner(), flow_xy=(0.0, 0.3))
    out = driver.step()
    assert out.behaviour == "find_plume" and deg(out.command.direction_rad) == pytest.approx(190.0)


def test_find_plume_replans_when_the_measured_flow_turns(driver_for):
    driver = driver_for(FlowSensorPlanner())
    assert deg(driver.step().command.direction_rad) == pytest.approx(100.0)
    driver.flow_xy = (0.3 * math.cos(math.radians(30)), 0.3 * math.sin(math.radians(30)))
    out = driver.run_until(lambda o: o.new_command, max_steps=200)
    # The filter (tau = 5 s) turns by 30 (1 - exp(-t / 5)) deg: past the 5 deg threshold at 0.9 s.
    assert 5.0 < deg(out.command.direction_rad) - 100.0 < 7.0
    assert 0.8 < driver.time_s < 1.2


def test_find_plume_to_track_in_up_flow_with_an_offset(driver_for):
    driver = driver_for(FlowSensorPlanner())
    out = into_track_in(driver)
    assert out.behaviour == "track_in" and out.new_command
    assert last(driver.planner) == [("find_plume", "track_in", "detected")]
    # Moving +y (to starboard of the up-flow direction): offset to the right, 180 - 25 deg.
    assert (out.sub_behaviour, deg(out.command.direction_rad)) == ("right", pytest.approx(155.0))


def test_track_in_lost_saves_an_lcdp_tries_to_declare_then_tracks_out(driver_for):
    driver = driver_for(FlowSensorPlanner())
    into_track_in(driver)
    lcdp, out = lose_plume(driver)
    assert driver.planner.log.lcdps[-1]["position_xy"] == pytest.approx(lcdp)
    assert last(driver.planner, 3) == [
        ("find_plume", "track_in", "detected"),
        ("track_in", "declare_source", "lost"),
        ("declare_source", "track_out", "not_declared"),
    ]
    assert out.behaviour == "track_out" and deg(out.command.direction_rad) == pytest.approx(270.0)


def test_track_out_to_track_in_on_detection(driver_for):
    driver = driver_for(FlowSensorPlanner())
    into_track_in(driver)
    lose_plume(driver)
    driver.run(10)
    out = driver.step(right=True)
    assert last(driver.planner) == [("track_out", "track_in", "detected")]
    assert (out.sub_behaviour, deg(out.command.direction_rad)) == ("left", pytest.approx(205.0))


def test_track_out_to_reacquire_then_track_in_or_find_plume(driver_for):
    driver = driver_for(FlowSensorPlanner())
    into_track_in(driver)
    lcdp, _ = lose_plume(driver)
    out = driver.run_until(lambda o: o.behaviour != "track_out", max_steps=100)
    assert out.behaviour == "reacquire" and isinstance(out.command, PolygonCommand)
    assert last(driver.planner) == [("track_out", "reacquire", "exhausted")]
    # Aligned with the measured flow (+x): edges parallel and perpendicular to it.
    local = to_local(out.command.vertices_xy, lcdp, 0.0)
    assert local[0, 0] == pytest.approx(local[1, 0]) and local[1, 1] == pytest.approx(local[2, 1])
    assert local[2, 0] - local[1, 0] == pytest.approx(20.0)
    # A down-flow detection is just a detection here: no LCDP-S.
    driver.run_until(lambda o: to_local(driver.position, lcdp, 0.0)[0] > 5.0, max_steps=800)
    out = driver.step(left=True)
    assert out.behaviour == "track_in" and driver.planner.log.lcdp_s == []
    assert last(driver.planner) == [("reacquire", "track_in", "detected")]


def test_reacquire_to_find_plume_after_n_r_rectangles(driver_for):
    driver = driver_for(FlowSensorPlanner(FlowMothConfig(n_r=1)))
    into_track_in(driver)
    lose_plume(driver)
    driver.run_until(lambda o: o.behaviour == "reacquire", max_steps=100)
    out = driver.run_until(lambda o: o.behaviour != "reacquire", max_steps=2000)
    assert out.behaviour == "find_plume" and last(driver.planner) == [("reacquire", "find_plume", "exhausted")]


def test_three_lcdps_within_4_m_along_the_flow_declare_the_most_up_flow(driver_for):
    driver = driver_for(FlowSensorPlanner())
    into_track_in(driver)
    # LCDPs 3.5 m apart along the flow at most, spread across it; the first one far down-flow.
    for spot in [(80.0, 0.0), (53.0, 3.0), (50.5, -2.0)]:
        driver.step(left=True, position=spot)
        out = driver.run_until(lambda o: o.behaviour != "track_in", max_steps=40)
        assert not out.declared
        driver.run(3)
        driver.step(right=True)  # back to Track-In from Track-Out
    driver.step(left=True, position=(54.0, 1.0))
    out = driver.run_until(lambda o: o.behaviour != "track_in", max_steps=40)
    assert out.declared and out.behaviour == "return"
    assert out.source_estimate_xy == pytest.approx((50.5, -2.0))
    assert last(driver.planner, 2) == [("track_in", "declare_source", "lost"), ("declare_source", "return", "declared")]
    assert driver.planner.log.declaration["span_m"] == pytest.approx(3.5)
    assert driver.planner.log.declaration["rule"] == "LcdpUpflowRule"


def test_flow_sensor_bias_and_noise(rng):
    sensor = FlowSensor(FlowSensorConfig(noise_std_mps=0.05, bias_xy_mps=(0.1, -0.02)), rng)
    samples = np.array([sensor.measure((0.3, 0.0)) for _ in range(4000)])
    assert samples.mean(axis=0) == pytest.approx((0.4, -0.02), abs=0.005)
    assert samples.std(axis=0) == pytest.approx((0.05, 0.05), rel=0.05)
    exact = FlowSensor(FlowSensorConfig(noise_std_mps=0.0), rng)
    assert exact.measure((0.3, 0.1)) == (0.3, 0.1)


def test_config_validation():
    with pytest.raises(ValueError, match=r"FlowMothConfig.d_r_m = 4.0: must be > D_T \* \|cos\(theta\)\|"):
        FlowMothConfig(d_r_m=4.0)
    with pytest.raises(ValueError, match="FlowMothConfig.n_declare"):
        FlowMothConfig(n_declare=1)
    with pytest.raises(ValueError, match="FlowSensorConfig.noise_std_mps = -1"):
        FlowSensorConfig(noise_std_mps=-1.0)
