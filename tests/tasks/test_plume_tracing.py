"""The dm_control plume-tracing domain: suite conventions, plug-in fields, and whole missions."""

import dataclasses
import math

import mujoco
import numpy as np
import pytest
from dm_env import StepType, specs

import tasks
from plumesim.fields.flow import UniformFlow
from plumesim.gnc.control import Autopilot
from plumesim.mission.missions import run_mission
from plumesim.mission.policy import PlannerPolicy, nav_from_observation
from plumesim.mission.registry import get_scenario


def _quick(name, **changes):
    """The named scenario with a short spin-up, for tests that only need a few steps."""
    return dataclasses.replace(get_scenario(name), spin_up_s=changes.pop("spin_up_s", 60.0), allow_short_spin_up=True, **changes)


def _random_actions(env, rng, n):
    spec = env.action_spec()
    low, high = spec.minimum.copy(), spec.maximum.copy()
    high[3] = 0.4  # never declare
    return [rng.uniform(low, high) for _ in range(n)]


def test_all_tasks_are_the_papers_three_the_stress_test_and_their_random_twins():
    paper = ("straight", "meander", "dynamic", "dynamic_strong")
    assert tasks.ALL_TASKS == paper + tuple(f"random_{name}" for name in paper)
    assert tasks.SUITE.tagged("paper").keys() == {"straight", "meander", "dynamic"}
    assert tasks.SUITE.tagged("stress").keys() == {"dynamic_strong"}
    assert tasks.SUITE.tagged("random").keys() == {f"random_{name}" for name in paper}
    with pytest.raises(
        ValueError, match=r"task_name = 'swim': must be one of 'straight', 'meander', 'dynamic', 'dynamic_strong', 'random_"
    ):
        tasks.load("swim")


@pytest.mark.parametrize("name", ["straight", "meander", "dynamic"])
def test_task_conforms_to_its_specs(name, seed):
    env = tasks.load(name, seed=seed, scenario=_quick(name))
    ts = env.reset()
    assert ts.step_type == StepType.FIRST
    obs_spec = env.observation_spec()
    assert (
        list(obs_spec)
        == list(ts.observation)
        == [
            "chem_left",
            "chem_right",
            "chem_detected",
            "position",
            "heading",
            "velocity",
            "depth",
            "time",
            "current",
            "attitude",
            "angular_velocity",
            "speed",
            "area",
            "flow_dir_prior",
            "mission_speed",
            "mission_depth",
        ]
    )
    action_spec = env.action_spec()
    assert isinstance(action_spec, specs.BoundedArray) and action_spec.shape == (6,)
    np.testing.assert_array_equal(action_spec.minimum, [-1, -1, -1, 0, 0, -250])
    np.testing.assert_array_equal(action_spec.maximum, [1, 1, 1, 1, 500, 250])
    np.testing.assert_allclose(ts.observation["position"], [500.0, -250.0, -10.0])
    assert ts.observation["speed"][0] == pytest.approx(2.0)
    assert env.control_timestep() == pytest.approx(0.1)
    for action in _random_actions(env, np.random.default_rng(seed), 20):
        ts = env.step(action)
        for key, value in ts.observation.items():
            obs_spec[key].validate(value)
        assert 0.0 <= ts.reward <= 1.0 and ts.discount == 1.0
    assert ts.observation["time"][0] == pytest.approx(2.0)


def test_same_seed_same_episode_and_observations_do_not_share_memory(seed):
    def episode(s):
        env = tasks.load("dynamic", seed=s, scenario=_quick("dynamic"))
        ts = env.reset()
        out = [ts.observation]
        for action in _random_actions(env, np.random.default_rng(1), 30):
            ts = env.step(action)
            out.append(ts.observation)
        return env, out

    env, a = episode(seed)
    _, b = episode(seed)
    _, c = episode(seed + 1)
    for oa, ob in zip(a, b):
        for key in oa:
            np.testing.assert_array_equal(oa[key], ob[key])
    assert not np.array_equal(a[-1]["current"], c[-1]["current"])  # another seed, another flow
    data = env.physics.data
    for key, value in a[-1].items():
        for other in a[-2].values():
            assert not np.shares_memory(value, other), key
        for buffer in (data.qpos, data.qvel, data.site_xpos, data.xpos):
            assert not np.shares_memory(value, buffer), key


