"""Scenario geometry as data: refusals, derived fields, files and the --set vector syntax."""

from __future__ import annotations

import dataclasses
import json
import math
import re
import subprocess
import sys

import pytest

from plumesim.evaluation.batch import MissionSpec, parse_sweep
from plumesim.fields.config import MeanderingFlowConfig, PlumeConfig
from plumesim.mission.registry import get_scenario
from plumesim.mission.runners import check_specs
from plumesim.mission.scenario_files import load_scenario, save_scenario, scenario_json
from plumesim.mission.scenarios import Scenario
from plumesim.validation import ConfigError

STRAIGHT = get_scenario("straight")


@pytest.mark.parametrize(
    "changes, message",
    [
        (dict(plume=PlumeConfig(source=(520.0, 0.0, -10.0), domain=((-50, 600), (-300, 300), (-30, 0)))),
         r"Scenario.plume.source = \(520.0, 0.0, -10.0\): must lie in the area \[0, 500\] x \[-250, 250\] m"),
        (dict(plume=PlumeConfig(source=(50.0, 0.0, 1.0), domain=((-50, 550), (-300, 300), (-30, 5)))),
         r"Scenario.plume.source = \(50.0, 0.0, 1.0\): must lie below the surface"),
        (dict(current_mps=2.0), r"Scenario.current_mps = 2.0: must be < speed_mps = 2 m/s"),
        (dict(current_mps=1.0, speed_mps=0.9), r"Scenario.current_mps = 1.0: must be < speed_mps = 0.9 m/s"),
        (dict(spin_up_s=600.0), r"Scenario.spin_up_s = 600.0: must be >= 900 s for the plume to reach the start \(450 m down-flow"),
        (dict(plume=PlumeConfig(domain=((-50.0, 450.0), (-300.0, 300.0), (-30.0, 0.0)))),
         r"Scenario.plume.domain = .*: must hold the area, whose bounding box is \[0, 500\] x \[-250, 250\] m"),
        (dict(current_mps=0.0), r"Scenario.spin_up_s = None: must be given when current_mps is 0"),
        (dict(start_xy=(600.0, 0.0)), r"Scenario.start_xy = \(600.0, 0.0\): must lie in the area"),
        (dict(area_rotation_deg=45.0), r"Scenario.start_xy = \(500.0, -250.0\): must lie in the area .* turned 45 deg"),
        (dict(flow=MeanderingFlowConfig(mean_velocity_mps=(0.0, 0.3))), r"Scenario.flow.mean_velocity_mps = \(0.0, 0.3\): is the scenario's mean current"),
        (dict(flow_dir_prior_error_deg=90.0), r"Scenario.flow_dir_prior_error_deg = 90.0: must be in \(-90, 90\)"),
    ],
)  # fmt: skip
def test_a_scenario_refuses_a_geometry_no_mission_can_fly(changes, message):
    with pytest.raises(ConfigError, match=message):
        dataclasses.replace(STRAIGHT, **changes)


def test_an_explicit_short_spin_up_is_taken_when_asked_for():
    quick = dataclasses.replace(STRAIGHT, spin_up_s=60.0, allow_short_spin_up=True)
    assert quick.spin_up_time_s == 60.0


def test_the_papers_numbers_are_derived_from_its_scenario():
    # Domain, grid, warm-up and spin-up are derived, and are the paper's: the missions fly as they did.
    assert STRAIGHT.spin_up_s is None and STRAIGHT.spin_up_time_s == 1200.0
    assert STRAIGHT.plume_config is STRAIGHT.plume and STRAIGHT.plume.domain == ((-50.0, 550.0), (-300.0, 300.0), (-30.0, 0.0))
    meander = get_scenario("meander")
    assert meander.flow_config is meander.flow and meander.flow.warm_up_s == 1500.0
    # Elsewhere they follow the scenario: a wider area, a slower current along +y.
    wide = dataclasses.replace(STRAIGHT, area_y_m=(-400.0, 400.0), start_xy=(250.0, 400.0), current_mps=0.25, current_dir_deg=90.0,
                               start_heading_deg=0.0, flow=MeanderingFlowConfig.meander())  # fmt: skip
    assert wide.plume_config.domain == ((-50.0, 550.0), (-450.0, 450.0), (-30.0, 0.0))
    assert (wide.flow_config.x_range_m, wide.flow_config.y_range_m) == ((-100.0, 600.0), (-500.0, 500.0))
    u, v = wide.flow_config.mean_velocity_mps
    assert u == pytest.approx(0.0, abs=1e-15) and v == 0.25
    assert wide.flow_config.warm_up_s == 4000.0  # one crossing of the 1000 m grid at 0.25 m/s
    # 1.2 x (the start's 400 m down the flow of the source at (50, 0), plus the 50 m pad) / 0.25 m/s
    assert wide.spin_up_time_s == 2160.0


def test_a_turned_scenario_turns_its_area_source_start_and_current():
    turned = STRAIGHT.turned(90.0)
    assert turned.area_rotation_deg == 90.0 and turned.current_dir_deg == 90.0 and turned.flow_dir_prior_deg == 90.0
    assert turned.source_xy == pytest.approx((0.0, 50.0), abs=1e-12)
    assert turned.start_xy == pytest.approx((250.0, 500.0))
    (x0, x1), (y0, y1) = turned.area.bounds
    assert (x0, x1, y0, y1) == pytest.approx((-250.0, 250.0, 0.0, 500.0), abs=1e-9)
    assert turned.spin_up_time_s == 1200.0 and turned.outside_area_m((0.0, 600.0)) == pytest.approx(100.0)


