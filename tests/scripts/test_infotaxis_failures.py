"""The infotaxis failure analysis: the estimate's offset in the belief's flow frame, the counts, the refusals."""

import importlib.util
import json
import math
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def _script():
    spec = importlib.util.spec_from_file_location("_docs_infotaxis_failures", ROOT / "scripts" / "docs" / "infotaxis_failures.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _row(seed, estimate, success, cl_dir_deg=180.0, declared=True, radius=2.0):
    from plumesim.mission.registry import SCENARIOS

    source = SCENARIOS["random_straight"].for_seed(seed).plume.source[:2]
    error = math.dist(estimate, source) if declared else None
    return {
        "key": f"k{seed}",
        "task": "random_straight",
        "strategy": "infotaxis",
        "seed": seed,
        "overrides": {},
        "status": "ok",
        "success": success,
        "declared": declared,
        "source_true": list(source),
        "source_estimate": list(estimate) if declared else None,
        "error_m": error,
        "evidence": {"cl_dir_deg": cl_dir_deg, "radius_m": radius} if declared else None,
    }


def test_the_offsets_are_along_and_across_the_belief_s_flow():
    script = _script()
    row = {"source_true": [100.0, 50.0], "source_estimate": [100.0, 58.0], "evidence": {"cl_dir_deg": -90.0}}
    # CL_dir points up-flow (-y): the flow runs +y, and an estimate 8 m along +y is 8 m down-flow.
    assert script.offsets(row) == pytest.approx((8.0, 0.0), abs=1e-9)
    row["evidence"]["cl_dir_deg"] = 0.0  # the flow along -x: the same estimate lies 8 m across it
    along, across = script.offsets(row)
    assert along == pytest.approx(0.0, abs=1e-9) and abs(across) == pytest.approx(8.0)


def test_the_summary_counts_the_failures_and_where_they_declared():
    from plumesim.mission.registry import SCENARIOS

    script = _script()
    rows = []
    for seed in range(6):
        sx, sy = SCENARIOS["random_straight"].for_seed(seed).plume.source[:2]
        flow = SCENARIOS["random_straight"].for_seed(seed).current_dir_deg
        c, s = math.cos(math.radians(flow)), math.sin(math.radians(flow))
        cl = flow + 180.0
        down = {0: 1.0, 1: 1.0, 2: 7.0, 3: 30.0, 4: -20.0}.get(seed)  # seed 5: undeclared
        if down is None:
            rows.append(_row(seed, None, False, declared=False))
        else:
            rows.append(_row(seed, (sx + down * c, sy + down * s), abs(down) <= 5.0, cl_dir_deg=cl + (seed == 3) * 4.0))
    (summary,) = script.summarise(rows)
    assert (summary["n"], summary["failures"], summary["undeclared"]) == (6, 4, 1)
    assert (summary["near_miss"], summary["far_off"], summary["downflow"]) == (1, 2, 2)
    assert summary["along_median_m"] == pytest.approx(7.0, abs=0.8)  # seed 3's direction is 4 deg off
    assert summary["direction_error_success_deg"] == pytest.approx(0.0, abs=1e-9)
    assert summary["direction_error_failure_deg"] == pytest.approx(0.0, abs=1e-9)  # the median of 0, 4, 0
    assert sum(b["n"] for b in summary["by_current_mps"]) == 6
    assert sum(b["successes"] for b in summary["by_current_mps"]) == 2
    # The rows of one override are counted apart from the defaults' (an override's value compared as text).
    scored = [dict(r, overrides={"planner.score": "space_aware"}) for r in rows[:2]]
    (only,) = script.summarise(rows + scored, overrides={"planner.score": "space_aware"})
    assert (only["n"], only["failures"]) == (2, 0)
    assert script.summarise(rows + scored)[0]["n"] == 6


def test_bad_arguments_exit_2_before_anything_is_written(tmp_path, capsys):
    script = _script()
    results = tmp_path / "results.jsonl"
    results.write_text(json.dumps(_row(0, (0.0, 0.0), False)) + "\n")
    with pytest.raises(SystemExit) as stop:
        script.main([str(results), "--out", str(tmp_path / "nowhere" / "f.json")])
    assert stop.value.code == 2 and "--out" in capsys.readouterr().err
    with pytest.raises(SystemExit) as stop:
        script.main([str(tmp_path / "missing.jsonl"), "--out", str(tmp_path / "f.json")])
    assert stop.value.code == 2 and not (tmp_path / "f.json").exists()
    (tmp_path / "dual.jsonl").write_text(json.dumps({**_row(0, (0.0, 0.0), False), "strategy": "dual"}) + "\n")
    with pytest.raises(SystemExit) as stop:
        script.main([str(tmp_path / "dual.jsonl"), "--out", str(tmp_path / "f.json")])
    assert stop.value.code == 2 and "no infotaxis row" in capsys.readouterr().err
    assert script.main([str(results), "--out", str(tmp_path / "f.json")]) == 0
    assert json.loads((tmp_path / "f.json").read_text())[0]["failures"] == 1
