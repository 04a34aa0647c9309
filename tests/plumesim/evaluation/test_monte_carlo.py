"""Monte Carlo batches of real missions: resume after a kill, a dying worker, backends agreeing."""

import functools
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import tasks
from plumesim.evaluation.batch import MissionSpec, expand_batch, run_batch
from plumesim.evaluation.statistics import summarize
from plumesim.mission.runners import mujoco_runner, split_overrides

SCRIPT = Path(__file__).resolve().parents[3] / "scripts" / "monte_carlo.py"
# Short missions of the real MuJoCo vehicle: a 60 s plume spin-up and a 40 s time limit.
QUICK = ["--set", "scenario.time_limit_s=40", "--set", "scenario.spin_up_s=60", "--set", "scenario.allow_short_spin_up=true"]


def _command(out, backend, seeds="0-7", extra=()):
    return [
        sys.executable,
        str(SCRIPT),
        "--tasks",
        "straight",
        "--strategies",
        "dual",
        "--seeds",
        seeds,
        "--backend",
        backend,
        "--out",
        str(out),
        "--no-plots",
        *QUICK,
        *extra,
    ]


def _rows(out):
    path = Path(out) / "results.jsonl"
    return [json.loads(line) for line in path.read_text().splitlines()] if path.exists() else []


def _wait_for_rows(out, proc, n, timeout=240):
    t0 = time.time()
    while len(_rows(out)) < n:
        assert proc.poll() is None, proc.communicate()
        assert time.time() - t0 < timeout, "the batch made no progress"
        time.sleep(0.2)


def _pool_workers(pid):
    """Process ids of a process's multiprocessing workers (not its resource tracker)."""
    workers = []
    for child in Path(f"/proc/{pid}/task/{pid}/children").read_text().split():
        cmdline = Path(f"/proc/{child}/cmdline").read_bytes().replace(b"\0", b" ")
        if b"spawn_main" in cmdline:
            workers.append(int(child))
    return workers


def _assert_each_mission_once(out, seeds):
    rows = _rows(out)
    assert sorted(r["seed"] for r in rows) == list(seeds)
    assert len({r["key"] for r in rows}) == len(rows)
    assert all(r["status"] == "ok" for r in rows), [r.get("error") for r in rows]


def test_an_interrupted_batch_resumes_with_each_mission_once(tmp_path):
    proc = subprocess.Popen(_command(tmp_path, "serial"), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        _wait_for_rows(tmp_path, proc, 2)
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    done = len(_rows(tmp_path))
    assert 2 <= done < 8
    rerun = subprocess.run(_command(tmp_path, "serial"), capture_output=True, text=True, timeout=600)
    assert rerun.returncode == 0, rerun.stderr
    _assert_each_mission_once(tmp_path, range(8))
    assert "8 missions (0 failed)" in rerun.stdout


def test_a_killed_worker_does_not_lose_or_repeat_missions(tmp_path):
    proc = subprocess.Popen(
        _command(tmp_path, "local", extra=("--workers", "2")), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    try:
        _wait_for_rows(tmp_path, proc, 1)
        workers = _pool_workers(proc.pid)
        assert workers, "no pool worker found"
        os.kill(workers[0], signal.SIGKILL)
        stdout, stderr = proc.communicate(timeout=600)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, stderr
    _assert_each_mission_once(tmp_path, range(8))


def test_bad_arguments_exit_2(tmp_path):
    for args, message in (
        (["--tasks", "circle"], "--tasks 'circle': each must be one of straight, meander, dynamic"),
        (["--seeds", "9-3"], "part '9-3' is not N or N-M"),
        (["--set", "theta"], "expected PATH=V1"),
        (["--workers", "0"], "--workers: 0: must be an integer >= 1"),
    ):
        proc = subprocess.run([sys.executable, str(SCRIPT), "--out", str(tmp_path), *args], capture_output=True, text=True)
        assert proc.returncode == 2 and message in proc.stderr, proc.stderr


def test_overrides_reach_the_mission_and_unknown_ones_are_refused():
    runner = functools.partial(mujoco_runner, make_env=tasks.load)
    spec = MissionSpec(
        task="straight",
        strategy="dual",
        seed=0,
        overrides=(("scenario.time_limit_s", 5.0), ("scenario.spin_up_s", 10.0), ("scenario.allow_short_spin_up", True)),
    )
    assert runner(spec)["sim_time_s"] == pytest.approx(5.0)
    with pytest.raises(ValueError, match=r"planner\.bogus = 1: is not a field of PlannerConfig"):
        runner(MissionSpec(task="straight", strategy="dual", seed=0, overrides=(("planner.bogus", 1),)))
    with pytest.raises(ValueError, match="must be section.field with a section in planner, sensor"):
        split_overrides({"wing.span": 2})


@pytest.mark.slow
def test_ray_gives_the_same_rows_as_the_local_backend(tmp_path):
    pytest.importorskip("ray", reason="the Ray backend needs the cluster extra (make test-all installs it)")
    specs = expand_batch(
        ["straight"],
        ["dual", "flow"],
        [0, 1],
        {"scenario.time_limit_s": [40.0], "scenario.spin_up_s": [60.0], "scenario.allow_short_spin_up": [True]},
    )
    runner = functools.partial(mujoco_runner, make_env=tasks.load)
    local = run_batch(specs, tmp_path / "local.jsonl", runner, backend="local", workers=2, progress=False)
    remote = run_batch(specs, tmp_path / "ray.jsonl", runner, backend="ray", workers=2, progress=False)

    def comparable(rows):
        return sorted(({k: v for k, v in r.items() if k != "wall_time_s"} for r in rows), key=lambda r: r["key"])

    assert comparable(local) == comparable(remote)
    assert [s["n"] for s in summarize(remote)] == [2, 2]
