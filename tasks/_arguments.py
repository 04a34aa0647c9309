"""The arguments of the plume-tracing tasks (tasks/plume_tracing.py), checked before anything is built:
``TypeError`` for a wrong type, ``ConfigError`` (a ValueError) naming the argument for a value out of range."""

from __future__ import annotations

import numpy as np

from plumesim.mission.scenarios import Scenario
from plumesim.validation import ConfigError, check_positive
from plumesim.vehicle.config import HYDRODYNAMICS_MODELS, VehicleConfig

__all__ = ["check_arguments", "check_reward", "REWARDS"]

REWARDS = ("outcome", "distance")
"""The reward options: the declaration's outcome only, or with the privileged distance shaping."""


def _is_number(value) -> bool:
    """A real number (int, float or their NumPy kinds), not a bool."""
    return not isinstance(value, bool) and isinstance(value, (int, float, np.integer, np.floating))


def check_arguments(time_limit, environment_kwargs, hydrodynamics, scenario, max_current_mps, timestep_s) -> None:
    """The keyword arguments of a task, before anything is built: TypeError for a wrong type,
    ConfigError (a ValueError) for a value out of range."""
    if time_limit is not None:
        if not _is_number(time_limit):
            raise TypeError(f"time_limit = {time_limit!r}: must be a number of seconds (or None for the scenario's)")
        check_positive("tasks.load", "time_limit", time_limit)
    if environment_kwargs is not None and not isinstance(environment_kwargs, dict):
        raise TypeError(f"environment_kwargs = {environment_kwargs!r}: must be a dict (or None)")
    if not isinstance(hydrodynamics, str):
        raise TypeError(f"hydrodynamics = {hydrodynamics!r}: must be a str, 'prestero' or 'mujoco'")
    if hydrodynamics not in HYDRODYNAMICS_MODELS:
        raise ConfigError("tasks.load.hydrodynamics", hydrodynamics, "must be 'prestero' or 'mujoco'")
    if scenario is not None and not isinstance(scenario, Scenario):
        raise TypeError(f"scenario = {scenario!r}: must be a plumesim.mission.scenarios.Scenario (or None)")
    if not _is_number(max_current_mps):
        raise TypeError(f"max_current_mps = {max_current_mps!r}: must be a number (m/s)")
    check_positive("tasks.load", "max_current_mps", max_current_mps)
    if not _is_number(timestep_s):
        raise TypeError(f"timestep_s = {timestep_s!r}: must be a number of seconds (the physics step)")
    try:
        VehicleConfig(timestep_s=float(timestep_s))  # its range, and a whole number of steps a control step
    except ConfigError as exc:
        raise ConfigError("tasks.load.timestep_s", timestep_s, f"must be a step VehicleConfig takes ({exc})") from None


def check_reward(reward) -> None:
    """``reward`` is one of :data:`REWARDS`: TypeError for a non-string, ConfigError otherwise."""
    if not isinstance(reward, str):
        raise TypeError(f"reward = {reward!r}: must be a str, one of {', '.join(map(repr, REWARDS))}")
    if reward not in REWARDS:
        raise ConfigError("tasks.load.reward", reward, f"must be one of {', '.join(map(repr, REWARDS))}")
