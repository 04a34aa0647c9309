"""Issue 12, the task's boundaries: arguments refused before anything is built, actions clipped
as documented, user fields checked where the physics reads them, the area margin, the surface."""

import dataclasses
import math
import types

import numpy as np
import pytest

import tasks
from plumesim.fields.flow import UniformFlow
from plumesim.mission.registry import get_scenario
from plumesim.validation import ConfigError
from tasks import plume_tracing


def _quick(name="straight", **changes):
    return dataclasses.replace(get_scenario(name), spin_up_s=changes.pop("spin_up_s", 20.0), allow_short_spin_up=True, **changes)


@pytest.mark.parametrize(
    "kwargs, error, match",
    [
        (dict(seed=-1), ConfigError, r"tasks.load.seed = -1: must be an integer seed in \[0, 4294967295\]"),
        (dict(seed=2**32), ConfigError, r"tasks.load.seed = 4294967296: must be an integer seed"),
        (dict(seed=1.5), TypeError, r"seed = 1.5: must be an integer"),
        (dict(seed="3"), TypeError, r"seed = '3': must be an integer"),
        (dict(seed=True), TypeError, r"seed = True: must be an integer"),
        (dict(time_limit=float("nan")), ConfigError, r"tasks.load.time_limit = nan: must be finite"),
        (dict(time_limit=float("inf")), ConfigError, r"tasks.load.time_limit = inf: must be finite"),
        (dict(time_limit=0), ConfigError, r"tasks.load.time_limit = 0: must be > 0"),
        (dict(time_limit=-5.0), ConfigError, r"tasks.load.time_limit = -5.0: must be > 0"),
        (dict(time_limit="60"), TypeError, r"time_limit = '60': must be a number"),
        (dict(hydrodynamics=1), TypeError, r"hydrodynamics = 1: must be a str"),
        (dict(hydrodynamics="fluid"), ConfigError, r"hydrodynamics = 'fluid': must be 'prestero' or 'mujoco'"),
        (dict(scenario="straight"), TypeError, r"scenario = 'straight': must be a plumesim.mission.scenarios.Scenario"),
        (dict(environment_kwargs=[("n_sub_steps", 2)]), TypeError, r"environment_kwargs = .*: must be a dict"),
        (dict(plume=np.zeros(3)), TypeError, r"plume = .*: must implement the field protocol"),
        (dict(flow="uniform"), TypeError, r"flow = 'uniform': must implement the field protocol"),
        (dict(max_current_mps=0.0), ConfigError, r"max_current_mps = 0.0: must be > 0"),
        (
            dict(timestep_s=0.03),
            ConfigError,
            r"tasks\.load\.timestep_s = 0\.03: must be a step VehicleConfig takes "
            r"\(VehicleConfig\.timestep_s = 0\.03: must be in \[0\.0005, 0\.02\]\)",
        ),
        (dict(timestep_s=0.015), ConfigError, r"tasks\.load\.timestep_s = 0\.015: .*whole multiple of timestep_s = 0\.015"),
        (dict(timestep_s=True), TypeError, r"timestep_s = True: must be a number of seconds"),
        (dict(timestep_s="0.02"), TypeError, r"timestep_s = '0\.02': must be a number of seconds"),
    ],
)
def test_load_refuses_bad_arguments_before_building(monkeypatch, kwargs, error, match):
    built = []
    monkeypatch.setattr(plume_tracing, "_scene_physics", lambda *a, **k: built.append(a))
    with pytest.raises(error, match=match):
        tasks.load("straight", **kwargs)
    assert not built  # refused before the model (or a plume) was built


def test_load_refuses_a_task_name_of_the_wrong_type():
    with pytest.raises(TypeError, match=r"task_name = 3: must be a str"):
        tasks.load(3)


