"""Monte Carlo evaluation: batches of missions on one machine or a Ray cluster.

A batch is the product tasks x strategies x seeds x parameter overrides; each mission is
one unit of work, described by a :class:`MissionSpec` and run by a *runner*, a picklable
callable ``runner(spec) -> dict`` (the mission summary; see ``plumesim.missions``). The
same runner runs on every backend, so a seed gives the same row whichever backend ran it:

- ``serial``: in this process, one after another (for debugging);
- ``local``: a pool of worker processes (all cores by default);
- ``ray``: Ray tasks, on a local Ray instance or the cluster at ``address``.

Rows are appended to a JSON-lines results file as missions finish (one line, flushed and
fsynced, per mission), so an interrupted batch loses nothing: a rerun with the same file
skips every mission already done there (a row of a failed mission is retried). A mission that
raises is recorded with its error and traceback; the batch goes on. A results file that is not
one (a line in the middle that is no row, bytes that are no text) is refused with
:class:`ResultsFileError`; a row that could not be written whole (a full disk) is cut back off
the file and raises :class:`ResultsWriteError`. Pool workers and Ray tasks do not outlive the
batch: a worker exits when its parent dies (even by SIGKILL), and Ctrl-C cancels the Ray tasks.
"""

from __future__ import annotations

import concurrent.futures as cf
import dataclasses
import json
import math
import multiprocessing
import os
import signal
import sys
import threading
import time
import traceback
from collections import defaultdict
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping, Sequence

import numpy as np

from plumesim.atomic import write_text
from plumesim.config import SEED_MAX
from plumesim.scenarios import get_scenario, scenario_order

