"""The planners: the dual-sensor moth-inspired strategy of Tian, Li and Zhang (2015), the
flow-sensor baseline of Li et al. (2006), ``dual_robust``, a dual-sensor strategy past the
paper (plumesim.planner.robust), and ``infotaxis``, a Bayesian searcher (plumesim.planner.infotaxis).

Both are called every 0.1 s with a :class:`PlannerInput` and answer a :class:`PlannerOutput`
whose ``command`` (a :class:`~plumesim.gnc.guidance.LineCommand` or
:class:`~plumesim.gnc.guidance.PolygonCommand`) the host hands to
:class:`~plumesim.gnc.guidance.LineOfSightGuidance` when ``new_command`` is set::

    planner = make_planner("dual")
    out = planner.step(PlannerInput(time_s=0.0, position_xy=(500.0, -250.0), heading_rad=0.0,
                                    c_left=0.0, c_right=0.0, detect_left=False, detect_right=False))
    guidance.set_command(out.command)

``planner.log`` records every decision (``planner.log.to_dict()`` is JSON-ready).
"""

from __future__ import annotations

from plumesim.planner.blind import BlindConfig, BlindPlanner
from plumesim.planner.config import FlowMothConfig, FlowSensorConfig, PlannerConfig
from plumesim.planner.flow_moth import FLOW_TRANSITIONS, FlowSensor, FlowSensorPlanner
from plumesim.planner.fsm import DUAL_TRANSITIONS, BasePlanner, Coordinator, DualSensorPlanner
from plumesim.planner.infotaxis import INFOTAXIS_TRANSITIONS, InfotaxisConfig, InfotaxisPlanner
from plumesim.planner.robust import ROBUST_TRANSITIONS, RobustDualPlanner, RobustPlannerConfig
from plumesim.planner.types import (
    BEHAVIOURS,
    DECLARE_SOURCE,
    FIND_PLUME,
    REACQUIRE,
    RETURN,
    TRACK_IN,
    TRACK_OUT,
    VERIFY,
    PlannerInput,
    PlannerLog,
    PlannerOutput,
)

__all__ = [
    "PlannerConfig",
    "RobustPlannerConfig",
    "FlowMothConfig",
    "FlowSensorConfig",
    "BlindConfig",
    "BlindPlanner",
    "InfotaxisConfig",
    "InfotaxisPlanner",
    "INFOTAXIS_TRANSITIONS",
    "PlannerInput",
    "PlannerOutput",
    "PlannerLog",
    "DualSensorPlanner",
    "RobustDualPlanner",
    "FlowSensorPlanner",
    "FlowSensor",
    "BasePlanner",
    "Coordinator",
    "DUAL_TRANSITIONS",
    "ROBUST_TRANSITIONS",
    "FLOW_TRANSITIONS",
    "BEHAVIOURS",
    "FIND_PLUME",
    "TRACK_IN",
    "TRACK_OUT",
    "REACQUIRE",
    "DECLARE_SOURCE",
    "VERIFY",
    "RETURN",
    "STRATEGIES",
    "PLANNERS",
    "make_planner",
    "config_class",
]

PLANNERS = {
    "dual": DualSensorPlanner,
    "dual_robust": RobustDualPlanner,
    "flow": FlowSensorPlanner,
    "blind": BlindPlanner,
    "infotaxis": InfotaxisPlanner,
}
"""Every strategy by name: the paper's (``dual``), the one past it (``dual_robust``), the flow-sensor
baseline (``flow``), the baseline that declares without sensing (``blind``) and the Bayesian
searcher (``infotaxis``, plumesim.planner.infotaxis)."""
STRATEGIES = tuple(PLANNERS)


def make_planner(strategy: str = "dual", config=None) -> BasePlanner:
    """A planner by name, with its default config or ``config``.

    Args:
        strategy: one of :data:`STRATEGIES` (``'dual'``, ``'dual_robust'``, ``'flow'``, ``'blind'``).
        config: the planner's config (of :func:`config_class`), or None for its default.

    Returns:
        The planner, reset and ready for its first step.

    Raises:
        ValueError: an unknown strategy.
        TypeError: a config that is not of the strategy's config class.
    """
    if strategy not in PLANNERS:
        raise ValueError(f"strategy = {strategy!r}: must be one of {', '.join(map(repr, STRATEGIES))}")
    return PLANNERS[strategy](config)


def config_class(strategy: str):
    """The config class of a strategy's planner.

    Args:
        strategy: one of :data:`STRATEGIES`.

    Returns:
        The class: PlannerConfig, RobustPlannerConfig, FlowMothConfig or BlindConfig.

    Raises:
        ValueError: an unknown strategy.
    """
    if strategy not in PLANNERS:
        raise ValueError(f"strategy = {strategy!r}: must be one of {', '.join(map(repr, STRATEGIES))}")
    return PLANNERS[strategy].config_class
