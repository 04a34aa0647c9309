"""Run the benchmark several times and keep its figures, with the machine and the command, as JSON.

    python scripts/docs/record_benchmark.py --runs 3 --quick --out docs/data/benchmark.json

Each run is a fresh ``plumesim bench`` process (``python -m plumesim bench``), so every run pays
the same start-up. The file holds the command line, the machine (CPU model, cores, load average
before the first run, operating system, the versions of Python, MuJoCo, numba and numpy) and
every run's JSON; ``scripts/docs/pages.py`` turns it into the documentation's performance page
(medians over the runs). Exit code 0 when written, 2 on bad arguments or an output that cannot
be written (checked before any run), 1 when a run failed (nothing is written then), 4 when the
file could not be written.
"""

from __future__ import annotations

import importlib.metadata
import json
import os
import platform
import shlex
import subprocess
import sys
from pathlib import Path

from plumesim import cli
from plumesim.atomic import write_json

SUITES = ("plume", "vehicle", "mission", "infotaxis", "infotaxis_space_aware")
DEFAULT_SUITES = ("plume", "vehicle", "mission")
"""The performance page's suites; ``infotaxis`` and ``infotaxis_space_aware`` are recorded on their own for the
infotaxis page."""
PACKAGES = ("mujoco", "dm-control", "numba", "llvmlite", "numpy")


def build_parser() -> cli.ArgumentParser:
    parser = cli.ArgumentParser(prog="record_benchmark.py", description=__doc__)
    parser.add_argument("--runs", type=int, default=3, help="how many benchmark processes, one after another (1-20)")
    parser.add_argument(
        "--only",
        default=",".join(DEFAULT_SUITES),
        help=f"comma-separated suites, from {', '.join(SUITES)} (default: the first three)",
    )
    parser.add_argument("--quick", action="store_true", help="the benchmark's --quick: fewer repeats and sizes")
    parser.add_argument("--out", type=cli.output_path, required=True, help="the JSON file to write")
    return parser


def cpu_model() -> str:
    """The CPU's model name from /proc/cpuinfo (Linux), else what ``platform`` says."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def machine() -> dict:
    """What the figures depend on: the CPU, the cores, the load, the system and the package versions."""
    versions = {}
    for name in PACKAGES:
        try:
            versions[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            versions[name] = None
    load = os.getloadavg() if hasattr(os, "getloadavg") else None
    return {
        "cpu": cpu_model(),
        "cores": os.cpu_count(),
        "load_average_1min": None if load is None else round(load[0], 2),
        "system": platform.platform(),
        "python": platform.python_version(),
        "packages": versions,
    }


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not 1 <= args.runs <= 20:
        parser.fail(cli.UsageError("--runs", str(args.runs), "must be in [1, 20]"))
    names = [n.strip() for n in args.only.split(",") if n.strip()]
    if not names or any(n not in SUITES for n in names):
        parser.fail(cli.UsageError("--only", args.only, f"each must be one of {', '.join(SUITES)}"))
    try:
        out = cli.check_output_file("--out", args.out, suffix=".json")
    except cli.UsageError as err:
        parser.fail(err)

    bench = [sys.executable, "-m", "plumesim", "bench", "--only", ",".join(names)] + (["--quick"] if args.quick else [])
    record = {
        "command": "python scripts/docs/record_benchmark.py " + shlex.join(sys.argv[1:] if argv is None else list(argv)),
        "benchmark_command": "plumesim bench --only " + ",".join(names) + (" --quick" if args.quick else ""),
        "machine": machine(),
        "runs": [],
    }
    for i in range(args.runs):
        print(f"run {i + 1} of {args.runs}: {shlex.join(bench)}", file=sys.stderr)
        done = subprocess.run(bench, stdout=subprocess.PIPE, text=True)
        if done.returncode != 0:
            return cli.fail(1, f"run {i + 1} exited {done.returncode}; nothing written")
        record["runs"].append(json.loads(done.stdout))
    try:
        write_json(out, record)
    except OSError as err:
        return cli.fail(cli.EXIT_WRITE, cli.describe_write_error(err))
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
