"""The results file of a batch: foreign lines refused, repeats counted once, failed rows retried, no cut line on a full disk."""

import json
import math
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from plumesim.evaluation.batch import expand_batch, run_batch
from plumesim.evaluation.results import ResultsFile, ResultsFileError
from plumesim.evaluation.statistics import summarize

ROOT = Path(__file__).resolve().parents[3]
SCRIPT = ROOT / "scripts" / "monte_carlo.py"
KINEMATIC = ["--tasks", "straight", "--strategies", "dual", "--vehicle", "kinematic", "--backend", "serial", "--no-plots",
             "--set", "scenario.time_limit_s=60", "--set", "scenario.spin_up_s=30", "--set", "scenario.allow_short_spin_up=true"]  # fmt: skip


def _line(key, status="ok", **extra):
    row = {"key": key, "task": "straight", "strategy": "dual", "seed": 0, "status": status, **extra}
    return json.dumps(row, separators=(",", ":")) + "\n"


@pytest.mark.parametrize(
    ("middle", "message"),
    [
        (b"not json at all\n", "line 2 is not JSON"),
        (b'{"task": "straight", "status": "ok"}\n', "line 2 is not a mission row (no key, strategy, seed)"),
        (b'["a", "list"]\n', "line 2 is not a mission row"),
        (b'{"key": 3, "task": "s", "strategy": "d", "seed": 0, "status": "ok"}\n', "line 2 is not a mission row (no string key)"),
        (b"\x89PNG\r\n\x1a\x00\xff\xfe\n", "line 2 holds bytes that are not UTF-8 text"),
    ],
)
def test_a_foreign_line_in_the_middle_is_refused_and_the_file_left_alone(tmp_path, middle, message):
    path = tmp_path / "results.jsonl"
    data = _line("a").encode() + middle + _line("b").encode()
    path.write_bytes(data)
    with pytest.raises(ResultsFileError, match=re.escape(message)):
        ResultsFile(path)
    assert path.read_bytes() == data


@pytest.mark.parametrize("middle", [b"not json at all\n", b"\xff\xfe\x00binary\n", b'{"no": "key"}\n'])
def test_the_script_refuses_a_foreign_results_file_before_flying(tmp_path, middle):
    path = tmp_path / "results.jsonl"
    data = _line("a").encode() + middle + _line("b").encode()
    path.write_bytes(data)
    proc = subprocess.run([sys.executable, str(SCRIPT), "--out", str(tmp_path), "--seeds", "0", *KINEMATIC],
                          capture_output=True, text=True, timeout=120, env={**os.environ, "PYTHONPATH": str(ROOT)})  # fmt: skip
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: {path}: line 2 "), proc.stderr
    assert "remove the line or use another --out" in lines[0] and "Traceback" not in proc.stderr
    assert path.read_bytes() == data and sorted(p.name for p in tmp_path.iterdir()) == ["results.jsonl"]


def test_a_cut_last_line_with_binary_bytes_is_dropped_and_said(tmp_path):
    path = tmp_path / "results.jsonl"
    path.write_bytes(_line("a").encode() + b'{"key": "b", "\xe2\x82')  # cut inside a UTF-8 character
    results = ResultsFile(path)
    assert [r["key"] for r in results.rows] == ["a"] and results.repairs == [f"{path}: dropped a cut-off last line (16 bytes)"]
    assert path.read_text() == _line("a")


def test_repeated_rows_are_counted_once_and_the_file_compacted(tmp_path):
    path = tmp_path / "results.jsonl"
    path.write_text(_line("a", success=True) + _line("b", "error") + _line("a", success=True) + _line("b", success=False)
                    + _line("c", success=True) + _line("c", "error"))  # fmt: skip
    results = ResultsFile(path)
    assert sorted(r["key"] for r in results.rows) == ["a", "b", "c"]
    assert results.repairs == [f"{path}: 3 repeated row(s) of the same mission counted once (the last that ran)"]
    assert results.done_keys == {"a", "b", "c"}  # c's later error does not hide the mission that ran
    assert [s["n"] for s in summarize(results.rows)] == [3]
    assert len(path.read_text().splitlines()) == 3 and ResultsFile(path).repairs == []


