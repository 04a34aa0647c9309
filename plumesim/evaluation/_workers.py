"""The batch's worker processes: their lifetime (tied to the batch's process) and their numba threads.

A local Ray that a batch starts is tied to it too: Ray's own agents (its dashboard and runtime-env
agents, started by its raylet) outlive a driver killed by SIGKILL by a minute, so the batch starts
a reaper (:func:`start_reaper`, ``python -m plumesim.evaluation._workers PID``), a process of its
own session that follows the batch's descendants and ends them once the batch is gone.

Two workers on two cores, each running a parallel plume kernel on two threads, put four threads
on two cores: a parallel region then waits for a thread the other worker's process holds off its
core (a meander reset, whose late spin-up moves hold more than ``parallel_min_particles``, took
4.7-7.6 s on two threads against 2.7-4.1 s on one while another process held the other core).
So a worker runs its numba kernels on ``cores // workers`` threads (at least one); the plume's
results do not depend on the thread count (``plumesim.fields._plume_kernels.step_particles``).
"""

from __future__ import annotations

import concurrent.futures as cf
import os
import signal
import subprocess
import sys
import threading
import time

_PR_SET_PDEATHSIG = 1


def die_with_parent(parent_pid: int) -> None:
    """Pool-worker initializer: exit as soon as the batch's process is gone, however it died.

    On Linux the kernel sends SIGKILL when the parent dies (prctl PR_SET_PDEATHSIG); everywhere a
    daemon thread also polls the parent's pid once a second (and covers the race of a parent that
    died before the prctl).
    """
    if sys.platform.startswith("linux"):
        try:
            import ctypes

            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
        except (OSError, AttributeError):
            pass

    def watch() -> None:
        while os.getppid() == parent_pid:
            time.sleep(1.0)
        os._exit(1)  # the parent is gone: nobody will read this worker's rows

    if os.getppid() != parent_pid:
        os._exit(1)
    threading.Thread(target=watch, name="parent-watch", daemon=True).start()


def stop_pool(pool: cf.ProcessPoolExecutor) -> None:
    """Cancel what has not started and end the workers now (an interrupted batch resumes from its file)."""
    processes = list((getattr(pool, "_processes", None) or {}).values())  # shutdown() forgets them
    pool.shutdown(wait=False, cancel_futures=True)
    for proc in processes:
        if proc.is_alive():
            proc.terminate()
    for proc in processes:
        proc.join(timeout=5)


def cancel_ray(ray, refs) -> None:
    """Cancel every unfinished Ray task (force: a mission in numba code does not see a KeyboardInterrupt)."""
    for ref in refs:
        try:
            ray.cancel(ref, force=True)
        except Exception:  # noqa: BLE001 - a task that finished meanwhile cannot be cancelled; nothing to do
            pass


def run_ray(run_job, jobs, runner, workers, address, record, reuse=True, threads=None) -> None:
    """``run_job`` (``plumesim.evaluation.batch._run_job``) on each job as a Ray task, ``record`` told each row.

    Ray starts here unless it is up (and is shut down at the end): at ``address``, else a local Ray
    of ``workers`` CPUs with its reaper (:func:`start_reaper`). Ctrl-C or a failure to record cancels
    the tasks. ray.init takes SIGTERM over: the caller's Python handler (plumesim mc's) is put back.
    """
    try:
        import ray
    except ImportError:
        raise RuntimeError("backend 'ray' needs Ray: pip install 'plumesim[cluster]'") from None
    started_here, reaper = not ray.is_initialized(), None
    if started_here:
        handler = signal.getsignal(signal.SIGTERM)
        if address:
            ray.init(address=address, log_to_driver=False)
        else:
            sparing = descendants()  # the caller's own children, not Ray's
            ray.init(num_cpus=workers, log_to_driver=False, include_dashboard=False)
            reaper = start_reaper(sparing)  # a SIGKILL of this process must not leave Ray's agents running
        if callable(handler) and threading.current_thread() is threading.main_thread():
            signal.signal(signal.SIGTERM, handler)  # Ray took SIGTERM over: give it back to the caller (plumesim mc)
    refs = []
    try:
        remote = ray.remote(run_job)
        runner_ref = ray.put(runner)
        refs = [remote.remote(runner_ref, [s.to_dict() for s in job], reuse, threads) for job in jobs]
        while refs:
            ready, refs = ray.wait(refs, num_returns=1)
            for row in ray.get(ready[0]):
                record(row)
    except BaseException:  # Ctrl-C (KeyboardInterrupt), a full disk: the cluster must not go on flying
        cancel_ray(ray, refs)
        raise
    finally:
        if started_here:
            ray.shutdown()
        if reaper is not None:
            reaper.kill()
            reaper.wait()


