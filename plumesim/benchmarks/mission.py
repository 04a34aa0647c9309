"""Benchmark of whole missions: wall time (spin-up included) against simulated time, on one core.

Needs the ``tasks`` environment factory (plumesim does not import ``tasks``):
``scripts/benchmark.py`` passes ``tasks.load`` as ``make_env``. Each task is flown with the
dual-sensor strategy on a few seeds, one mission at a time in this process (numba's threads are
pinned to one, so the figure is a one-core figure); reported per task: the median wall time,
the median build and spin-up (a first reset) and the median ratio of simulated to wall time.
"""

from __future__ import annotations

import statistics
import time

import numba

__all__ = ["run"]

TASKS = ("straight", "meander", "dynamic")


def run(quick: bool = False, make_env=None) -> dict:
    if make_env is None:
        raise ValueError("the mission benchmark needs make_env (tasks.load): run it through scripts/benchmark.py")
    from plumesim.mission.missions import run_mission
    from plumesim.mission.policy import PlannerPolicy

    seeds = (0,) if quick else (0, 1, 2)
    threads = numba.get_num_threads()
    numba.set_num_threads(1)
    out = {"seeds": list(seeds), "strategy": "dual"}
    try:
        for task in TASKS:
            walls, resets, ratios, sims = [], [], [], []
            for seed in seeds:
                t0 = time.perf_counter()
                make_env(task, seed=seed).reset()  # a separate environment: a second reset is another episode
                resets.append(time.perf_counter() - t0)
                env = make_env(task, seed=seed)
                summary, _ = run_mission(env, PlannerPolicy("dual"), task=task, strategy="dual", seed=seed)
                walls.append(summary["wall_time_s"])
                sims.append(summary["sim_time_s"])
                ratios.append(summary["sim_time_s"] / summary["wall_time_s"])
            out[task] = {
                "sim_time_s": sims,
                "wall_time_s_median": statistics.median(walls),
                "spin_up_s_median": statistics.median(resets),
                "realtime_ratio_median": statistics.median(ratios),
                "realtime_ratio_min": min(ratios),
            }
    finally:
        numba.set_num_threads(threads)
    return out
