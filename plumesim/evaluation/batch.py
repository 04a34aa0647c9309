"""Monte Carlo evaluation: batches of missions on one machine or a Ray cluster.

A batch is the product tasks x strategies x seeds x parameter overrides; each mission is
one unit of work, described by a :class:`MissionSpec` and run by a *runner*, a picklable
callable ``runner(spec) -> dict`` (the mission summary; see ``plumesim.mission.missions``). The
same runner runs on every backend, so a seed gives the same row whichever backend ran it:

- ``serial``: in this process, one after another (for debugging);
- ``local``: a pool of worker processes (all cores by default);
- ``ray``: Ray tasks, on a local Ray instance or the cluster at ``address``.

Missions that fly the same plume (one task and seed: the strategies, and the sweep values that
leave the plume alone) run as one job, in one process, inside
:func:`plumesim.mission.scenarios.reusing_plumes`: the plume is spun up once. A runner with a flight
form (``runner.flight``, :func:`plumesim.mission.runners.mujoco_flight`) flies them in turn, a control
step each (:func:`plumesim.mission.missions.fly_together`), in that one plume, each move made once
(:mod:`plumesim.fields.shared`; a mission's ``wall_time_s`` then counts its own reset and steps);
any other flies them one after another in copies. Each meets bit for bit the plume it would have
built (``reuse_plumes=False`` builds one per mission). Jobs start longest first (their missions' wall times in the results file, where
it has rows of the same task and strategy), so that no worker idles at the end.

Rows are appended to a JSON-lines results file as jobs finish (one line, flushed and fsynced,
per mission), so an interrupted batch loses only the jobs in flight: a rerun with the same file
skips every mission already done there (a row of a failed mission is retried). A mission that
raises is recorded with its error and traceback; the batch goes on. A results file that is not
one (a line in the middle that is no row, bytes that are no text) is refused with
:class:`~plumesim.evaluation.results.ResultsFileError`; a row that could not be written whole (a full disk) is cut back off
the file and raises :class:`~plumesim.evaluation.results.ResultsWriteError`. Pool workers and Ray tasks do not outlive the
batch: a worker exits when its parent dies (even by SIGKILL), and Ctrl-C cancels the Ray tasks.

One batch at a time writes a results file; every row records what made it (plumesim.evaluation.versions).
"""

from __future__ import annotations

import concurrent.futures as cf
import dataclasses
import functools
import hashlib
import json
import math
import multiprocessing
import os
import statistics
import time
import traceback
from typing import Any, Callable, Iterable, Mapping, Sequence

from plumesim.evaluation._workers import die_with_parent, numba_threads_per_worker, pin_numba_threads, run_ray, stop_pool
from plumesim.evaluation.results import ResultsFile, results_lock
from plumesim.evaluation.versions import THIS_RUN, check_versions, version_record
from plumesim.validation import SEED_MAX, ascii_number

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
MAX_MISSIONS = 100_000
"""The most missions one batch may hold: its specs and rows are held in memory, and 100 000
missions are about 4 CPU-days (the 600-mission batch of the README took 3.5 core-seconds a
mission); a larger study is several batches (each its own --out, or the same one: rows are
keyed by mission)."""
_WHY_MAX = "its missions are held in memory, and 100000 take about 4 CPU-days: split a larger study into batches"
_POOL_RESTARTS = 3


@dataclasses.dataclass(frozen=True)
class MissionSpec:
    """One mission of a batch."""

    task: str
    strategy: str
    seed: int
    vehicle: str = "mujoco"
    """``mujoco`` (the full vehicle) or ``kinematic`` (the fast point-vehicle harness)."""
    overrides: tuple[tuple[str, Any], ...] = ()
    """Dotted-path parameter overrides, e.g. ``(("planner.theta_tr_deg", 15.0),)``, sorted by path; a
    vector is a tuple."""
    scenario: str | None = None
    """A scenario of its own, as the canonical JSON of plumesim.mission.scenario_files.scenario_json
    (``plumesim mc --scenario FILE``), named ``task``; None flies the registry's task."""

    def __post_init__(self):
        object.__setattr__(self, "overrides", tuple(sorted((str(k), _hashable(v)) for k, v in self.overrides)))

    @property
    def key(self) -> str:
        """A canonical string naming this mission; equal specs have equal keys."""
        parts = [self.task, self.strategy, int(self.seed), self.vehicle, [list(o) for o in self.overrides]]
        if self.scenario is not None:
            parts.append(hashlib.sha256(self.scenario.encode()).hexdigest()[:16])
        return json.dumps(parts, separators=(",", ":"))

    def to_dict(self) -> dict:
        out = {
            "task": self.task,
            "strategy": self.strategy,
            "seed": int(self.seed),
            "vehicle": self.vehicle,
            "overrides": dict(self.overrides),
        }
        if self.scenario is not None:
            out["scenario"] = json.loads(self.scenario)
        return out

    @classmethod
    def from_dict(cls, row: Mapping[str, Any]) -> "MissionSpec":
        scenario = row.get("scenario")
        return cls(
            task=row["task"],
            strategy=row["strategy"],
            seed=int(row["seed"]),
            vehicle=row.get("vehicle", "mujoco"),
            overrides=tuple(dict(row.get("overrides") or {}).items()),
            scenario=None if scenario is None else json.dumps(scenario, sort_keys=True, separators=(",", ":")),
        )


