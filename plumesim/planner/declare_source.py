"""Declare-Source (seed paper, section III.E, eq. 5-6), the baseline's rule, and the Return leg.

Declare-Source activates when a new candidate point appears: an LCDP-S for the dual-sensor
planner (when Reacquire-Plume ends with one), an LCDP for the baseline (when Track-In loses
the plume). It takes no time: it either declares (outcome 'declared', then the Return leg
to (0, 0) of section IV) or hands over at once ('not_declared').

- :class:`LcdpSClusterRule` (dual): the most-left LCDP-S and its right neighbours, N_D in all
  counting itself, within D_D along the local x axis (CL_dir - 180 deg); the estimate is
  x_s = x_min, y_s = (y_max + y_min)/2 of those N_D points in the local frame (eq. 5-6).
- :class:`LcdpUpflowRule` (baseline, Farrell, Pang and Li): the three most up-flow LCDPs within
  4 m along the measured flow; the estimate is the most up-flow one.
Both use the current direction estimate to lay out the local frame.
"""

from __future__ import annotations

import dataclasses
import math
from typing import ClassVar

from plumesim.planner.context import Behaviour, PlannerContext, Result
from plumesim.planner.estimation import SOURCE_ESTIMATORS as ESTIMATORS
from plumesim.planner.estimation import upflow_cluster
from plumesim.planner.types import DECLARE_SOURCE, RETURN, PlannerInput

__all__ = ["ESTIMATORS", "Declaration", "LcdpSClusterRule", "LcdpUpflowRule", "DeclareSource", "Return"]


@dataclasses.dataclass(frozen=True)
class Declaration:
    """A rule's verdict: the estimate and the points it came from, or why not."""

    declared: bool
    reason: str
    estimate_xy: tuple[float, float] | None = None
    points_xy: tuple[tuple[float, float], ...] = ()
    span_m: float | None = None


@dataclasses.dataclass(frozen=True)
class _ClusterRule:
    """The shared shape of both rules: cluster the most up-flow ``n`` points, then estimate from them."""

    n: int
    span_m: float
    estimator: str = "eq56"
    """A key of ESTIMATORS."""
    label: ClassVar[str] = ""
    points_attr: ClassVar[str] = ""
    """Which of the context's point lists the rule reads."""

    def __post_init__(self):
        if self.estimator not in ESTIMATORS:
            raise ValueError(f"estimator = {self.estimator!r}: must be one of {', '.join(map(repr, ESTIMATORS))}")

    def __call__(self, ctx: PlannerContext) -> Declaration:
        points = getattr(ctx, self.points_attr)
        cluster = upflow_cluster(points, ctx.reference_dir_rad, self.n, self.span_m)
        if not cluster.ok:
            return Declaration(False, f"{len(points)} {self.label}: {cluster.status}")
        chosen = tuple(points[i] for i in cluster.indices)
        estimate = ESTIMATORS[self.estimator](chosen, ctx.reference_dir_rad)
        if not estimate.ok:
            return Declaration(False, f"estimate {estimate.status}")
        return Declaration(
            True,
            f"{self.n} {self.label} within {cluster.span_m:.2f} m < {self.span_m:g} m",
            estimate.xy,
            chosen,
            cluster.span_m,
        )


class LcdpSClusterRule(_ClusterRule):
    """Section III.E with eq. 5-6 or the most-left LCDP-S (the paper: N_D = 4, D_D = 20 m)."""

    label = "LCDP-S"
    points_attr = "lcdp_s"


@dataclasses.dataclass(frozen=True)
class LcdpUpflowRule(_ClusterRule):
    """Farrell, Pang and Li: the first three LCDPs within 4 m along the flow; the most up-flow is the source."""

    estimator: str = "most_left"
    label = "LCDPs"
    points_attr = "lcdps"


class DeclareSource(Behaviour):
    """Apply a declaration rule; never stays active."""

    name = DECLARE_SOURCE
    outcomes = ("declared", "not_declared")

    def __init__(self, rule: _ClusterRule):
        self.rule = rule

    def enter(self, ctx: PlannerContext, inp: PlannerInput) -> Result:
        verdict = self.rule(ctx)
        if not verdict.declared:
            return Result(outcome="not_declared", reason=verdict.reason)
        ctx.source_estimate_xy = verdict.estimate_xy
        ctx.log.declare(
            ctx.time_s,
            verdict.estimate_xy,
            verdict.points_xy,
            verdict.span_m,
            type(self.rule).__name__,
            estimator=self.rule.estimator,
            cl_dir_rad=ctx.reference_dir_rad,
            lcdp_s_all=ctx.lcdp_s,
        )
        x, y = ctx.world(verdict.estimate_xy)
        return Result(outcome="declared", reason=f"{verdict.reason}: source at ({x:.2f}, {y:.2f})")

    def step(self, ctx: PlannerContext, inp: PlannerInput) -> Result:
        raise RuntimeError("DeclareSource is instantaneous: it decides in enter()")


class Return(Behaviour):
    """After the declaration: a line toward the mission's return point (section IV: (0, 0))."""

    name = RETURN
    outcomes = ()

    def __init__(self, *, return_xy=(0.0, 0.0)):
        self.return_xy = (float(return_xy[0]), float(return_xy[1]))

    def enter(self, ctx: PlannerContext, inp: PlannerInput) -> Result:
        x, y = inp.position_xy
        direction = math.atan2(self.return_xy[1] - y, self.return_xy[0] - x)
        rx, ry = ctx.world(self.return_xy)
        return Result(command=ctx.line(direction), reason=f"return to ({rx:g}, {ry:g})")

    def step(self, ctx: PlannerContext, inp: PlannerInput) -> Result:
        return Result()
