"""MissionRecorder: the summary keys, time per behaviour, atomic .npz files."""

import json
import os

import numpy as np
import pytest

from plumesim.mission.log import SUMMARY_KEYS, MissionRecorder, load_npz
from plumesim.planner.types import BEHAVIOURS, PlannerLog


def record_steps(recorder, behaviours, detections=(), dt=0.1):
    for i, name in enumerate(behaviours):
        recorder.record(
            time_s=i * dt,
            position_xy=(i * 0.2, 0.0),
            heading_rad=0.0,
            velocity_xyz=(2.0, 0.0, 0.0),
            depth_m=10.0,
            c_left=1.0 if i in detections else 0.0,
            c_right=0.0,
            detect_left=i in detections,
            detect_right=False,
            behaviour=name,
            sub_behaviour="right" if name == "track_in" else None,
        )


def make_recorder(log=None):
    return MissionRecorder(task="straight", strategy="dual", seed=3, source_true_xy=(50.0, 0.0), planner_log=log)


def test_summary_has_exactly_the_mission_keys_and_is_json():
    log = PlannerLog()
    log.declare(0.3, (53.0, 4.0), [(53.0, 4.0)], 0.0, "LcdpSClusterRule", estimator="eq56", cl_dir_rad=3.14)
    recorder = make_recorder(log)
    record_steps(recorder, ["find_plume"] * 2 + ["track_in"] * 2, detections={2})
    recorder.finish(sim_time_s=0.4, wall_time_s=0.01)
    summary = json.loads(json.dumps(recorder.summary()))
    assert tuple(summary) == SUMMARY_KEYS
    assert summary["declared"] and summary["error_m"] == pytest.approx(5.0)
    assert summary["success"]  # within 5 m counts
    assert summary["t_first_detection_s"] == pytest.approx(0.2)
    assert summary["first_detection_xy"] == pytest.approx([0.4, 0.0])
    assert summary["t_declared_s"] == pytest.approx(0.3)
    assert summary["distance_m"] == pytest.approx(0.6)
    assert (summary["sim_time_s"], summary["wall_time_s"]) == (0.4, 0.01)
    assert set(summary["time_in_behaviour_s"]) == set(BEHAVIOURS)
    assert summary["time_in_behaviour_s"]["find_plume"] == pytest.approx(0.2)
    assert summary["time_in_behaviour_s"]["track_in"] == pytest.approx(0.2)


def test_undeclared_mission_and_a_miss():
    recorder = make_recorder()
    record_steps(recorder, ["find_plume"] * 5)
    summary = recorder.summary()
    assert not summary["declared"] and not summary["success"]
    assert summary["error_m"] is None and summary["t_first_detection_s"] is None
    log = PlannerLog()
    log.declare(1.0, (56.0, 0.0), [], 0.0, "x", estimator="eq56", cl_dir_rad=3.14)
    missed = make_recorder(log)
    record_steps(missed, ["track_in"] * 3)
    assert missed.summary()["declared"] and not missed.summary()["success"]


def test_save_npz_round_trip_and_atomic(tmp_path):
    log = PlannerLog()
    log.lcdp(1.0, (60.0, 1.0))
    recorder = make_recorder(log)
    record_steps(recorder, ["find_plume", "track_in", "track_out"], detections={1})
    path = recorder.save_npz(tmp_path / "sub" / "mission.npz")
    assert os.listdir(tmp_path / "sub") == ["mission.npz"]  # no temporary file left behind
    data = load_npz(path)
    assert data["position_xy"].shape == (3, 2) and data["velocity_xyz"].shape == (3, 3)
    assert list(data["behaviour"]) == ["find_plume", "track_in", "track_out"]
    assert list(data["detect_left"]) == [False, True, False]
    assert data["planner_log"]["lcdps"][0]["position_xy"] == [60.0, 1.0]
    assert data["summary"]["task"] == "straight"
    np.testing.assert_allclose(data["time_s"], [0.0, 0.1, 0.2])


def test_bad_records_are_refused():
    recorder = make_recorder()
    with pytest.raises(ValueError, match="velocity_xyz"):
        recorder.record(
            time_s=0,
            position_xy=(0, 0),
            heading_rad=0,
            velocity_xyz=(1, 2),
            depth_m=10,
            c_left=0,
            c_right=0,
            detect_left=False,
            detect_right=False,
            behaviour="find_plume",
        )
    with pytest.raises(ValueError, match="success_radius_m"):
        MissionRecorder(task="t", strategy="dual", seed=0, source_true_xy=(0, 0), success_radius_m=0)