def _hashable(value):
    """An override's value with its JSON lists as tuples (a vector: ``scenario.start_xy=[480,-200]``)."""
    if isinstance(value, list):
        return tuple(_hashable(v) for v in value)
    return value


def parse_seeds(text: str, max_count: int = MAX_MISSIONS) -> list[int]:
    """Seeds from ``"0-99"``, ``"3"`` or ``"0-9,20,30-32"`` (ranges inclusive), in order, without repeats.

    Each seed is in [0, SEED_MAX] (plumesim.validation.check_seed); more than ``max_count`` seeds
    are refused before any list is built (``0-1000000000`` would not fit in memory).
    """
    ranges: list[tuple[int, int]] = []
    count = 0
    for part in str(text).split(","):
        part = part.strip()
        if not part:
            continue
        try:
            lo, sep, hi = part.partition("-")
            lo_i = ascii_number(lo.strip(), int)
            hi_i = ascii_number(hi.strip(), int) if sep else lo_i
            if hi_i < lo_i:
                raise ValueError
        except ValueError:
            raise ValueError(f"seeds = {text!r}: part {part!r} is not N or N-M with 0 <= N <= M") from None
        if lo_i < 0 or hi_i > SEED_MAX:
            raise ValueError(f"seeds = {text!r}: part {part!r}: each seed must be in [0, {SEED_MAX}]")
        count += hi_i - lo_i + 1
        if count > max_count:
            raise ValueError(
                f"seeds = {text!r}: more than {max_count} seeds (a batch holds at most {MAX_MISSIONS} missions: {_WHY_MAX})"
            )
        ranges.append((lo_i, hi_i))
    if not ranges:
        raise ValueError(f"seeds = {text!r}: no seeds given (expected e.g. 0-99 or 0,3,5)")
    return list(dict.fromkeys(seed for lo, hi in ranges for seed in range(lo, hi + 1)))


def _parse_value(text: str) -> Any:
    try:
        return json.loads(text)
    except (ValueError, RecursionError):  # not JSON (a word), an integer of thousands of digits, brackets nested deep
        return text


def _split_values(text: str, values: str) -> list[str]:
    """The sweep's values: ``values`` split at the commas outside brackets (``[480,-200],[400,0]`` is two)."""
    parts, depth, start = [], 0, 0
    for i, ch in enumerate(values):
        if ch in "[{":
            depth += 1
        elif ch in "]}":
            depth -= 1
            if depth < 0:
                raise ValueError(f"--set {text!r}: a {ch!r} closes nothing")
        elif ch == "," and depth == 0:
            parts.append(values[start:i])
            start = i + 1
    if depth != 0:
        raise ValueError(f"--set {text!r}: a bracket is not closed")
    parts.append(values[start:])
    return [p.strip() for p in parts if p.strip()]


def parse_sweep(text: str) -> tuple[str, list[Any]]:
    """A ``--set`` argument ``"planner.theta_tr_deg=15,25,35"`` as ``("planner.theta_tr_deg", [15, 25, 35])``.

    A vector is written in brackets, ``scenario.start_xy=[480,-200]`` (and ``[480,-200],[400,0]`` sweeps
    two); a value that is not JSON stays a string (``sensor.kind=gaussian``); a value given twice is refused.
    """
    if "=" not in text:
        raise ValueError(f"--set {text!r}: expected PATH=V1[,V2...], e.g. planner.theta_tr_deg=15,25,35")
    path, values = text.split("=", 1)
    path = path.strip()
    if not path or "." not in path:
        raise ValueError(f"--set {text!r}: PATH must be section.field, e.g. planner.theta_tr_deg")
    parsed = [_hashable(_parse_value(v)) for v in _split_values(text, values)]
    if not parsed:
        raise ValueError(f"--set {text!r}: no values after '='")
    seen = set()
    for value in parsed:
        tag = json.dumps(value, sort_keys=True)
        if tag in seen:
            raise ValueError(f"--set {text!r}: the value {value!r} is given twice")
        seen.add(tag)
    return path, parsed


