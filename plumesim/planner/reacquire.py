"""Reacquire-Plume (seed paper, section III.D): a rectangle around the LCDP, aligned with CL_dir.

Geometry (local frame at the LCDP, x along CL_dir - 180 deg, i.e. down the plume; y to its
left). Track-In ran D_T past the LCDP at theta from CL_dir and Track-Out D_O across, so
Reacquire starts about D_T cos(theta) up-flow of the LCDP and D_O - D_T sin(theta) to one
side of the line through it. The rectangle is fixed by the paper's two constraints:
- its centreline "is parallel with the estimated plume centerline and passes LCDP", so its
  cross half-width is the vehicle's distance from that line (at least
  ``min_half_width_m``, one turning radius);
- it reaches D_R down-flow of where it starts, and D_R > D_T cos(theta) "to make the
  rectangle cover the LCDP": its up-flow edge passes through the start, its down-flow edge
  D_R further down the plume.

Order of the legs. Any detection ends Reacquire, so the order decides what an LCDP-S can
mean: the LCDP is an LCDP-S when the plume is found down-flow of it and not up-flow
(III.D, "plumes could only be detected down flow of the source"). The legs are therefore
flown up-flow side first: (1) the up-flow edge, back across the LCDP line from the side
Track-Out ended on; (2) the far side, from up-flow to down-flow; (3) the down-flow edge,
back across; (4) the near side, up to the start. Legs (1) and the first D_T cos(theta) of
(2) cover the up-flow side before a down-flow detection can end the pattern, the far end of
Track-Out's own path already having swept the near side up-flow. This is the "second
scenario" of Fig. 4: Track-Out left in the wrong direction, and the turn back across the
up-flow edge is what re-crosses the plume if it is still there.

A detection left of the LCDP line (port side, facing CL_dir) starts Track-In right-to-left
(Track-In-to-Left), otherwise left-to-right. After ``n_r`` laps without detection
('exhausted') the vehicle returns to Find-Plume; laps are counted from the path flown (N_R
perimeters), which the planner measures itself.
"""

from __future__ import annotations

import math

import numpy as np

from plumesim.geometry import from_local, to_local
from plumesim.gnc.guidance import PolygonCommand
from plumesim.planner.context import STAY, Behaviour, PlannerContext, Result
from plumesim.planner.estimation import lcdp_s_rule, local_frame_axis, side_of_line
from plumesim.planner.types import REACQUIRE, PlannerInput

__all__ = ["Reacquire", "reacquire_rectangle"]


def reacquire_rectangle(
    lcdp_xy, start_xy, reference_dir_rad: float, d_r_m: float, min_half_width_m: float
) -> tuple[tuple[tuple[float, float], ...], float]:
    """The rectangle's four vertices (world, in flying order) and its perimeter (m)."""
    axis = local_frame_axis(reference_dir_rad)
    x_v, y_v = to_local(np.asarray(start_xy, dtype=float), lcdp_xy, axis)
    side = 1.0 if y_v >= 0.0 else -1.0
    half = max(abs(float(y_v)), min_half_width_m)
    x_up, x_down = float(x_v), float(x_v) + d_r_m
    local = np.array([(x_up, side * half), (x_up, -side * half), (x_down, -side * half), (x_down, side * half)])
    world = from_local(local, lcdp_xy, axis)
    vertices = tuple((float(x), float(y)) for x, y in world)
    return vertices, 2.0 * (d_r_m + 2.0 * half)


class Reacquire(Behaviour):
    """Fly the rectangle around the most recent LCDP until a detection, at most ``n_r`` laps."""

    name = REACQUIRE

    def __init__(
        self, *, d_r_m: float, n_r: int, min_half_width_m: float, record_lcdp_s: bool, forget_on_exhausted: bool = False
    ):
        self.d_r_m = float(d_r_m)
        self.forget_on_exhausted = bool(forget_on_exhausted)
        """Dual strategy (III.D): N_R laps without detection forget the plume (CL_dir, L_T, LCDP-S)."""
        self.n_r = int(n_r)
        self.min_half_width_m = float(min_half_width_m)
        self.record_lcdp_s = bool(record_lcdp_s)
        self.outcomes = ("detected", "detected_lcdp_s", "exhausted") if record_lcdp_s else ("detected", "exhausted")
        self._mark = 0.0
        self._limit_m = math.inf
        self._lcdp: tuple[float, float] | None = None
        self._reference: float | None = None

    def enter(self, ctx: PlannerContext, inp: PlannerInput) -> Result:
        self._lcdp = ctx.lcdps[-1]
        self._reference = ctx.reference_dir_rad
        vertices, perimeter = reacquire_rectangle(self._lcdp, inp.position_xy, self._reference, self.d_r_m, self.min_half_width_m)
        self._mark = ctx.mark()
        self._limit_m = self.n_r * perimeter
        command = PolygonCommand(vertices_xy=vertices, closed=True, speed_mps=ctx.speed_mps, depth_m=ctx.depth_m)
        x, y = ctx.world(self._lcdp)
        return Result(command=command, reason=f"rectangle around LCDP ({x:.1f}, {y:.1f})")

    def step(self, ctx: PlannerContext, inp: PlannerInput) -> Result:
        if inp.detected:
            # Any detection ends Reacquire, so the rule sees this one point; "not detected up-flow"
            # then holds by the leg order (see the module docstring): the up-flow edge came first.
            side = side_of_line(inp.detection_xy, self._lcdp, self._reference)
            ctx.cross_to = side
            where = f"detection on the {side} of the rectangle's centreline: Track-In-to-{side.title()}"
            if self.record_lcdp_s and lcdp_s_rule(self._lcdp, [inp.detection_xy], self._reference):
                ctx.lcdp_s.append(self._lcdp)
                ctx.log.add_lcdp_s(ctx.time_s, self._lcdp)
                return Result(outcome="detected_lcdp_s", reason=f"{where}; down-flow of the LCDP only: LCDP-S")
            return Result(outcome="detected", reason=where)
        if ctx.travelled_since(self._mark) >= self._limit_m:
            reason = f"N_R = {self.n_r} rectangles without detection"
            if self.forget_on_exhausted:
                ctx.forget_plume(reason)
                reason += ": the plume has changed, CL_dir, L_T and LCDP-S forgotten"
            return Result(outcome="exhausted", reason=reason)
        return STAY
