"""The batch's worker processes: their lifetime (tied to the batch's process) and their numba threads.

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
