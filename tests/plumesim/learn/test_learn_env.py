"""The point vehicle's environment for learners (plumesim.learn.env) and the learner's features (plumesim.learn.features)."""

import math

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

from plumesim.geometry import wrap_angle  # noqa: E402
from plumesim.learn import FEATURES, OBSERVATION_KEYS, KinematicPlumeEnv, PlumeFeatures, learner_env  # noqa: E402
from plumesim.mission.brief import brief_array  # noqa: E402
from plumesim.mission.kinematic import run_kinematic_mission  # noqa: E402
from plumesim.mission.registry import get_scenario  # noqa: E402
from plumesim.validation import ConfigError  # noqa: E402

UP, DECLINE = -1.0, -1.0  # action[0] = 0 is straight up the prior flow; action[1] <= 0 declares nothing


def frozen(**kwargs):
    return KinematicPlumeEnv("random_straight", freeze_plume=True, **kwargs)


def to_source(env):
    """The privileged oracle's action: the heading to the true source, declaring within 2.5 m of it."""
    (sx, sy), (x, y) = env.scenario.source_xy, env._vehicle.position_xy
    heading = math.atan2(sy - y, sx - x)
    declare = 1.0 if math.dist((sx, sy), env.sensor_midpoint()) < 2.5 else -1.0
    return [float(wrap_angle(heading - env._upflow_rad)) / math.pi, declare]


def test_check_env_passes_and_the_spaces_are_float():
    from gymnasium.utils.env_checker import check_env

    env = frozen(time_limit_s=3.0)
    check_env(env, skip_render_check=True)
    assert (
        env.action_space.dtype == np.float32
        and tuple(env.action_space.low) == (-1, -1)
        and tuple(env.action_space.high) == (1, 1)
    )
    assert set(env.observation_space.spaces) == set(OBSERVATION_KEYS)
    assert env.observation_space["chem_detected"].high.tolist() == [1.0, 1.0] and env.observation_space["time"].high[0] == 3.0


def test_an_episode_flies_the_kinematic_missions_plume_start_and_sensors():
    seed = 4
    env = KinematicPlumeEnv("random_straight", record=True)
    obs, info = env.reset(seed=seed)
    scn = get_scenario("random_straight").for_seed(seed)
    assert env.scenario == scn and info["seed"] == seed
    _, rec = run_kinematic_mission("random_straight", "dual", seed, time_limit_s=0.1)
    first = rec.arrays()
    assert obs["chem_left"][0] == first["c_left"][0] and obs["chem_right"][0] == first["c_right"][0]
    np.testing.assert_array_equal(obs["position"][:2], scn.start_xy)
    assert obs["heading"][0] == pytest.approx(math.radians(scn.start_heading_deg))
    brief = brief_array(scn)
    np.testing.assert_array_equal(
        np.concatenate([obs["area"], obs["flow_dir_prior"], obs["mission_speed"], obs["mission_depth"]]), brief
    )
    np.testing.assert_array_equal(env._fields.plume.positions, scn.build_plume(seed).positions)
    # The same seed again flies the same episode; reset() without one goes on to [seed, 1].
    obs2, _ = env.reset(seed=seed)
    np.testing.assert_array_equal(obs2["chem_left"], obs["chem_left"])
    _, info = env.reset()
    assert info["seed"] == [seed, 1]


def test_the_heading_action_is_relative_to_up_flow_of_the_prior_and_held_for_the_period():
    env = frozen(decision_period_s=2.0)
    obs, _ = env.reset(seed=2)
    upflow = float(obs["flow_dir_prior"][0]) + math.pi
    for _ in range(15):  # 30 s: the turn (at most 12 deg/s) is over
        obs, *_ = env.step([0.5, DECLINE])  # across the prior flow, to its left looking up-flow
    assert float(wrap_angle(obs["heading"][0] - (upflow + math.pi / 2))) == pytest.approx(0.0, abs=1e-6)
    assert obs["time"][0] == pytest.approx(30.0)
    # The velocity over ground is the speed along the heading plus the current, as the harness moves it.
    speed = env.scenario.speed_mps
    h = obs["heading"][0]
    current = env.scenario.mean_current_xy
    np.testing.assert_allclose(
        obs["velocity"][:2], (speed * math.cos(h) + current[0], speed * math.sin(h) + current[1]), atol=1e-9
    )
    assert obs["speed"][0] == speed and obs["depth"][0] == env.scenario.depth_m and np.all(obs["attitude"] == 0)


def test_the_oracle_declares_a_success_at_the_sensors_and_the_summary_says_so():
    env = frozen(record=True, strategy="oracle")
    env.reset(seed=3)
    total = 0.0
    while True:
        obs, reward, terminated, truncated, info = env.step(to_source(env))
        total += reward
        if terminated or truncated:
            break
    assert terminated and not truncated and reward == 1.0 and info["success"] and info["end_reason"] == "declared"
    assert math.dist(info["declared_xy"], env.scenario.source_xy) < 2.5
    s = info["summary"]
    assert s["strategy"] == "oracle" and s["declared"] and s["success"] and s["error_m"] < 2.5
    assert s["t_declared_s"] == pytest.approx(obs["time"][0]) and s["end_reason"] == "declared"
    assert s["time_in_behaviour_s"]["agent"] == pytest.approx(s["sim_time_s"])
    with pytest.raises(RuntimeError, match="reset"):
        env.step([0.0, DECLINE])