def numba_threads_per_worker(workers: int, cores: int | None = None) -> int:
    """The numba threads each of ``workers`` processes sharing ``cores`` (default this machine's) runs: the
    cores shared out, at least one each."""
    cores = cores or os.cpu_count() or 1
    return max(1, cores // max(1, workers))


def pin_numba_threads(threads: int | None) -> None:
    """Run this process's numba kernels on ``threads`` threads (None: leave them as they are)."""
    if threads is not None:
        import numba

        numba.set_num_threads(min(int(threads), numba.config.NUMBA_NUM_THREADS))


def start_reaper(sparing: dict[int, str] | None = None) -> subprocess.Popen | None:
    """Start the reaper of this process's descendants (module docstring); None off Linux (it reads /proc).

    The caller ends it (``kill``) once it has stopped what it started; if the caller is killed
    instead, the reaper ends every process it saw descend from it (SIGTERM, then SIGKILL) but those
    in ``sparing`` (:func:`descendants` taken before the caller started what is to be reaped: a
    notebook's other children are not the batch's).
    """
    if not sys.platform.startswith("linux"):
        return None
    spared = [f"{pid}:{started}" for pid, started in (sparing or {}).items()]
    return subprocess.Popen([sys.executable, "-m", __name__, str(os.getpid()), *spared], stdin=subprocess.DEVNULL,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)  # fmt: skip


def _started(pid: int) -> str | None:
    """The start time of the live process ``pid`` (its identity, as pids are reused); None if gone or a zombie."""
    try:
        fields = open(f"/proc/{pid}/stat").read().rsplit(")", 1)[1].split()
    except (OSError, IndexError):
        return None
    return None if fields[0] in ("Z", "X") else fields[19]


def descendants(pid: int | None = None) -> dict[int, str]:
    """The live descendants of ``pid`` (default this process): process id -> start time (Linux, /proc)."""
    found, todo = {}, [os.getpid() if pid is None else pid]
    while todo:
        parent = todo.pop()
        try:
            threads = os.listdir(f"/proc/{parent}/task")
        except OSError:
            continue
        for thread in threads:
            try:
                children = open(f"/proc/{parent}/task/{thread}/children").read().split()
            except OSError:
                continue
            for child in map(int, children):
                started = _started(child)
                if started is not None and child not in found:
                    found[child] = started
                    todo.append(child)
    return found


def reap(parent: int, sparing: dict[int, str] | None = None, interval_s: float = 0.5) -> None:
    """Follow ``parent``'s descendants until it is gone, then end those still running but the ones in
    ``sparing`` (the reaper's body)."""
    me, seen, sparing = _started(parent), {}, {**(sparing or {}), os.getpid(): _started(os.getpid())}  # not itself
    while me is not None and _started(parent) == me:
        seen.update((pid, started) for pid, started in descendants(parent).items() if sparing.get(pid) != started)
        time.sleep(interval_s)
    for sig, grace in ((signal.SIGTERM, 1.0), (signal.SIGKILL, 0.0)):
        alive = [pid for pid, started in seen.items() if _started(pid) == started]
        for pid in alive:
            try:
                os.kill(pid, sig)
            except OSError:
                pass
        time.sleep(grace if alive else 0.0)


if __name__ == "__main__":
    reap(int(sys.argv[1]), dict((int(p), started) for p, _, started in (a.partition(":") for a in sys.argv[2:])))
