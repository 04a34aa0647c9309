"""Benchmark of whole missions: wall time (spin-up included) against simulated time and bare physics, on one core.

Needs the ``tasks`` environment factory (plumesim does not import ``tasks``):
``scripts/benchmark.py`` passes ``tasks.load`` as ``make_env``. Each task is flown with the
dual-sensor strategy on a few seeds, one mission at a time, numba on one thread. Reported per
task (medians over the seeds):

- the wall time of the whole mission (``env.reset()``, i.e. the plume's spin-up, included), the
  spin-up alone (:func:`spin_up_times`), the first reset of the task in the process (numba's
  cache load included) and the real-time factor (simulated / wall time);
- ``bare_ratio``: the mission's wall time over that of the bare vehicle MJCF (``mj_step``
  alone) stepped as many physics steps in the same process (the target: at most 6);
- ``per_step_us``: where a control step's time goes, from a second, instrumented flight of the
  same mission (:func:`breakdown`);
- ``plume_free_realtime_cap``: the real-time factor the control steps would reach if the plume's
  move cost nothing (:func:`plume_free_realtime_cap`), against the real-time target of 400x.

The breakdown wraps methods of that one environment's instances with ``time.perf_counter``
accumulators; nothing is changed in the classes, so no other environment pays for it.
"""

from __future__ import annotations

import statistics
import time

import numba

from plumesim.benchmarks import median_time

__all__ = ["run", "breakdown", "spin_up_times", "CATEGORIES", "format_table", "plume_free_realtime_cap"]

TASKS = ("straight", "meander", "dynamic")

CATEGORIES = {
    "plume": "the fields' step (plume particles moved, current advanced): FieldSet.step",
    "sensing": "the current at the vehicle, the chemical sensors (concentration queries) and the flow sensor",
    "physics": "mj_step x substeps and mj_forward (Physics.step less the other parts inside it), with the Prestero "
    "kernel before each mj_step where both run in one numba call (hydrodynamics.substeps)",
    "hydrodynamics": "the hydrodynamics called from Python once per substep (hydrodynamics.apply: MuJoCo's fluid "
    "model, or the Prestero kernel where MuJoCo's library was not found); 0 where the kernel is inside physics",
    "planner": "the planner's step",
    "policy": "the rest of the policy: observation to navigation, guidance, autopilots, the action",
    "host": "everything else: dm_control's step, the task's action check, observation, reward and termination, the recorder",
    "hook": "this breakdown's own timing wrappers (calibrated per call, taken out of the parts above)",
}
"""The breakdown's parts, in the order shown."""


def plume_free_realtime_cap(per_step_us: dict, control_timestep_s: float) -> float:
    """Simulated over wall time of control steps whose plume move is free: ``control_timestep_s`` over
    a step's parts less ``plume`` and ``hook`` (the spin-up, which only makes it lower, left out)."""
    rest_us = sum(v for k, v in per_step_us.items() if k not in ("plume", "hook"))
    return control_timestep_s * 1e6 / rest_us


class _Timer:
    """Wall time and calls of one method of one instance, accumulated while wrapped (:meth:`wrap`)."""

    def __init__(self):
        self.seconds = 0.0
        self.calls = 0

    def wrap(self, obj, name: str) -> None:
        inner = getattr(obj, name)
        clock = time.perf_counter

        def timed(*args, **kwargs):
            t0 = clock()
            out = inner(*args, **kwargs)
            self.seconds += clock() - t0
            self.calls += 1
            return out

        setattr(obj, name, timed)


class _TimedPolicy:
    """A policy whose calls are timed; everything else is the policy's."""

    def __init__(self, policy, timer: _Timer):
        self._policy = policy
        self._call = policy.__call__
        timer.wrap(self, "_call")

    def __call__(self, time_step):
        return self._call(time_step)

    def __getattr__(self, name):
        return getattr(self._policy, name)


def _hook_overhead_s(calls: int = 20000) -> float:
    """Seconds one :class:`_Timer` wrapper adds to a call, outside the interval it measures."""

    class Probe:
        def f(self, x):
            return x

    plain, wrapped = Probe(), Probe()
    _Timer().wrap(wrapped, "f")

    def loop(fn):
        def run():
            for i in range(calls):
                fn(i)

        return run

    return max(0.0, (median_time(loop(wrapped.f), 5) - median_time(loop(plain.f), 5)) / calls)