def test_a_declaration_far_off_is_no_success_and_leaving_the_area_truncates():
    env = frozen(record=True)
    env.reset(seed=3)
    _, reward, terminated, _, info = env.step([0.0, 1.0])
    assert terminated and reward == 0.0 and not info["success"] and info["summary"]["declared"] and not info["summary"]["success"]
    env.reset(seed=3)
    while True:  # straight down the flow, out of the area
        _, reward, terminated, truncated, info = env.step([1.0, DECLINE])
        if terminated or truncated:
            break
    assert truncated and not terminated and info["end_reason"] == "left_area" and "area_margin_m" in info["end_detail"]
    assert info["summary"]["end_reason"].startswith("left_area: ") and not info["summary"]["declared"]


def test_the_time_limit_truncates_with_its_end_reason():
    env = frozen(record=True, time_limit_s=5.0)
    env.reset(seed=1)
    ends = [env.step([0.0, DECLINE])[2:4] for _ in range(5)]
    assert ends == [(False, False)] * 4 + [(False, True)]
    assert env._info()["end_reason"] == "time_limit" and env.recorder.summary()["end_reason"] == "time_limit"
    assert env.recorder.summary()["sim_time_s"] == pytest.approx(5.0)


@pytest.mark.parametrize("reward", ["progress", "distance", "outcome"])
def test_the_rewards(reward):
    env = frozen(reward=reward, progress_scale_m=50.0, time_limit_s=40.0)
    _, info = env.reset(seed=5)
    d0, total, last = info["source_distance_m"], 0.0, None
    while True:
        _, r, terminated, truncated, info = env.step([0.0, DECLINE])
        total += r
        last = r
        if terminated or truncated:
            break
    d = info["source_distance_m"]
    assert d < d0  # up the flow toward the source
    if reward == "progress":  # potential-based: the sum is the distance made good
        assert total == pytest.approx((d0 - d) / 50.0, rel=1e-9)
    elif reward == "distance":
        assert last == pytest.approx(math.exp(-d / 100.0))
    else:
        assert total == 0.0
    assert info["closest_source_distance_m"] == pytest.approx(d)


def test_bad_arguments_are_refused_before_anything_is_built():
    with pytest.raises(ConfigError, match="reward"):
        KinematicPlumeEnv(reward="shaped")
    with pytest.raises(ConfigError, match="decision_period_s"):
        KinematicPlumeEnv(decision_period_s=0.15)
    with pytest.raises(ConfigError, match="scenario"):
        KinematicPlumeEnv("nowhere")
    with pytest.raises(TypeError, match="scenario"):
        KinematicPlumeEnv(scenario="straight")
    env = frozen()
    env.reset(seed=0)
    for bad in ([0.0], [0.0, float("nan")], [[0.0, 0.0, 0.0]]):
        with pytest.raises(ValueError, match="2 finite numbers"):
            env.step(bad)


def test_the_kinematic_ids_are_registered():
    import plumesim.gym as pgym

    assert pgym.KINEMATIC_GYM_IDS["plumesim/KinematicRandomStraight-v0"] == "random_straight"
    env = gym.make("plumesim/KinematicRandomStraight-v0", freeze_plume=True, time_limit_s=2.0)
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs)


def test_the_features_are_in_the_prior_s_frame_and_remember_the_plume():
    env = PlumeFeatures(frozen())
    f, _ = env.reset(seed=3)
    assert f.shape == (len(FEATURES),) and f.dtype == np.float32
    name = {n: i for i, n in enumerate(FEATURES)}
    assert f[name["start_up"]] == 0 and f[name["detected_ever"]] == 0 and f[name["time_lost"]] == 10.0
    assert -1 <= f[name["area_u"]] <= 1 and -1 <= f[name["area_v"]] <= 1
    base = env.unwrapped
    for _ in range(30):
        f, *_ = env.step([0.0, DECLINE])
    assert f[name["heading_cos"]] == pytest.approx(1.0, abs=1e-6)  # heading up the prior flow
    assert f[name["start_up"]] > 0.3 and abs(f[name["start_left"]]) < 0.2  # made way up it, a little drift across
    while not f[name["detected_ever"]]:  # the oracle into the plume
        f, *_ = env.step(to_source(base)[:1] + [DECLINE])
    assert f[name["time_lost"]] == 0 and f[name["last_up"]] == 0 and f[name["last_left"]] == 0
    assert max(f[name["chem_left"]], f[name["chem_right"]]) > 0
    for _ in range(200):  # across the flow to its left, out of the plume
        f, *_ = env.step([0.5, DECLINE])
        if f[name["time_lost"]] > 0:
            break
    assert f[name["time_lost"]] > 0 and f[name["last_left"]] < 0  # the plume met lies to the right now
    assert f[name["upmost_up"]] >= f[name["last_up"]] - 1e-6


def test_the_learner_env_stacks_the_features():
    env = learner_env("random_straight", n_stack=3, freeze_plume=True, time_limit_s=2.0)
    f, _ = env.reset(seed=0)
    n = len(FEATURES)
    assert f.shape == (3 * n,) and np.all(f[: 2 * n] == 0)  # zeros before the first
    f2, *_ = env.step(np.zeros(2, dtype=np.float32))
    np.testing.assert_array_equal(f2[n : 2 * n], f[2 * n :])
