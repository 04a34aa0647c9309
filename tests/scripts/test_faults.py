"""Faults survived: a mission's outputs appear together or not at all; a batch's workers do not outlive it."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
ENV = {**os.environ, "PYTHONPATH": str(ROOT)}

_WRITE = """
import resource, signal, sys
from plumesim.mission.kinematic import run_kinematic_mission
from plumesim.evaluation.outputs import write_mission_outputs
from plumesim.mission.registry import get_scenario
import dataclasses
scenario = dataclasses.replace(get_scenario("straight"), time_limit_s=60.0, spin_up_s=30.0, allow_short_spin_up=True)
summary, recorder = run_kinematic_mission(scenario, "dual", 0)
limit = int(sys.argv[2])
if limit:
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    resource.setrlimit(resource.RLIMIT_FSIZE, (limit, resource.RLIM_INFINITY))  # a disk with room for small files only
try:
    for path in write_mission_outputs(recorder, sys.argv[1], plume=None):
        print(path.name)
except OSError as exc:
    print("OSError", exc.strerror)
"""


@pytest.mark.parametrize("limit", [0, 20_000])
def test_a_missions_outputs_appear_together_or_not_at_all(tmp_path, limit):
    from plumesim.evaluation.outputs import MISSION_OUTPUTS

    out = tmp_path / "out"
    out.mkdir()
    (out / "keep.txt").write_text("the user's")
    proc = subprocess.run(
        [sys.executable, "-c", _WRITE, str(out), str(limit)], capture_output=True, text=True, timeout=120, env=ENV
    )
    assert proc.returncode == 0, proc.stderr
    names = sorted(p.name for p in out.iterdir())
    if limit:
        assert proc.stdout.strip() == "OSError File too large", proc.stdout
        assert names == ["keep.txt"]  # not the small summary.json alone, and no staging folder left
    else:
        assert sorted(proc.stdout.split()) == sorted(MISSION_OUTPUTS)
        assert names == sorted(MISSION_OUTPUTS + ("keep.txt",))


def _workers(pid):
    """Process ids of a process's multiprocessing pool workers."""
    try:
        children = Path(f"/proc/{pid}/task/{pid}/children").read_text().split()
    except FileNotFoundError:
        return []
    workers = []
    for child in children:
        try:
            if b"spawn_main" in Path(f"/proc/{child}/cmdline").read_bytes():
                workers.append(int(child))
        except FileNotFoundError:
            pass
    return workers


def _alive(pid):
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except FileNotFoundError:
        return False
    return state not in ("Z", "X")  # a zombie has exited; only its parent (now init) has not reaped it yet


def _interruptible():
    # A suite started in the background of a non-interactive shell (nohup ... &) inherits SIGINT
    # ignored, and Python then raises no KeyboardInterrupt: give the batch the default disposition,
    # as an interactive user's Ctrl-C finds it.
    signal.signal(signal.SIGINT, signal.SIG_DFL)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
@pytest.mark.parametrize("signum", [signal.SIGKILL, signal.SIGINT], ids=["SIGKILL", "SIGINT"])
def test_pool_workers_exit_promptly_when_the_batch_dies(tmp_path, signum):
    # Missions that never detect (a threshold no reading reaches) fly their whole 1800 s, tens of seconds of wall time:
    # without the parent-death watch the workers fly on that long after the batch died.
    command = [
        sys.executable,
        str(ROOT / "scripts" / "monte_carlo.py"),
        "--tasks",
        "straight",
        "--strategies",
        "dual",
        "--seeds",
        "0-3",
        "--backend",
        "local",
        "--workers",
        "2",
        "--out",
        str(tmp_path),
        "--no-plots",
        "--set",
        "sensor.threshold_gpm3=1e9",
        "--set",
        "scenario.spin_up_s=60",
        "--set",
        "scenario.allow_short_spin_up=true",
    ]
    proc = subprocess.Popen(
        command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV, preexec_fn=_interruptible
    )
    workers = []
    try:
        t0 = time.time()
        while len(_workers(proc.pid)) < 2:
            assert proc.poll() is None, proc.communicate()
            assert time.time() - t0 < 60, "no pool workers started"
            time.sleep(0.1)
        workers = _workers(proc.pid)
        time.sleep(3.0)  # the workers are flying their missions
        assert all(_alive(w) for w in workers)
        proc.send_signal(signum)
        t_signal = time.time()
        while any(_alive(w) for w in workers) and time.time() - t_signal < 5:
            time.sleep(0.1)
        assert not any(_alive(w) for w in workers), f"workers still alive {time.time() - t_signal:.0f} s after the signal"
        if signum == signal.SIGINT:
            _, stderr = proc.communicate(timeout=30)
            assert proc.returncode == 130, stderr
            assert stderr.strip().endswith("keeps the missions that finished; a rerun resumes"), stderr
            assert "Traceback" not in stderr
    finally:
        for w in workers:  # survivors hold the pipes open: end them before reading
            if _alive(w):
                os.kill(w, signal.SIGKILL)
        if proc.poll() is None:
            proc.kill()
        proc.communicate(timeout=30)


@pytest.mark.slow
def test_ray_tasks_are_cancelled_on_sigint(tmp_path):
    ray = pytest.importorskip("ray", reason="the Ray backend needs the cluster extra (make test-all installs it)")
    del ray
    # Eight whole missions, about 10 s of work for two workers, interrupted a second after the
    # first Ray task (one job per task and seed: batch._run_job) starts. A fixed 30 s wait for
    # four 600 s missions let the whole batch finish first once missions got faster, and the
    # check below looked for tasks named _run_one, which no longer exist, so it always passed.
    command = [
        sys.executable,
        str(ROOT / "scripts" / "monte_carlo.py"),
        "--tasks",
        "straight",
        "--strategies",
        "dual",
        "--seeds",
        "0-7",
        "--backend",
        "ray",
        "--workers",
        "2",
        "--out",
        str(tmp_path),
        "--no-plots",
        "--set",
        "scenario.spin_up_s=60",
        "--set",
        "scenario.allow_short_spin_up=true",
    ]
    proc = subprocess.Popen(
        command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV, preexec_fn=_interruptible
    )
    t0 = time.time()
    while subprocess.run(["pgrep", "-f", "ray::_run_job"], capture_output=True).returncode != 0:  # no task started yet
        assert proc.poll() is None, proc.communicate()
        assert time.time() - t0 < 120, "no Ray task started"
        time.sleep(0.2)
    time.sleep(1.0)  # the tasks are flying their missions
    proc.send_signal(signal.SIGINT)
    _, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 130, stderr
    results = tmp_path / "results.jsonl"
    assert not results.exists() or len(results.read_text().splitlines()) < 8
    t0 = time.time()
    while subprocess.run(["pgrep", "-f", "ray::_run_job"], capture_output=True).returncode == 0:  # a task still running
        assert time.time() - t0 < 15, "Ray tasks still running after the interrupt"
        time.sleep(0.5)