def breakdown(env, policy, *, task: str, seed: int, hook_s: float | None = None) -> dict:
    """Fly one mission of ``policy`` in ``env`` (fresh, not reset) with the timing wrappers on:
    its wall time per part, in microseconds per control step (the reset apart, in s).

    Returns ``{"control_steps", "sim_time_s", "reset_s", "mission_s", "per_step_us": {part: us},
    "share": {part: fraction}, "hook_us_per_call", "summary"}``: the parts are :data:`CATEGORIES`,
    the shares are of the mission less its reset, ``summary`` is the mission's (run_mission).
    """
    from plumesim.mission.missions import run_mission

    hook_s = _hook_overhead_s() if hook_s is None else hook_s
    names = ("reset", "step", "fields", "current", "sense", "hydro", "policy", "planner")
    t = {n: _Timer() for n in names}
    physics = env.physics
    timed_policy = _TimedPolicy(policy, t["policy"])
    t["planner"].wrap(policy.planner, "step")
    t["reset"].wrap(env, "reset")
    inner_reset = env.reset

    def reset_then_wrap():
        out = inner_reset()  # the spin-up; what it senses is not a control step's
        for n in ("step", "fields", "current", "sense", "hydro"):
            t[n].seconds, t[n].calls = 0.0, 0
        t["step"].wrap(physics, "step")
        t["fields"].wrap(physics.fields, "step")
        t["current"].wrap(physics, "_update_current")
        t["sense"].wrap(physics, "_sense")
        t["hydro"].wrap(physics._hydro, "apply")
        return out

    env.reset = reset_then_wrap
    t0 = time.perf_counter()
    summary, _ = run_mission(env, timed_policy, task=task, strategy=policy.strategy, seed=seed)
    total = time.perf_counter() - t0
    steps = t["step"].calls
    if steps == 0:
        raise RuntimeError(f"{task} seed {seed}: the mission made no control step")
    sec = {n: t[n].seconds for n in names}
    calls = {n: t[n].calls for n in names}
    # A wrapper's cost outside its interval falls on the part that encloses the call.
    inside_step = ("fields", "current", "sense", "hydro")
    parts = {
        "plume": sec["fields"],
        "sensing": sec["current"] + sec["sense"],
        "physics": sec["step"] - sum(sec[n] for n in inside_step) - hook_s * sum(calls[n] for n in inside_step),
        "hydrodynamics": sec["hydro"],
        "planner": sec["planner"],
        "policy": sec["policy"] - sec["planner"] - hook_s * calls["planner"],
        "host": total - sec["reset"] - sec["step"] - sec["policy"] - hook_s * (calls["step"] + calls["policy"] + 1),
        "hook": hook_s * sum(calls.values()),
    }
    loop = total - sec["reset"]
    return {
        "control_steps": steps,
        "sim_time_s": summary["sim_time_s"],
        "reset_s": sec["reset"],
        "mission_s": total,
        "per_step_us": {k: v / steps * 1e6 for k, v in parts.items()},
        "share": {k: v / loop for k, v in parts.items()},
        "hook_us_per_call": hook_s * 1e6,
        "summary": summary,
    }


def spin_up_times(make_env, task: str, seeds) -> tuple[float, list[float]]:
    """(the first reset of ``task`` in this process, [the spin-up of each seed]) in seconds, each the
    first reset of a separate environment.

    The first reset loads the task's kernels from numba's cache (and, the first time numba
    dispatches in the process, numba's own type registries: 0.3-0.8 s here), a cost a process pays
    once, not the spin-up's; it is timed apart, on the first seed, before the seeds' spin-ups.
    """

    def reset_s(seed):
        t0 = time.perf_counter()
        make_env(task, seed=seed).reset()  # a separate environment: a second reset is another episode
        return time.perf_counter() - t0

    first = reset_s(seeds[0])
    return first, [reset_s(seed) for seed in seeds]