__all__ = [
    "MissionSpec",
    "BACKENDS",
    "expand_batch",
    "parse_seeds",
    "parse_sweep",
    "parse_sweeps",
    "MAX_MISSIONS",
    "ResultsFile",
    "ResultsFileError",
    "ResultsWriteError",
    "run_batch",
    "wilson_interval",
    "summarize",
    "summary_markdown",
    "write_report",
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
    """Dotted-path parameter overrides, e.g. ``(("planner.theta_tr_deg", 15.0),)``, sorted by path."""

    def __post_init__(self):
        object.__setattr__(self, "overrides", tuple(sorted((str(k), v) for k, v in self.overrides)))

    @property
    def key(self) -> str:
        """A canonical string naming this mission; equal specs have equal keys."""
        return json.dumps(
            [self.task, self.strategy, int(self.seed), self.vehicle, [list(o) for o in self.overrides]],
            separators=(",", ":"),
        )

    def to_dict(self) -> dict:
        return {
            "task": self.task,
            "strategy": self.strategy,
            "seed": int(self.seed),
            "vehicle": self.vehicle,
            "overrides": dict(self.overrides),
        }

    @classmethod
    def from_dict(cls, row: Mapping[str, Any]) -> "MissionSpec":
        return cls(
            task=row["task"],
            strategy=row["strategy"],
            seed=int(row["seed"]),
            vehicle=row.get("vehicle", "mujoco"),
            overrides=tuple(dict(row.get("overrides") or {}).items()),
        )


def parse_seeds(text: str, max_count: int = MAX_MISSIONS) -> list[int]:
    """Seeds from ``"0-99"``, ``"3"`` or ``"0-9,20,30-32"`` (ranges inclusive), in order, without repeats.

    Each seed is in [0, SEED_MAX] (plumesim.config.check_seed); more than ``max_count`` seeds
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
            lo_i = int(lo)
            hi_i = int(hi) if sep else lo_i
            if hi_i < lo_i:
                raise ValueError
        except ValueError:
            raise ValueError(f"seeds = {text!r}: part {part!r} is not N or N-M with 0 <= N <= M") from None
        if lo_i < 0 or hi_i > SEED_MAX:
            raise ValueError(f"seeds = {text!r}: part {part!r}: each seed must be in [0, {SEED_MAX}]")
        count += hi_i - lo_i + 1
        if count > max_count:
            raise ValueError(f"seeds = {text!r}: more than {max_count} seeds (a batch holds at most {MAX_MISSIONS} missions: {_WHY_MAX})")
        ranges.append((lo_i, hi_i))
    if not ranges:
        raise ValueError(f"seeds = {text!r}: no seeds given (expected e.g. 0-99 or 0,3,5)")
    return list(dict.fromkeys(seed for lo, hi in ranges for seed in range(lo, hi + 1)))


def _parse_value(text: str) -> Any:
    try:
        return json.loads(text)
    except json.JSONDecodeError:
        return text


def parse_sweep(text: str) -> tuple[str, list[Any]]:
    """A ``--set`` argument ``"planner.theta_tr_deg=15,25,35"`` as ``("planner.theta_tr_deg", [15, 25, 35])``.

    A value that is not JSON stays a string (``sensor.kind=gaussian``); a value given twice is refused.
    """
    if "=" not in text:
        raise ValueError(f"--set {text!r}: expected PATH=V1[,V2...], e.g. planner.theta_tr_deg=15,25,35")
    path, values = text.split("=", 1)
    path = path.strip()
    if not path or "." not in path:
        raise ValueError(f"--set {text!r}: PATH must be section.field, e.g. planner.theta_tr_deg")
    parsed = [_parse_value(v.strip()) for v in values.split(",") if v.strip()]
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
) -> list[MissionSpec]:
    """Every combination of tasks, strategies, sweep values and seeds, as mission specs (at most :data:`MAX_MISSIONS`)."""
    total = len(tasks) * len(strategies) * len(seeds) * math.prod(len(v) for v in (sweeps or {}).values())
    if total > MAX_MISSIONS:
        raise ValueError(f"the batch holds {total} missions (tasks x strategies x seeds x --set values): at most "
                         f"{MAX_MISSIONS} ({_WHY_MAX})")  # fmt: skip
    combos: list[tuple[tuple[str, Any], ...]] = [()]
    for path, values in (sweeps or {}).items():
        combos = [c + ((path, v),) for c in combos for v in values]
    return [
        MissionSpec(task=t, strategy=s, seed=int(seed), vehicle=vehicle, overrides=combo)
        for t in tasks
        for s in strategies
        for combo in combos
        for seed in seeds
    ]


class ResultsFileError(ValueError):
    """A results file that is not one (a line in the middle that is no row, bytes that are no text): one line saying where."""


class ResultsWriteError(OSError):
    """A row could not be appended whole (a full disk, ...): the file was cut back to its whole rows."""


_ROW_FIELDS = ("key", "task", "strategy", "seed", "status")


class ResultsFile:
    """A JSON-lines file of mission rows, appended as missions finish.

    On opening, a trailing line cut short by an interrupted write is dropped and rows repeated
    for the same mission are counted once (the last row that ran to the end, else the last one):
    the file is rewritten through a temporary file and :attr:`repairs` says what was dropped. A
    line before the last that is not a row, or bytes that are not UTF-8 text, raise
    :class:`ResultsFileError` naming the line: the file is left as it is (it may not be ours).
    """

    def __init__(self, path: str | os.PathLike):
        self.path = Path(path)
        self._rows: dict[str, dict] = {}
        self.repairs: list[str] = []
        if self.path.exists():
            self._load()

    @property
    def rows(self) -> list[dict]:
        """One row per mission (its latest), in the order the rows were written."""
        return list(self._rows.values())

    def _load(self) -> None:
        if self.path.is_dir():
            raise ResultsFileError(f"{self.path}: is a folder, not a results file")
        data = self.path.read_bytes()
        lines = data.split(b"\n")
        if lines and lines[-1] == b"":
            lines.pop()  # the file ends with a newline
        kept: list[bytes] = []
        rows = 0
        for i, raw in enumerate(lines):
            if not raw.strip():
                continue
            last = i == len(lines) - 1
            try:
                row = self._parse(raw, i + 1)
            except ResultsFileError:
                if last:  # a write cut short: the only damage a crash can do
                    self.repairs.append(f"{self.path}: dropped a cut-off last line ({len(raw)} bytes)")
                    continue
                raise
            rows += 1
            key = row["key"]
            old = self._rows.pop(key, None)
            if old is not None and old.get("status") == "ok" and row.get("status") != "ok":
                row = old  # a failed retry does not hide a mission that ran
            self._rows[key] = row
            kept.append(raw)
        repeated = rows - len(self._rows)
        if repeated:
            self.repairs.append(f"{self.path}: {repeated} repeated row(s) of the same mission counted once (the last that ran)")
        if self.repairs or (data and not data.endswith(b"\n")):
            write_text(self.path, "".join(json.dumps(r, separators=(",", ":"), default=_json_default) + "\n" for r in self._rows.values()))

    def _parse(self, raw: bytes, number: int) -> dict:
        where = f"{self.path}: line {number}"
        try:
            text = raw.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise ResultsFileError(f"{where} holds bytes that are not UTF-8 text (at byte {exc.start}): not a results file "
                                   "of plumesim.evaluation; remove the line or use another --out") from None  # fmt: skip
        try:
            row = json.loads(text)
        except json.JSONDecodeError as exc:
            raise ResultsFileError(f"{where} is not JSON ({exc.msg}): {text[:40]!r}; only a cut-off last line is "
                                   "repaired: remove the line or use another --out") from None  # fmt: skip
        missing = [f for f in _ROW_FIELDS if not isinstance(row, dict) or f not in row]
        if missing or not isinstance(row["key"], str):
            raise ResultsFileError(f"{where} is not a mission row (no {', '.join(missing) or 'string key'}): "
                                   f"{text[:40]!r}; remove the line or use another --out")  # fmt: skip
        return row

    @property
    def done_keys(self) -> set[str]:
        """The missions that ran to the end (a failed mission's row does not count: a rerun retries it)."""
        return {key for key, row in self._rows.items() if row.get("status") == "ok"}

    @property
    def failed_keys(self) -> set[str]:
        return {key for key, row in self._rows.items() if row.get("status") != "ok"}

    def append(self, row: dict) -> None:
        """Append ``row`` as one line, flushed and fsynced; a write that fails is cut back off (ResultsWriteError)."""
        data = (json.dumps(row, separators=(",", ":"), default=_json_default) + "\n").encode()
        self.path.parent.mkdir(parents=True, exist_ok=True)
        fd = os.open(self.path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o666)
        size = os.fstat(fd).st_size
        try:
            view = memoryview(data)
            while view:
                view = view[os.write(fd, view):]
            os.fsync(fd)
        except OSError as exc:
            try:
                os.ftruncate(fd, size)  # no cut line left behind
            except OSError:
                pass
            raise ResultsWriteError(exc.errno, f"{self.path}: the row of {row.get('key')} could not be written "
                                    f"({exc.strerror or exc}); the file keeps its {len(self._rows)} whole rows, "
                                    "a rerun resumes from them") from exc  # fmt: skip
        finally:
            os.close(fd)
        key = row["key"]
        self._rows.pop(key, None)
        self._rows[key] = json.loads(data)


def _json_default(obj):
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    raise TypeError(f"{type(obj).__name__} is not JSON serialisable")


def _run_one(runner: Callable[[MissionSpec], dict], spec_dict: dict) -> dict:
    """Run one mission and return its row; an exception becomes an error row."""
    spec = MissionSpec.from_dict(spec_dict)
    row = {"key": spec.key, **spec.to_dict()}
    t0 = time.perf_counter()
    try:
        summary = runner(spec)
        row.update({k: v for k, v in summary.items() if k not in row})
        row["status"] = "ok"
        row["error"] = None
    except Exception as exc:  # a failed mission is data, not the end of the batch
        row["status"] = "error"
        row["error"] = f"{type(exc).__name__}: {exc}"
        row["traceback"] = traceback.format_exc()
    row.setdefault("wall_time_s", time.perf_counter() - t0)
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
) -> list[dict]:
    """Run every spec not already done in the results file; returns all rows of the batch (one per mission).

    Missions whose rows in the file are errors are run again (``say``, if given, is told how
    many, and what a repair of the file dropped). ``runner`` must be picklable (a module-level
    function or a ``functools.partial`` of one) for the ``local`` and ``ray`` backends.
    """
    if backend not in BACKENDS:
        raise ValueError(f"backend = {backend!r}: must be one of {', '.join(BACKENDS)}")
    specs = list(dict.fromkeys(specs))
    results = ResultsFile(results_path)
    done, failed = results.done_keys, results.failed_keys
    pending = [s for s in specs if s.key not in done]
    retried = sum(s.key in failed for s in pending)
    if say is not None:
        for note in results.repairs:
            say(note)
        if retried:
            say(f"{results.path}: retrying {retried} mission(s) that failed in an earlier run")
    workers = workers or os.cpu_count() or 1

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
            for spec in pending:
                record(_run_one(runner, spec.to_dict()))
        elif backend == "local":
            _run_local(pending, runner, workers, record)
        else:
            _run_ray(pending, runner, workers, address, record)
    finally:
        bar.close()
    wanted = {s.key for s in specs}
    return [row for row in results.rows if row.get("key") in wanted]


_PR_SET_PDEATHSIG = 1


def _die_with_parent(parent_pid: int) -> None:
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


def _stop_pool(pool: cf.ProcessPoolExecutor) -> None:
    """Cancel what has not started and end the workers now (an interrupted batch resumes from its file)."""
    processes = list((getattr(pool, "_processes", None) or {}).values())  # shutdown() forgets them
    pool.shutdown(wait=False, cancel_futures=True)
    for proc in processes:
        if proc.is_alive():
            proc.terminate()
    for proc in processes:
        proc.join(timeout=5)


def _run_local(pending, runner, workers, record) -> None:
    """A process pool; a pool broken by a dying worker is rebuilt and the unfinished missions resubmitted.

    A failure to record a row (a full disk) or Ctrl-C stops the pool at once instead of waiting
    for the batch's remaining missions.
    """
    remaining = {s.key: s for s in pending}
    context = multiprocessing.get_context("spawn")  # no inherited numba/MuJoCo/GL state
    for attempt in range(_POOL_RESTARTS + 1):
        if not remaining:
            return
        pool = cf.ProcessPoolExecutor(max_workers=min(workers, len(remaining)), mp_context=context,
                                      initializer=_die_with_parent, initargs=(os.getpid(),))  # fmt: skip
        try:
            futures = {pool.submit(_run_one, runner, s.to_dict()): k for k, s in remaining.items()}
            for fut in cf.as_completed(futures):
                row = fut.result()
                remaining.pop(futures[fut])
                record(row)
        except cf.process.BrokenProcessPool:
            pool.shutdown(wait=True)
            if attempt == _POOL_RESTARTS:
                for key, spec in list(remaining.items()):
                    record({"key": key, **spec.to_dict(), "status": "error",
                            "error": "worker process died (the pool broke repeatedly)"})
                return
        except BaseException:
            _stop_pool(pool)
            raise
        else:
            pool.shutdown(wait=True)


def _run_ray(pending, runner, workers, address, record) -> None:
    try:
        import ray
    except ImportError:
        raise RuntimeError("backend 'ray' needs Ray: pip install 'plumesim[cluster]'") from None
    started_here = not ray.is_initialized()
    if started_here:
        if address:
            ray.init(address=address, log_to_driver=False)
        else:
            ray.init(num_cpus=workers, log_to_driver=False, include_dashboard=False)
    refs = []
    try:
        remote = ray.remote(_run_one)
        runner_ref = ray.put(runner)
        refs = [remote.remote(runner_ref, s.to_dict()) for s in pending]
        while refs:
            ready, refs = ray.wait(refs, num_returns=1)
            record(ray.get(ready[0]))
    except BaseException:  # Ctrl-C (KeyboardInterrupt), a full disk: the cluster must not go on flying
        _cancel_ray(ray, refs)
        raise
    finally:
        if started_here:
            ray.shutdown()


def _cancel_ray(ray, refs) -> None:
    """Cancel every unfinished Ray task (force: a mission in numba code does not see a KeyboardInterrupt)."""
    for ref in refs:
        try:
            ray.cancel(ref, force=True)
        except Exception:  # noqa: BLE001 - a task that finished meanwhile cannot be cancelled; nothing to do
            pass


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


# --------------------------------------------------------------------------------------
# Summary statistics
# --------------------------------------------------------------------------------------


def wilson_interval(successes: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """Wilson score interval for a binomial proportion (Wilson 1927); ``(0, 1)`` when ``n`` is 0."""
    if n < 0 or not 0 <= successes <= n:
        raise ValueError(f"successes = {successes}, n = {n}: need 0 <= successes <= n")
    if n == 0:
        return 0.0, 1.0
    z = _normal_quantile(0.5 + confidence / 2.0)
    p = successes / n
    denom = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    return max(0.0, centre - half), min(1.0, centre + half)


def _normal_quantile(p: float) -> float:
    """Inverse standard normal CDF by bisection on erf (exact to ~1e-12; no SciPy needed)."""
    lo, hi = -10.0, 10.0
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        if 0.5 * (1 + math.erf(mid / math.sqrt(2))) < p:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


FAR_OFF_M = 10.0
"""A declaration farther than this from the true source is "far off" (issue 11): twice the success radius."""


def summarize(rows: Iterable[Mapping[str, Any]]) -> list[dict]:
    """Per task, strategy, vehicle and override set: success rate with its 95 % Wilson interval,
    mean, median, 90th-percentile and worst localisation error and mean time to declaration (over
    declared missions), the mean error over the successes, the declarations farther than
    ``FAR_OFF_M`` (``far_off``), the share of stated radii that hold the true source
    (``radius_coverage``, None where no radius is stated), mean time to the first detection (over
    missions with one; these None when there are none), and the count of missions that failed
    with an error (not counted in ``n``)."""
    groups: dict[tuple, list] = defaultdict(list)
    for row in rows:
        overrides = tuple(sorted((row.get("overrides") or {}).items()))
        groups[(row["task"], row["strategy"], row.get("vehicle", "mujoco"), overrides)].append(row)
    out = []
    by_task = lambda kv: (scenario_order(kv[0][0]), str(kv[0]))  # noqa: E731
    for (task, strategy, vehicle, overrides), members in sorted(groups.items(), key=by_task):
        ok = [r for r in members if r.get("status") == "ok"]
        n = len(ok)
        k = sum(bool(r.get("success")) for r in ok)
        declared = [r for r in ok if r.get("declared")]
        errors = np.array([r["error_m"] for r in declared if r.get("error_m") is not None], dtype=float)
        times = np.array([r["t_declared_s"] for r in declared if r.get("t_declared_s") is not None], dtype=float)
        first = np.array([r["t_first_detection_s"] for r in ok if r.get("t_first_detection_s") is not None], dtype=float)
        success_errors = np.array([r["error_m"] for r in ok if r.get("success")], dtype=float)
        radii = [(r["error_m"], (r.get("evidence") or {}).get("radius_m")) for r in declared]
        stated = [(e, rad) for e, rad in radii if rad is not None and e is not None]
        lo, hi = wilson_interval(k, n)
        out.append({
            "task": task,
            "strategy": strategy,
            "vehicle": vehicle,
            "overrides": dict(overrides),
            "n": n,
            "successes": k,
            "success_rate": k / n if n else None,
            "ci95_low": lo,
            "ci95_high": hi,
            "declared": len(declared),
            "error_mean_m": float(errors.mean()) if errors.size else None,
            "error_median_m": float(np.median(errors)) if errors.size else None,
            "error_p90_m": float(np.percentile(errors, 90)) if errors.size else None,
            "error_max_m": float(errors.max()) if errors.size else None,
            "error_mean_success_m": float(success_errors.mean()) if success_errors.size else None,
            "far_off": int(np.sum(errors > FAR_OFF_M)),
            "radius_coverage": sum(e <= rad for e, rad in stated) / len(stated) if stated else None,
            "t_declared_mean_s": float(times.mean()) if times.size else None,
            "t_first_detection_mean_s": float(first.mean()) if first.size else None,
            "failed_runs": len(members) - n,
        })
    return out


def summary_markdown(summary: Sequence[Mapping[str, Any]]) -> str:
    """The summary as a Markdown table."""
    header = (
        "| task | strategy | vehicle | overrides | n | success | 95 % CI | mean error (m) | mean error of successes (m) "
        "| p90 error (m) | worst error (m) | far off (> 10 m) | radius coverage | mean t_declared (s) "
        "| mean t_first_detection (s) | failed runs |\n"
        "| --- | --- | --- | --- | ---: | ---: | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n"
    )

    def f(x, fmt="{:.1f}"):
        return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else fmt.format(x)

    lines = []
    for s in summary:
        ov = ", ".join(f"{k}={v}" for k, v in s["overrides"].items()) or "-"
        lines.append(
            f"| {s['task']} | {s['strategy']} | {s['vehicle']} | {ov} | {s['n']} | "
            f"{s['successes']}/{s['n']} ({f(None if s['success_rate'] is None else 100 * s['success_rate'], '{:.0f}')} %) | "
            f"{f(100 * s['ci95_low'], '{:.0f}')}-{f(100 * s['ci95_high'], '{:.0f}')} % | "
            f"{f(s['error_mean_m'])} | {f(s['error_mean_success_m'])} | {f(s['error_p90_m'])} | {f(s['error_max_m'])} | "
            f"{s['far_off']} | {f(None if s['radius_coverage'] is None else 100 * s['radius_coverage'], '{:.0f} %')} | "
            f"{f(s['t_declared_mean_s'], '{:.0f}')} | {f(s['t_first_detection_mean_s'])} | {s['failed_runs']} |"
        )
    return header + "\n".join(lines) + "\n"


def write_report(rows: Sequence[Mapping[str, Any]], out_dir, *, sweeps: Sequence[str] = ()) -> list[Path]:
    """The batch's summary as ``summary.md`` and ``summary.json`` and its plots, in ``out_dir``.

    Plots: ``success_rate.png`` (per task and strategy, without overrides or, if every row has
    some, all), ``distributions.png`` (error and time to declaration) and one
    ``sweep_<parameter>.png`` per swept parameter.
    """
    from plumesim import plots
    from plumesim.atomic import write_json

    out_dir = Path(out_dir)
    summary = summarize(rows)
    paths = [write_text(out_dir / "summary.md", summary_markdown(summary)), write_json(out_dir / "summary.json", summary)]
    estimators = paper_estimators(rows)
    if estimators:
        paths.append(write_text(out_dir / "estimators.md", paper_estimators_markdown(estimators)))
    plain = [s for s in summary if not s["overrides"]] or summary
    paths.append(plots.success_rate_figure(plain, out_dir / "success_rate.png"))
    paths.append(plots.distributions_figure(list(rows), out_dir / "distributions.png"))
    for parameter in sweeps:
        paths.append(plots.sweep_figure(summary, parameter, out_dir / f"sweep_{parameter.replace('.', '_')}.png"))
    return paths


def paper_estimators(rows: Iterable[Mapping[str, Any]]) -> list[dict]:
    """Section III.E's two source estimates recomputed from each declaration's evidence, per task and strategy.

    Every declared row whose evidence holds the declaring LCDP-S and CL_dir (the ``dual`` and
    ``dual_robust`` strategies) is re-estimated with each of ``SOURCE_ESTIMATORS`` (eq. 5-6 and
    the most-left LCDP-S): the declaration's timing is the rule's, only the estimate differs, so
    both are measured on the same missions without flying them again.
    """
    from plumesim.planner.estimation import SOURCE_ESTIMATORS

    groups: dict[tuple, list] = defaultdict(list)
    for row in rows:
        evidence = row.get("evidence") or {}
        if row.get("status") == "ok" and evidence.get("lcdp_s_used") and evidence.get("cl_dir_deg") is not None:
            groups[(row["task"], row["strategy"], tuple(sorted((row.get("overrides") or {}).items())))].append(row)
    out = []
    for (task, strategy, overrides), members in sorted(groups.items(), key=lambda kv: (scenario_order(kv[0][0]), str(kv[0]))):
        n = sum(1 for r in rows if r.get("status") == "ok" and (r["task"], r["strategy"]) == (task, strategy)
                and tuple(sorted((r.get("overrides") or {}).items())) == overrides)  # fmt: skip
        for name, estimator in SOURCE_ESTIMATORS.items():
            errors = []
            for r in members:
                est = estimator(r["evidence"]["lcdp_s_used"], math.radians(r["evidence"]["cl_dir_deg"]))
                errors.append(math.dist(est.xy, r["source_true"]))
            errors = np.array(errors)
            wins = errors <= get_scenario(task).success_radius_m
            out.append({
                "task": task, "strategy": strategy, "overrides": dict(overrides), "estimator": name, "n": n,
                "declared": len(members), "successes": int(wins.sum()),
                "error_mean_m": float(errors.mean()), "error_mean_success_m": float(errors[wins].mean()) if wins.any() else None,
                "error_max_m": float(errors.max()),
            })  # fmt: skip
    return out


def paper_estimators_markdown(table: Sequence[Mapping[str, Any]]) -> str:
    """:func:`paper_estimators` as a Markdown table."""
    lines = [
        "| task | strategy | overrides | estimator (III.E) | success | mean error (m) | mean error of successes (m) | worst error (m) |",
        "| --- | --- | --- | --- | ---: | ---: | ---: | ---: |",
    ]
    for s in table:
        ov = ", ".join(f"{k}={v}" for k, v in s["overrides"].items()) or "-"
        mean_s = "-" if s["error_mean_success_m"] is None else f"{s['error_mean_success_m']:.2f}"
        lines.append(f"| {s['task']} | {s['strategy']} | {ov} | {s['estimator']} | {s['successes']}/{s['n']} | "
                     f"{s['error_mean_m']:.2f} | {mean_s} | {s['error_max_m']:.1f} |")  # fmt: skip
    return "\n".join(lines) + "\n"
