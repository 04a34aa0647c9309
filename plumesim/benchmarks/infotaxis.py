"""Benchmark of ``infotaxis``: the planner's cost per decision and per control step, and its missions' wall
time against ``dual_robust``'s on the same seeds, on one core.

Needs the ``tasks`` environment factory (``scripts/benchmark.py`` passes ``tasks.load``); ``score`` is
``InfotaxisConfig.score`` (the ``infotaxis_space_aware`` suite: ``"space_aware"``). Each task is flown with
both strategies on the same seeds, one mission at a time, numba's threads pinned to one. The planner's
parts are timed by wrapping methods of its instances (its step, the belief's updates and resamplings, the
leg choices). Reported per task:

- ``per_step_us``: the planner's step, in microseconds per control step (median over the seeds);
- ``per_decision_ms``, ``per_update_ms``, ``per_resample_ms``: one leg choice, one window's update
  (a resampling it starts included), one resampling (medians over every call of every seed);
- ``decisions``, ``updates``, ``resamples``: their counts per mission (medians);
- ``wall_ratio``: a mission's wall time (spin-up included) over ``dual_robust``'s on the same seed,
  per seed and their median; ``cpu_ratio``, the same for the process's CPU time (what the wall time
  is on an idle core; on a shared machine the wall time also counts the other processes' turns);
  ``sim_ratio``, the same for the simulated time;
- ``per_step_cpu_us``, ``per_decision_cpu_ms``: the same in the thread's CPU time.
"""

from __future__ import annotations

import statistics
import time

import numba

__all__ = ["run", "policy_for", "TASKS", "format_table"]

TASKS = ("random_straight", "random_meander", "random_dynamic", "random_dynamic_strong")
SEEDS = (1000, 1001, 1002)
"""Tuning seeds (the random tasks keep 0-199 for the evaluation)."""


class _Calls:
    """Each call's wall time of one wrapped method of one instance."""

    def __init__(self, obj, name: str):
        self.seconds: list[float] = []
        self.cpu_seconds: list[float] = []
        inner = getattr(obj, name)
        clock, cpu = time.perf_counter, time.thread_time

        def timed(*args, **kwargs):
            t0, c0 = clock(), cpu()
            out = inner(*args, **kwargs)
            self.seconds.append(clock() - t0)
            self.cpu_seconds.append(cpu() - c0)
            return out

        setattr(obj, name, timed)


def policy_for(env, strategy: str, score: str = "infotaxis"):
    """The policy that flies ``strategy`` in ``env``: ``infotaxis`` with its legs scored by ``score``."""
    from plumesim.mission.policy import PlannerPolicy
    from plumesim.planner import InfotaxisConfig

    config = InfotaxisConfig(score=score) if strategy == "infotaxis" else None
    return PlannerPolicy(strategy, config, control_timestep_s=env.control_timestep(), scenario=env.task.scenario)


def _fly(make_env, task: str, seed: int, strategy: str, score: str) -> dict:
    from plumesim.mission.missions import run_mission

    env = make_env(task, seed=seed)
    policy = policy_for(env, strategy, score)
    calls = {}
    if strategy == "infotaxis":
        planner = policy.planner
        reset = planner.reset

        def reset_then_wrap():  # the policy resets the planner at the episode's start: wrap the new parts
            reset()
            belief = planner.search.belief
            calls.update(
                step=_Calls(planner, "step"),
                decide=_Calls(planner.search, "_decide"),
                update=_Calls(belief, "update"),
                resample=_Calls(belief, "resample"),
            )

        planner.reset = reset_then_wrap
    c0 = time.process_time()
    summary, recorder = run_mission(env, policy, task=task, strategy=strategy, seed=seed)
    out = {
        "wall_s": summary["wall_time_s"],
        "cpu_s": time.process_time() - c0,
        "sim_s": summary["sim_time_s"],
        "steps": len(recorder),
        "success": summary["success"],
    }
    if calls:
        for name, c in calls.items():
            out[name] = c.seconds
            out[name + "_cpu"] = c.cpu_seconds
    return out


