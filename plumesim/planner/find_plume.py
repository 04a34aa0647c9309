"""Find-Plume: the zigzag search of the operational area (seed paper, sections II and III.A).

The commanded course is ``psi_c = f_dir + sign(eta) * Delta_psi`` with
``eta = 0.5 (Y_max + Y_min) - y`` (section II). ``sign(eta)`` is evaluated when a search leg
starts and again whenever the vehicle reaches a y edge of the area, where it points back
inside: so the legs run edge to edge and reverse at the y edges (evaluated continuously, the
sign would flip at the mid-line and the vehicle would chatter along it). ``Delta_psi`` takes
one of two values: up-flow search moves at ``find_offset_up_deg`` (80 deg, section IV) from
the up-flow direction, i.e. ``Delta_psi_up = 180 - 80 = 100`` deg from ``f_dir``; down-flow
search at ``find_offset_down_deg`` from the down-flow direction. The search switches to
down-flow at X_min and back to up-flow at X_max.

Everything is in the plume frame (x along f_dir, plumesim.planner.frame), where the paper's area
is the rectangle [X_min, X_max] x [Y_min, Y_max]. An area in any other orientation is a convex
polygon there, and the same rules read it where the vehicle is: Y_min and Y_max are the ends of
the polygon's chord across the flow at the vehicle's x (so a leg reverses at whichever edge it
meets), X_min and X_max the up- and down-flow ends of the part of the polygon at least
``find_min_leg_m`` wide. For the paper's rectangle these are its own four numbers. A leg shorter than
``find_min_leg_m`` between two reversals makes no way along the flow (its U-turns drift down with
the current as far as the leg gains): the search then turns along the flow too, as at X_min or X_max.

From the paper's start (500, -250) this heads 100 deg (CCW from +x), toward +y and slightly
up-flow, which is the course that reaches the paper's first detection (452.6, -21.3) at 120 s.
The dual-sensor planner's ``f_dir`` is the x axis (III.A); the baseline's is its measured flow.
"""

from __future__ import annotations

import math

from plumesim.geometry import ConvexArea
from plumesim.planner.context import STAY, Behaviour, PlannerContext, Result
from plumesim.planner.types import FIND_PLUME, PlannerInput

__all__ = ["FindPlume", "searchable_x_range"]


def searchable_x_range(area: ConvexArea, min_width_m: float) -> tuple[float, float]:
    """The x interval over which ``area`` is at least ``min_width_m`` wide across y.

    The width of a convex polygon is a concave, piecewise linear function of x with its breaks at
    the vertices; where the polygon is nowhere that wide, its widest x (both ends).
    """
    xs = sorted({float(x) for x in area.vertices[:, 0]})
    widths = []
    for x in xs:
        lo, hi = area.chord_y(x)
        widths.append(hi - lo)
    best = max(range(len(xs)), key=lambda i: widths[i])
    if widths[best] < min_width_m:
        return (xs[best], xs[best])

    def crossing(i: int, j: int) -> float:
        """Where the width between breaks i (below the minimum) and j (at or above it) reaches it."""
        t = (min_width_m - widths[i]) / (widths[j] - widths[i])
        return xs[i] + t * (xs[j] - xs[i])

    i = best
    while i > 0 and widths[i - 1] >= min_width_m:
        i -= 1
    low = xs[i] if i == 0 else crossing(i - 1, i)
    j = best
    while j < len(xs) - 1 and widths[j + 1] >= min_width_m:
        j += 1
    high = xs[j] if j == len(xs) - 1 else crossing(j + 1, j)
    return (low, high)


