"""scripts/batch_report.py: the report of finished batches, merged, without flying."""

import importlib.util
import json
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def _main():
    spec = importlib.util.spec_from_file_location("_script_batch_report", ROOT / "scripts" / "batch_report.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.main


def _row(strategy, seed, error, t):
    return {
        "key": json.dumps(["straight", strategy, seed, "mujoco", []]),
        "task": "straight",
        "strategy": strategy,
        "seed": seed,
        "vehicle": "mujoco",
        "overrides": {},
        "status": "ok",
        "declared": True,
        "success": error <= 5.0,
        "error_m": error,
        "source_true": [50.0, 0.0],
        "t_declared_s": t,
        "t_first_detection_s": 120.0,
        "evidence": {"lcdp_s_used": [[50.0 + error, 0.0]], "cl_dir_deg": 180.0, "radius_m": None},
    }


def test_two_batches_are_merged_into_one_report(tmp_path, capsys):
    a, b = tmp_path / "a.jsonl", tmp_path / "b.jsonl"
    a.write_text("".join(json.dumps(r) + "\n" for r in [_row("dual", 0, 1.0, 600.0), _row("dual", 1, 9.0, 700.0)]))
    b.write_text("".join(json.dumps(r) + "\n" for r in [_row("dual_robust", 0, 1.0, 660.0), _row("dual_robust", 1, 2.0, 770.0)]))
    assert _main()([str(a), str(b), "--out", str(tmp_path / "rep"), "--no-plots"]) == 0
    summary = {s["strategy"]: s for s in json.loads((tmp_path / "rep" / "summary.json").read_text())}
    assert (summary["dual"]["successes"], summary["dual_robust"]["successes"]) == (1, 2)
    out = capsys.readouterr().out
    assert "| straight | dual_robust | dual | 2 | 2 | 715 | 650 | 1.100 | 1 | 0 |" in out  # paired times
    assert "4 missions from 2 results file(s)" in out


@pytest.mark.parametrize("content", ["not json\n", json.dumps({"no": "key"}) + "\n"])
def test_a_file_that_is_not_a_results_file_exits_2(tmp_path, capsys, content):
    bad = tmp_path / "bad.jsonl"
    bad.write_text(content + json.dumps(_row("dual", 0, 1.0, 600.0)) + "\n")
    assert _main()([str(bad), "--out", str(tmp_path / "rep")]) == 2
    assert "error:" in capsys.readouterr().err and not (tmp_path / "rep" / "summary.md").exists()


def test_a_cut_off_last_line_is_dropped_but_the_file_is_not_rewritten(tmp_path, capsys):
    path = tmp_path / "a.jsonl"
    text = json.dumps(_row("dual", 0, 1.0, 600.0)) + "\n" + '{"key": "cut'
    path.write_text(text)
    assert _main()([str(path), "--out", str(tmp_path / "rep"), "--no-plots"]) == 0
    assert "dropped a cut-off last line" in capsys.readouterr().err
    assert path.read_text() == text


def test_missing_input_and_unwritable_out_exit_2(tmp_path):
    with pytest.raises(SystemExit) as exit_:
        _main()([str(tmp_path / "none.jsonl"), "--out", str(tmp_path / "rep")])
    assert exit_.value.code == 2
    (tmp_path / "file").write_text("x")
    good = tmp_path / "a.jsonl"
    good.write_text(json.dumps(_row("dual", 0, 1.0, 600.0)) + "\n")
    with pytest.raises(SystemExit) as exit_:
        _main()([str(good), "--out", str(tmp_path / "file")])
    assert exit_.value.code == 2
