"""Print the benchmark figures as one JSON object: ``python scripts/benchmark.py [--only plume,vehicle,mission] [--quick]``.

The JSON goes to stdout; the mission suite's per-control-step breakdown is also printed as a
readable table, on stderr (so that stdout stays one JSON object).

Exit code 0 when the figures were printed, 2 on bad arguments (checked before any suite runs),
3 when MUJOCO_GL is unusable (MuJoCo would refuse it at import; no suite renders).
"""

import json
import sys

from plumesim import cli  # imports no MuJoCo

cli.exit_on_bad_backend(renders=False)  # MUJOCO_GL=egl unless set; checked before MuJoCo is imported

import tasks  # noqa: E402
from plumesim.benchmarks import SUITES, run_suites  # noqa: E402
from plumesim.benchmarks.mission import format_table  # noqa: E402


def main(argv=None) -> int:
    parser = cli.ArgumentParser(description=__doc__)
    parser.add_argument("--only", default="", help=f"comma-separated suites, from {', '.join(SUITES)} (default: all)")
    parser.add_argument("--quick", action="store_true", help="fewer repeats and sizes, for a smoke run")
    args = parser.parse_args(argv)
    names = [n.strip() for n in args.only.split(",") if n.strip()]
    unknown = [n for n in names if n not in SUITES]
    if unknown or (args.only.strip() and not names):
        parser.fail(cli.UsageError("--only", args.only, f"each must be one of {', '.join(SUITES)}"))
    figures = run_suites(list(dict.fromkeys(names)), quick=args.quick, make_env=tasks.load)
    if "mission" in figures:
        print(format_table(figures["mission"]), file=sys.stderr)
    print(json.dumps(figures, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
