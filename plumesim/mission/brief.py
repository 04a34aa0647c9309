"""The mission brief: what a planner is told of a mission, and the planner configs made from it.

A planner knows the operational area, its speed and depth, and a prior of the flow direction f_dir
(section III.A); nothing else of the scenario. :func:`mission_brief` takes those from a
:class:`~plumesim.mission.scenarios.Scenario`, :func:`planner_config_for_brief` puts them into a
planner's config, and :func:`brief_array` / :func:`brief_from_array` are the brief as the ``tasks``
observations carry it (``area``, ``flow_dir_prior``, ``mission_speed``, ``mission_depth``), so that a
learning agent is told exactly what a planner is.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from plumesim.mission.scenarios import Scenario
from plumesim.planner import config_class
from plumesim.validation import ConfigError

__all__ = [
    "MISSION_FIELDS",
    "mission_brief",
    "planner_config_for_brief",
    "planner_config_for_scenario",
    "brief_array",
    "brief_from_array",
    "first_search_heading_deg",
]

MISSION_FIELDS = ("area_x_m", "area_y_m", "area_rotation_deg", "speed_mps", "depth_m", "assumed_flow_dir_deg")
"""The mission brief, the quantities a planner config repeats: the hosts take them from the scenario
(:func:`planner_config_for_scenario`, :func:`mission_brief`), so the scenario is their one source."""
_BRIEF_SOURCE = {"assumed_flow_dir_deg": "flow_dir_prior_deg"}
"""The scenario attribute of a brief field whose name differs (the planner's f_dir is the scenario's prior)."""


def mission_brief(scenario: Scenario) -> dict[str, object]:
    """What a planner is told of a mission: the area, the speed, the depth and the prior f_dir.

    Args:
        scenario: the mission's scenario.

    Returns:
        :data:`MISSION_FIELDS` to their values, by the planner config's field names.
    """
    return {name: getattr(scenario, _BRIEF_SOURCE.get(name, name)) for name in MISSION_FIELDS}


def planner_config_for_brief(brief, strategy: str, config=None):
    """The planner config of a strategy with the mission brief's values.

    Args:
        brief: the :data:`MISSION_FIELDS` by name (:func:`mission_brief`).
        strategy: one of plumesim.planner.STRATEGIES.
        config: a config of the strategy's class, or None for its defaults.

    Returns:
        The config with the brief's area, speed, depth and f_dir.

    Raises:
        ConfigError: ``config`` sets one of them to a value other than both the brief's and its
            class's default (the scenario is their one source).
        ValueError: an unknown strategy.
    """
    cls = config_class(strategy)
    cfg = config if config is not None else cls()
    default = cls()
    for name in MISSION_FIELDS:
        value, wanted = getattr(cfg, name), brief[name]
        if value != wanted and value != getattr(default, name):
            where = _BRIEF_SOURCE.get(name, name)
            hint = "current_dir_deg and flow_dir_prior_error_deg" if name in _BRIEF_SOURCE else where
            raise ConfigError(
                f"{type(cfg).__name__}.{name}", value, f"is the scenario's ({wanted!r}): set Scenario.{hint} instead"
            )
    changes = {name: brief[name] for name in MISSION_FIELDS if getattr(cfg, name) != brief[name]}
    return dataclasses.replace(cfg, **changes) if changes else cfg


def planner_config_for_scenario(scenario: Scenario, strategy: str, config=None):
    """:func:`planner_config_for_brief` with the brief of a scenario.

    Args:
        scenario: the mission's scenario; a random one gives its area, speed and depth, with the
            prior f_dir of its own, undrawn geometry.
        strategy: one of plumesim.planner.STRATEGIES.
        config: a config of the strategy's class, or None for its defaults.

    Returns:
        The config with the scenario's area, speed, depth and f_dir.

    Raises:
        ConfigError: ``config`` contradicts the scenario (see :func:`planner_config_for_brief`).
        ValueError: an unknown strategy.
    """
    return planner_config_for_brief(mission_brief(scenario), strategy, config)


def brief_array(scenario: Scenario) -> np.ndarray:
    """The brief as the observations carry it.

    Args:
        scenario: the mission's scenario.

    Returns:
        One float64 array of 8: the area's x_min, x_max, y_min, y_max (m) and its turn about the
        world origin (rad), the prior f_dir (rad), the speed (m/s) and the depth (m).
    """
    (x0, x1), (y0, y1) = scenario.area_x_m, scenario.area_y_m
    turn, prior = math.radians(scenario.area_rotation_deg), math.radians(scenario.flow_dir_prior_deg)
    return np.array([x0, x1, y0, y1, turn, prior, scenario.speed_mps, scenario.depth_m], dtype=np.float64)


def brief_from_array(area, flow_dir_prior_rad: float, speed_mps: float, depth_m: float) -> dict:
    """The brief from its observations, the parts of :func:`brief_array`.

    Args:
        area: the area's x_min, x_max, y_min, y_max (m) and turn (rad).
        flow_dir_prior_rad: the prior f_dir (rad).
        speed_mps: the mission speed (m/s).
        depth_m: the mission depth (m).

    Returns:
        :data:`MISSION_FIELDS` to their values.
    """
    x0, x1, y0, y1, turn = (float(v) for v in area)
    return {
        "area_x_m": (x0, x1),
        "area_y_m": (y0, y1),
        "area_rotation_deg": math.degrees(turn),
        "speed_mps": float(speed_mps),
        "depth_m": float(depth_m),
        "assumed_flow_dir_deg": math.degrees(float(flow_dir_prior_rad)),
    }


def first_search_heading_deg(scenario: Scenario) -> float:
    """The first Find-Plume course from the scenario's start, so that a start on it wastes no turn.

    Args:
        scenario: the mission's scenario.

    Returns:
        ``f_dir + sign(eta) Delta_psi_up`` (section II) of the default planner, with the scenario's
        prior f_dir (deg, world).
    """
    from plumesim.planner.config import PlannerConfig
    from plumesim.planner.find_plume import FindPlume
    from plumesim.planner.frame import PlumeFrame

    planner = PlannerConfig()
    frame = PlumeFrame(math.radians(scenario.flow_dir_prior_deg))
    find = FindPlume(
        area=scenario.area.transformed(frame.to_plume),
        find_offset_up_deg=planner.find_offset_up_deg,
        find_offset_down_deg=planner.find_offset_down_deg,
        min_leg_m=planner.find_min_leg_m,
    )
    x, y = frame.to_plume(scenario.start_xy)
    heading = find.delta_up_rad * find.eta_sign(x, y, 1)
    return math.degrees(frame.heading_to_world(heading))
