"""Faults that need processes: two batches on one results file, a full disk met by mission and report, a batch
ended by SIGTERM (its workers, or the local Ray it started, stopped with it)."""

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
ENV = {**os.environ, "PYTHONPATH": str(ROOT)}
MC = [sys.executable, str(ROOT / "scripts" / "monte_carlo.py")]
# Eight missions of the point vehicle, a few seconds each: long enough for a second batch to start while the first flies.
EIGHT = ["--tasks", "straight", "--strategies", "dual,flow", "--seeds", "0-3", "--vehicle", "kinematic", "--backend", "serial",
         "--no-plots", "--set", "scenario.time_limit_s=300", "--set", "scenario.spin_up_s=60", "--set", "scenario.allow_short_spin_up=true"]  # fmt: skip


def _start(out, *extra):
    return subprocess.Popen([*MC, "--out", str(out), *EIGHT, *extra], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=ENV)  # fmt: skip


def _wait_for_lock(out, proc, timeout=60):
    lock = Path(out) / ".results.jsonl.lock"
    t0 = time.time()
    while not (lock.exists() and lock.read_text().strip() == str(proc.pid)):
        assert proc.poll() is None, proc.communicate()
        assert time.time() - t0 < timeout, "the first batch never took its lock"
        time.sleep(0.05)


@pytest.mark.slow
def test_a_second_batch_on_the_same_results_file_is_refused_or_waits(tmp_path):
    first = _start(tmp_path)
    try:
        _wait_for_lock(tmp_path, first)
        second = subprocess.run([*MC, "--out", str(tmp_path), *EIGHT], capture_output=True, text=True, env=ENV, timeout=120)
        assert second.returncode == 2, second.stderr
        lines = second.stderr.strip().splitlines()
        assert len(lines) == 1 and f"results.jsonl is in use by another batch (pid {first.pid})" in lines[0], second.stderr
        waiting = _start(tmp_path, "--wait")
        _, err = waiting.communicate(timeout=300)
        assert waiting.returncode == 0, err
        assert f"is in use by another batch (pid {first.pid}): waiting for it to end" in err
        _, err = first.communicate(timeout=300)
        assert first.returncode == 0, err
    finally:
        if first.poll() is None:
            first.kill()
            first.communicate()
    rows = [json.loads(line) for line in (tmp_path / "results.jsonl").read_text().splitlines()]
    assert len(rows) == 8 and len({r["key"] for r in rows}) == 8  # each mission flown once, not twice
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results.jsonl"]  # no lock left behind


_FULL_DISK = """
import resource, runpy, signal, sys
signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
resource.setrlimit(resource.RLIMIT_FSIZE, (int(sys.argv[1]), resource.RLIM_INFINITY))
sys.argv = sys.argv[2:]
runpy.run_path(sys.argv[0], run_name="__main__")
"""


@pytest.mark.slow
@pytest.mark.parametrize(
    ("script", "args", "named"),
    [
        ("run_mission.py", ["--time-limit-s", "3", "--out", "{out}"], "mission.npz"),
        ("batch_report.py", ["{results}", "--out", "{out}", "--no-plots"], "summary.md"),
    ],
)
def test_a_full_disk_is_said_naming_the_file(tmp_path, script, args, named):
    results = tmp_path / "results.jsonl"
    key = json.dumps(["straight", "dual", 0, "mujoco", []], separators=(",", ":"))
    row = {"key": key, "task": "straight", "strategy": "dual", "seed": 0, "status": "ok", "declared": False, "success": False}
    results.write_text(json.dumps(row) + "\n")
    out = tmp_path / "out"
    argv = [a.format(out=out, results=results) for a in args]
    proc = subprocess.run([sys.executable, "-c", _FULL_DISK, "100", str(ROOT / "scripts" / script), *argv], capture_output=True,
                          text=True, env=ENV, timeout=300)  # fmt: skip
    assert proc.returncode == 4, proc.stderr
    last = proc.stderr.strip().splitlines()[-1]
    assert re.fullmatch(
        rf"error: File too large \({re.escape(str(out))}/{named}\); nothing half-written was left behind", last
    ), last
    assert "Traceback" not in proc.stderr and (not out.exists() or not list(out.iterdir()))


