"""What a results file may be, as report, compare and a resuming batch read it: one line (exit 2), no traceback, no hang."""

import importlib.util
import json
import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
KINEMATIC = ["--tasks", "straight", "--strategies", "dual", "--vehicle", "kinematic", "--backend", "serial", "--no-plots",
             "--set", "scenario.time_limit_s=30", "--set", "scenario.spin_up_s=10", "--set", "scenario.allow_short_spin_up=true",
             "--seeds", "0"]  # fmt: skip


def _main(script):
    spec = importlib.util.spec_from_file_location(f"_script_{script}", ROOT / "scripts" / f"{script}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.main


def _row(seed=0, **changes):
    key = json.dumps(["straight", "dual", seed, "mujoco", []], separators=(",", ":"))
    return {"key": key, "task": "straight", "strategy": "dual", "seed": seed, "vehicle": "mujoco", "overrides": {},
            "status": "ok", "declared": True, "success": True, "error_m": 1.0, "t_declared_s": 600.0,
            "source_true": [50.0, 0.0], **changes}  # fmt: skip


def _exit(main, argv):
    try:
        return main(argv)
    except SystemExit as exc:
        return exc.code


def _one_line(capsys):
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


def _nested(depth):
    return "[" * depth + "]" * depth


# what goes into a results file, and what the reading commands must say of it (each exit 2, one line)
BAD_CONTENTS = {
    "a user's object only": ('{"hello": 1}\n', "line 1 is not a mission row"),
    "a cut-off line only": ('{"key":"[\\"straight', "holds no mission row"),
    "empty": ("", "holds no mission row"),
    "a list as the task": (json.dumps(_row(task=["straight"])) + "\n", 'has task = ["straight"]: must be a task'),
    "a string as error_m": (json.dumps(_row(error_m="1.0")) + "\n", 'has error_m = "1.0": must be a number'),
    "an unknown task": (json.dumps(_row(task="circle")) + "\n", 'has task = "circle": must be a task'),
    "an unknown strategy": (json.dumps(_row(strategy="zigzag")) + "\n", 'has strategy = "zigzag": must be a strategy'),
    "a seed abc": (json.dumps(_row(seed="abc")) + "\n", 'has seed = "abc": must be an integer seed'),
    "NaN": (json.dumps(_row(error_m=float("nan"))) + "\n", "holds error_m = nan: a row's numbers are finite"),
    "nested past the recursion limit": (_nested(100_000) + "\n", "line 1 nests deeper than 32 levels"),
    "binary": (b"\x00\xff\xfe binary\n", "line 1 holds bytes that are not UTF-8 text"),
}


@pytest.mark.parametrize("case", sorted(BAD_CONTENTS))
def test_report_refuses_what_is_not_a_results_file(tmp_path, capsys, case):
    content, message = BAD_CONTENTS[case]
    path = tmp_path / "results.jsonl"
    (path.write_bytes if isinstance(content, bytes) else path.write_text)(content)
    assert _exit(_main("batch_report"), [str(path), "--out", str(tmp_path / "rep"), "--no-plots"]) == 2
    line = _one_line(capsys)
    assert message in line and str(path) in line, line
    assert not (tmp_path / "rep").exists()


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda tmp: "/dev/zero", "/dev/zero': is not a regular file"),
        (lambda tmp: (os.mkfifo(tmp / "pipe.jsonl"), tmp / "pipe.jsonl")[1], "pipe.jsonl': is not a regular file"),
        (lambda tmp: tmp, "is a folder: a file is needed"),
        (lambda tmp: tmp / ("x" * 300), "has a name of 300 bytes: the file system takes at most 255"),
        (lambda tmp: "/".join(["d" * 200] * 21), "bytes long: the file system takes paths under 4096"),
        (lambda tmp: tmp / "none.jsonl", "none.jsonl': does not exist"),
    ],
    ids=["device", "fifo", "folder", "long-name", "long-path", "missing"],
)
@pytest.mark.parametrize("script", ["batch_report", "compare_batches"])
def test_report_and_compare_refuse_what_is_not_a_regular_file(tmp_path, capsys, make, message, script):
    target = str(make(tmp_path))
    good = tmp_path / "good.jsonl"
    good.write_text(json.dumps(_row()) + "\n")
    argv = [target, "--out", str(tmp_path / "rep")] if script == "batch_report" else [str(good), target]
    assert _exit(_main(script), argv) == 2
    assert message in _one_line(capsys)


@pytest.mark.parametrize(
    ("content", "message"),
    [
        (b"\x89PNG\r\n\x1a\n\x00\x00", "bin.jsonl: line 1 holds bytes that are not UTF-8 text"),
        ((_nested(100_000) + "\n").encode(), "bin.jsonl: line 1 nests deeper than 32 levels"),
        (b"x" * (1 << 20 | 1), "bin.jsonl: line 1 is longer than 1048576 bytes"),
    ],
    ids=["binary", "nested", "endless"],
)
def test_compare_names_the_file_it_cannot_read(tmp_path, capsys, content, message):
    bad = tmp_path / "bin.jsonl"
    bad.write_bytes(content)
    good = tmp_path / "good.jsonl"
    good.write_text(json.dumps(_row()) + "\n")
    assert _exit(_main("compare_batches"), [str(good), str(bad)]) == 2
    assert message in _one_line(capsys)


def test_compare_finds_a_file_with_nan_and_infinity_equal_to_itself(tmp_path, capsys):
    path = tmp_path / "a.jsonl"
    path.write_text(json.dumps(_row(error_m=float("nan"), t_declared_s=float("inf"))) + "\n" + json.dumps(_row(1)) + "\n")
    assert _exit(_main("compare_batches"), [str(path), str(path)]) == 0
    assert "identical: 2 missions" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("content", "message"),
    [
        ('{"hello": 1}\n', "line 1 is not a mission row"),
        ("[0]\n" * 3 + '{"hello": 1}', "line 1 is not a mission row"),
        (_nested(100_000) + "\n", "line 1 nests deeper than 32 levels"),
        (json.dumps(_row(error_m="x")) + "\n", 'has error_m = "x": must be a number'),
    ],
    ids=["object", "complete-last-line", "nested", "wrong-type"],
)
def test_a_batch_does_not_resume_a_file_that_is_not_one(tmp_path, capsys, content, message):
    path = tmp_path / "results.jsonl"
    path.write_text(content)
    assert _exit(_main("monte_carlo"), ["--out", str(tmp_path), *KINEMATIC]) == 2
    assert message in _one_line(capsys)
    assert path.read_text() == content and sorted(p.name for p in tmp_path.iterdir()) == ["results.jsonl"]
