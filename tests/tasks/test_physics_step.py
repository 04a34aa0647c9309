"""The physics step of a task (``tasks.load(..., timestep_s=...)``, ``--set vehicle.timestep_s``): ten
substeps of 0.01 s a 0.1 s control step by default, other steps that divide it on request."""

import dataclasses

import numpy as np
import pytest

import tasks
from plumesim.evaluation.batch import MissionSpec
from plumesim.mission.registry import get_scenario
from plumesim.mission.runners import _mujoco_configs, mujoco_runner
from plumesim.validation import ConfigError

QUICK = dataclasses.replace(get_scenario("straight"), spin_up_s=30.0, allow_short_spin_up=True)


def _fly(n, **kwargs):
    """``n`` control steps of cruise with a little rudder: the positions and the physics clock."""
    env = tasks.load("straight", seed=3, scenario=QUICK, **kwargs)
    env.reset()
    track = []
    for _ in range(n):
        ts = env.step(np.array([0.4, 0.1, 0.0, 0.0, 0.0, 0.0]))
        track.append(ts.observation["position"].copy())
    return env, np.array(track)


def test_the_default_step_is_ten_substeps_and_naming_it_changes_nothing():
    default, track = _fly(30)
    named, same = _fly(30, timestep_s=0.01)
    assert default.physics.timestep() == named.physics.timestep() == 0.01
    assert default.physics.data.time == pytest.approx(3.0, abs=1e-9)
    np.testing.assert_array_equal(track, same)  # bit for bit


def test_a_coarser_step_keeps_the_control_clock_and_moves_the_vehicle_alike():
    env, coarse = _fly(30, timestep_s=0.02)
    _, fine = _fly(30)
    assert env.physics.timestep() == 0.02
    # five substeps a control step: 3 s after 30 steps (ten substeps of 0.02 s would make it 6 s)
    assert env.physics.data.time == pytest.approx(3.0, abs=1e-9)
    assert not np.array_equal(coarse, fine)  # another integration...
    np.testing.assert_allclose(coarse, fine, atol=0.03)  # ...of the same 5 m of cruise, within 3 cm


def test_the_mujoco_runner_takes_vehicle_timestep_s():
    spec = MissionSpec(task="straight", strategy="dual", seed=0, overrides=(("vehicle.timestep_s", 0.02),))
    assert _mujoco_configs(spec)["timestep_s"] == 0.02
    assert _mujoco_configs(MissionSpec(task="straight", strategy="dual", seed=0))["timestep_s"] == 0.01
    short = (
        ("scenario.spin_up_s", 10.0),
        ("scenario.allow_short_spin_up", True),
        ("scenario.time_limit_s", 2.0),
        ("vehicle.timestep_s", 0.02),
    )
    row = mujoco_runner(MissionSpec(task="straight", strategy="dual", seed=0, overrides=short), make_env=tasks.load)
    assert row["sim_time_s"] == pytest.approx(2.0)
    with pytest.raises(ConfigError, match=r"VehicleConfig\.timestep_s = 0\.05: must be in \[0\.0005, 0\.02\]"):
        _mujoco_configs(dataclasses.replace(spec, overrides=(("vehicle.timestep_s", 0.05),)))
    with pytest.raises(ConfigError, match=r"the MuJoCo runner knows vehicle\.hydrodynamics and vehicle\.timestep_s only"):
        _mujoco_configs(dataclasses.replace(spec, overrides=(("vehicle.max_fin_deg", 25.0),)))