def run(quick: bool = False, make_env=None, score: str = "infotaxis") -> dict:
    if make_env is None:
        raise ValueError("the infotaxis benchmark needs make_env (tasks.load): run it through scripts/benchmark.py")
    tasks = TASKS[:1] if quick else TASKS
    seeds = SEEDS[:1] if quick else SEEDS
    threads = numba.get_num_threads()
    numba.set_num_threads(1)
    out: dict = {"seeds": list(seeds), "baseline": "dual_robust", "score": score}
    try:
        _fly(make_env, tasks[0], seeds[0], "infotaxis", score)  # the kernels' load from numba's cache, once, untimed
        for task in tasks:
            rows = []
            for seed in seeds:
                base = _fly(make_env, task, seed, "dual_robust", score)
                info = _fly(make_env, task, seed, "infotaxis", score)
                rows.append((base, info))
            every = {name: [s for _, i in rows for s in i[name]] for name in ("decide", "update", "resample")}
            out[task] = {
                "per_step_us": statistics.median(1e6 * sum(i["step"]) / i["steps"] for _, i in rows),
                "per_step_cpu_us": statistics.median(1e6 * sum(i["step_cpu"]) / i["steps"] for _, i in rows),
                "per_decision_ms": 1e3 * statistics.median(every["decide"]),
                "per_decision_cpu_ms": 1e3 * statistics.median(s for _, i in rows for s in i["decide_cpu"]),
                "per_update_ms": 1e3 * statistics.median(every["update"]),
                "per_resample_ms": 1e3 * statistics.median(every["resample"]) if every["resample"] else None,
                "decisions": statistics.median(len(i["decide"]) for _, i in rows),
                "updates": statistics.median(len(i["update"]) for _, i in rows),
                "resamples": statistics.median(len(i["resample"]) for _, i in rows),
                "planner_share": statistics.median(sum(i["step"]) / i["wall_s"] for _, i in rows),
                "wall_s": [i["wall_s"] for _, i in rows],
                "baseline_wall_s": [b["wall_s"] for b, _ in rows],
                "wall_ratio": [i["wall_s"] / b["wall_s"] for b, i in rows],
                "wall_ratio_median": statistics.median(i["wall_s"] / b["wall_s"] for b, i in rows),
                "cpu_ratio": [i["cpu_s"] / b["cpu_s"] for b, i in rows],
                "cpu_ratio_median": statistics.median(i["cpu_s"] / b["cpu_s"] for b, i in rows),
                "sim_ratio": [i["sim_s"] / b["sim_s"] for b, i in rows],
                "success": [i["success"] for _, i in rows],
                "baseline_success": [b["success"] for b, _ in rows],
            }
    finally:
        numba.set_num_threads(threads)
    return out


def format_table(figures: dict) -> str:
    """The suite's figures (:func:`run`'s result) as a readable Markdown table."""
    tasks = [t for t in TASKS if t in figures]
    rows = (
        ("planner per control step (us)", "per_step_us", "{:.0f}"),
        ("planner per control step, CPU (us)", "per_step_cpu_us", "{:.0f}"),
        ("per decision (ms)", "per_decision_ms", "{:.1f}"),
        ("per decision, CPU (ms)", "per_decision_cpu_ms", "{:.1f}"),
        ("per window update (ms)", "per_update_ms", "{:.2f}"),
        ("per resampling (ms)", "per_resample_ms", "{:.1f}"),
        ("decisions per mission", "decisions", "{:.0f}"),
        ("planner's share of the mission", "planner_share", "{:.0%}"),
        ("wall time / dual_robust's (median)", "wall_ratio_median", "{:.2f}x"),
        ("CPU time / dual_robust's (median)", "cpu_ratio_median", "{:.2f}x"),
    )
    lines = ["| infotaxis | " + " | ".join(tasks) + " |", "| --- |" + " ---: |" * len(tasks)]
    for label, key, fmt in rows:
        cells = ["-" if figures[t][key] is None else fmt.format(figures[t][key]) for t in tasks]
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return "\n".join(lines)
