"""Track-In (seed paper, section III.B): plume mapping, then Track-In-to-Right / -to-Left.

Adaptive plume mapping (no prior CL_dir). It continues the Find-Plume zigzag over two
tracklines. Trackline 1 goes on along the Find-Plume leg; its entry (the first detection) and
its exit (the last detection once the vehicle is D_F past it) are boundary points 1 and 2.
The cross-plume direction then reverses (the Find-Plume course mirrored about f_dir) for
trackline 2, whose entry and exit (again D_F past) are points 3 and 4. Each reversed trackline
starts where the vehicle has turned onto its course (``LineCommand(start_xy=None)``), so
that it crosses the plume on the mirrored course over ground. The least-squares line
through the four points (eq. 3) gives the initial CL_dir (eq. 4). The direction reverses once
more to return into the plume, and at the first detection of that return Track-In-to-Right or
-to-Left starts in the same cross direction, so that the vehicle "continue[s] moving into the
plume" (III.B) and the D_T rule starts from a detection rather than from D_F outside.

Track-In-to-Right follows a line from where it activates at the world heading
``CL_dir - theta_TR`` (to starboard, see plumesim.planner.config), Track-In-to-Left at
``CL_dir - theta_TL``. Each keeps the comparisons of the most recent s f readings; in
Track-In-to-Right, ``sum[C(S_L) > C(S_R)] > [(s f)/p_T]`` says the vehicle is on the right
of the centreline: its position (x_bs, y_bs) joins L_T, the centreline is refitted on the
most recent n points (eq. 3-4) and Track-In-to-Left starts; symmetrically for Left. After
D_T without a detection the most recent detected location is saved as an LCDP and the
behaviour ends ('lost').

The baseline's Track-In (Li et al. 2006, eq. 1) is :class:`FixedOffsetTrackIn`: up-flow with a
fixed offset toward the side being crossed, no side test; it shares the D_T rule.
"""

from __future__ import annotations

import math

from plumesim.planner.context import STAY, Behaviour, PlannerContext, Result, cross_side, toward
from plumesim.planner.estimation import SideWindow, fit_centreline, side_threshold
from plumesim.planner.types import TRACK_IN, PlannerInput

__all__ = ["PlumeMapping", "TrackIn", "FixedOffsetTrackIn"]


class _TrackInBase(Behaviour):
    """What both Track-Ins share: a line at an offset from the reference, and the D_T rule."""

    name = TRACK_IN

    def __init__(self, *, d_t_m: float):
        self.d_t_m = float(d_t_m)
        self._basis: float | None = None

    def offset_rad(self, side: str) -> float:
        raise NotImplementedError

    def _activate(self, ctx: PlannerContext, side: str, reason: str) -> Result:
        ctx.cross_to = side
        ctx.sub_behaviour = side
        self._basis = ctx.reference_dir_rad
        return Result(command=ctx.line(toward(ctx.reference_dir_rad, side, self.offset_rad(side))), reason=reason)

    def _lost(self, ctx: PlannerContext) -> Result | None:
        """Section III.B: D_T from the most recent detection without one: save the LCDP, end."""
        if ctx.distance_since_detection_m < self.d_t_m:
            return None
        lcdp = ctx.save_lcdp()
        x, y = ctx.world(lcdp)
        return Result(outcome="lost", reason=f"no detection for D_T = {self.d_t_m:g} m: LCDP ({x:.1f}, {y:.1f})")

    def _entry_side(self, ctx: PlannerContext) -> str:
        if ctx.cross_to is not None:
            return ctx.cross_to
        heading = ctx.find_heading_rad if ctx.find_heading_rad is not None else ctx.heading_rad
        return cross_side(heading, ctx.reference_dir_rad)

    def _replan(self, ctx: PlannerContext) -> Result:
        if ctx.drifted(self._basis, ctx.reference_dir_rad):
            return self._activate(ctx, ctx.cross_to, "reference direction changed")
        return STAY