def test_actions_outside_their_range_are_clipped_and_the_declaration_taken_as_given():
    def run(action, n=30):
        env = tasks.load("straight", seed=0, scenario=_quick())
        env.reset()
        for _ in range(n):
            ts = env.step(action)
        return env, ts

    env_big, _ = run(np.array([5.0, -7.0, 3.0, 0.4, 0.0, 0.0]))
    np.testing.assert_array_equal(env_big.physics.data.ctrl[:3], [1.0, -1.0, 1.0])
    env_one, _ = run(np.array([1.0, -1.0, 1.0, -3.0, 0.0, 0.0]))  # a flag below 0: no declaration
    np.testing.assert_array_equal(env_big.physics.data.qpos, env_one.physics.data.qpos)  # clipped: the same flight
    assert env_one.task.declared_xy is None
    env, ts = run(np.array([0.3, 0.0, 0.0, 2.0, 900.0, -1e4]), n=1)  # flag above 1 declares; x, y unclipped
    assert ts.last() and ts.discount == 0.0 and ts.reward == 0.0
    assert env.task.declared_xy == (900.0, -1e4) and env.task.end_reason == "declared"
    with pytest.raises(ValueError, match="action = .*must be 6 finite numbers"):
        env.reset()
        env.step(np.array([np.nan, 0, 0, 0, 0, 0]))


def test_leaving_the_area_by_more_than_the_margin_truncates():
    # From the corner (500, -250) heading -45 deg: 2 m/s through the water plus 0.5 m/s current
    # along +x, about 2.4 m/s away from the area; 5 m outside after about 2.1 s.
    scn = _quick(start_heading_deg=-45.0, area_margin_m=5.0)
    env = tasks.load("straight", seed=0, scenario=scn)
    env.reset()
    action = np.array([0.35, 0.0, 0.0, 0.0, 0.0, 0.0])
    outside = []  # how far outside the area the vehicle is after each control step (m)
    for k in range(200):
        ts = env.step(action)
        outside.append(scn.outside_area_m(ts.observation["position"][:2]))
        if ts.last():
            break
    assert ts.last() and ts.discount == 1.0  # a truncation, not a termination
    assert env.task.end_reason == "left_area" and "area_margin_m = 5 m" in env.task.end_detail
    # the truncation comes on the first control step more than the margin outside, not before or after
    assert outside[-1] > 5.0 and max(outside[:-1]) <= 5.0
    # the observation's clock is the steps flown, and the crossing comes after 16-28 of them (1.6-2.8 s)
    assert float(ts.observation["time"][0]) == pytest.approx(0.1 * len(outside), abs=1e-9)
    assert len(outside) in range(16, 29)
    assert scn.outside_area_m(ts.observation["position"][:2]) == pytest.approx(5.0, abs=0.3)
    env.reset()
    assert env.task.end_reason is None
    # the time limit ends an episode with its own reason (the one the mission summary gives)
    short = tasks.load("straight", seed=0, scenario=_quick(), time_limit=0.3)
    ts = short.reset()
    while not ts.last():
        ts = short.step(np.zeros(6))
    assert ts.discount == 1.0 and short.task.end_reason == "time_limit" and short.task.end_detail is None
    # the default margin (100 m) lets the same vehicle go on
    env = tasks.load("straight", seed=0, scenario=_quick(start_heading_deg=-45.0))
    env.reset()
    for _ in range(30):
        assert not env.step(action).last()
    assert get_scenario("straight").area_margin_m == 100.0


class _Field:
    """A user field whose sample returns ``value`` (callable of the points)."""

    def __init__(self, value):
        self.value = value

    def reset(self, rng):
        pass

    def step(self, t, dt):
        pass

    def sample(self, points):
        return self.value(np.asarray(points))


@pytest.mark.parametrize(
    "value, match",
    [
        (lambda p: np.full(len(p), np.nan), r"plume field _Field.sample returned \[nan, nan\]: concentrations must be finite"),
        (lambda p: np.full(len(p), np.inf), r"concentrations must be finite"),
        (lambda p: np.array([0.5, -1e-3]), r"plume field _Field.sample returned \[0.5, -0.001\]: concentrations must be >= 0"),
        (lambda p: np.ones((len(p), 1)), r"returned shape \(2, 1\) for 2 point\(s\): must be \(2,\) concentrations"),
        (lambda p: 0.5, r"returned shape \(\) for 2 point\(s\)"),
    ],
)
def test_a_bad_user_plume_is_refused_with_its_name(value, match):
    env = tasks.load("straight", seed=0, plume=_Field(value), scenario=_quick())
    with pytest.raises(ValueError, match=match):
        env.reset()


@pytest.mark.parametrize(
    "value, match",
    [
        (lambda p: np.full((len(p), 3), np.nan), r"flow field _Field.sample returned .*: velocities must be finite"),
        (lambda p: np.zeros(3), r"flow field _Field.sample returned shape \(3,\) for 1 point\(s\): must be \(1, 3\)"),
        (lambda p: np.tile([12.0, 0.0, 0.0], (len(p), 1)), r"a current of 12 m/s: must be at most 10 m/s"),
    ],
)
def test_a_bad_user_current_is_refused_with_its_name(value, match):
    env = tasks.load("straight", seed=0, flow=_Field(value), plume=_Field(lambda p: np.zeros(len(p))), scenario=_quick())
    with pytest.raises(ValueError, match=match):
        env.reset()


