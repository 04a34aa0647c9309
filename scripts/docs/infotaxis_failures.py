"""Where ``infotaxis`` declared when it failed: the estimate's offset from the source in its own flow frame.

    python scripts/docs/infotaxis_failures.py results/infotaxis/results.jsonl --out docs/infotaxis/failures.json
    python scripts/docs/infotaxis_failures.py results/it_sa/results.jsonl --set planner.score=space_aware --out f.json

Reads a results file of ``plumesim mc`` and, for each task, counts the infotaxis missions that
failed (undeclared, declared 5-10 m off, farther), and for the declared failures measures where the
estimate lay from the true source: along the belief's flow direction (positive down-flow; the
row's ``evidence.cl_dir_deg`` points up-flow) and across it, with the stated radius; the belief's
flow direction's error against the episode's mean current direction, for the successes and the
failures; and the success rate by the episode's current speed (the model assumes one speed,
``InfotaxisConfig.model_current_mps``; the tasks draw 0.25-1.0 m/s). The JSON is
what the infotaxis page's failure table is generated from (``scripts/docs/pages.py``). Exit code 0
when written, 2 on bad arguments or an input that is not a results file (checked before anything
is written).
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
TASKS = ("random_straight", "random_meander", "random_dynamic", "random_dynamic_strong")
SPEED_BINS_MPS = (0.25, 0.4, 0.6, 0.8, 1.0)
"""Edges of the current-speed bins of the success table (m/s)."""


def offsets(row: dict) -> tuple[float, float]:
    """The estimate minus the true source, (along, across) the belief's flow direction (m; along > 0: down-flow)."""
    flow = math.radians(row["evidence"]["cl_dir_deg"]) + math.pi
    dx = row["source_estimate"][0] - row["source_true"][0]
    dy = row["source_estimate"][1] - row["source_true"][1]
    return dx * math.cos(flow) + dy * math.sin(flow), -dx * math.sin(flow) + dy * math.cos(flow)


def direction_error_deg(row: dict, scenario) -> float:
    """The declared belief's flow direction minus the episode's mean current direction, wrapped to [-180, 180) deg."""
    return (row["evidence"]["cl_dir_deg"] + 180.0 - scenario.current_dir_deg + 180.0) % 360.0 - 180.0


def _median(values):
    return statistics.median(values) if values else None


def summarise(rows: list[dict], far_m: float = 10.0, overrides: dict | None = None) -> list[dict]:
    """Per task, the infotaxis failures and where their estimates lay (see the module docstring), over the rows
    flown with exactly ``overrides`` (their values compared as text; None: the defaults)."""
    want = {k: str(v) for k, v in (overrides or {}).items()}
    from plumesim.mission.registry import SCENARIOS

    out = []
    for task in TASKS:
        mine = [
            r
            for r in rows
            if r["task"] == task
            and r["strategy"] == "infotaxis"
            and r["status"] == "ok"
            and {k: str(v) for k, v in r["overrides"].items()} == want
        ]
        if not mine:
            continue
        failed = [r for r in mine if not r["success"]]
        declared = [r for r in failed if r["declared"]]
        along, across = zip(*(offsets(r) for r in declared)) if declared else ((), ())
        scenario = {r["seed"]: SCENARIOS[task].for_seed(r["seed"]) for r in mine}
        speed = np.array([scenario[r["seed"]].current_mps for r in mine])
        ok = np.array([bool(r["success"]) for r in mine])
        bins = np.digitize(speed, SPEED_BINS_MPS[1:-1])

        def direction(group):
            return _median([abs(direction_error_deg(r, scenario[r["seed"]])) for r in group if r["declared"]])

        out.append(
            {
                "task": task,
                "n": len(mine),
                "failures": len(failed),
                "undeclared": len(failed) - len(declared),
                "near_miss": sum(1 for r in declared if r["error_m"] <= far_m),
                "far_off": sum(1 for r in declared if r["error_m"] > far_m),
                "downflow": sum(1 for a in along if a > 0.0),
                "along_median_m": _median(list(along)),
                "across_abs_median_m": _median([abs(c) for c in across]),
                "error_median_m": _median([r["error_m"] for r in declared]),
                "radius_median_m": _median([r["evidence"]["radius_m"] for r in declared]),
                "direction_error_success_deg": direction([r for r in mine if r["success"]]),
                "direction_error_failure_deg": direction(declared),
                "by_current_mps": [
                    {"from": lo, "to": hi, "n": int((bins == i).sum()), "successes": int(ok[bins == i].sum())}
                    for i, (lo, hi) in enumerate(zip(SPEED_BINS_MPS[:-1], SPEED_BINS_MPS[1:]))
                ],
            }
        )
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("results", type=Path, help="a results.jsonl of plumesim mc holding infotaxis rows")
    parser.add_argument("--out", type=Path, required=True, help="the JSON file to write")
    parser.add_argument(
        "--set", action="append", default=[], metavar="PATH=VALUE", help="the rows flown with this override (repeatable)"
    )
    args = parser.parse_args(argv)
    overrides = {}
    for item in args.set:
        path, sep, value = item.partition("=")
        if not sep or not path or not value:
            parser.error(f"--set = {item!r}: must be PATH=VALUE, e.g. planner.score=space_aware")
        overrides[path] = value
    sys.path.insert(0, str(ROOT))
    os.environ.setdefault("MUJOCO_GL", "egl")  # the scenarios' registry imports dm_control: no window wanted
    from plumesim.atomic import write_json
    from plumesim.evaluation.results_read import read_rows

    if args.out.suffix != ".json" or not args.out.parent.is_dir():
        parser.error(f"--out = {args.out}: must be a .json file in an existing folder")
    try:
        rows = list(read_rows(args.results).values())
    except (OSError, ValueError) as err:
        parser.error(f"results = {args.results}: {err}")
    try:
        summary = summarise(rows, overrides=overrides)
    except (KeyError, TypeError) as err:
        parser.error(f"results = {args.results}: a row lacks or mistypes a field of a mission row ({err!r})")
    if not summary:
        parser.error(
            f"results = {args.results}: holds no infotaxis row of the random tasks flown with --set {overrides or 'none'}"
        )
    write_json(args.out, summary)
    print(f"wrote {args.out}: {sum(s['failures'] for s in summary)} failures of {sum(s['n'] for s in summary)} missions")
    return 0


if __name__ == "__main__":
    sys.exit(main())
