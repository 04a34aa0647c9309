"""An agent's evaluation by the protocol: rows in the batches' results format, beside the planners' in one report."""

import json

import numpy as np
import pytest

pytest.importorskip("gymnasium")

from plumesim.evaluation.batch import MissionSpec, run_batch  # noqa: E402
from plumesim.evaluation.results import ResultsFile  # noqa: E402
from plumesim.learn import FEATURES, evaluate_agent  # noqa: E402
from plumesim.mission.log import SUMMARY_KEYS  # noqa: E402
from plumesim.mission.runners import kinematic_runner  # noqa: E402
from plumesim.validation import ConfigError  # noqa: E402

N = len(FEATURES)
TIME = FEATURES.index("time")


class UpThenDeclare:
    """A fixed policy over the features: up the prior flow, declaring after ``after_s`` of mission time."""

    def __init__(self, after_s=40.0):
        self.after_s = after_s
        self.resets = 0

    def reset(self):
        self.resets += 1

    def __call__(self, features):
        t = features[-N + TIME] * 1000.0  # the newest of the stacked vectors
        return np.array([0.0, 1.0 if t >= self.after_s else -1.0], dtype=np.float32)


def test_the_agent_s_rows_are_a_batch_s_and_plumesim_report_puts_them_beside_the_planners(tmp_path, capsys):
    results = tmp_path / "results.jsonl"
    policy = UpThenDeclare()
    rows = evaluate_agent(policy, results, strategy="up_then_declare", seeds=[0, 1], progress=False)
    assert len(rows) == 2 and policy.resets == 2 and all(r["agent"] is True for r in rows)
    for row, seed in zip(rows, (0, 1)):
        spec = MissionSpec(task="random_straight", strategy="up_then_declare", seed=seed, vehicle="kinematic")
        assert row["key"] == spec.key and row["status"] == "ok" and row["vehicle"] == "kinematic"
        assert set(SUMMARY_KEYS) <= set(row)
        assert row["declared"] and row["t_declared_s"] == pytest.approx(40.0) and not row["success"]
        assert row["error_m"] == pytest.approx(np.hypot(*np.subtract(row["source_estimate"], row["source_true"])))
    # Resumable: the missions done are not flown again.
    again = UpThenDeclare()
    evaluate_agent(again, results, strategy="up_then_declare", seeds=[0, 1, 2], progress=False)
    assert again.resets == 1 and len(ResultsFile(results).rows) == 3
    # A planner's rows of the same seeds, then the report of both files: one table.
    planners = tmp_path / "planners.jsonl"
    run_batch([MissionSpec("random_straight", "blind", s, vehicle="kinematic") for s in (0, 1, 2)], planners,
              kinematic_runner, backend="serial", progress=False)  # fmt: skip
    from plumesim.commands import report

    capsys.readouterr()
    assert report.main([str(planners), str(results), "--out", str(tmp_path / "report"), "--no-plots"]) == 0
    printed = capsys.readouterr().out
    assert "| random_straight | blind | kinematic | - | 3 |" in printed
    assert "estimator (III.E)" not in printed and "only the baseline succeeded" not in printed  # no empty tables
    table = (tmp_path / "report" / "summary.md").read_text()
    assert "| random_straight | blind | kinematic | - | 3 |" in table
    assert "| random_straight | up_then_declare | kinematic | - | 3 | 0/3 (0 %) |" in table
    summary = json.loads((tmp_path / "report" / "summary.json").read_text())
    assert {s["strategy"] for s in summary} == {"blind", "up_then_declare"}


def test_the_evaluation_refuses_what_would_not_be_the_protocol(tmp_path):
    with pytest.raises(ConfigError, match="planner"):
        evaluate_agent(UpThenDeclare(), tmp_path / "r.jsonl", strategy="dual", seeds=[0])
    for name, value in (("freeze_plume", True), ("time_limit_s", 60.0)):
        with pytest.raises(ConfigError, match=name):
            evaluate_agent(UpThenDeclare(), tmp_path / "r.jsonl", strategy="agent", seeds=[0], env_kwargs={name: value})
    assert not (tmp_path / "r.jsonl").exists()


class Crashes:
    def __call__(self, features):
        raise RuntimeError("the policy broke")


def test_an_agent_s_failed_mission_is_an_agent_s_error_row_and_the_file_reads_back(tmp_path):
    results = tmp_path / "results.jsonl"
    (row,) = evaluate_agent(Crashes(), results, strategy="crashes", seeds=[0], progress=False)
    assert row["status"] == "error" and "the policy broke" in row["error"] and row["agent"] is True
    assert [r["strategy"] for r in ResultsFile(results).rows] == ["crashes"]  # read back: not refused as a planner's


def test_an_agent_s_name_is_checked_before_any_mission(tmp_path):
    with pytest.raises(ConfigError, match="agent's name"):
        evaluate_agent(UpThenDeclare(), tmp_path / "r.jsonl", strategy="PPO agent", seeds=[0])
    assert not (tmp_path / "r.jsonl").exists()