def test_every_model_component_is_named():
    env = tasks.load("straight", seed=0, scenario=_quick("straight"))
    m = env.physics.model.ptr
    kinds = {
        mujoco.mjtObj.mjOBJ_BODY: m.nbody,
        mujoco.mjtObj.mjOBJ_JOINT: m.njnt,
        mujoco.mjtObj.mjOBJ_GEOM: m.ngeom,
        mujoco.mjtObj.mjOBJ_SITE: m.nsite,
        mujoco.mjtObj.mjOBJ_ACTUATOR: m.nu,
        mujoco.mjtObj.mjOBJ_SENSOR: m.nsensor,
        mujoco.mjtObj.mjOBJ_CAMERA: m.ncam,
        mujoco.mjtObj.mjOBJ_LIGHT: m.nlight,
        mujoco.mjtObj.mjOBJ_TENDON: m.ntendon,
        mujoco.mjtObj.mjOBJ_EQUALITY: m.neq,
    }
    for kind, count in kinds.items():
        for i in range(1 if kind == mujoco.mjtObj.mjOBJ_BODY else 0, count):  # body 0 is the world
            assert mujoco.mj_id2name(m, kind, i), f"unnamed {kind.name} {i}"
    assert {m.camera(i).name for i in range(m.ncam)} >= {"chase", "topdown", "overview"}


def test_random_actions_raise_no_mujoco_warning(seed):
    env = tasks.load("straight", seed=seed, scenario=_quick("straight"))
    env.reset()
    for action in _random_actions(env, np.random.default_rng(seed), 600):
        env.step(action)
    data = env.physics.data
    assert all(int(w.number) == 0 for w in data.ptr.warning)
    assert np.all(np.isfinite(data.qpos)) and np.all(np.isfinite(data.qvel))


def test_bad_action_and_seed_are_refused():
    env = tasks.load("straight", seed=0, scenario=_quick("straight"))
    env.reset()
    with pytest.raises(ValueError, match="action = .*must be 6 finite numbers"):
        env.step(np.zeros(3))
    with pytest.raises(ValueError, match=r"tasks.load.seed = -1: must be an integer seed in \[0, 4294967295\]"):
        tasks.load("straight", seed=-1)


class _HalfPlanePlume:
    """A user-defined plume field: 0.5 g/m^3 everywhere left of y = -200 m, nothing elsewhere."""

    def __init__(self):
        self.steps = 0
        self.resets = 0

    def reset(self, rng):
        self.resets += 1

    def step(self, t, dt):
        self.steps += 1

    def sample(self, points):
        points = np.asarray(points, dtype=float)
        return np.where(points[:, 1] > -200.0, 0.5, 0.0)


def test_a_user_defined_plume_field_plugs_in(seed):
    plume = _HalfPlanePlume()
    env = tasks.load("straight", seed=seed, plume=plume, scenario=_quick("straight"))
    ts = env.reset()
    assert plume.resets == 1 and env.physics.plume is plume
    threshold = get_scenario("straight").chem_sensor.threshold_gpm3
    autopilot = Autopilot()
    crossed = None
    for k in range(400):  # from y = -250 on a 90 deg heading at 2 m/s: y = -200 after ~25 s
        cmd = autopilot.update(nav_from_observation(ts.observation), 2.0, math.pi / 2, 10.0, 0.1)
        ts = env.step(np.concatenate([cmd.as_ctrl(), np.zeros(3)]))
        y_sensors = env.physics.chem_positions()[:, 1]
        expected = np.where(y_sensors > -200.0, 0.5, 0.0)
        np.testing.assert_allclose([ts.observation["chem_left"][0], ts.observation["chem_right"][0]], expected)
        np.testing.assert_array_equal(ts.observation["chem_detected"], expected > threshold)
        if crossed is None and expected.any():
            crossed = k
    assert plume.steps == 400 and crossed is not None and 200 < crossed < 350


