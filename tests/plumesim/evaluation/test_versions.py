"""Every row says what made it; rows of other versions are not mixed unless asked (a batch resuming, a report, a comparison)."""

import importlib.metadata
import importlib.util
import json
import shutil
import subprocess
from pathlib import Path

import pytest

from plumesim.evaluation.batch import expand_batch, run_batch
from plumesim.evaluation.results import ResultsFile
from plumesim.evaluation.versions import MixedVersionsError, describe_mix, git_commit, version_record

ROOT = Path(__file__).resolve().parents[3]


def _main(script):
    spec = importlib.util.spec_from_file_location(f"_script_{script}", ROOT / "scripts" / f"{script}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.main


def _runner(spec):
    return {"declared": True, "success": True, "error_m": 1.0 + spec.seed, "t_declared_s": 600.0, "source_true": [50.0, 0.0]}


def _batch(path, seeds=range(2), **kwargs):
    return run_batch(expand_batch(["straight"], ["dual"], seeds), path, _runner, backend="serial", progress=False, **kwargs)


def test_the_record_names_the_versions_and_the_cpu():
    record = version_record()
    assert set(record) == {"plumesim", "plumesim_commit", "mujoco", "dm_control", "numpy", "numba", "cpu"}
    for field, package in (("mujoco", "mujoco"), ("dm_control", "dm-control"), ("numpy", "numpy"), ("numba", "numba")):
        assert record[field] == importlib.metadata.version(package)
    assert record["cpu"] and "(" in record["cpu"]
    if shutil.which("git") and (ROOT / ".git").exists():
        head = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "HEAD"], capture_output=True, text=True, check=True)
        assert record["plumesim_commit"].removesuffix("-dirty") == head.stdout.strip()


def test_the_commit_is_read_from_the_git_files(tmp_path):
    assert git_commit(tmp_path) is None  # no checkout
    sha = "0123456789abcdef0123456789abcdef01234567"
    (tmp_path / "repo" / ".git" / "refs" / "heads").mkdir(parents=True)
    (tmp_path / "repo" / ".git" / "HEAD").write_text("ref: refs/heads/main\n")
    (tmp_path / "repo" / ".git" / "packed-refs").write_text(f"# pack-refs\n{sha} refs/heads/main\n")
    assert git_commit(tmp_path / "repo").removesuffix("-dirty") == sha
    # a worktree: .git is a file naming its git folder, whose commondir holds the refs
    worktree = tmp_path / "repo" / ".git" / "worktrees" / "wt"
    worktree.mkdir(parents=True)
    (worktree / "HEAD").write_text("ref: refs/heads/topic\n")
    (worktree / "commondir").write_text("../..\n")
    (tmp_path / "repo" / ".git" / "refs" / "heads" / "topic").write_text(sha.replace("0", "f") + "\n")
    (tmp_path / "wt").mkdir()
    (tmp_path / "wt" / ".git").write_text(f"gitdir: {worktree}\n")
    assert git_commit(tmp_path / "wt").removesuffix("-dirty") == sha.replace("0", "f")


def test_every_row_holds_the_record(tmp_path):
    rows = _batch(tmp_path / "results.jsonl")
    assert [r["versions"] for r in rows] == [version_record()] * 2
    assert all(r["versions"] == version_record() for r in ResultsFile(tmp_path / "results.jsonl").rows)


def _rewrite(path, **changes):
    rows = [json.loads(line) for line in path.read_text().splitlines()]
    for row in rows:
        row["versions"] = None if changes.get("versions", 1) is None else {**row["versions"], **changes}
    path.write_text("".join(json.dumps(r) + "\n" for r in rows))


def test_a_batch_does_not_resume_a_file_of_other_versions_unless_asked(tmp_path):
    path = tmp_path / "results.jsonl"
    _batch(path)
    _rewrite(path, mujoco="4.2.0")
    before = path.read_bytes()
    here = version_record()["mujoco"]
    with pytest.raises(
        MixedVersionsError, match=rf"mujoco 4\.2\.0 \(2 row\(s\) of .*results.jsonl\) against {here} \(this run\)"
    ):
        _batch(path, seeds=range(3))
    assert path.read_bytes() == before
    notes = []
    rows = _batch(path, seeds=range(3), mix_versions=True, say=notes.append)
    assert len(rows) == 3 and rows[-1]["versions"] == version_record()
    assert any(n.startswith("note: mixing rows made under other versions, as asked: mujoco 4.2.0") for n in notes), notes


def test_rows_without_a_record_are_other_versions_and_another_cpu_is_said(tmp_path):
    path = tmp_path / "results.jsonl"
    _batch(path)
    _rewrite(path, versions=None)
    with pytest.raises(MixedVersionsError, match=r"no version record in 2 row\(s\) of"):
        _batch(path)
    path.unlink()
    _batch(path)
    _rewrite(path, cpu="Another CPU (aarch64)")
    notes = []
    _batch(path, seeds=range(3), say=notes.append)  # the same software on another CPU: said, not refused
    assert any("note: rows made on other CPUs: cpu Another CPU (aarch64)" in n for n in notes), notes


def test_describe_mix_says_each_field_that_differs_once():
    a = version_record()
    b = {**a, "numpy": "9.9", "numba": "0.1"}
    line = describe_mix({"x.jsonl": [a, a], "y.jsonl": [b]})
    assert line == (f"numpy {a['numpy']} (2 row(s) of x.jsonl) against 9.9 (1 row(s) of y.jsonl); "
                    f"numba {a['numba']} (2 row(s) of x.jsonl) against 0.1 (1 row(s) of y.jsonl)")  # fmt: skip
    assert describe_mix({"x.jsonl": [a], "y.jsonl": [dict(a)]}) is None
    assert describe_mix({"x.jsonl": [None], "y.jsonl": [None]}) is None  # no record anywhere: nothing to tell apart


def test_report_and_compare_refuse_files_of_other_versions_unless_asked(tmp_path, capsys):
    a, b = tmp_path / "a" / "results.jsonl", tmp_path / "b" / "results.jsonl"
    _batch(a)
    _batch(b)
    _rewrite(b, plumesim_commit="feedface")
    report = _main("batch_report")
    assert report([str(a), str(b), "--out", str(tmp_path / "rep"), "--no-plots"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "rows made under other versions: plumesim_commit" in err[0] and "--mix-versions" in err[0]
    assert not (tmp_path / "rep").exists()
    assert report([str(a), str(b), "--out", str(tmp_path / "rep"), "--no-plots", "--mix-versions"]) == 0
    assert "note: mixing rows made under other versions, as asked: plumesim_commit" in capsys.readouterr().err
    compare = _main("compare_batches")
    with pytest.raises(SystemExit) as exit_:
        compare([str(a), str(b)])
    assert exit_.value.code == 2 and "rows made under other versions: plumesim_commit" in capsys.readouterr().err
    assert compare([str(a), str(b), "--mix-versions"]) == 0  # the rows are the same, their records apart
    assert "identical: 2 missions" in capsys.readouterr().out
    assert compare([str(a), str(a)]) == 0