@pytest.mark.slow
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_sigterm_ends_a_batch_as_ctrl_c_does(tmp_path):
    from tests.scripts.test_faults import _workers

    command = [*MC, "--tasks", "straight", "--strategies", "dual", "--seeds", "0-3", "--backend", "local", "--workers", "2",
               "--out", str(tmp_path), "--no-plots", "--set", "sensor.threshold_gpm3=1e9", "--set", "scenario.spin_up_s=60", "--set", "scenario.allow_short_spin_up=true"]  # fmt: skip
    proc = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV)
    workers = []
    try:
        t0 = time.time()
        while len(_workers(proc.pid)) < 2:
            assert proc.poll() is None, proc.communicate()
            assert time.time() - t0 < 60, "no pool workers started"
            time.sleep(0.1)
        workers = _workers(proc.pid)
        time.sleep(2.0)
        proc.send_signal(signal.SIGTERM)
        _, stderr = proc.communicate(timeout=30)
        assert proc.returncode == 130, stderr
        assert stderr.strip().endswith("keeps the missions that finished; a rerun resumes") and "Traceback" not in stderr
        assert not any(_alive(w) for w in workers)
        assert not (tmp_path / ".results.jsonl.lock").exists()
    finally:
        for w in workers:
            if _alive(w):
                os.kill(w, signal.SIGKILL)
        if proc.poll() is None:
            proc.kill()
            proc.communicate()


def _ray_agents():
    """Process ids of Ray's processes on this machine: its raylet and GCS server, its agents, its workers."""
    found = subprocess.run(["pgrep", "-f", "raylet|gcs_server|ray::"], capture_output=True, text=True)
    return {pid for pid in map(int, found.stdout.split()) if _alive(pid)}


def _alive(pid):
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (FileNotFoundError, IndexError):
        return False
    return state not in ("Z", "X")


@pytest.mark.slow
@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGKILL], ids=["SIGTERM", "SIGKILL"])
def test_a_killed_batch_stops_the_local_ray_it_started(tmp_path, signum):
    pytest.importorskip("ray", reason="the Ray backend needs the cluster extra (make test-all installs it)")
    before = _ray_agents()
    command = [*MC, "--tasks", "straight", "--strategies", "dual", "--seeds", "0-3", "--backend", "ray", "--workers", "2",
               "--out", str(tmp_path), "--no-plots", "--set", "sensor.threshold_gpm3=1e9", "--set", "scenario.spin_up_s=60", "--set", "scenario.allow_short_spin_up=true"]  # fmt: skip
    proc = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV)
    try:
        t0 = time.time()
        while subprocess.run(["pgrep", "-f", "ray::_run_job"], capture_output=True).returncode != 0:
            assert proc.poll() is None, proc.communicate()
            assert time.time() - t0 < 120, "no Ray task started"
            time.sleep(0.2)
        time.sleep(1.0)  # Ray's agents are up
        started = _ray_agents() - before
        assert any(b"Agent" in Path(f"/proc/{pid}/cmdline").read_bytes() for pid in started), "no Ray agent started"
        proc.send_signal(signum)
        _, stderr = proc.communicate(timeout=60)
        assert proc.returncode == (130 if signum == signal.SIGTERM else -signal.SIGKILL), stderr
        t0 = time.time()
        while started & _ray_agents():  # left alone, the agents outlive a SIGKILL by a minute
            assert time.time() - t0 < 10, f"Ray's processes {started & _ray_agents()} outlived the batch"
            time.sleep(0.2)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()


_PARENT = """
import subprocess, sys
early = subprocess.Popen(["sleep", "120"])
print(early.pid, flush=True)
sys.stdin.readline()
late = subprocess.Popen(["sleep", "120"])
print(late.pid, flush=True)
sys.stdin.readline()
"""


@pytest.mark.slow
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_the_reaper_ends_what_started_after_it_was_told_and_spares_the_rest():
    import threading

    from plumesim.evaluation._workers import descendants, reap

    parent = subprocess.Popen([sys.executable, "-c", _PARENT], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    early = int(parent.stdout.readline())
    sparing = descendants(parent.pid)  # taken before "Ray" starts
    assert early in sparing
    parent.stdin.write("\n")
    parent.stdin.flush()
    late = int(parent.stdout.readline())
    reaper = threading.Thread(target=reap, args=(parent.pid, sparing, 0.1))
    reaper.start()
    time.sleep(0.5)  # it has seen the late child
    parent.kill()
    parent.wait()
    reaper.join(timeout=10)
    try:
        assert not reaper.is_alive() and not _alive(late), "the late child outlived its parent"
        assert _alive(early), "the reaper ended a process it was told to spare"
    finally:
        for pid in (early, late):
            if _alive(pid):
                os.kill(pid, signal.SIGKILL)