class PlumeMapping:
    """The adaptive plume-mapping sub-behaviour: four boundary points, then the initial CL_dir."""

    def __init__(self, *, d_f_m: float, n_fit: int, reentry_limit_m: float):
        self.d_f_m = float(d_f_m)
        self.n_fit = int(n_fit)
        self.reentry_limit_m = float(reentry_limit_m)
        self.phase = "trackline1"
        self._headings: tuple[float, float] = (0.0, 0.0)
        self._entered = False
        self._mark = 0.0

    def _boundary(self, ctx: PlannerContext, xy) -> None:
        ctx.lt_points.append(xy)
        ctx.log.lt_point(ctx.time_s, xy, "boundary")

    def start(self, ctx: PlannerContext, inp: PlannerInput) -> Result:
        first = ctx.find_heading_rad if ctx.find_heading_rad is not None else inp.heading_rad
        # Reversing the cross-plume direction mirrors the course about f_dir, as Find-Plume's
        # sign(eta) flip does.
        mirrored = 2.0 * ctx.flow_dir_rad - first
        self._headings = (first, mirrored)
        self.phase = "trackline1"
        ctx.log.mapping(ctx.time_s, inp.detection_xy)
        self._boundary(ctx, inp.detection_xy)
        return Result(command=ctx.line(first), reason="mapping trackline 1")

    @property
    def return_heading_rad(self) -> float:
        """The course of trackline 1, flown again by the return leg into the plume."""
        return self._headings[0]

    def _reverse(self, ctx: PlannerContext, heading: float, phase: str) -> Result:
        # The paper says only that the vehicle "reverses its cross-plume movement direction"
        # (III.B), not where the new trackline starts. A line anchored here would pull the
        # vehicle back over the ~15 m its U-turn carries it up-flow, so it would cross the plume
        # on a skewed course and tilt the eq. 3 fit; the trackline therefore starts where the
        # turn ends, and runs on the mirrored course over ground.
        self.phase = phase
        self._entered = False
        self._mark = ctx.mark()
        return Result(command=ctx.line_after_turn(heading), reason=f"mapping: {phase}")

    def step(self, ctx: PlannerContext, inp: PlannerInput) -> Result:
        """A command while mapping; outcome 'mapped' (with ``ctx.reference_dir_rad`` set) or 'mapping_failed'."""
        if self.phase == "trackline1":
            if ctx.distance_since_detection_m >= self.d_f_m:
                self._boundary(ctx, ctx.last_detection_xy)
                return self._reverse(ctx, self._headings[1], "trackline2")
            return STAY
        if self.phase == "trackline2":
            if not self._entered:
                if inp.detected:
                    self._entered = True
                    self._boundary(ctx, inp.detection_xy)
                elif ctx.travelled_since(self._mark) > self.reentry_limit_m:
                    return Result(outcome="mapping_failed", reason="trackline 2 did not re-enter the plume")
                return STAY
            if ctx.distance_since_detection_m >= self.d_f_m:
                self._boundary(ctx, ctx.last_detection_xy)
                self._fit(ctx)
                return self._reverse(ctx, self.return_heading_rad, "return")
            return STAY
        # Return into the plume.
        if inp.detected:
            side = cross_side(self.return_heading_rad, ctx.reference_dir_rad)
            return Result(outcome="mapped", reason=f"re-entered the plume: Track-In-to-{side.title()}")
        if ctx.travelled_since(self._mark) > self.reentry_limit_m:
            return Result(outcome="mapping_failed", reason="the return leg did not re-enter the plume")
        return STAY

    def _fit(self, ctx: PlannerContext) -> None:
        fit = fit_centreline(ctx.lt_points, self.n_fit)
        ctx.centreline_xy = fit.through_xy
        if fit.ok:
            ctx.reference_dir_rad = fit.cl_dir_rad
        else:
            # A vertical fit has no direction; fall back on the assumed up-flow (f_dir + 180 deg).
            ctx.reference_dir_rad = ctx.flow_dir_rad + math.pi
        ctx.log.cl_estimate(ctx.time_s, ctx.reference_dir_rad, fit.slope, fit.n_points, fit.status, "mapping")


