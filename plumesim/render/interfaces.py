"""What the renderer reads of a mission, as typed interfaces (no ``getattr`` with defaults).

A ``tasks`` environment's task (``env.task``, tasks.plume_tracing.PlumeTracing) is a
:class:`RenderedTask`; the policy (plumesim.mission.policy.PlannerPolicy) a
:class:`RenderedPolicy`. A plume is drawn when it is a :class:`ParticlePlume` (the Lagrangian
plume is); a user's field that is not (any ``sample(points)`` field) is flown but not drawn.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Protocol, runtime_checkable

import numpy as np

if TYPE_CHECKING:
    from plumesim.mission.scenarios import Scenario
    from plumesim.planner.fsm import BasePlanner
    from plumesim.planner.types import PlannerOutput

__all__ = ["ParticlePlume", "RenderedTask", "RenderedPolicy"]


@runtime_checkable
class ParticlePlume(Protocol):
    """A plume of particles: their positions, their ages and the plume clock those ages hold for."""

    @property
    def positions(self) -> np.ndarray: ...

    @property
    def ages(self) -> np.ndarray: ...

    ages_time_s: float


class RenderedTask(Protocol):
    """The task of a mission: its scenario (sensors, depth, area), the true source and the declaration."""

    scenario: Scenario
    source_xy: tuple[float, float]
    success_radius_m: float
    declared_xy: tuple[float, float] | None


class RenderedPolicy(Protocol):
    """The policy of a mission: its planner (whose log holds L_T and the centreline fits) and its last output."""

    planner: BasePlanner
    last_output: PlannerOutput | None
