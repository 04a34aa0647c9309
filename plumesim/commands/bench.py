"""Print the benchmark figures as one JSON object: ``plumesim bench [--only plume,vehicle,mission] [--quick]``.

(In a checkout also ``python scripts/benchmark.py``, the same options.) The JSON goes to stdout;
the mission suite's per-control-step breakdown is also printed as a readable table, on stderr
(so that stdout stays one JSON object). Exit code 0 when the
figures were printed, 2 on bad arguments (checked before any suite runs), 3 when MUJOCO_GL is
unusable (MuJoCo would refuse it at import; no suite renders).
"""

import json
import sys

from plumesim import cli  # imports no MuJoCo; the rest is imported once MUJOCO_GL is checked


def build_parser(prog: str | None = None) -> cli.ArgumentParser:
    from plumesim.benchmarks import SUITES

    parser = cli.ArgumentParser(prog=prog, description=__doc__)
    parser.add_argument("--only", default=None, help=f"comma-separated suites, from {', '.join(SUITES)} (default: all)")
    parser.add_argument("--quick", action="store_true", help="fewer repeats and sizes, for a smoke run")
    return parser


def main(argv=None, prog: str | None = None) -> int:
    cli.exit_on_bad_backend(renders=False)  # MUJOCO_GL=egl unless set; checked before MuJoCo is imported
    parser = build_parser(prog)
    args = parser.parse_args(argv)

    import tasks
    from plumesim.benchmarks import SUITES, run_suites
    from plumesim.benchmarks.mission import format_table

    names = [n.strip() for n in (args.only or "").split(",") if n.strip()]
    unknown = [n for n in names if n not in SUITES]
    if unknown or (args.only is not None and not names):  # --only '' names no suite: not "all of them"
        parser.fail(cli.UsageError("--only", args.only, f"each must be one of {', '.join(SUITES)}"))
    figures = run_suites(list(dict.fromkeys(names)), quick=args.quick, make_env=tasks.load)
    if "mission" in figures:
        print(format_table(figures["mission"]), file=sys.stderr)
    print(json.dumps(figures, indent=2))
    return 0
