"""Statistics of a batch's rows: success rates with Wilson intervals, errors, times (:func:`summarize`),
and section III.E's two source estimates recomputed from each declaration's evidence."""

from __future__ import annotations

import math
from collections import Counter, defaultdict
from typing import Any, Iterable, Mapping

import numpy as np

from plumesim.evaluation.batch_spec import hashable
from plumesim.mission.registry import SCENARIOS, scenario_order

__all__ = ["FAR_OFF_M", "wilson_interval", "override_key", "summarize", "paper_estimators"]


def wilson_interval(successes: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """The Wilson score interval of a binomial proportion (Wilson 1927).

    Args:
        successes: the successes.
        n: the trials.
        confidence: the interval's confidence level.

    Returns:
        ``(low, high)``; ``(0, 1)`` when ``n`` is 0.

    Raises:
        ValueError: unless ``0 <= successes <= n``.
    """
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
"""A declaration farther than this from the true source is "far off": twice the success radius."""


def override_key(row: Mapping[str, Any]) -> tuple:
    """A row's overrides as a sorted tuple to group rows by, its vectors (JSON lists) as tuples."""
    return tuple(sorted((path, hashable(value)) for path, value in (row.get("overrides") or {}).items()))


def summarize(rows: Iterable[Mapping[str, Any]]) -> list[dict]:
    """Summarise a batch per task, strategy, vehicle and override set.

    Args:
        rows: the batch's rows.

    Returns:
        One dict per group, in the registry's task order: the success rate with its 95 % Wilson
        interval; the mean, median, 90th-percentile and worst localisation error and the mean
        time to declaration (over declared missions); the mean error over the successes; the
        declarations farther than :data:`FAR_OFF_M` (``far_off``); the share of stated radii that
        hold the true source (``radius_coverage``, None where no radius is stated); the mean time
        to the first detection (over missions with one); the mean path length; and the count of
        missions that failed with an error (not counted in ``n``). A figure over no missions is None.
    """
    groups: dict[tuple, list] = defaultdict(list)
    for row in rows:
        groups[(row["task"], row["strategy"], row.get("vehicle", "mujoco"), override_key(row))].append(row)
    out = []
    by_task = lambda kv: (scenario_order(kv[0][0]), str(kv[0]))  # noqa: E731
    for (task, strategy, vehicle, _), members in sorted(groups.items(), key=by_task):
        ok = [r for r in members if r.get("status") == "ok"]
        n = len(ok)
        k = sum(bool(r.get("success")) for r in ok)
        declared = [r for r in ok if r.get("declared")]
        errors = np.array([r["error_m"] for r in declared if r.get("error_m") is not None], dtype=float)
        times = np.array([r["t_declared_s"] for r in declared if r.get("t_declared_s") is not None], dtype=float)
        first = np.array([r["t_first_detection_s"] for r in ok if r.get("t_first_detection_s") is not None], dtype=float)
        paths = np.array([r["distance_m"] for r in ok if r.get("distance_m") is not None], dtype=float)
        success_errors = np.array([r["error_m"] for r in ok if r.get("success") and r.get("error_m") is not None], dtype=float)
        radii = [(r["error_m"], (r.get("evidence") or {}).get("radius_m")) for r in declared]
        stated = [(e, rad) for e, rad in radii if rad is not None and e is not None]
        lo, hi = wilson_interval(k, n)
        out.append(
            {
                "task": task,
                "strategy": strategy,
                "vehicle": vehicle,
                "overrides": dict(members[0].get("overrides") or {}),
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
                "t_declared_median_s": float(np.median(times)) if times.size else None,
                "distance_mean_m": float(paths.mean()) if paths.size else None,
                "failed_runs": len(members) - n,
            }
        )
    return out


def paper_estimators(rows: Iterable[Mapping[str, Any]]) -> list[dict]:
    """Section III.E's two source estimates recomputed from each declaration's evidence.

    Every declared row whose evidence holds the declaring LCDP-S and CL_dir (the ``dual`` and
    ``dual_robust`` strategies) is re-estimated with each of
    plumesim.planner.estimation.SOURCE_ESTIMATORS (eq. 5-6, and the most-left LCDP-S). The
    declaration's timing is the rule's; only the estimate differs, so both are measured on the
    same missions without flying them again. A success is an estimate within the task's
    ``success_radius_m``; for a task of a scenario file (not in the registry, and rows do not
    record the radius) ``successes`` and ``error_mean_success_m`` are None.

    Args:
        rows: the batch's rows.

    Returns:
        One dict per task, strategy, override set and estimator: the missions, the declared, the
        successes, the mean error, the mean error of the successes and the worst error.
    """
    from plumesim.planner.estimation import SOURCE_ESTIMATORS

    groups: dict[tuple, list] = defaultdict(list)
    for row in rows:
        evidence = row.get("evidence") or {}
        if row.get("status") == "ok" and evidence.get("lcdp_s_used") and evidence.get("cl_dir_deg") is not None:
            groups[(row["task"], row["strategy"], override_key(row))].append(row)
    flown = Counter((r["task"], r["strategy"], override_key(r)) for r in rows if r.get("status") == "ok")
    out = []
    for (task, strategy, overrides), members in sorted(groups.items(), key=lambda kv: (scenario_order(kv[0][0]), str(kv[0]))):
        n = flown[(task, strategy, overrides)]
        for name, estimator in SOURCE_ESTIMATORS.items():
            errors = []
            for r in members:
                est = estimator(r["evidence"]["lcdp_s_used"], math.radians(r["evidence"]["cl_dir_deg"]))
                errors.append(math.dist(est.xy, r["source_true"]))
            errors = np.array(errors)
            radius = SCENARIOS[task].success_radius_m if task in SCENARIOS else None
            wins = errors <= radius if radius is not None else np.zeros(errors.shape, dtype=bool)
            out.append(
                {
                    "task": task,
                    "strategy": strategy,
                    "overrides": dict(members[0].get("overrides") or {}),
                    "estimator": name,
                    "n": n,
                    "declared": len(members),
                    "successes": None if radius is None else int(wins.sum()),
                    "error_mean_m": float(errors.mean()),
                    "error_mean_success_m": float(errors[wins].mean()) if wins.any() else None,
                    "error_max_m": float(errors.max()),
                }
            )
    return out


def paired_times(rows: Iterable[Mapping[str, Any]], baseline: str = "dual") -> list[dict]:
    """Each strategy against a baseline on the same tasks and seeds (rows without overrides).

    Args:
        rows: the batch's rows.
        baseline: the strategy compared against.

    Returns:
        One dict per task and strategy: the seeds both declared, the mean time to declaration of
        each over those and their ratio, and the seeds each succeeded on that the other did not.
    """
    plain = [r for r in rows if r.get("status") == "ok" and not r.get("overrides")]
    base = {(r["task"], r["seed"]): r for r in plain if r["strategy"] == baseline}
    groups: dict[tuple, list] = defaultdict(list)
    for r in plain:
        if r["strategy"] != baseline and (r["task"], r["seed"]) in base:
            groups[(r["task"], r["strategy"])].append((r, base[(r["task"], r["seed"])]))
    out = []
    for (task, strategy), pairs in sorted(groups.items(), key=lambda kv: (scenario_order(kv[0][0]), kv[0][1])):
        both = [(a, b) for a, b in pairs if a.get("declared") and b.get("declared")]
        t_a = float(np.mean([a["t_declared_s"] for a, _ in both])) if both else None
        t_b = float(np.mean([b["t_declared_s"] for _, b in both])) if both else None
        out.append(
            {
                "task": task,
                "strategy": strategy,
                "baseline": baseline,
                "n": len(pairs),
                "both_declared": len(both),
                "t_declared_mean_s": t_a,
                "baseline_t_declared_mean_s": t_b,
                "time_ratio": t_a / t_b if both else None,
                "only_strategy_succeeded": sum(bool(a.get("success")) and not b.get("success") for a, b in pairs),
                "only_baseline_succeeded": sum(bool(b.get("success")) and not a.get("success") for a, b in pairs),
            }
        )
    return out