def test_the_current_bound_is_a_parameter():
    flow = UniformFlow((3.0, 0.0, 0.0))
    plume = _Field(lambda p: np.zeros(len(p)))
    env = tasks.load("straight", seed=0, flow=flow, plume=plume, scenario=_quick(), max_current_mps=2.0)
    with pytest.raises(ValueError, match=r"flow field UniformFlow.sample returned a current of 3 m/s: must be at most 2 m/s"):
        env.reset()
    env = tasks.load("straight", seed=0, flow=flow, plume=plume, scenario=_quick())
    env.reset()
    np.testing.assert_allclose(env.physics.true_current(), [3.0, 0.0, 0.0])


def test_full_climb_in_the_task_stays_at_the_surface():
    env = tasks.load("straight", seed=0, plume=_Field(lambda p: np.zeros(len(p))), scenario=_quick())
    env.reset()
    z = []
    for _ in range(600):  # 60 s of full thrust and full rise from 10 m
        ts = env.step(np.array([1.0, 0.0, -1.0, 0.0, 0.0, 0.0]))
        z.append(-ts.observation["depth"][0])
    z = np.array(z)
    assert z.max() < 0.5 and z[-100:].min() > -0.5  # at the surface, not above it
    assert math.isclose(env.physics.depth(), -env.physics.vehicle_position()[2])


class _FullAhead:
    """A policy that only drives ahead (no planner decisions): the recorder reads its log and output."""

    def __init__(self):
        from plumesim.planner import PlannerLog, PlannerOutput

        self.planner = types.SimpleNamespace(log=PlannerLog())
        self.last_output = PlannerOutput(
            command=None, new_command=False, behaviour="find_plume", declared=False, source_estimate_xy=None
        )

    def __call__(self, time_step):
        return np.array([0.35, 0.0, 0.0, 0.0, 0.0, 0.0])


def test_the_mission_summary_says_why_it_ended():
    from plumesim.mission.missions import run_mission

    env = tasks.load("straight", seed=0, scenario=_quick(start_heading_deg=-45.0, area_margin_m=5.0))
    summary, _ = run_mission(env, _FullAhead(), task="straight", strategy="dual", seed=0)
    assert summary["end_reason"].startswith("left_area: ") and "area_margin_m = 5 m" in summary["end_reason"]
    assert summary["sim_time_s"] < 3.0 and not summary["declared"]


def test_the_action_clip_on_floats_is_numpys_clip_bit_for_bit():
    """``before_step`` clips the actuator commands as floats: the bits of ``np.clip(action[:3], -1, 1)``
    for signed zeros, subnormals and values at, just inside and beyond both bounds."""
    env = tasks.load("straight", seed=0, scenario=_quick())
    env.reset()
    values = [-0.0, 0.0, 5e-324, -5e-324, 1.0, -1.0, 1.0000000000000002, -0.9999999999999999, 0.3, -7.0, 1e300, -1e300]
    rng = np.random.default_rng(2)
    for _ in range(300):
        action = np.array([*rng.choice(values, 3), 0.0, 0.0, 0.0])
        env.task.before_step(action, env.physics)
        want = np.clip(action[:3], -1.0, 1.0)
        assert env.physics.data.ctrl[:3].tobytes() == want.tobytes(), action


def test_the_scene_is_compiled_once_and_each_environment_has_its_own_model(monkeypatch):
    calls = []
    build = plume_tracing.get_model_and_assets
    monkeypatch.setattr(plume_tracing, "get_model_and_assets", lambda *a: calls.append(a) or build(*a))
    plume_tracing._compiled_scene.cache_clear()
    a, b = tasks.load("straight", seed=0), tasks.load("straight", seed=1, scenario=_quick())
    assert len(calls) == 1  # one build and compile for the two
    assert a.physics.model.ptr is not b.physics.model.ptr
    a.physics.model.geom_rgba[0, 0] = 0.25  # a change to one environment's model stays there
    assert b.physics.model.geom_rgba[0, 0] != 0.25
    plume_tracing._compiled_scene.cache_clear()
