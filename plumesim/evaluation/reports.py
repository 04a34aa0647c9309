"""Reports of a batch: the summary and the estimators as Markdown tables, and the report folder
(summary.md, summary.json, estimators.md and the plots) that :func:`write_report` writes."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Mapping, Sequence

from plumesim.atomic import write_text
from plumesim.evaluation.statistics import paired_times, paper_estimators, summarize

__all__ = ["summary_markdown", "write_report", "paper_estimators_markdown"]


def summary_markdown(summary: Sequence[Mapping[str, Any]]) -> str:
    """The summary as a Markdown table."""
    header = (
        "| task | strategy | vehicle | overrides | n | success | 95 % CI | mean error (m) | mean error of successes (m) "
        "| p90 error (m) | worst error (m) | far off (> 10 m) | radius coverage | mean t_declared (s) "
        "| mean t_first_detection (s) | mean path (m) | failed runs |\n"
        "| --- | --- | --- | --- | ---: | ---: | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n"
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
            f"{f(s['t_declared_mean_s'], '{:.0f}')} | {f(s['t_first_detection_mean_s'])} | "
            f"{f(s.get('distance_mean_m'), '{:.0f}')} | {s['failed_runs']} |"
        )
    return header + "\n".join(lines) + "\n"


def write_report(rows: Sequence[Mapping[str, Any]], out_dir, *, sweeps: Sequence[str] = ()) -> list[Path]:
    """The batch's summary as ``summary.md`` and ``summary.json`` and its plots, in ``out_dir``.

    Plots: ``success_rate.png`` (per task and strategy, without overrides or, if every row has
    some, all), ``distributions.png`` (error and time to declaration) and one
    ``sweep_<parameter>.png`` per swept parameter.
    """
    from plumesim.atomic import write_json
    from plumesim.evaluation import plots, tables

    out_dir = Path(out_dir)
    summary = summarize(rows)
    paths = [write_text(out_dir / "summary.md", summary_markdown(summary)), write_json(out_dir / "summary.json", summary)]
    estimators = paper_estimators(rows)
    if estimators:
        paths.append(write_text(out_dir / "estimators.md", paper_estimators_markdown(estimators)))
    paired = paired_times(rows)
    if paired:
        paths.append(write_text(out_dir / "paired.md", paired_times_markdown(paired)))
    plain = [s for s in summary if not s["overrides"]] or summary
    paths.append(plots.success_rate_figure(plain, out_dir / "success_rate.png"))
    paths.append(plots.distributions_figure(list(rows), out_dir / "distributions.png"))
    for parameter in sweeps:
        paths.append(plots.sweep_figure(summary, parameter, out_dir / f"sweep_{parameter.replace('.', '_')}.png"))
    paths += tables.write_results_tables(rows, out_dir)  # results.csv (and .parquet)
    return paths


def paper_estimators_markdown(table: Sequence[Mapping[str, Any]]) -> str:
    """:func:`paper_estimators` as a Markdown table."""
    lines = [
        "| task | strategy | overrides | estimator (III.E) | success | mean error (m) | mean error of successes (m) | worst error (m) |",
        "| --- | --- | --- | --- | ---: | ---: | ---: | ---: |",
    ]
    for s in table:
        ov = ", ".join(f"{k}={v}" for k, v in s["overrides"].items()) or "-"
        mean_s = "-" if s["error_mean_success_m"] is None else f"{s['error_mean_success_m']:.2f}"
        wins = "-" if s["successes"] is None else f"{s['successes']}/{s['n']}"
        lines.append(f"| {s['task']} | {s['strategy']} | {ov} | {s['estimator']} | {wins} | "
                     f"{s['error_mean_m']:.2f} | {mean_s} | {s['error_max_m']:.1f} |")  # fmt: skip
    return "\n".join(lines) + "\n"


def paired_times_markdown(table: Sequence[Mapping[str, Any]]) -> str:
    """:func:`~plumesim.evaluation.statistics.paired_times` as a Markdown table."""
    lines = [
        "| task | strategy | baseline | seeds | both declared | mean t_declared (s) | baseline's (s) | ratio "
        "| only it succeeded | only the baseline succeeded |",
        "| --- | --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    for s in table:
        t = "- | - | -"
        if s["time_ratio"] is not None:
            t = f"{s['t_declared_mean_s']:.0f} | {s['baseline_t_declared_mean_s']:.0f} | {s['time_ratio']:.3f}"
        lines.append(
            f"| {s['task']} | {s['strategy']} | {s['baseline']} | {s['n']} | {s['both_declared']} | {t} | "
            f"{s['only_strategy_succeeded']} | {s['only_baseline_succeeded']} |"
        )
    return "\n".join(lines) + "\n"
