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
skips every mission already there. A mission that raises is recorded with its error and
traceback; the batch goes on.
"""

from __future__ import annotations

import concurrent.futures as cf
import dataclasses
import json
import math
import multiprocessing
import os
import time
import traceback
from collections import defaultdict
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping, Sequence

import numpy as np

from plumesim.atomic import write_text
from plumesim.scenarios import scenario_order

__all__ = [
    "MissionSpec",
    "BACKENDS",
    "expand_batch",
    "parse_seeds",
    "parse_sweep",
    "ResultsFile",
    "run_batch",
    "wilson_interval",
    "summarize",
    "summary_markdown",
    "write_report",
]

BACKENDS = ("local", "ray", "serial")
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


def parse_seeds(text: str) -> list[int]:
    """Seeds from ``"0-99"``, ``"3"`` or ``"0-9,20,30-32"`` (ranges inclusive), in order, without repeats."""
    seeds: list[int] = []
    for part in str(text).split(","):
        part = part.strip()
        if not part:
            continue
        try:
            if "-" in part:
                lo, hi = part.split("-", 1)
                lo_i, hi_i = int(lo), int(hi)
                if hi_i < lo_i:
                    raise ValueError
                seeds.extend(range(lo_i, hi_i + 1))
            else:
                seeds.append(int(part))
        except ValueError:
            raise ValueError(f"seeds = {text!r}: part {part!r} is not N or N-M with N <= M") from None
    if not seeds:
        raise ValueError(f"seeds = {text!r}: no seeds given (expected e.g. 0-99 or 0,3,5)")
    return list(dict.fromkeys(seeds))


def _parse_value(text: str) -> Any:
    try:
        return json.loads(text)
    except json.JSONDecodeError:
        return text


def parse_sweep(text: str) -> tuple[str, list[Any]]:
    """A ``--set`` argument ``"planner.theta_tr_deg=15,25,35"`` as ``("planner.theta_tr_deg", [15, 25, 35])``."""
    if "=" not in text:
        raise ValueError(f"--set {text!r}: expected PATH=V1[,V2...], e.g. planner.theta_tr_deg=15,25,35")
    path, values = text.split("=", 1)
    path = path.strip()
    if not path or "." not in path:
        raise ValueError(f"--set {text!r}: PATH must be section.field, e.g. planner.theta_tr_deg")
    parsed = [_parse_value(v.strip()) for v in values.split(",") if v.strip()]
    if not parsed:
        raise ValueError(f"--set {text!r}: no values after '='")
    return path, parsed


def expand_batch(
    tasks: Sequence[str],
    strategies: Sequence[str],
    seeds: Sequence[int],
    sweeps: Mapping[str, Sequence[Any]] | None = None,
    vehicle: str = "mujoco",
) -> list[MissionSpec]:
    """Every combination of tasks, strategies, sweep values and seeds, as mission specs."""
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


class ResultsFile:
    """A JSON-lines file of mission rows, appended as missions finish.

    On opening, a trailing line cut short by an interrupted write is dropped (the file is
    rewritten without it through a temporary file), so the file always holds whole rows.
    """

    def __init__(self, path: str | os.PathLike):
        self.path = Path(path)
        self.rows: list[dict] = []
        if self.path.exists():
            self._load()

    def _load(self) -> None:
        text = self.path.read_text()
        lines = text.splitlines()
        good: list[str] = []
        for i, line in enumerate(lines):
            if not line.strip():
                continue
            try:
                self.rows.append(json.loads(line))
                good.append(line)
            except json.JSONDecodeError:
                if i != len(lines) - 1:
                    raise ValueError(f"{self.path}: line {i + 1} is not JSON (only a cut-off last line is repaired)")
        if good != [ln for ln in lines if ln.strip()] or (text and not text.endswith("\n")):
            write_text(self.path, "".join(line + "\n" for line in good))

    @property
    def done_keys(self) -> set[str]:
        return {row["key"] for row in self.rows if "key" in row}

    def append(self, row: dict) -> None:
        line = json.dumps(row, separators=(",", ":"), default=_json_default) + "\n"
        self.path.parent.mkdir(parents=True, exist_ok=True)
        with open(self.path, "a") as fh:
            fh.write(line)
            fh.flush()
            os.fsync(fh.fileno())
        self.rows.append(json.loads(line))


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
) -> list[dict]:
    """Run every spec not already in the results file; returns all rows of the batch.

    ``runner`` must be picklable (a module-level function or a ``functools.partial`` of
    one) for the ``local`` and ``ray`` backends.
    """
    if backend not in BACKENDS:
        raise ValueError(f"backend = {backend!r}: must be one of {', '.join(BACKENDS)}")
    specs = list(dict.fromkeys(specs))
    results = ResultsFile(results_path)
    done = results.done_keys
    pending = [s for s in specs if s.key not in done]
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


def _run_local(pending, runner, workers, record) -> None:
    """A process pool; a pool broken by a dying worker is rebuilt and the unfinished missions resubmitted."""
    remaining = {s.key: s for s in pending}
    context = multiprocessing.get_context("spawn")  # no inherited numba/MuJoCo/GL state
    for attempt in range(_POOL_RESTARTS + 1):
        if not remaining:
            return
        try:
            with cf.ProcessPoolExecutor(max_workers=min(workers, len(remaining)), mp_context=context) as pool:
                futures = {pool.submit(_run_one, runner, s.to_dict()): k for k, s in remaining.items()}
                for fut in cf.as_completed(futures):
                    row = fut.result()
                    remaining.pop(futures[fut])
                    record(row)
        except cf.process.BrokenProcessPool:
            if attempt == _POOL_RESTARTS:
                for key, spec in list(remaining.items()):
                    record({"key": key, **spec.to_dict(), "status": "error",
                            "error": "worker process died (the pool broke repeatedly)"})
                return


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
    try:
        remote = ray.remote(_run_one)
        runner_ref = ray.put(runner)
        refs = [remote.remote(runner_ref, s.to_dict()) for s in pending]
        while refs:
            ready, refs = ray.wait(refs, num_returns=1)
            record(ray.get(ready[0]))
    finally:
        if started_here:
            ray.shutdown()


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


def summarize(rows: Iterable[Mapping[str, Any]]) -> list[dict]:
    """Per task, strategy, vehicle and override set: success rate with its 95 % Wilson interval,
    mean, median, 90th-percentile and worst localisation error and mean time to declaration (over
    declared missions), mean time to the first detection (over missions with one; these two None
    when there are none), and the count of missions that failed with an error (not counted in ``n``)."""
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
            "t_declared_mean_s": float(times.mean()) if times.size else None,
            "t_first_detection_mean_s": float(first.mean()) if first.size else None,
            "failed_runs": len(members) - n,
        })
    return out


def summary_markdown(summary: Sequence[Mapping[str, Any]]) -> str:
    """The summary as a Markdown table."""
    header = (
        "| task | strategy | vehicle | overrides | n | success | 95 % CI | mean error (m) | p90 error (m) "
        "| worst error (m) | mean t_declared (s) | mean t_first_detection (s) | failed runs |\n"
        "| --- | --- | --- | --- | ---: | ---: | --- | ---: | ---: | ---: | ---: | ---: | ---: |\n"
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
            f"{f(s['error_mean_m'])} | {f(s['error_p90_m'])} | {f(s['error_max_m'])} | "
            f"{f(s['t_declared_mean_s'], '{:.0f}')} | {f(s['t_first_detection_mean_s'])} | {s['failed_runs']} |"
        )
    return header + "\n".join(lines) + "\n"


def write_report(rows: Sequence[Mapping[str, Any]], out_dir, *, sweeps: Sequence[str] = ()) -> list[Path]:
    """The batch's summary as ``summary.md`` and ``summary.json`` and its plots, in ``out_dir``.

    Plots: ``success_rate.png`` (per task and strategy, without overrides or, if every row has
    some, all), ``distributions.png`` (error and time to declaration) and one
    ``sweep_<parameter>.png`` per swept parameter.
    """
    from plumesim import plots, tables
    from plumesim.atomic import write_json

    out_dir = Path(out_dir)
    summary = summarize(rows)
    paths = [write_text(out_dir / "summary.md", summary_markdown(summary)), write_json(out_dir / "summary.json", summary)]
    plain = [s for s in summary if not s["overrides"]] or summary
    paths.append(plots.success_rate_figure(plain, out_dir / "success_rate.png"))
    paths.append(plots.distributions_figure(list(rows), out_dir / "distributions.png"))
    for parameter in sweeps:
        paths.append(plots.sweep_figure(summary, parameter, out_dir / f"sweep_{parameter.replace('.', '_')}.png"))
    paths += tables.write_results_tables(rows, out_dir)  # results.csv (and .parquet): plumesim.tables
    return paths