@pytest.mark.parametrize("angle_deg", [90.0, 180.0, 225.0, -45.0])
def test_a_turned_scenario_takes_a_domain_around_its_turned_area(angle_deg):
    # Turned by 180 deg the source (-50, 0) falls on the edge of PlumeConfig's default box: the turned
    # plume's domain is the turned area's, padded, and holds it.
    turned = STRAIGHT.turned(angle_deg)
    (ax0, ax1), (ay0, ay1) = turned.area.bounds
    (dx0, dx1), (dy0, dy1), _ = turned.plume_config.domain
    assert (dx0, dx1, dy0, dy1) == pytest.approx((ax0 - 50.0, ax1 + 50.0, ay0 - 50.0, ay1 + 50.0))
    assert turned.spin_up_time_s == 1200.0


@pytest.mark.parametrize("name", ["straight", "random_dynamic_strong"])
def test_a_saved_scenario_reads_back_the_same(tmp_path, name):
    scn = dataclasses.replace(get_scenario(name).turned(30.0), name="mine")
    path = save_scenario(tmp_path / "mine.json", scn)
    assert load_scenario(path) == scn
    assert json.loads(path.read_text())["format"] == "plumesim-scenario/1"
    assert scenario_json(load_scenario(path)) == scenario_json(scn)


def test_a_scenario_file_with_a_bad_field_is_refused_naming_it(tmp_path):
    data = json.loads(scenario_json(STRAIGHT))
    data["scenario"]["plume"]["release_rat"] = 5.0
    (tmp_path / "bad.json").write_text(json.dumps(data))
    with pytest.raises(ConfigError, match="scenario.plume.release_rat = 5.0: is not a field of PlumeConfig"):
        load_scenario(tmp_path / "bad.json")
    (tmp_path / "text.json").write_text("not json")
    with pytest.raises(ConfigError, match="is not JSON"):
        load_scenario(tmp_path / "text.json")


@pytest.mark.parametrize(
    ("name", "content", "message"),
    [
        ("text.nc", "not NetCDF", "'text.nc': is not a file xarray can read (ValueError"),
        ("empty.nc", "", "'empty.nc': is not a file xarray can read"),
        ("digits.json", '{"format": ' + "9" * 5000 + "}", "is not JSON (Exceeds the limit"),
        ("deep.json", "[" * 100_000, "is not JSON (maximum recursion depth"),
        ("large.json", None, "is larger than 16777216 bytes"),
    ],
)
def test_a_scenario_file_that_cannot_be_one_is_refused_naming_it(tmp_path, name, content, message):
    path = tmp_path / name
    if content is None:
        with open(path, "wb") as f:
            f.truncate((1 << 24) + 1)  # sparse: no disk used
    else:
        path.write_text(content)
    with pytest.raises(ConfigError, match=re.escape(message)):
        load_scenario(path)


def test_set_takes_vectors_in_brackets_and_keeps_the_comma_for_sweeps():
    assert parse_sweep("scenario.start_xy=[480,-200]") == ("scenario.start_xy", [(480, -200)])
    assert parse_sweep("scenario.start_xy=[480,-200],[400,0]") == ("scenario.start_xy", [(480, -200), (400, 0)])
    assert parse_sweep("plume.domain=[[-50,600],[-300,300],[-30,0]]")[1] == [((-50, 600), (-300, 300), (-30, 0))]
    assert parse_sweep("planner.theta_tr_deg=15,25") == ("planner.theta_tr_deg", [15, 25])
    for bad in ("scenario.start_xy=[480,-200", "scenario.start_xy=480,-200]"):
        with pytest.raises(ValueError, match="bracket|closes nothing"):
            parse_sweep(bad)
    spec = MissionSpec(task="straight", strategy="dual", seed=0, overrides=(("scenario.start_xy", [480, -200]),))
    check_specs([spec])  # a list arrives as the tuple the scenario holds
    assert spec.overrides == (("scenario.start_xy", (480, -200)),) and hash(spec)
    assert MissionSpec.from_dict(spec.to_dict()) == spec


def test_mc_and_mission_fly_a_scenario_saved_as_a_file(tmp_path):
    scn = dataclasses.replace(STRAIGHT.turned(90.0), name="turned90", spin_up_s=30.0, allow_short_spin_up=True, time_limit_s=20.0)
    path = save_scenario(tmp_path / "turned.json", scn)
    out = tmp_path / "mc"
    run = [sys.executable, "-m", "plumesim", "mc", "--scenario", str(path), "--strategies", "dual", "--seeds", "0",
           "--vehicle", "kinematic", "--out", str(out), "--no-plots"]  # fmt: skip
    done = subprocess.run(run, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    (row,) = [json.loads(line) for line in (out / "results.jsonl").read_text().splitlines()]
    assert row["task"] == "turned90" and row["scenario"]["scenario"]["area_rotation_deg"] == 90.0
    assert row["sim_time_s"] == pytest.approx(20.0, abs=0.2)
    again = subprocess.run(run, capture_output=True, text=True, timeout=300)  # resumes: nothing left to fly
    assert again.returncode == 0 and len((out / "results.jsonl").read_text().splitlines()) == 1
    done = subprocess.run([sys.executable, "-m", "plumesim", "mission", "--scenario", str(path), "--seed", "0", "--json"],
                          capture_output=True, text=True, timeout=300)  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout.strip().splitlines()[-1])["task"] == "turned90"
    bad = subprocess.run([sys.executable, "-m", "plumesim", "mission", "--scenario", str(tmp_path / "none.json")],
                         capture_output=True, text=True, timeout=120)  # fmt: skip
    assert bad.returncode == 2 and "--scenario" in bad.stderr and "Traceback" not in bad.stderr
    assert isinstance(load_scenario(path), Scenario) and math.isfinite(load_scenario(path).spin_up_time_s)
