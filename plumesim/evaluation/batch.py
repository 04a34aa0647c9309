"""Monte Carlo evaluation: batches of missions on one machine or a Ray cluster.

A batch is the product tasks x strategies x seeds x parameter overrides
(:mod:`plumesim.evaluation.batch_spec`). Each mission, a :class:`MissionSpec`, is run by a
*runner*: a picklable ``runner(spec) -> dict`` (its summary). The same runner runs on every
backend (``serial`` in this process, ``local`` on a pool of worker processes, ``ray`` on Ray
tasks), so a seed gives the same row on any backend.

The missions of one task and seed fly one plume: they run as one job inside
:func:`plumesim.mission.scenarios.reusing_plumes`, which spins the plume up once, in lockstep
where the runner has a flight form (:func:`plumesim.mission.missions.fly_together`). Each meets
bit for bit the plume it would have built. Jobs start longest first, so that no worker idles at
the end.

Rows are appended to a JSON-lines results file as missions finish, so an interrupted batch loses
only the jobs in flight, and a rerun skips every mission done. A mission that raises is recorded
with its error and traceback; the batch goes on. A file that is not a results file raises
:class:`~plumesim.evaluation.results.ResultsFileError`; a row that could not be written whole is
cut back off and raises :class:`~plumesim.evaluation.results.ResultsWriteError`. Workers do not
outlive the batch. Every row records what made it (:mod:`plumesim.evaluation.versions`).
docs/guide/evaluation.md and docs/guide/contract.md say what a batch promises.
"""

from __future__ import annotations

import concurrent.futures as cf
import functools
import json
import math
import multiprocessing
import os
import statistics
import time
import traceback
from typing import Any, Callable, Iterable, Mapping, Sequence

from plumesim.evaluation._workers import die_with_parent, numba_threads_per_worker, pin_numba_threads, run_ray, stop_pool
from plumesim.evaluation.batch_spec import (
    MAX_MISSIONS,
    MissionSpec,
    expand_batch,
    parse_seeds,
    parse_sweep,
    parse_sweeps,
)
from plumesim.evaluation.results import ResultsFile, results_lock
from plumesim.evaluation.versions import THIS_RUN, check_versions, version_record

__all__ = [
    "MissionSpec",
    "BACKENDS",
    "expand_batch",
    "parse_seeds",
    "parse_sweep",
    "parse_sweeps",
    "plan_jobs",
    "MAX_MISSIONS",
    "run_batch",
]

BACKENDS = ("local", "ray", "serial")
"""Where a batch runs: a pool of local processes, Ray tasks, or this process."""
_POOL_RESTARTS = 3


_PLUME_SECTIONS = ("plume.", "scenario.")
"""Override sections that can change a mission's plume (plumesim.mission.runners.scenario_for);
the others (planner, sensors, vehicle, ...) leave it alone. Only the grouping reads this: whether
a plume is reused is decided by the plume's own key (Scenario.plume_key)."""


def _group_key(spec: MissionSpec) -> tuple:
    plume_overrides = tuple(o for o in spec.overrides if o[0].startswith(_PLUME_SECTIONS))
    return (spec.task, spec.scenario, int(spec.seed), spec.vehicle, json.dumps(plume_overrides, sort_keys=True, default=str))


def plan_jobs(pending: Sequence[MissionSpec], rows: Sequence[Mapping[str, Any]] = ()) -> list[list[MissionSpec]]:
    """The jobs of a batch: the missions that share a plume together, the longest expected job first.

    A mission's expected wall time is the median of the ``ok`` rows of its task, strategy and
    vehicle in ``rows`` (else of its task, else of all rows, else 1 s); ties keep the batch's order.

    Args:
        pending: the missions to run.
        rows: the results file's rows, for the expected wall times.

    Returns:
        The jobs, each a list of specs in the batch's order.
    """
    groups: dict[tuple, list[MissionSpec]] = {}
    for spec in pending:
        groups.setdefault(_group_key(spec), []).append(spec)
    times: dict[tuple, list[float]] = {}
    for row in rows:
        wall = row.get("wall_time_s")
        if row.get("status") == "ok" and isinstance(wall, (int, float)) and math.isfinite(wall):
            for k in ((row.get("task"), row.get("strategy"), row.get("vehicle", "mujoco")), (row.get("task"),), ()):
                times.setdefault(k, []).append(float(wall))

    def expected(spec: MissionSpec) -> float:
        for k in ((spec.task, spec.strategy, spec.vehicle), (spec.task,), ()):
            if k in times:
                return statistics.median(times[k])
        return 1.0

    jobs = list(groups.values())
    cost = [sum(expected(s) for s in job) for job in jobs]
    order = sorted(range(len(jobs)), key=lambda i: -cost[i])
    return [jobs[i] for i in order]