def test_a_user_defined_plume_keeps_the_scenarios_current(seed):
    # regression: with a user plume and no user flow the current was the preset of the
    # scenario's name (dynamic: the full noise gain), not the scenario's own (noise_gain=0.4)
    env = tasks.load("dynamic", seed=seed, plume=_HalfPlanePlume(), scenario=_quick("dynamic"))
    env.reset()
    assert env.physics.fields.flow.config == get_scenario("dynamic").flow
    env = tasks.load("straight", seed=seed, plume=_HalfPlanePlume(), scenario=_quick("straight", current_mps=0.3))
    env.reset()
    np.testing.assert_allclose(env.physics.fields.flow.sample(np.zeros((1, 3))), [[0.3, 0.0, 0.0]])  # not 0.5


def test_a_user_defined_current_drives_the_vehicle(seed):
    def coast(current):
        flow = UniformFlow(current)
        env = tasks.load("straight", seed=seed, flow=flow, scenario=_quick("straight"))
        env.reset()
        assert env.physics.plume.flow is flow
        for _ in range(100):  # 10 s, propeller off, fins centred
            ts = env.step(np.zeros(6))
        return env.physics.vehicle_position(), ts.observation["current"]

    still, _ = coast((0.0, 0.0, 0.0))
    moved, measured = coast((0.0, 0.8, 0.0))
    # The hydrodynamics act on the velocity through the water: a uniform current adds c t, exactly.
    np.testing.assert_allclose(moved - still, (0.0, 8.0, 0.0), atol=0.02)
    np.testing.assert_allclose(measured[:2], (0.0, 0.8), atol=0.1)  # the flow sensor's reading


def test_declaration_ends_the_episode_and_is_scored():
    env = tasks.load("straight", seed=0, scenario=_quick("straight"))
    env.reset()
    ts = env.step(np.array([0.35, 0, 0, 1.0, 52.0, 1.0]))  # 2.2 m from the source
    assert ts.last() and ts.discount == 0.0 and ts.reward == 1.0 and env.task.success
    env.reset()
    assert env.task.declared_xy is None
    ts = env.step(np.array([0.35, 0, 0, 1.0, 60.0, 0.0]))  # 10 m off
    assert ts.last() and ts.reward == 0.0 and not env.task.success


@pytest.mark.parametrize("name, strategy", [("straight", "dual"), ("meander", "dual"), ("dynamic", "dual")])
def test_whole_mission_declares_the_source(name, strategy):
    env = tasks.load(name, seed=0)
    policy = PlannerPolicy(strategy)
    summary, recorder = run_mission(env, policy, task=name, strategy=strategy, seed=0)
    assert summary["declared"] and summary["success"], summary
    assert summary["error_m"] < 5.0
    used = {b for b, t in summary["time_in_behaviour_s"].items() if t > 0}
    assert {"find_plume", "track_in"} <= used
    assert len(recorder) == round(summary["sim_time_s"] / 0.1)
    # the vehicle held its depth and speed through the water on the way
    arrays = recorder.arrays()
    assert np.all(np.abs(arrays["depth_m"][50:] - 10.0) < 1.5)
    assert summary["distance_m"] == pytest.approx(2.0 * summary["sim_time_s"], rel=0.25)


# How many of seeds 0-9 the paper's dual strategy must bring within 5 m: a pin of these seeds'
# plumes, at most their counts (straight 8, meander 9, dynamic 9 of 10). Straight asked 9 of the
# stepped plumes; the closed-form spin-up draws other, statistically equivalent ones (dual on
# straight: 26/30 stepped and 28/30 closed-form on seeds 0-29; 88/100 on seeds 0-99), 8 of these
# ten within 5 m. A planner at 60 % would pass 8 of 10 about once in six (at 50 %, once in eighteen).
DUAL_TEN_SEEDS = [("straight", 8), ("meander", 9), ("dynamic", 8)]


@pytest.mark.slow
@pytest.mark.parametrize("name, needed", DUAL_TEN_SEEDS)
def test_dual_strategy_over_ten_seeds(name, needed):
    successes = 0
    for seed in range(10):
        env = tasks.load(name, seed=seed)
        summary, _ = run_mission(env, PlannerPolicy("dual"), task=name, strategy="dual", seed=seed)
        successes += summary["success"]
    assert successes >= needed