def test_a_rerun_retries_the_failed_missions_and_says_how_many(tmp_path):
    path = tmp_path / "r.jsonl"
    specs = expand_batch(["straight"], ["dual"], range(4))
    broken = {1, 3}
    calls = []

    def runner(spec):
        calls.append(spec.seed)
        if spec.seed in broken:
            raise RuntimeError(f"seed {spec.seed} breaks")
        return {"declared": False, "success": False}

    first = run_batch(specs, path, runner, backend="serial", progress=False)
    assert sorted(r["seed"] for r in first if r["status"] == "error") == [1, 3]
    broken.clear()
    notes = []
    rows = run_batch(specs, path, runner, backend="serial", progress=False, say=notes.append)
    assert calls == [0, 1, 2, 3, 1, 3]  # only the failed ones ran again
    assert notes == [f"{path}: retrying 2 mission(s) that failed in an earlier run"]
    assert len(rows) == 4 and all(r["status"] == "ok" for r in rows)
    assert len(ResultsFile(path).rows) == 4


_FULL_DISK = """
import json, resource, signal, sys
from plumesim.evaluation.results import ResultsFile, ResultsWriteError
path = sys.argv[1]
results = ResultsFile(path)
size = len(open(path, "rb").read())
signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
resource.setrlimit(resource.RLIMIT_FSIZE, (size + 40, resource.RLIM_INFINITY))  # the disk is full after 40 more bytes
row = {"key": "z", "task": "straight", "strategy": "dual", "seed": 9, "status": "ok", "pad": "x" * 200}
try:
    results.append(row)
except ResultsWriteError as exc:
    print(exc.strerror)
"""


def test_a_full_disk_leaves_no_cut_line(tmp_path):
    path = tmp_path / "results.jsonl"
    path.write_text(_line("a") + _line("b"))
    before = path.read_bytes()
    proc = subprocess.run([sys.executable, "-c", _FULL_DISK, str(path)], capture_output=True, text=True, timeout=60,
                          env={**os.environ, "PYTHONPATH": str(ROOT)})  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert f"{path}: the row of z could not be written (File too large); the file keeps its 2 whole rows" in proc.stdout
    assert path.read_bytes() == before  # what was written of the row was cut back off
    assert ResultsFile(path).repairs == []


def test_the_script_says_what_happened_when_the_disk_fills(tmp_path):
    out = tmp_path / "out"
    first = subprocess.run([sys.executable, str(SCRIPT), "--out", str(out), "--seeds", "0", *KINEMATIC], capture_output=True,
                           text=True, timeout=120, env={**os.environ, "PYTHONPATH": str(ROOT)})  # fmt: skip
    assert first.returncode == 0, first.stderr
    path = out / "results.jsonl"
    before = path.read_bytes()
    limit = len(before) + 100  # room for less than one more row

    def full_disk():
        import resource
        import signal

        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, resource.RLIM_INFINITY))

    proc = subprocess.run([sys.executable, str(SCRIPT), "--out", str(out), "--seeds", "0-2", *KINEMATIC], capture_output=True,
                          text=True, timeout=120, env={**os.environ, "PYTHONPATH": str(ROOT)}, preexec_fn=full_disk)  # fmt: skip
    assert proc.returncode == 4, proc.stderr
    assert f"error: {path}: the row of " in proc.stderr and "could not be written (File too large)" in proc.stderr, proc.stderr
    assert "a rerun resumes from them; nothing half-written was left behind" in proc.stderr and "Traceback" not in proc.stderr
    assert path.read_bytes() == before