def _run_job(runner: Callable[[MissionSpec], dict], spec_dicts: list[dict], reuse: bool = True, threads=None) -> list[dict]:
    """Run one job's missions, sharing their plume when ``reuse`` (module docstring), numba on ``threads``
    threads (None: as they are); one row each, with the runner's ``row_fields`` (a mapping, where it has one:
    ``{"agent": True}`` on a learning agent's runner, plumesim.learn.evaluate_agent), an error row too."""
    pin_numba_threads(threads)
    extra = getattr(runner, "row_fields", None) or {}
    return [{**row, **extra} for row in _job_rows(runner, spec_dicts, reuse)]


def _job_rows(runner: Callable[[MissionSpec], dict], spec_dicts: list[dict], reuse: bool) -> list[dict]:
    if not reuse:
        return [_run_one(runner, d) for d in spec_dicts]
    from plumesim.mission.scenarios import reusing_plumes

    fly = _flight_of(runner)
    if fly is None or len(spec_dicts) < 2:
        with reusing_plumes():
            return [_run_one(runner, d) for d in spec_dicts]
    from plumesim.mission.missions import fly_together

    specs, t0 = [MissionSpec.from_dict(d) for d in spec_dicts], time.perf_counter()
    with reusing_plumes(lockstep=True):
        results = fly_together([fly(spec) for spec in specs])
    return [_row(spec, result, time.perf_counter() - t0) for spec, result in zip(specs, results)]


def _flight_of(runner) -> Callable | None:
    """The runner's flight form (``runner.flight``, e.g. ``plumesim.mission.runners.mujoco_flight``; for a
    ``functools.partial`` of a runner, the same partial of its flight), or None."""
    if isinstance(runner, functools.partial):
        fly = getattr(runner.func, "flight", None)
        return None if fly is None else functools.partial(fly, *runner.args, **runner.keywords)
    return getattr(runner, "flight", None)


def _run_one(runner: Callable[[MissionSpec], dict], spec_dict: dict) -> dict:
    """Run one mission and return its row; an exception becomes an error row."""
    spec, t0 = MissionSpec.from_dict(spec_dict), time.perf_counter()
    try:
        result = runner(spec)
    except Exception as exc:  # a failed mission is data, not the end of the batch
        result = exc
    return _row(spec, result, time.perf_counter() - t0)


def _row(spec: MissionSpec, result, wall_time_s: float) -> dict:
    """A mission's row: its summary, or for an exception an error row (``wall_time_s`` where the summary has none)."""
    row = {"key": spec.key, **spec.to_dict()}
    if isinstance(result, BaseException):
        row["status"] = "error"
        row["error"] = f"{type(result).__name__}: {result}"
        row["traceback"] = "".join(traceback.format_exception(result))
    else:
        row.update({k: v for k, v in result.items() if k not in row})
        row["status"] = "ok"
        row["error"] = None
    row.setdefault("wall_time_s", wall_time_s)
    row["versions"] = version_record()  # of the process that flew it
    return row


def run_batch(
    specs: Iterable[MissionSpec],
    results_path: str | os.PathLike,
    runner: Callable[[MissionSpec], dict],
    *,
    backend: str = "local",
    workers: int | None = None,
    address: str | None = None,
    progress: bool = True,
    say: Callable[[str], None] | None = None,
    reuse_plumes: bool = True,
    numba_threads: int | None = None,
    wait: bool = False,
    mix_versions: bool = False,
) -> list[dict]:
    """Run every mission not already done in the results file.

    Missions whose rows in the file are errors are run again. The results file is locked while
    the batch runs.

    Args:
        specs: the batch's missions (:func:`expand_batch`).
        results_path: the JSON-lines results file; rows are appended as missions finish.
        runner: ``runner(spec) -> summary``, picklable (a module-level function or a
            ``functools.partial`` of one) for the ``local`` and ``ray`` backends:
            ``functools.partial(plumesim.mission.runners.mujoco_runner, make_env=tasks.load)``
            or plumesim.mission.runners.kinematic_runner.
        backend: one of :data:`BACKENDS`.
        workers: the local pool's processes, or Ray's concurrent tasks; None for the CPU count.
        address: the Ray cluster's address; None starts (or joins) a local Ray.
        progress: show a progress bar.
        say: told what happens (missions retried, what a repair of the file dropped); None is silent.
        reuse_plumes: run the missions that share a plume as one job and spin it up once.
        numba_threads: each worker's numba threads. ``local``: None shares the cores out among
            the workers, at least one each; ``ray``: None is one, a Ray task's CPU; ``serial``
            leaves this process's alone.
        wait: wait for another process's lock on the results file instead of refusing.
        mix_versions: accept rows of the file made under other software versions.

    Returns:
        Every row of the batch, one per mission, from the file.

    Raises:
        ValueError: an unknown backend.
        plumesim.evaluation.results.ResultsFileError: the file is not a results file.
        plumesim.evaluation.results.ResultsLockedError: another process holds the file (without ``wait``).
        plumesim.evaluation.versions.MixedVersionsError: the file's rows were made under other
            versions (without ``mix_versions``), before anything runs.
        plumesim.evaluation.results.ResultsWriteError: a row could not be written (a full disk).
    """
    if backend not in BACKENDS:
        raise ValueError(f"backend = {backend!r}: must be one of {', '.join(BACKENDS)}")
    specs = list(dict.fromkeys(specs))
    with results_lock(results_path, wait=wait, say=say):
        return _run_locked(
            specs,
            ResultsFile(results_path),
            runner,
            backend,
            workers,
            address,
            progress,
            say,
            reuse_plumes,
            numba_threads,
            mix_versions,
        )


