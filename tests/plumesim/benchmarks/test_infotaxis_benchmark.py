"""The infotaxis benchmark flies the score it is given beside dual_robust, on short missions here."""

import dataclasses

import tasks
from plumesim.benchmarks import SUITES, infotaxis
from plumesim.mission.registry import get_scenario


def _short(task, seed):
    # 15 s missions after a 30 s spin-up: every figure of the suite, in seconds of the test's time.
    scenario = dataclasses.replace(get_scenario(task), spin_up_s=30.0, allow_short_spin_up=True, time_limit_s=15.0)
    return tasks.load(task, seed=seed, scenario=scenario)


def test_the_space_aware_suite_flies_the_space_aware_score_beside_dual_robust():
    assert SUITES["infotaxis_space_aware"] == "plumesim.benchmarks.infotaxis_space_aware"
    env = _short("random_straight", 1000)
    assert infotaxis.policy_for(env, "infotaxis", "space_aware").planner.config.score == "space_aware"
    assert infotaxis.policy_for(env, "infotaxis").planner.config.score == "infotaxis"
    assert infotaxis.policy_for(env, "dual_robust").strategy == "dual_robust"
    figures = infotaxis.run(quick=True, make_env=_short, score="space_aware")
    assert figures["score"] == "space_aware" and figures["seeds"] == [1000]
    row = figures["random_straight"]
    assert row["sim_ratio"] == [1.0]  # both flew the 15 s to the time limit
    assert row["per_step_us"] > 0.0 and row["updates"] >= 10 and 0.0 < row["planner_share"] < 1.0
