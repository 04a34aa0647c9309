"""The random tasks: each episode draws its geometry from its seed; nothing a blind policy can use."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import tasks
from plumesim.geometry import wrap_angle
from plumesim.mission.brief import mission_brief, planner_config_for_scenario
from plumesim.mission.policy import PlannerPolicy
from plumesim.mission.random_geometry import RandomGeometry
from plumesim.mission.registry import RANDOM_TASKS, SCENARIOS, get_scenario
from plumesim.mission.runners import scenario_for, split_overrides
from plumesim.planner import PlannerInput, make_planner
from plumesim.validation import ConfigError

SEEDS = range(200)


def _draws(name, seeds=SEEDS):
    return [get_scenario(name).for_seed(seed) for seed in seeds]


def test_the_random_twins_keep_their_tasks_plume_and_current_noise():
    assert RANDOM_TASKS == ("random_straight", "random_meander", "random_dynamic", "random_dynamic_strong")
    for name in RANDOM_TASKS:
        twin, paper = SCENARIOS[name], SCENARIOS[name.removeprefix("random_")]
        assert twin.geometry == RandomGeometry()
        assert (twin.flow is None) == (paper.flow is None) and twin.freeze_after_spin_up == paper.freeze_after_spin_up
        assert twin.plume.release_rate == paper.plume.release_rate and twin.chem_sensor == paper.chem_sensor


@pytest.mark.parametrize("name", RANDOM_TASKS)
def test_every_draw_is_in_its_ranges_and_the_same_seed_draws_the_same(name):
    geo = RandomGeometry()
    draws = _draws(name)
    assert draws == _draws(name)  # deterministic
    area = SCENARIOS[name].area
    for d in draws:
        assert d.geometry is None and area.contains(d.source_xy, geo.source_margin_m - 1e-6)
        assert area.contains(d.start_xy, geo.start_margin_m - 1e-6)
        assert geo.current_speed_mps[0] <= d.current_mps <= geo.current_speed_mps[1]
        assert abs(d.flow_dir_prior_error_deg) <= geo.prior_error_deg
        flow = math.radians(d.current_dir_deg)
        along = (d.start_xy[0] - d.source_xy[0]) * math.cos(flow) + (d.start_xy[1] - d.source_xy[1]) * math.sin(flow)
        across = -(d.start_xy[0] - d.source_xy[0]) * math.sin(flow) + (d.start_xy[1] - d.source_xy[1]) * math.cos(flow)
        assert geo.start_distance_m[0] - 1e-9 <= along <= geo.start_distance_m[1] + 1e-9
        assert geo.start_offset_m[0] - 1e-9 <= across <= geo.start_offset_m[1] + 1e-9
        # The plume is spun up to reach past the start at the drawn current.
        assert d.spin_up_time_s * d.current_mps >= along
    # The draws cover the ranges: directions all round, speeds from end to end.
    directions = np.array([d.current_dir_deg for d in draws]) % 360.0
    assert np.histogram(directions, bins=8, range=(0, 360))[0].min() >= 10
    speeds = np.array([d.current_mps for d in draws])
    assert speeds.min() < 0.3 and speeds.max() > 0.95
    assert len({d.source_xy for d in draws}) == len(draws)


def test_a_meandering_currents_noise_keeps_its_strength_relative_to_the_drawn_mean():
    base = SCENARIOS["random_dynamic"]
    for d in _draws("random_dynamic", range(5)):
        assert d.flow.noise_gain == pytest.approx(base.flow.noise_gain * d.current_mps / 0.5)
        u, v = d.flow_config.mean_velocity_mps
        assert math.hypot(u, v) == pytest.approx(d.current_mps) and math.degrees(math.atan2(v, u)) == pytest.approx(
            d.current_dir_deg
        )
        # the grid pads the area by 100 m, warmed up for at least one crossing of it at the mean current
        assert d.flow_config.x_range_m == (-100.0, 600.0) and d.flow_config.warm_up_s * d.current_mps >= 700.0 - 1e-6


def test_the_first_episode_of_a_random_task_flies_the_draw_of_its_seed_and_briefs_it():
    scn = dataclasses.replace(get_scenario("random_straight"), spin_up_s=20.0, allow_short_spin_up=True)
    env = tasks.load("random_straight", seed=7, scenario=scn)
    assert env.task.scenario is scn  # before the first reset: the task's own, undrawn
    obs = env.reset().observation
    drawn = scn.for_seed(7)
    assert env.task.scenario == drawn and env.task.source_xy == drawn.source_xy
    np.testing.assert_allclose(obs["position"][:2], drawn.start_xy, atol=1e-9)
    np.testing.assert_array_equal(obs["area"], [0.0, 500.0, -250.0, 250.0, 0.0])
    assert obs["flow_dir_prior"][0] == pytest.approx(math.radians(drawn.flow_dir_prior_deg))
    assert (obs["mission_speed"][0], obs["mission_depth"][0]) == (2.0, 10.0)
    env.reset()  # the next episode draws another geometry
    assert env.task.scenario != drawn and env.task.scenario == scn.for_seed([7, 1])
    # The policy flies the brief of the episode's first observation.
    policy = PlannerPolicy("dual_robust", scenario=scn)
    first = env.reset()
    policy(first)
    assert policy.planner.config.assumed_flow_dir_deg == pytest.approx(math.degrees(first.observation["flow_dir_prior"][0]))
    assert policy.planner.config.assumed_flow_dir_deg == pytest.approx(env.task.scenario.flow_dir_prior_deg)


@pytest.mark.parametrize("name", RANDOM_TASKS)
def test_blind_succeeds_in_at_most_one_percent_of_200_seeds(name):
    hits = 0
    for d in _draws(name):
        planner = make_planner("blind", planner_config_for_scenario(d, "blind"))
        out = planner.step(
            PlannerInput(
                time_s=0.0,
                position_xy=d.start_xy,
                heading_rad=math.radians(d.start_heading_deg),
                c_left=0.0,
                c_right=0.0,
                detect_left=False,
                detect_right=False,
            )
        )
        assert out.declared and planner.area.contains(planner.context.source_estimate_xy)
        hits += math.dist(out.source_estimate_xy, d.source_xy) <= d.success_radius_m
    assert hits <= 2  # 1 % of 200


def test_blind_through_the_environment_declares_on_its_first_step_and_misses():
    scn = dataclasses.replace(get_scenario("random_meander"), spin_up_s=10.0, allow_short_spin_up=True)
    env = tasks.load("random_meander", seed=3, scenario=scn)
    policy = PlannerPolicy("blind", scenario=scn)
    ts = env.reset()
    ts = env.step(policy(ts))
    assert ts.last() and env.task.end_reason == "declared" and ts.reward == 0.0 and not env.task.success
    assert ts.observation["time"][0] == pytest.approx(0.1)


def test_the_default_reward_gives_nothing_away_and_the_shaping_is_asked_for():
    scn = dataclasses.replace(get_scenario("random_straight"), spin_up_s=10.0, allow_short_spin_up=True)
    plain = tasks.load("random_straight", seed=1, scenario=scn)
    shaped = tasks.load("random_straight", seed=1, scenario=scn, reward="distance")
    a, b = plain.reset(), shaped.reset()
    for _ in range(5):
        a, b = plain.step(np.zeros(6)), shaped.step(np.zeros(6))
        assert a.reward == 0.0 and 0.0 < b.reward < 1.0
    with pytest.raises(ValueError, match="tasks.load.reward = 'dense': must be one of 'outcome', 'distance'"):
        tasks.load("straight", reward="dense")


def test_a_random_task_refuses_an_override_of_what_it_draws_and_takes_its_distributions():
    with pytest.raises(ConfigError, match=r"scenario.start_xy = \(1.0, 2.0\): is drawn for each episode of 'random_straight'"):
        scenario_for("random_straight", split_overrides({"scenario.start_xy": (1.0, 2.0)}))
    with pytest.raises(ConfigError, match=r"plume.source = .*: is drawn for each episode"):
        scenario_for("random_meander", split_overrides({"plume.source": (1.0, 2.0, -10.0)}))
    with pytest.raises(ConfigError, match="geometry = .*: applies to random tasks only"):
        scenario_for("straight", split_overrides({"geometry.prior_error_deg": 0.0}))
    slow = scenario_for("random_straight", split_overrides({"geometry.current_speed_mps": (0.3, 0.3)}))
    assert all(slow.for_seed(s).current_mps == 0.3 for s in range(5))


def test_the_brief_is_what_a_planner_is_told():
    d = get_scenario("random_dynamic").for_seed(11)
    brief = mission_brief(d)
    assert brief == {
        "area_x_m": (0.0, 500.0),
        "area_y_m": (-250.0, 250.0),
        "area_rotation_deg": 0.0,
        "speed_mps": 2.0,
        "depth_m": 10.0,
        "assumed_flow_dir_deg": d.flow_dir_prior_deg,
    }
    assert abs(wrap_angle(math.radians(d.flow_dir_prior_deg - d.current_dir_deg))) <= math.radians(10.0) + 1e-12


def test_a_fixed_prior_error_has_the_stated_size_and_leaves_the_rest_of_the_draw_alone():
    base = scenario_for("random_straight", split_overrides({"geometry.prior_error_deg": 15.0}))
    fixed = scenario_for(
        "random_straight", split_overrides({"geometry.prior_error_deg": 15.0, "geometry.prior_error_fixed": True})
    )
    signs = set()
    for seed in range(40):
        a, b = base.for_seed(seed), fixed.for_seed(seed)
        assert abs(b.flow_dir_prior_error_deg) == 15.0 and math.copysign(1.0, a.flow_dir_prior_error_deg) == math.copysign(
            1.0, b.flow_dir_prior_error_deg
        )
        assert (a.source_xy, a.start_xy, a.current_mps, a.current_dir_deg) == (
            b.source_xy,
            b.start_xy,
            b.current_mps,
            b.current_dir_deg,
        )
        signs.add(b.flow_dir_prior_error_deg > 0)
    assert signs == {True, False}
    with pytest.raises(ConfigError, match="RandomGeometry.prior_error_fixed = 1: must be True or False"):
        RandomGeometry(prior_error_fixed=1)
