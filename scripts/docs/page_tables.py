"""The tables and inputs the documentation's generated pages share (``scripts/docs/pages.py``)."""

from __future__ import annotations

import json
import statistics
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
BENCH_SUMMARY = ROOT / "docs" / "random" / "summary.json"
RANDOM_ORDER = ("random_straight", "random_meander", "random_dynamic", "random_dynamic_strong")


class InputError(Exception):
    """An input file is missing or does not hold what the page needs."""


def load_json(path: Path):
    """The JSON in ``path``; InputError naming the file when it is missing or not JSON."""
    try:
        return json.loads(path.read_text())
    except FileNotFoundError:
        raise InputError(f"{path.relative_to(ROOT)}: missing") from None
    except json.JSONDecodeError as err:
        raise InputError(f"{path.relative_to(ROOT)}: not JSON ({err})") from None


def fmt_or_dash(value, fmt: str) -> str:
    """``value`` formatted by ``fmt``, or a dash where there is none."""
    return "-" if value is None else fmt.format(value)


def values(runs, *path):
    """The runs' values at the nested keys ``path``, as floats, leaving out the runs that lack one."""
    out = []
    for run in runs:
        value = run
        for key in path:
            if not isinstance(value, dict) or key not in value:
                value = None
                break
            value = value[key]
        if value is not None:
            out.append(float(value))
    return out


def cell(values, fmt: str) -> str:
    """The median of the runs' values, with their range when there are several."""
    if not values:
        return "-"
    median = fmt.format(statistics.median(values))
    if len(values) == 1 or min(values) == max(values):
        return median
    return f"{median} ({fmt.format(min(values))}-{fmt.format(max(values))})"


def table(header: list[str], rows: list[list[str]]) -> str:
    """A Markdown table, its first column left-aligned and the others right."""
    lines = ["| " + " | ".join(header) + " |", "| --- |" + " ---: |" * (len(header) - 1)]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines) + "\n"


def ordered(summary, tasks, strategies):
    """The summary's rows without overrides, in the order of ``tasks``, then of ``strategies``."""
    rows = {(r["task"], r["strategy"]): r for r in summary if not r["overrides"]}
    return [rows[(t, s)] for t in tasks for s in strategies if (t, s) in rows]


def result_table(labelled, label_columns: tuple[str, ...], coverage: bool = False) -> str:
    """A results table, one row per ``(labels, summary row)``: within 5 m with its interval, the median error,
    the far-off count, the radius coverage (``coverage``), the median time to declare and the mean path."""

    def pct(x):
        return f"{100 * x:.0f}"

    figures = ["within 5 m", "95 % CI", "median error (m)", "far off (> 10 m)"]
    figures += ["radius coverage"] * coverage + ["median time to declare (s)", "mean path (m)"]
    align = ["---:", "---", "---:", "---:"] + ["---:"] * coverage + ["---:", "---:"]
    lines = ["| " + " | ".join([*label_columns, *figures]) + " |", "| " + " | ".join(["---"] * len(label_columns) + align) + " |"]
    for labels, r in labelled:
        cells = [*labels, f"{r['successes']}/{r['n']}", f"{pct(r['ci95_low'])}-{pct(r['ci95_high'])} %"]
        cells += [fmt_or_dash(r["error_median_m"], "{:.1f}"), str(r["far_off"])]
        if coverage:
            cells.append("-" if r.get("radius_coverage") is None else f"{pct(r['radius_coverage'])} %")
        cells += [fmt_or_dash(r.get("t_declared_median_s"), "{:.0f}"), fmt_or_dash(r.get("distance_mean_m"), "{:.0f}")]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"