def run(quick: bool = False, make_env=None) -> dict:
    if make_env is None:
        raise ValueError("the mission benchmark needs make_env (tasks.load): run it through scripts/benchmark.py")
    from plumesim.benchmarks.vehicle import bare_steps, cruising_sim
    from plumesim.mission.missions import run_mission
    from plumesim.mission.policy import PlannerPolicy

    seeds = (0,) if quick else (0, 1, 2)
    threads = numba.get_num_threads()
    numba.set_num_threads(1)
    out = {"seeds": list(seeds), "strategy": "dual", "categories": dict(CATEGORIES)}
    try:
        hook_s = _hook_overhead_s()
        for task in TASKS:
            walls, ratios, sims, bare_ratios, per_step, shares = [], [], [], [], [], []
            first_reset, resets = spin_up_times(make_env, task, seeds)
            for seed in seeds:
                env = make_env(task, seed=seed)
                policy = PlannerPolicy("dual", control_timestep_s=env.control_timestep(), scenario=env.task.scenario)
                summary, recorder = run_mission(env, policy, task=task, strategy="dual", seed=seed)
                wall = summary["wall_time_s"]
                physics_steps = len(recorder) * int(round(env.control_timestep() / env.physics.timestep()))
                bare_s = median_time(bare_steps(cruising_sim(), physics_steps), repeats=3)
                walls.append(wall)
                sims.append(summary["sim_time_s"])
                ratios.append(summary["sim_time_s"] / wall)
                bare_ratios.append(wall / bare_s)
                env = make_env(task, seed=seed)
                policy = PlannerPolicy("dual", control_timestep_s=env.control_timestep(), scenario=env.task.scenario)
                b = breakdown(env, policy, task=task, seed=seed, hook_s=hook_s)
                per_step.append(b["per_step_us"])
                shares.append(b["share"])
            per_step_median = {k: statistics.median(p[k] for p in per_step) for k in CATEGORIES}
            out[task] = {
                "sim_time_s": sims,
                "wall_time_s_median": statistics.median(walls),
                "spin_up_s_median": statistics.median(resets),
                "first_reset_s": first_reset,
                "realtime_ratio_median": statistics.median(ratios),
                "realtime_ratio_min": min(ratios),
                "bare_ratio_median": statistics.median(bare_ratios),
                "bare_ratio_max": max(bare_ratios),
                "per_step_us_median": per_step_median,
                "share_median": {k: statistics.median(s[k] for s in shares) for k in CATEGORIES},
                "plume_free_realtime_cap": plume_free_realtime_cap(per_step_median, env.control_timestep()),
            }
    finally:
        numba.set_num_threads(threads)
    return out


def format_table(figures: dict) -> str:
    """The mission suite's figures (:func:`run`'s result) as a readable Markdown table."""
    tasks = [t for t in TASKS if t in figures]
    lines = [
        "| per control step (us) | " + " | ".join(tasks) + " |",
        "| --- |" + " ---: |" * len(tasks),
    ]
    for part in CATEGORIES:
        cells = [f"{figures[t]['per_step_us_median'][part]:.1f} ({100 * figures[t]['share_median'][part]:.0f} %)" for t in tasks]
        lines.append(f"| {part} | " + " | ".join(cells) + " |")
    total = [sum(figures[t]["per_step_us_median"].values()) for t in tasks]
    lines.append("| sum of the medians | " + " | ".join(f"{v:.1f}" for v in total) + " |")
    rows = (
        ("whole mission, wall (s)", "wall_time_s_median", "{:.2f}"),
        ("spin-up alone (s)", "spin_up_s_median", "{:.2f}"),
        ("first reset in the process, kernels' load included (s)", "first_reset_s", "{:.2f}"),
        ("mission / bare MJCF steps", "bare_ratio_median", "{:.1f}x"),
        ("faster than real time", "realtime_ratio_median", "{:.0f}x"),
        ("faster than real time if the plume's move were free", "plume_free_realtime_cap", "{:.0f}x"),
    )
    for label, key, fmt in rows:
        lines.append(f"| {label} | " + " | ".join(fmt.format(figures[t][key]) for t in tasks) + " |")
    return "\n".join(lines)
