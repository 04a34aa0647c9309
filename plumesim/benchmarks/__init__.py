"""Benchmark suites behind ``scripts/benchmark.py`` (``make bench``).

Each suite is a module here with a ``run(quick: bool = False) -> dict`` that times its part
and returns JSON-serialisable figures; ``run_suites`` gathers them under the suite names.
Timings are medians of several repeats (this machine is shared and noisy); ratios are
measured within one run.
"""

from __future__ import annotations

import importlib
import statistics
import time
from typing import Callable

SUITES = {
    "plume": "plumesim.benchmarks.plume",
    "vehicle": "plumesim.benchmarks.vehicle",
    "mission": "plumesim.benchmarks.mission",
    "infotaxis": "plumesim.benchmarks.infotaxis",
    "infotaxis_space_aware": "plumesim.benchmarks.infotaxis_space_aware",
}
NEEDS_ENV = ("mission", "infotaxis", "infotaxis_space_aware")
"""Suites that fly the dm_control tasks: their ``run`` takes ``make_env`` (``tasks.load``)."""


def median_time(fn: Callable[[], object], repeats: int = 5, warmup: int = 1) -> float:
    """Median wall time of ``fn()`` in seconds over ``repeats`` calls, after ``warmup`` calls."""
    for _ in range(warmup):
        fn()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def run_suites(names=None, quick: bool = False, make_env=None) -> dict:
    """Run the named suites (all by default); unknown names raise ``KeyError`` listing the known ones.

    ``make_env`` (``tasks.load``) goes to the suites of :data:`NEEDS_ENV`; without it they are skipped.
    """
    names = list(SUITES) if not names else list(names)
    unknown = [n for n in names if n not in SUITES]
    if unknown:
        raise KeyError(f"unknown benchmark suite(s) {unknown}: known are {sorted(SUITES)}")
    out = {}
    for name in names:
        module = importlib.import_module(SUITES[name])
        if name in NEEDS_ENV:
            if make_env is not None:
                out[name] = module.run(quick=quick, make_env=make_env)
        else:
            out[name] = module.run(quick=quick)
    return out