def _run_locked(specs, results, runner, backend, workers, address, progress, say, reuse_plumes, numba_threads, mix_versions):
    """:func:`run_batch` once the results file is locked and read."""
    if results.rows:
        check_versions(
            {str(results.path): [r.get("versions") for r in results.rows], THIS_RUN: [version_record()]},
            mix=mix_versions,
            say=say,
        )
    done, failed = results.done_keys, results.failed_keys
    pending = [s for s in specs if s.key not in done]
    retried = sum(s.key in failed for s in pending)
    if say is not None:
        for note in results.repairs:
            say(note)
        if retried:
            say(f"{results.path}: retrying {retried} mission(s) that failed in an earlier run")
    workers = workers or os.cpu_count() or 1
    jobs = plan_jobs(pending, results.rows) if reuse_plumes else [[s] for s in pending]

    bar = _progress(total=len(specs), initial=len(specs) - len(pending), enabled=progress)
    failures = 0

    def record(row: dict) -> None:
        nonlocal failures
        results.append(row)
        failures += row["status"] != "ok"
        bar.set_postfix(failures=failures, refresh=False)
        bar.update(1)

    try:
        if backend == "serial":
            for job in jobs:
                for row in _run_job(runner, [s.to_dict() for s in job], reuse_plumes):
                    record(row)
        elif backend == "local":
            _run_local(jobs, runner, workers, record, reuse_plumes, numba_threads or numba_threads_per_worker(workers))
        else:
            _run_ray(jobs, runner, workers, address, record, reuse_plumes, numba_threads or 1)
    finally:
        bar.close()
    wanted = {s.key for s in specs}
    return [row for row in results.rows if row.get("key") in wanted]


def _run_local(jobs, runner, workers, record, reuse=True, threads=None) -> None:
    """A process pool; a pool broken by a dying worker is rebuilt and the unfinished jobs resubmitted.

    A failure to record a row (a full disk) or Ctrl-C stops the pool at once instead of waiting
    for the batch's remaining missions.
    """
    remaining = {job[0].key: job for job in jobs}  # in the planned order (dicts keep it)
    context = multiprocessing.get_context("spawn")  # no inherited numba/MuJoCo/GL state
    for attempt in range(_POOL_RESTARTS + 1):
        if not remaining:
            return
        pool = cf.ProcessPoolExecutor(
            max_workers=min(workers, len(remaining)), mp_context=context, initializer=die_with_parent, initargs=(os.getpid(),)
        )
        try:
            futures = {
                pool.submit(_run_job, runner, [s.to_dict() for s in job], reuse, threads): k for k, job in remaining.items()
            }
            for fut in cf.as_completed(futures):
                rows = fut.result()
                remaining.pop(futures[fut])
                for row in rows:
                    record(row)
        except cf.process.BrokenProcessPool:
            pool.shutdown(wait=True)
            if attempt == _POOL_RESTARTS:
                for job in remaining.values():
                    for spec in job:
                        record(
                            {
                                "key": spec.key,
                                **spec.to_dict(),
                                "status": "error",
                                "error": "worker process died (the pool broke repeatedly)",
                                "versions": version_record(),
                            }
                        )
                return
        except BaseException:
            stop_pool(pool)
            raise
        else:
            pool.shutdown(wait=True)


def _run_ray(jobs, runner, workers, address, record, reuse=True, threads=None) -> None:
    run_ray(_run_job, jobs, runner, workers, address, record, reuse, threads)


class _NoBar:
    def set_postfix(self, *a, **k):
        pass

    def update(self, n=1):
        pass

    def close(self):
        pass


def _progress(total: int, initial: int, enabled: bool):
    if not enabled:
        return _NoBar()
    from tqdm import tqdm

    return tqdm(total=total, initial=initial, unit="mission", dynamic_ncols=True)