class TrackIn(_TrackInBase):
    """The dual-sensor Track-In with its mapping, side test and centreline refits."""

    outcomes = ("lost", "mapping_failed")

    def __init__(
        self,
        *,
        theta_tr_deg: float,
        theta_tl_deg: float,
        window_samples: int,
        p_t: float,
        n_fit: int,
        d_t_m: float,
        d_f_m: float,
        mapping_reentry_limit_m: float,
        partial_window: str = "count",
    ):
        super().__init__(d_t_m=d_t_m)
        self.wait_for_full_window = partial_window == "wait"
        self.theta = {"right": math.radians(theta_tr_deg), "left": math.radians(theta_tl_deg)}
        self.window = SideWindow(window_samples)
        self.threshold = side_threshold(window_samples, p_t)
        self.n_fit = int(n_fit)
        self.mapping = PlumeMapping(d_f_m=d_f_m, n_fit=n_fit, reentry_limit_m=mapping_reentry_limit_m)

    @classmethod
    def from_config(cls, cfg) -> "TrackIn":
        return cls(**cls.config_kwargs(cfg))

    @staticmethod
    def config_kwargs(cfg) -> dict:
        """The constructor's arguments from a PlannerConfig."""
        return dict(
            theta_tr_deg=cfg.theta_tr_deg,
            theta_tl_deg=cfg.theta_tl_deg,
            window_samples=cfg.window_samples,
            p_t=cfg.p_t,
            n_fit=cfg.n_fit,
            d_t_m=cfg.d_t_m,
            d_f_m=cfg.d_f_m,
            mapping_reentry_limit_m=cfg.mapping_reentry_limit_m,
            partial_window=cfg.partial_window,
        )

    def offset_rad(self, side: str) -> float:
        return self.theta[side]

    def _activate(self, ctx: PlannerContext, side: str, reason: str) -> Result:
        self.window.clear()
        return super()._activate(ctx, side, reason)

    def enter(self, ctx: PlannerContext, inp: PlannerInput) -> Result:
        if ctx.reference_dir_rad is None:
            ctx.sub_behaviour = "mapping"
            return self.mapping.start(ctx, inp)
        side = self._entry_side(ctx)
        return self._activate(ctx, side, f"Track-In-to-{side.title()}")

    def step(self, ctx: PlannerContext, inp: PlannerInput) -> Result:
        if ctx.sub_behaviour == "mapping":
            result = self.mapping.step(ctx, inp)
            if result.outcome == "mapped":
                side = cross_side(self.mapping.return_heading_rad, ctx.reference_dir_rad)
                ctx.log.sub_transition(ctx.time_s, inp.position_xy, "mapping", side, result.reason)
                return self._activate(ctx, side, result.reason)
            return result
        self.window.push(inp.c_left, inp.c_right)
        lost = self._lost(ctx)
        if lost is not None:
            return lost
        side = ctx.sub_behaviour
        # Section III.B: in Right, C(S_L) > C(S_R) dominating means the right side was reached.
        # The window holds the most recent s f readings; before it is full (the first s seconds
        # after an activation) it counts what it has against the same threshold, or decides
        # nothing (PlannerConfig.partial_window).
        if self.wait_for_full_window and not self.window.full:
            return self._replan(ctx)
        count = self.window.left_greater if side == "right" else self.window.right_greater
        if count > self.threshold:
            return self._switch(ctx, inp, side, count)
        return self._replan(ctx)

    def _refit(self, ctx: PlannerContext):
        """Eq. 3-4 on the most recent n points of L_T."""
        return fit_centreline(ctx.lt_points, self.n_fit)

    def _switch(self, ctx: PlannerContext, inp: PlannerInput, side: str, count: int) -> Result:
        # (x_bs, y_bs): where the sensors are at the switch (the nose), as every other point of L_T.
        ctx.lt_points.append(inp.nose_xy)
        ctx.log.lt_point(ctx.time_s, inp.nose_xy, "switch")
        fit = self._refit(ctx)
        if fit.ok:
            ctx.reference_dir_rad = fit.cl_dir_rad
            ctx.centreline_xy = fit.through_xy
        ctx.log.cl_estimate(ctx.time_s, ctx.reference_dir_rad, fit.slope, fit.n_points, fit.status, "switch")
        new_side = "left" if side == "right" else "right"
        which = "C(S_L) > C(S_R)" if side == "right" else "C(S_R) > C(S_L)"
        reason = f"{which} in {count} of {len(self.window)} > {self.threshold}: on the {side} of the centreline"
        ctx.log.sub_transition(ctx.time_s, inp.position_xy, side, new_side, reason)
        return self._activate(ctx, new_side, reason)


class FixedOffsetTrackIn(_TrackInBase):
    """Li et al. (2006) eq. 1: ``psi_c = f_dir + 180 deg + Delta_psi_Track-In``, toward the side being crossed."""

    outcomes = ("lost",)

    def __init__(self, *, offset_deg: float, d_t_m: float):
        super().__init__(d_t_m=d_t_m)
        self._offset = math.radians(offset_deg)

    def offset_rad(self, side: str) -> float:
        return self._offset

    def enter(self, ctx: PlannerContext, inp: PlannerInput) -> Result:
        side = self._entry_side(ctx)
        return self._activate(ctx, side, f"up-flow, offset to the {side}")

    def step(self, ctx: PlannerContext, inp: PlannerInput) -> Result:
        lost = self._lost(ctx)
        if lost is not None:
            return lost
        return self._replan(ctx)
