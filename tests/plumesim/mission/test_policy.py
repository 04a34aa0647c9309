"""PlannerPolicy's and the point vehicle's argument checks: refused before anything is built."""

import pytest

from plumesim.mission.kinematic import run_kinematic_mission
from plumesim.mission.policy import PlannerPolicy
from plumesim.validation import ConfigError


def test_an_unknown_strategy_is_refused_naming_the_strategies():
    with pytest.raises(ValueError, match=r"strategy = 'dul': must be one of 'dual', 'dual_robust', 'flow', 'blind'"):
        PlannerPolicy("dul")


def test_a_scenario_that_is_not_one_is_refused():
    with pytest.raises(TypeError, match=r"scenario = 'straight': must be a plumesim.mission.scenarios.Scenario"):
        PlannerPolicy("dual", scenario="straight")


@pytest.mark.parametrize("seed", [-1, 2**32])
def test_the_point_vehicle_takes_the_seeds_every_mission_takes(seed):
    with pytest.raises(ConfigError, match=rf"run_kinematic_mission\.seed = {seed}: must be an integer seed in \[0, 4294967295\]"):
        run_kinematic_mission("straight", "dual", seed=seed)