def test_a_nose_offset_the_mjcf_does_not_have_is_refused():
    # regression: sensor.nose_offset_m moved the kinematic sensors but silently not the MuJoCo sites
    base = get_scenario("straight")
    moved = dataclasses.replace(base, chem_sensor=dataclasses.replace(base.chem_sensor, nose_offset_m=0.3))
    with pytest.raises(ValueError, match=r"SensorConfig\.nose_offset_m = 0\.3: must be 0\.58 m for the MuJoCo REMUS 100"):
        tasks.load("straight", seed=0, scenario=moved)


# The targets for dual_robust over seeds 0-99 (at least 99 % within 5 m on straight, 97 % on
# meander and dynamic, 90 % on dynamic_strong; at most one of the 400 farther than 10 m; mean error
# of the successes at most 1.5 m on each task), scaled to ten seeds by rounding: 10, 10, 10 and 9
# of 10, no far-off declaration, the same mean error.
ROBUST_TARGETS = [("straight", 10), ("meander", 10), ("dynamic", 10), ("dynamic_strong", 9)]


@pytest.mark.slow
@pytest.mark.parametrize("name, needed", ROBUST_TARGETS)
def test_dual_robust_over_ten_seeds(name, needed):
    summaries = []
    for seed in range(10):
        env = tasks.load(name, seed=seed)
        summaries.append(run_mission(env, PlannerPolicy("dual_robust"), task=name, strategy="dual_robust", seed=seed)[0])
    successes = [s for s in summaries if s["success"]]
    assert len(successes) >= needed, [(s["seed"], s["error_m"]) for s in summaries]
    assert not [s for s in summaries if s["declared"] and s["error_m"] > 10.0]
    assert np.mean([s["error_m"] for s in successes]) <= 1.5


def test_a_renamed_scenario_loads_and_flies_as_the_original(seed):
    """Scenarios are data: a copy under another name builds the same current and plume and flies the same."""
    flights = {}
    for name in ("meander", "renamed"):
        scn = dataclasses.replace(_quick("meander"), name=name)
        env = tasks.load("meander", seed=seed, scenario=scn, time_limit=20.0)
        summary, recorder = run_mission(env, PlannerPolicy("dual", scenario=scn), task=name, strategy="dual", seed=seed)
        assert env.physics.plume.frozen  # the scenario's freeze_after_spin_up, not its name
        flights[name] = (recorder.arrays()["position_xy"], summary)
    np.testing.assert_array_equal(flights["meander"][0], flights["renamed"][0])
    assert len(flights["renamed"][0]) == 200 and flights["renamed"][1]["task"] == "renamed"
    straight = dataclasses.replace(get_scenario("straight"), name="renamed", spin_up_s=60.0, allow_short_spin_up=True)
    env = tasks.load("straight", seed=seed, scenario=straight, time_limit=1.0)
    run_mission(env, PlannerPolicy("dual", scenario=straight), task="renamed", strategy="dual", seed=seed)
    assert not env.physics.plume.frozen and isinstance(env.physics.plume.flow, UniformFlow)


def test_the_scenarios_speed_depth_and_area_reach_the_planner(seed):
    scn = dataclasses.replace(_quick("straight"), speed_mps=1.5, depth_m=6.0, area_x_m=(0.0, 520.0), area_y_m=(-260.0, 240.0))
    env = tasks.load("straight", seed=seed, scenario=scn, time_limit=30.0)
    policy = PlannerPolicy("dual", scenario=scn)
    cfg = policy.planner.config
    assert (cfg.speed_mps, cfg.depth_m, cfg.area_x_m, cfg.area_y_m) == (1.5, 6.0, (0.0, 520.0), (-260.0, 240.0))
    run_mission(env, policy, task="straight", strategy="dual", seed=seed)
    assert policy.guidance.command.speed_mps == 1.5 and policy.guidance.command.depth_m == 6.0
    speed = float(env.task.get_observation(env.physics)["speed"][0])
    assert abs(speed - 1.5) < 0.15  # the vehicle flies the scenario's speed (the default is 2.0)


