"""Print the benchmark figures as one JSON object: ``python scripts/benchmark.py [--only plume,vehicle,mission] [--quick]``."""

import argparse
import json
import sys

from plumesim.render_backend import select_backend  # imports no MuJoCo

select_backend()  # MUJOCO_GL=egl unless set; before MuJoCo is imported

import tasks  # noqa: E402
from plumesim.benchmarks import SUITES, run_suites  # noqa: E402


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--only", default="", help=f"comma-separated suites, from {sorted(SUITES)}")
    parser.add_argument("--quick", action="store_true", help="fewer repeats and sizes, for a smoke run")
    args = parser.parse_args(argv)
    names = [n for n in args.only.split(",") if n]
    try:
        figures = run_suites(names, quick=args.quick, make_env=tasks.load)
    except KeyError as exc:
        print(f"error: {exc.args[0]}", file=sys.stderr)
        return 2
    print(json.dumps(figures, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