def parse_sweeps(texts: Iterable[str]) -> dict[str, list[Any]]:
    """Every ``--set`` of a batch as ``{path: values}``; the same path given twice is refused."""
    sweeps: dict[str, list[Any]] = {}
    for text in texts:
        path, values = parse_sweep(text)
        if path in sweeps:
            raise ValueError(f"--set {text!r}: {path} is already set (give all its values in one --set {path}=V1,V2,...)")
        sweeps[path] = values
    return sweeps


def expand_batch(
    tasks: Sequence[str],
    strategies: Sequence[str],
    seeds: Sequence[int],
    sweeps: Mapping[str, Sequence[Any]] | None = None,
    vehicle: str = "mujoco",
    scenarios: Mapping[str, str] | None = None,
) -> list[MissionSpec]:
    """Every combination of tasks, strategies, sweep values and seeds, as mission specs (at most :data:`MAX_MISSIONS`).

    ``scenarios`` maps a task of ``tasks`` to its own scenario's JSON (:attr:`MissionSpec.scenario`).
    """
    scenarios = dict(scenarios or {})
    total = len(tasks) * len(strategies) * len(seeds) * math.prod(len(v) for v in (sweeps or {}).values())
    if total > MAX_MISSIONS:
        raise ValueError(f"the batch holds {total} missions (tasks x strategies x seeds x --set values): at most "
                         f"{MAX_MISSIONS} ({_WHY_MAX})")  # fmt: skip
    combos: list[tuple[tuple[str, Any], ...]] = [()]
    for path, values in (sweeps or {}).items():
        combos = [c + ((path, v),) for c in combos for v in values]
    return [
        MissionSpec(task=t, strategy=s, seed=int(seed), vehicle=vehicle, overrides=combo, scenario=scenarios.get(t))
        for t in tasks
        for s in strategies
        for combo in combos
        for seed in seeds
    ]


_PLUME_SECTIONS = ("plume.", "scenario.")
"""Override sections that can change a mission's plume (plumesim.mission.runners.scenario_for);
the others (planner, sensors, vehicle, ...) leave it alone. Only the grouping reads this: whether
a plume is reused is decided by the plume's own key (Scenario.plume_key)."""


def _group_key(spec: MissionSpec) -> tuple:
    plume_overrides = tuple(o for o in spec.overrides if o[0].startswith(_PLUME_SECTIONS))
    return (spec.task, spec.scenario, int(spec.seed), spec.vehicle, json.dumps(plume_overrides, sort_keys=True, default=str))


def plan_jobs(pending: Sequence[MissionSpec], rows: Sequence[Mapping[str, Any]] = ()) -> list[list[MissionSpec]]:
    """The jobs of a batch: the missions that share a plume together (in the batch's order), the
    longest expected job first.

    A mission's expected wall time is the median of the ``ok`` rows of its task, strategy and
    vehicle in ``rows`` (else of its task, else of all rows, else 1 s); ties keep the batch's order.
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
    threads (None: as they are); one row each."""
    pin_numba_threads(threads)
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
    """Run every spec not already done in the results file; returns all rows of the batch (one per mission).

    Missions whose rows in the file are errors are run again (``say``, if given, is told how
    many, and what a repair of the file dropped). ``runner`` must be picklable (a module-level
    function or a ``functools.partial`` of one) for the ``local`` and ``ray`` backends.
    ``reuse_plumes``: run the missions that share a plume as one job and spin it up once (module docstring).
    ``numba_threads``: each worker's numba threads (``local``: default the cores shared out among the
    workers, at least one, :mod:`plumesim.evaluation._workers`; ``ray``: default one, a Ray task's CPU;
    ``serial`` leaves this process's alone).
    The results file is locked while the batch runs: held by another process, ResultsLockedError is
    raised (``wait``: the batch waits for it). Rows of the file made under other software versions
    raise MixedVersionsError before anything runs, unless ``mix_versions``.
    """
    if backend not in BACKENDS:
        raise ValueError(f"backend = {backend!r}: must be one of {', '.join(BACKENDS)}")
    specs = list(dict.fromkeys(specs))
    with results_lock(results_path, wait=wait, say=say):
        return _run_locked(specs, ResultsFile(results_path), runner, backend, workers, address, progress, say, reuse_plumes,
                           numba_threads, mix_versions)  # fmt: skip


def _run_locked(specs, results, runner, backend, workers, address, progress, say, reuse_plumes, numba_threads, mix_versions):
    """:func:`run_batch` once the results file is locked and read."""
    if results.rows:
        check_versions({str(results.path): [r.get("versions") for r in results.rows], THIS_RUN: [version_record()]},
                       mix=mix_versions, say=say)  # fmt: skip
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
        pool = cf.ProcessPoolExecutor(max_workers=min(workers, len(remaining)), mp_context=context,
                                      initializer=die_with_parent, initargs=(os.getpid(),))  # fmt: skip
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