def test_observation_reward_and_termination_are_the_accessors_numbers_bit_for_bit(seed):
    # The observation's scalars are views of one array, the reward and the area test read the
    # position as two floats: the numbers of the forms they replace, each its own array.
    scn = _quick("dynamic", area_margin_m=5.0)
    env = tasks.load("dynamic", seed=seed, scenario=scn, reward="distance")
    ts = env.reset()
    ph, task = env.physics, env.task
    for action in _random_actions(env, np.random.default_rng(seed), 40):
        ts = env.step(action)
        old = {
            "position": ph.vehicle_position(),
            "heading": np.array([ph.heading()]),
            "velocity": ph.velocity(),
            "depth": np.array([ph.depth()]),
            "time": np.array([round(float(ph.data.time), 6)]),
            "attitude": ph.attitude(),
            "angular_velocity": ph.angular_velocity(),
            "speed": np.array([ph.water_speed()]),
        }
        obs = ts.observation
        for key, value in old.items():
            assert (obs[key].dtype, obs[key].shape, obs[key].tobytes()) == (value.dtype, value.shape, value.tobytes()), key
        distance = math.dist(ph.vehicle_position()[:2], task.source_xy)
        assert ts.reward == float(math.exp(-distance / 100.0))
    # Out of the area by more than its margin: the same detail, from the same numbers.
    ph.place_vehicle((600.0, 0.0, -10.0), 0.0, 2.0)
    position = ph.vehicle_position()
    assert task.get_termination(ph) == 1.0 and task.end_reason == "left_area"
    outside = scn.outside_area_m(position[:2])
    assert task.end_detail == (
        f"left the operational area by {outside:.1f} m (more than area_margin_m = {scn.area_margin_m:g} m) "
        f"at ({position[0]:.1f}, {position[1]:.1f}) m, t = {float(ph.data.time):.1f} s"
    )


@pytest.mark.filterwarnings("ignore:The 'warn' function is deprecated")  # dm_control's logging.warn
def test_a_mujoco_warning_in_a_step_is_dm_controls_physics_error(caplog):
    # The step compares the warning counters itself and replays a change inside dm_control's check:
    # its PhysicsError and message; inside suppress_physics_errors a log line, no error.
    from dm_control.rl.control import PhysicsError

    def blown_up():
        env = tasks.load("straight", seed=0, scenario=_quick("straight"))
        env.reset()
        env.physics.step(10)  # no warning: nothing raised
        env.physics.data.qvel[:] = 1e12  # velocities beyond MuJoCo's bound: mjWARN_BADQVEL
        return env.physics

    ph = blown_up()
    with pytest.raises(PhysicsError, match=r"^Physics state is invalid. Warning\(s\) raised: mjWARN_BADQVEL$"):
        ph.step(10)
    assert ph.data.warning.number[mujoco.mjtWarning.mjWARN_BADQVEL] == 1  # left as MuJoCo set them
    ph = blown_up()
    caplog.clear()
    # Logged, not raised: the step goes on, to the plume, which refuses the clock MuJoCo reset.
    with ph.suppress_physics_errors(), pytest.raises(ValueError, match="dt = 0.0: must be finite and > 0"):
        ph.step(10)
    assert "Physics state is invalid. Warning(s) raised: mjWARN_BADQVEL" in caplog.text
    assert ph.data.warning.number[mujoco.mjtWarning.mjWARN_BADQVEL] == 1


def test_a_copied_physics_reads_its_own_state():
    # The accessors hold MuJoCo's structs from _reload_from_data: a copy's are the copy's.
    env = tasks.load("straight", seed=0, scenario=_quick("straight"))
    env.reset()
    ph = env.physics
    twin = ph.copy(share_model=True)
    before = twin.vehicle_position()
    ph.step(10)
    assert twin.vehicle_position().tobytes() == before.tobytes() and twin.vehicle_xy() == tuple(before[:2].tolist())
    assert ph.vehicle_position().tobytes() != before.tobytes() and ph.vehicle_xy() == tuple(ph.vehicle_position()[:2].tolist())
    twin.set_actuators([0.5, 0.1, -0.2])
    assert twin.data.ctrl[:3].tolist() == [0.5, 0.1, -0.2] and ph.data.ctrl[:3].tolist() != [0.5, 0.1, -0.2]
