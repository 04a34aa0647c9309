"""The Gymnasium adapter (plumesim.gym): registration, spaces, seeding, endings, rendering, a planner through it."""

import dataclasses
import time

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

import plumesim.gym as pgym  # noqa: E402
import tasks  # noqa: E402
from plumesim.mission.policy import PlannerPolicy  # noqa: E402
from plumesim.mission.registry import get_scenario  # noqa: E402
from plumesim.render import RenderConfig  # noqa: E402

TINY = RenderConfig(width_px=160, height_px=120, view="overview", max_particles_overview=500, hud=False)


def quick(name="straight", **changes):
    """The scenario with a short spin-up (a reset then costs a few tenths of a second, not ~1 s)."""
    return dataclasses.replace(get_scenario(name), **{"spin_up_s": 60.0, "allow_short_spin_up": True, **changes})


def test_one_id_per_task():
    assert sorted(pgym.GYM_IDS.values()) == sorted(tasks.ALL_TASKS)
    assert pgym.gym_id("dynamic_strong") == "plumesim/DynamicStrong-v0"
    for gid in ("plumesim/Straight-v0", "plumesim/Meander-v0", "plumesim/Dynamic-v0", "plumesim/DynamicStrong-v0",
                "plumesim/RandomStraight-v0", "plumesim/RandomMeander-v0", "plumesim/RandomDynamic-v0",
                "plumesim/RandomDynamicStrong-v0"):  # fmt: skip
        assert gid in gym.registry
        assert gym.registry[gid].entry_point == "tasks:make_gym"


def test_a_constant_declaration_solves_the_papers_task_and_not_its_random_twin():
    # The paper's task has its answer in its constants; the random twin draws it per episode.
    action = np.array([0.0, 0.0, 0.0, 1.0, 50.0, 0.0])
    paper = gym.make("plumesim/Straight-v0", scenario=quick(spin_up_s=10.0))
    paper.reset(seed=0)
    assert paper.step(action)[1] == 1.0
    twin = gym.make("plumesim/RandomStraight-v0", scenario=quick("random_straight", spin_up_s=10.0))
    rewards = []
    for seed in range(20):
        twin.reset(seed=seed)
        _, reward, terminated, _, info = twin.step(action)
        assert terminated and info["end_reason"] == "declared"
        rewards.append(reward)
    assert sum(rewards) == 0.0


def test_spaces_come_from_the_dm_env_specs():
    env = gym.make("plumesim/Meander-v0", scenario=quick("meander"), time_limit=1.0)
    dm = env.unwrapped.dm_env
    spec = dm.action_spec()
    assert isinstance(env.action_space, gym.spaces.Box) and env.action_space.shape == (6,)
    np.testing.assert_array_equal(env.action_space.low, spec.minimum)
    np.testing.assert_array_equal(env.action_space.high, spec.maximum)
    assert set(env.observation_space.spaces) == set(dm.observation_spec())
    for name, s in dm.observation_spec().items():
        assert env.observation_space[name].shape == s.shape
    obs, _ = env.reset(seed=1)
    assert env.observation_space.contains(obs)


def test_check_env_passes():
    from gymnasium.utils.env_checker import check_env

    env = gym.make("plumesim/Straight-v0", render_mode="rgb_array", render_config=TINY, scenario=quick(), time_limit=1.0)
    check_env(env.unwrapped, skip_render_check=False)


def test_reset_seed_is_the_episode_of_tasks_load():
    scn = quick()
    env = gym.make("plumesim/Straight-v0", scenario=scn, time_limit=2.0)
    obs_a, info = env.reset(seed=7)
    assert info["seed"] == 7
    ref = tasks.load("straight", seed=7, scenario=scn, time_limit=2.0)
    ts = ref.reset()
    zero = np.zeros(6)
    for _ in range(5):
        obs_a, *_ = env.step(zero)
        ts = ref.step(zero)
    for name in ts.observation:
        np.testing.assert_array_equal(obs_a[name], ts.observation[name], err_msg=name)
    assert env.unwrapped.physics.plume.n_particles == ref.physics.plume.n_particles
    np.testing.assert_array_equal(env.unwrapped.physics.plume.positions, ref.physics.plume.positions)
    # reset() without a seed goes on, deterministically, as the tasks.load environment would
    env.reset()
    ref.reset()
    np.testing.assert_array_equal(env.unwrapped.physics.plume.positions, ref.physics.plume.positions)
    # another seed, another plume; the same seed again, the same one
    env.reset(seed=8)
    other = env.unwrapped.physics.plume.positions.copy()
    env.reset(seed=7)
    again = env.unwrapped.physics.plume.positions.copy()
    first = tasks.load("straight", seed=7, scenario=scn)
    first.reset()
    np.testing.assert_array_equal(again, first.physics.plume.positions)
    assert other.shape != again.shape or not np.array_equal(other, again)