class FindPlume(Behaviour):
    """Zigzag over the area at the configured offsets from the (assumed or measured) flow."""

    name = FIND_PLUME
    outcomes = ("detected",)

    def __init__(self, *, area: ConvexArea, find_offset_up_deg: float, find_offset_down_deg: float, min_leg_m: float):
        self.area = area
        """The operational area in the plume frame."""
        self.x_min, self.x_max = searchable_x_range(area, min_leg_m)
        self._x_bounds = area.bounds[0]
        self.delta_up_rad = math.pi - math.radians(find_offset_up_deg)
        self.delta_down_rad = math.radians(find_offset_down_deg)
        self._flow_basis: float | None = None
        self._command_dir: float | None = None
        self.min_leg_m = float(min_leg_m)
        self._reversed_at: tuple[float, float] | None = None

    def y_edges(self, x: float) -> tuple[float, float]:
        """(Y_min, Y_max): the area's chord across the flow at ``x`` (beyond its ends, just inside the nearer).

        "Just inside" by the area's tolerance: at an end that is an edge across the flow, the chord
        is the whole edge even when the turns into the plume frame have tilted it by a rounding."""
        lo, hi = self._x_bounds
        eps = self.area.tolerance_m
        return self.area.chord_y(min(max(x, lo + eps), hi - eps))

    def eta_sign(self, x: float, y: float, previous: int) -> int:
        """sign(eta), eta = 0.5 (Y_max + Y_min) - y at (x, y) (section II); ``previous`` where eta is 0."""
        y_min, y_max = self.y_edges(x)
        eta = 0.5 * (y_max + y_min) - y
        return previous if eta == 0.0 else (1 if eta > 0.0 else -1)

    def heading(self, ctx: PlannerContext) -> float:
        """psi_c = f_dir + sign(eta) * Delta_psi for the current leg (section II)."""
        delta = self.delta_up_rad if ctx.find_mode == "up" else self.delta_down_rad
        return ctx.flow_dir_rad + ctx.find_sign * delta

    def _issue(self, ctx: PlannerContext, reason: str) -> Result:
        self._flow_basis = ctx.flow_dir_rad
        command = ctx.line(self.heading(ctx))
        self._command_dir = command.direction_rad
        return Result(command=command, reason=reason)

    def enter(self, ctx: PlannerContext, inp: PlannerInput) -> Result:
        self._reversed_at = None
        if ctx.find_toward_xy is not None:
            # dual_robust's re-mapping: the legs head across the flow toward the plume just left and
            # reverse within ctx.find_y_window of it, instead of running to the area's edges.
            target_y = ctx.find_toward_xy[1]
            ctx.find_toward_xy = None
            ctx.find_sign = 1 if target_y >= inp.position_xy[1] else -1
            return self._issue(ctx, f"search {ctx.find_mode}-flow toward the plume just left, sign = {ctx.find_sign:+d}")
        ctx.find_sign = self.eta_sign(inp.position_xy[0], inp.position_xy[1], ctx.find_sign)
        return self._issue(ctx, f"search {ctx.find_mode}-flow, sign(eta) = {ctx.find_sign:+d}")

    def step(self, ctx: PlannerContext, inp: PlannerInput) -> Result:
        x, y = inp.position_xy
        if inp.detected:
            ctx.find_y_window = None
            ctx.find_heading_rad = self._command_dir
            ctx.cross_to = None  # Track-In takes its cross direction from this leg
            side = "both" if inp.detect_left and inp.detect_right else ("left" if inp.detect_left else "right")
            return Result(outcome="detected", reason=f"chemical detected by the {side} sensor(s)")
        reasons = []
        if ctx.find_y_window is not None:
            # The re-mapping search reverses at its window's edges, or at the area's where they come first.
            y_min, y_max = self.y_edges(x)
            low, high = max(ctx.find_y_window[0], y_min), min(ctx.find_y_window[1], y_max)
            if (y >= high and ctx.find_sign > 0) or (y <= low and ctx.find_sign < 0):
                ctx.find_sign = -ctx.find_sign
                reasons.append("reached the edge of the re-mapping search: leg reversed")
        else:
            y_min, y_max = self.y_edges(x)
            if y >= y_max or y <= y_min:
                sign = self.eta_sign(x, y, ctx.find_sign)
                if sign != ctx.find_sign:
                    ctx.find_sign = sign
                    reasons.append(f"reached the {'Y_max' if y >= y_max else 'Y_min'} edge: leg reversed")
        short = False
        if reasons:  # a reversal: a leg shorter than find_min_leg_m from the last one's end makes no way along the flow
            short = self._reversed_at is not None and math.dist(self._reversed_at, (x, y)) < self.min_leg_m
            self._reversed_at = (x, y)
        mode = ctx.find_mode
        if ctx.find_mode == "up" and (x <= self.x_min or short):
            ctx.find_mode = "down"
            reasons.append(
                "reached X_min: down-flow search" if not short else "legs shorter than find_min_leg_m: down-flow search"
            )
        elif ctx.find_mode == "down" and (x >= self.x_max or short):
            ctx.find_mode = "up"
            reasons.append("reached X_max: up-flow search" if not short else "legs shorter than find_min_leg_m: up-flow search")
        if ctx.find_mode != mode and ctx.find_y_window is not None:
            ctx.find_y_window = None  # a re-mapping search that swept its band to the end gives way to the whole area
            reasons.append("the re-mapping search's window gives way to the area")
        if reasons:
            return self._issue(ctx, "; ".join(reasons))
        if ctx.drifted(self._flow_basis, ctx.flow_dir_rad):
            return self._issue(ctx, "measured flow direction changed")
        return STAY
