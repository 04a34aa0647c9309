"""The mission benchmark's per-control-step breakdown: its parts add up, and timing a mission does not change it."""

import dataclasses
import time

import pytest

import tasks
from plumesim.benchmarks.mission import CATEGORIES, breakdown, format_table, plume_free_realtime_cap, spin_up_times
from plumesim.mission.missions import run_mission
from plumesim.mission.policy import PlannerPolicy
from plumesim.mission.registry import get_scenario
from plumesim.vehicle import hydrodynamics


def _mission(task="dynamic", seed=3):
    # A short spin-up and time limit: 150 control steps of a live plume in a time-varying current.
    scenario = dataclasses.replace(get_scenario(task), spin_up_s=30.0, allow_short_spin_up=True, time_limit_s=15.0)
    env = tasks.load(task, seed=seed, scenario=scenario)
    policy = PlannerPolicy("dual", control_timestep_s=env.control_timestep(), scenario=env.task.scenario)
    return env, policy


@pytest.mark.parametrize("native", [True, False])
def test_breakdown_parts_add_up_and_leave_the_mission_unchanged(native, monkeypatch):
    if not native:  # the substeps' Python loop: the hydrodynamics then timed apart
        monkeypatch.setattr(hydrodynamics, "MJ_STEP", None)
    env, policy = _mission()
    plain, plain_rec = run_mission(env, policy, task="dynamic", strategy="dual", seed=3)
    env, policy = _mission()
    b = breakdown(env, policy, task="dynamic", seed=3)
    assert b["control_steps"] == len(plain_rec) == 150 and b["sim_time_s"] == plain["sim_time_s"] == 15.0
    parts = b["per_step_us"]
    assert tuple(parts) == tuple(CATEGORIES)
    loop_us = (b["mission_s"] - b["reset_s"]) / b["control_steps"] * 1e6
    assert sum(parts.values()) == pytest.approx(loop_us, rel=1e-9)
    assert sum(b["share"].values()) == pytest.approx(1.0, rel=1e-9)
    # Every part was seen at work (the plume moves, the sensors read it, 10 substeps a step); the
    # Prestero kernel runs inside physics' numba call where MuJoCo's library was found.
    assert (hydrodynamics.MJ_STEP is not None) == native
    for name in ("plume", "sensing", "physics", "planner", "policy", "host") + (() if native else ("hydrodynamics",)):
        assert parts[name] > 0.5, (name, parts)
    if native:
        assert parts["hydrodynamics"] == 0.0
    assert b["reset_s"] > 0 and 0 < b["hook_us_per_call"] < 50
    # The wrappers are on that environment's instances only, and the mission flew the same
    # (distance_m sums the whole trajectory; the evidence holds the planner's points).
    assert "step" in vars(env.physics) and "step" not in vars(_mission()[0].physics)
    assert {k: v for k, v in b["summary"].items() if k != "wall_time_s"} == {k: v for k, v in plain.items() if k != "wall_time_s"}


def test_format_table_shows_every_part_and_the_targets():
    per_step = {k: float(i + 1) for i, k in enumerate(CATEGORIES)}
    share = {k: v / sum(per_step.values()) for k, v in per_step.items()}
    figures = {
        "straight": {
            "per_step_us_median": per_step,
            "share_median": share,
            "wall_time_s_median": 2.5,
            "spin_up_s_median": 0.9,
            "first_reset_s": 1.4,
            "bare_ratio_median": 7.25,
            "realtime_ratio_median": 260.4,
            "plume_free_realtime_cap": 371.4,
        }
    }
    table = format_table(figures)
    for name in CATEGORIES:
        assert f"| {name} | " in table
    assert "| mission / bare MJCF steps | 7.2x |" in table and "| faster than real time | 260x |" in table
    assert f"| sum of the medians | {sum(per_step.values()):.1f} |" in table
    assert "| faster than real time if the plume's move were free | 371x |" in table
    assert "| spin-up alone (s) | 0.90 |" in table
    assert "| first reset in the process, kernels' load included (s) | 1.40 |" in table


def test_spin_up_times_leave_the_first_reset_in_the_process_out_of_the_spin_up():
    # A bug mended: with one seed (--quick) the spin-up figure was the process's first reset, i.e.
    # numba's start-up and the kernels' load (0.3-0.8 s) beside a 0.04-0.08 s straight spin-up.
    made = []

    class Env:
        def __init__(self, seed):
            self.seed = seed

        def reset(self):
            made.append(self.seed)
            time.sleep(0.2 if len(made) == 1 else 0.001)  # only the first reset in the process loads the kernels

    first, resets = spin_up_times(lambda task, seed: Env(seed), "straight", [7])
    assert made == [7, 7]  # each timed reset is a separate environment's first
    assert first >= 0.2 and len(resets) == 1 and resets[0] < 0.1
    made.clear()
    first, resets = spin_up_times(lambda task, seed: Env(seed), "meander", [0, 1, 2])
    assert made == [0, 0, 1, 2] and first >= 0.2 and len(resets) == 3 and max(resets) < 0.1


def test_plume_free_cap_leaves_out_the_plume_and_the_hook_only():
    per_step = dict.fromkeys(CATEGORIES, 0.0) | {
        "plume": 200.0,
        "sensing": 70.0,
        "physics": 120.0,
        "planner": 10.0,
        "policy": 50.0,
        "host": 70.0,
        "hook": 4.0,
    }
    assert plume_free_realtime_cap(per_step, 0.1) == pytest.approx(0.1 / 320e-6, rel=1e-12)  # 312.5x
    # every other part counts, hydrodynamics included (the Python loop of substeps where MuJoCo's library is missing)
    assert plume_free_realtime_cap(per_step | {"hydrodynamics": 80.0}, 0.1) == pytest.approx(250.0, rel=1e-12)
    assert plume_free_realtime_cap(per_step | {"plume": 5000.0, "hook": 99.0}, 0.1) == pytest.approx(312.5, rel=1e-12)
