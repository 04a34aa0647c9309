"""scripts/compare_batches.py: the before/after check of a restructure (issue 13)."""

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "scripts" / "compare_batches.py"


def _write(path, rows):
    path.write_text("".join(json.dumps(r) + "\n" for r in rows))
    return path


def _run(*args):
    return subprocess.run([sys.executable, str(SCRIPT), *map(str, args)], capture_output=True, text=True, cwd=ROOT, timeout=120)


ROW = {"key": "straight/dual/0", "task": "straight", "seed": 0, "status": "ok", "error_m": 1.25, "wall_time_s": 3.0,
       "source_declared": [1.0, 2.5]}  # fmt: skip


def test_rows_equal_but_for_wall_time_and_order_are_identical(tmp_path):
    other = {**ROW, "key": "meander/dual/0", "task": "meander"}
    a = _write(tmp_path / "a.jsonl", [ROW, other])
    reordered = {k: other[k] for k in reversed(list(other))}  # another key order within the row
    b = _write(tmp_path / "b.jsonl", [reordered, {**ROW, "wall_time_s": 9.5}])
    proc = _run(a, b)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "identical: 2 missions, every field but wall_time_s" in proc.stdout


def test_a_changed_value_a_missing_mission_and_a_missing_field_are_differences(tmp_path):
    a = _write(tmp_path / "a.jsonl", [ROW, {**ROW, "key": "x"}])
    b = _write(tmp_path / "b.jsonl", [{**ROW, "error_m": 1.2500000000000002}])
    proc = _run(a, b)
    assert proc.returncode == 1
    assert "straight/dual/0: error_m = 1.25 against 1.2500000000000002" in proc.stdout
    assert "x: only in the first" in proc.stdout
    c = _write(tmp_path / "c.jsonl", [{k: v for k, v in ROW.items() if k != "status"}])
    proc = _run(a.parent / "c.jsonl", _write(tmp_path / "d.jsonl", [ROW]))
    assert proc.returncode == 1 and "straight/dual/0: status only in the second" in proc.stdout
    assert _run(c, c, "--ignore", "error_m").returncode == 0


def test_bad_files_exit_2_with_one_line(tmp_path):
    good = _write(tmp_path / "a.jsonl", [ROW])
    (tmp_path / "bad.jsonl").write_text(json.dumps(ROW) + "\nnot json\n")
    proc = _run(good, tmp_path / "bad.jsonl")
    assert proc.returncode == 2 and "bad.jsonl: line 2 is not JSON" in proc.stderr
    proc = _run(good, tmp_path / "missing.jsonl")
    assert proc.returncode == 2 and "missing.jsonl" in proc.stderr and len(proc.stderr.strip().splitlines()) == 1
