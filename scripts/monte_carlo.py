"""Monte Carlo evaluation: many missions over tasks x strategies x seeds x parameter values.

    python scripts/monte_carlo.py --tasks straight,meander,dynamic --strategies dual,flow --seeds 0-99 \\
        --out results/ [--backend local|ray|serial] [--address ADDR] [--workers N] \\
        [--set planner.theta_tr_deg=15,25,35] [--vehicle mujoco|kinematic]

Rows go to OUT/results.jsonl as missions finish (a rerun with the same OUT skips what is there,
so an interrupted batch resumes); then OUT/summary.md, summary.json and the plots are written and
the table is printed. Exit code 0 when every mission ran, 1 when some failed (their errors are in
the rows), 2 on bad arguments.
"""

import argparse
import functools
import sys
import time
from pathlib import Path

from plumesim.render_backend import select_backend  # imports no MuJoCo

select_backend()  # MUJOCO_GL=egl unless set; before MuJoCo is imported (workers inherit it)

import tasks  # noqa: E402
from plumesim.evaluation import BACKENDS, expand_batch, parse_seeds, parse_sweep, run_batch, summarize, summary_markdown, write_report  # noqa: E402
from plumesim.planner import STRATEGIES  # noqa: E402
from plumesim.runners import kinematic_runner, mujoco_runner  # noqa: E402


def _names(text, allowed, what):
    names = [n for n in text.split(",") if n]
    bad = [n for n in names if n not in allowed]
    if bad or not names:
        raise ValueError(f"--{what} {text!r}: each must be one of {', '.join(allowed)}")
    return names


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--tasks", default="straight,meander,dynamic", help="comma-separated, from " + ", ".join(tasks.ALL_TASKS))
    parser.add_argument("--strategies", default="dual,flow", help="comma-separated, from " + ", ".join(STRATEGIES))
    parser.add_argument("--seeds", default="0-9", help="e.g. 0-99 or 0,3,5-7")
    parser.add_argument("--set", action="append", default=[], metavar="PATH=V1,V2",
                        help="sweep a parameter, e.g. planner.theta_tr_deg=15,25,35 or sensor.separation_m=0.05,0.2,1 (repeatable)")  # fmt: skip
    parser.add_argument("--vehicle", choices=("mujoco", "kinematic"), default="mujoco",
                        help="mujoco: the REMUS 100 in the dm_control tasks; kinematic: the fast point vehicle")  # fmt: skip
    parser.add_argument("--out", type=Path, default=Path("results"), help="output folder (default results/)")
    parser.add_argument("--backend", choices=BACKENDS, default="local")
    parser.add_argument("--address", default=None, help="Ray cluster address (backend ray); default: a local Ray")
    parser.add_argument("--workers", type=int, default=None, help="parallel missions (default: all cores)")
    parser.add_argument("--no-plots", action="store_true", help="only the table and the results file")
    args = parser.parse_args(argv)
    try:
        sweeps = dict(parse_sweep(s) for s in args.set)
        specs = expand_batch(
            _names(args.tasks, tasks.ALL_TASKS, "tasks"),
            _names(args.strategies, STRATEGIES, "strategies"),
            parse_seeds(args.seeds),
            sweeps,
            vehicle=args.vehicle,
        )
    except ValueError as err:
        parser.error(str(err))
    if args.workers is not None and args.workers < 1:
        parser.error(f"--workers {args.workers}: must be >= 1")

    runner = kinematic_runner if args.vehicle == "kinematic" else functools.partial(mujoco_runner, make_env=tasks.load)
    t0 = time.perf_counter()
    rows = run_batch(specs, args.out / "results.jsonl", runner, backend=args.backend, workers=args.workers,
                     address=args.address, progress=sys.stderr.isatty())  # fmt: skip
    wall = time.perf_counter() - t0
    print(summary_markdown(summarize(rows)))
    if not args.no_plots:
        for path in write_report(rows, args.out, sweeps=list(sweeps)):
            print(f"wrote {path}")
    failed = [r for r in rows if r.get("status") != "ok"]
    for row in failed:
        print(f"failed: {row['key']}: {row['error']}", file=sys.stderr)
    print(f"{len(rows)} missions ({len(failed)} failed) in {args.out / 'results.jsonl'}; this run took {wall:.0f} s of wall time")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