def test_terminated_on_a_declaration_truncated_at_the_time_limit_and_on_leaving():
    env = gym.make("plumesim/Straight-v0", scenario=quick(), time_limit=0.5)
    env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(np.array([0.5, 0.0, 0.0, 1.0, 50.0, 0.0]))
    assert (terminated, truncated, info["end_reason"], reward, info["success"]) == (True, False, "declared", 1.0, True)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(6))
    env.reset(seed=0)
    steps = [env.step(np.zeros(6)) for _ in range(5)]
    assert [s[2:4] for s in steps] == [(False, False)] * 4 + [(False, True)]
    # the time limit says so, in the task and in the info (None while the episode runs)
    assert [s[4]["end_reason"] for s in steps] == [None] * 4 + ["time_limit"]
    assert env.unwrapped.task.end_reason == "time_limit"
    env.reset(seed=0)
    assert env.unwrapped.task.end_reason is None
    # leaving the area (margin 0, heading out of it) truncates with the task's reason
    env = gym.make("plumesim/Straight-v0", scenario=quick(area_margin_m=0.0, start_heading_deg=-90.0), time_limit=5.0)
    env.reset(seed=0)
    for _ in range(50):
        _, _, terminated, truncated, info = env.step(np.zeros(6))
        if terminated or truncated:
            break
    assert (terminated, truncated, info["end_reason"]) == (False, True, "left_area")
    assert "left the operational area" in info["end_detail"]


def test_a_seed_out_of_range_is_refused():
    env = gym.make("plumesim/Straight-v0", scenario=quick(), time_limit=1.0)
    with pytest.raises(ValueError, match="seed"):
        env.reset(seed=2**32)


@pytest.mark.parametrize(
    ("bad", "error"),
    [({"seed": -1}, ValueError), ({"seed": 2**40}, ValueError), ({"seed": 1.5}, TypeError), ({"options": {"x": 1}}, ValueError)],
    ids=["negative", "too large", "not an integer", "options"],
)
def test_a_refused_reset_leaves_the_environment_usable(bad, error):
    # as the first reset (gymnasium's passive checker broke for good after one) and mid-episode
    env = gym.make("plumesim/Straight-v0", scenario=quick(), time_limit=1.0)
    with pytest.raises(error):
        env.reset(**bad)
    obs, info = env.reset(seed=4)
    assert info["seed"] == 4
    first = env.step(np.zeros(6))
    with pytest.raises(error):
        env.reset(**bad)
    assert env.unwrapped.task.seed == 4  # nothing of the refused reset was applied
    env.reset(seed=4)
    again = env.step(np.zeros(6))
    np.testing.assert_array_equal(again[0]["position"], first[0]["position"])


def test_bad_render_mode_is_refused_before_the_environment_is_built(monkeypatch):
    built = []
    monkeypatch.setattr(tasks, "load", lambda *a, **k: built.append(1))
    with pytest.raises(ValueError, match="render_mode = 'human'"):
        tasks.make_gym("straight", render_mode="human")
    assert built == []


def test_render_is_the_mission_frame_with_the_plume():
    scn = quick(spin_up_s=300.0)  # a plume 150 m long: tens of pixels in the 160 px overview
    env = gym.make("plumesim/Straight-v0", render_mode="rgb_array", render_config=TINY, scenario=scn, time_limit=1.0)
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (120, 160, 3) and frame.dtype == np.uint8
    bare = gym.make("plumesim/Straight-v0", render_mode="rgb_array", scenario=scn, time_limit=1.0,
                    render_config=dataclasses.replace(TINY, draw_plume=False))  # fmt: skip
    bare.reset(seed=0)
    without = bare.render()
    differs = np.any(frame != without, axis=2)
    assert differs.sum() > 40, differs.sum()  # the particles
    assert differs[:, :80].sum() > 0.8 * differs.sum()  # ... on the source's (left) half of the area
    env.close()
    bare.close()


def fly(policy, env, steps=None):
    """The planner through the adapter: ``(observations, info)`` until the end or ``steps`` steps."""
    obs, info = env.reset(seed=0)
    first, seen = True, [obs]
    n = 0
    while steps is None or n < steps:
        action = policy(pgym.dm_time_step(obs, first))
        first = False
        obs, _, terminated, truncated, info = env.step(action)
        seen.append(obs)
        n += 1
        if terminated or truncated:
            break
    return seen, info


def test_planner_first_300_steps_identical_through_the_adapter():
    scn = quick()
    env = gym.make("plumesim/Straight-v0", scenario=scn)
    through, _ = fly(PlannerPolicy("dual"), env, steps=300)
    ref = tasks.load("straight", seed=0, scenario=scn)
    policy = PlannerPolicy("dual")
    ts = ref.reset()
    direct = [ts.observation]
    for _ in range(300):
        ts = ref.step(policy(ts))
        direct.append(ts.observation)
    assert len(through) == len(direct) == 301
    for a, b in zip(through, direct):
        for name in b:
            np.testing.assert_array_equal(a[name], b[name], err_msg=name)


@pytest.mark.slow
def test_planner_declares_the_same_through_the_adapter():
    from plumesim.mission.missions import run_mission

    t0 = time.perf_counter()
    env = gym.make("plumesim/Straight-v0")
    _, info = fly(PlannerPolicy("dual"), env)
    ref = tasks.load("straight", seed=0)
    summary, _ = run_mission(ref, PlannerPolicy("dual"), task="straight", strategy="dual", seed=0)
    assert info["end_reason"] == "declared" and summary["declared"]
    assert info["declared_xy"] == tuple(summary["source_estimate"])
    assert info["time_s"] == pytest.approx(summary["sim_time_s"])
    print(f"two missions in {time.perf_counter() - t0:.1f} s")