def test_the_script_retries_a_failed_row_and_says_so(tmp_path):
    from plumesim.evaluation.batch import MissionSpec
    from plumesim.evaluation.versions import version_record

    overrides = (("scenario.spin_up_s", 30), ("scenario.allow_short_spin_up", True), ("scenario.time_limit_s", 60))
    spec = MissionSpec(task="straight", strategy="dual", seed=0, vehicle="kinematic", overrides=overrides)
    path = tmp_path / "results.jsonl"
    row = {"key": spec.key, **spec.to_dict(), "status": "error", "error": "RuntimeError: earlier", "versions": version_record()}
    path.write_text(json.dumps(row) + "\n")
    proc = subprocess.run([sys.executable, str(SCRIPT), "--out", str(tmp_path), "--seeds", "0-1", *KINEMATIC],
                          capture_output=True, text=True, timeout=120, env={**os.environ, "PYTHONPATH": str(ROOT)})  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert f"{path}: retrying 1 mission(s) that failed in an earlier run" in proc.stderr
    assert "2 missions (0 failed)" in proc.stdout
    rows = ResultsFile(path).rows
    assert sorted(r["seed"] for r in rows) == [0, 1] and all(r["status"] == "ok" for r in rows)


_ROWS = _line("a") + _line("b") + _line("c")


@pytest.mark.parametrize(
    ("last", "message"),
    [
        (b'{"hello": 1}\n', "line 4 is not a mission row (no key, task, strategy, seed, status)"),  # a user's own object
        (b'{"hello": 1}', "line 4 is not a mission row"),  # ... without its newline
        (_line("d", seed="abc").encode(), 'line 4 has seed = "abc": must be an integer seed'),  # a complete line, not a row
        (b'{"key": "d"}', "line 4 is not a mission row (no task, strategy, seed, status)"),  # whole JSON: not cut off
        (b"\x89PNG\r\n\x1a\x00\xff\xfe", "line 4 holds bytes that are not UTF-8 text"),  # a binary blob
        (b'{"key":"d","task":"str\n', "line 4 is not JSON"),  # cut, but a newline follows: not a crash's cut
    ],
    ids=["object", "object-no-newline", "complete-line", "whole-json", "binary", "cut-with-newline"],
)
def test_only_a_cut_off_row_is_repaired_anything_else_at_the_end_is_refused(tmp_path, last, message):
    path = tmp_path / "results.jsonl"
    data = _ROWS.encode() + last
    path.write_bytes(data)
    with pytest.raises(ResultsFileError, match=re.escape(message)):
        ResultsFile(path)
    assert path.read_bytes() == data  # byte for byte


def test_a_cut_off_row_after_three_rows_is_dropped(tmp_path):
    path = tmp_path / "results.jsonl"
    path.write_text(_ROWS + _line("d")[:30])
    results = ResultsFile(path)
    assert [r["key"] for r in results.rows] == ["a", "b", "c"] and results.repairs == [
        f"{path}: dropped a cut-off last line (30 bytes)"
    ]
    assert path.read_text() == _ROWS


@pytest.mark.parametrize(
    ("row", "message"),
    [
        ({"task": ["straight"]}, 'has task = ["straight"]: must be a task, one of straight, meander, dynamic'),
        ({"task": "circle"}, 'has task = "circle": must be a task'),
        ({"strategy": "bogus"}, 'has strategy = "bogus": must be a strategy, one of dual'),
        ({"seed": "abc"}, 'has seed = "abc": must be an integer seed in [0, 4294967295]'),
        ({"seed": True}, "has seed = true: must be an integer seed"),
        ({"seed": -1}, "has seed = -1: must be an integer seed"),
        ({"status": "done"}, "has status = \"done\": must be 'ok' or 'error'"),
        ({"error_m": "1.5"}, 'has error_m = "1.5": must be a number'),
        ({"error_m": float("nan")}, "holds error_m = nan: a row's numbers are finite"),
        ({"evidence": {"cl_dir_deg": float("inf")}}, "holds evidence.cl_dir_deg = inf: a row's numbers are finite"),
        ({"source_estimate": [1.0]}, "has source_estimate = [1.0]: must be [x, y] in m"),
        ({"declared": 1}, "has declared = 1: must be true or false"),
        ({"overrides": [1, 2]}, "has overrides = [1, 2]: must be a JSON object"),
        ({"time_in_behaviour_s": {"track_in": "x"}}, "has time_in_behaviour_s"),
    ],
)
def test_a_row_with_the_right_keys_and_wrong_types_is_refused(tmp_path, row, message):
    path = tmp_path / "results.jsonl"
    data = (_line("a") + json.dumps({**json.loads(_line("b")), **row}) + "\n").encode()
    path.write_bytes(data)
    with pytest.raises(ResultsFileError, match=re.escape(f"{path}: line 2 {message}")):
        ResultsFile(path)
    assert path.read_bytes() == data


@pytest.mark.parametrize("depth", [33, 100_000], ids=["past MAX_NESTING", "past the recursion limit"])
def test_a_line_nested_too_deep_is_refused_by_every_reader(tmp_path, depth):
    from plumesim.evaluation.results import read_rows

    path = tmp_path / "results.jsonl"
    path.write_text(_line("a") + "[" * depth + "]" * depth + "\n" + _line("b"))
    for read in (ResultsFile, read_rows):
        with pytest.raises(ResultsFileError, match=re.escape(f"{path}: line 2 nests deeper than 32 levels")):
            read(path)


def test_what_is_not_a_regular_file_or_has_an_endless_line_is_refused(tmp_path):
    from plumesim.evaluation.results import MAX_LINE_BYTES, read_rows

    for read in (ResultsFile, read_rows):
        with pytest.raises(ResultsFileError, match="/dev/zero: is not a regular file"):
            read("/dev/zero")
    fifo = tmp_path / "pipe.jsonl"
    os.mkfifo(fifo)  # opening it to read would wait for a writer for ever
    with pytest.raises(ResultsFileError, match="pipe.jsonl: is not a regular file"):
        read_rows(fifo)
    long = tmp_path / "long.jsonl"
    long.write_text(_line("a") + "x" * (MAX_LINE_BYTES + 1) + "\n")
    for read in (ResultsFile, read_rows):
        with pytest.raises(ResultsFileError, match=f"line 2 is longer than {MAX_LINE_BYTES} bytes"):
            read(long)


def test_a_file_equals_itself_with_nan_and_infinity():
    from plumesim.evaluation.results import compare_rows

    rows = {"a": {"key": "a", "x": math.nan, "y": [math.inf, {"z": math.nan}], "w": 1.0}}
    same = json.loads(json.dumps(rows))  # NaN / Infinity through JSON, new objects
    assert compare_rows(rows, same) == []
    assert compare_rows(rows, {"a": {**same["a"], "w": math.nan}}) == ["a: w = 1.0 against nan"]
    assert compare_rows(rows, {"a": {**same["a"], "y": [math.inf, {"z": 0.0}]}}) != []


_HOLD = """
import sys, time
from plumesim.evaluation.results import results_lock
with results_lock(sys.argv[1]):
    print("held", flush=True)
    time.sleep(60)
"""


def test_a_results_file_held_by_another_process_is_refused_naming_it(tmp_path):
    from plumesim.evaluation.results import ResultsLockedError, results_lock

    path = tmp_path / "results.jsonl"
    holder = subprocess.Popen([sys.executable, "-c", _HOLD, str(path)], stdout=subprocess.PIPE, text=True,
                              env={**os.environ, "PYTHONPATH": str(ROOT)})  # fmt: skip
    try:
        assert holder.stdout.readline() == "held\n"
        with pytest.raises(ResultsLockedError, match=re.escape(f"{path} is in use by another batch (pid {holder.pid})")):
            with results_lock(path):
                pass
        with pytest.raises(ResultsLockedError):
            run_batch(expand_batch(["straight"], ["dual"], [0]), path, lambda spec: {}, backend="serial", progress=False)
        assert not path.exists()
    finally:
        holder.kill()
        holder.wait()
    with results_lock(path):  # the kernel let go of the killed holder's lock
        with results_lock(path):  # re-entrant in one process
            pass
    assert sorted(p.name for p in tmp_path.iterdir()) == []  # the lock file goes with the lock
