"""``dual_robust``: a dual-sensor strategy past the seed paper (two chemical sensors, no flow sensor).

It flies the paper's behaviours (sections III.A-E, ``DualSensorPlanner``) and adds ten rules, each a
parameter of :class:`RobustPlannerConfig` (docs/guide/dual_robust.md says why each is there):
1. a centreline fit the zigzag does not tilt; 2. a wrong CL_dir spotted by same-side losses, and
the plume mapped again; 3. a declaration guard: a compact cluster and a clean verification leg
up-flow of it; 4. an estimate from all the evidence, with a stated radius; 5. CL_dir held near the
assumed up-flow; 6. a plume end that drifts is not a source; 7. a source is where the plume is
strongest; 8. a D_T that bridges the gaps of a moving plume; 9. a failed mapping searches again
where the plume was; 10. a plume lost near the source is searched for near where it was lost.
``ROBUST_TRANSITIONS`` is the paper's table with the rows of rules 2, 3, 6 and 7 added.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from plumesim.geometry import ConvexArea, from_local, signed_offset, to_local, wrap_angle
from plumesim.gnc.guidance import PolygonCommand
from plumesim.planner.context import STAY, Behaviour, PlannerContext, Result
from plumesim.planner.estimation import (
    SOURCE_ESTIMATORS,
    fit_centreline_balanced,
    local_frame_axis,
    side_of_line,
    source_estimate_robust,
    upflow_cluster,
)
from plumesim.planner.fsm import DUAL_TRANSITIONS, Coordinator, DualSensorPlanner
from plumesim.planner.robust_config import RobustPlannerConfig
from plumesim.planner.track_in import PlumeMapping, TrackIn
from plumesim.planner.track_out import TrackOut
from plumesim.planner.types import DECLARE_SOURCE, FIND_PLUME, RETURN, TRACK_IN, VERIFY, PlannerInput

__all__ = ["RobustPlannerConfig", "RobustDualPlanner", "ROBUST_TRANSITIONS"]

ROBUST_TRANSITIONS: dict[tuple[str, str], str] = {
    **{k: v for k, v in DUAL_TRANSITIONS.items() if k[0] != DECLARE_SOURCE},
    (TRACK_IN, "wrong_cl_dir"): FIND_PLUME,
    (DECLARE_SOURCE, "candidate"): VERIFY,
    (DECLARE_SOURCE, "wrong_cl_dir"): FIND_PLUME,
    (DECLARE_SOURCE, "drifting"): FIND_PLUME,
    (DECLARE_SOURCE, "weak_plume"): FIND_PLUME,
    (DECLARE_SOURCE, "not_declared"): TRACK_IN,
    (VERIFY, "confirmed"): RETURN,
    (VERIFY, "refuted"): TRACK_IN,
}


def _remap(ctx: PlannerContext, toward_xy, reason: str, half_width_m: float) -> None:
    """Rule 2's recovery: forget the plume (as III.D does) and search back across the flow toward ``toward_xy``."""
    ctx.forget_plume(reason)
    ctx.find_toward_xy = toward_xy
    ctx.find_y_window = (toward_xy[1] - half_width_m, toward_xy[1] + half_width_m)


def _clamp_to_upflow(ctx: PlannerContext, limit_deg: float, event: str) -> None:
    """Rule 5: hold CL_dir within ``limit_deg`` of the assumed up-flow (f_dir + 180 deg)."""
    upflow = ctx.flow_dir_rad + math.pi
    offset = wrap_angle(ctx.reference_dir_rad - upflow)
    limit = math.radians(limit_deg)
    if abs(offset) > limit:
        ctx.reference_dir_rad = wrap_angle(upflow + math.copysign(limit, offset))
        ctx.log.cl_estimate(ctx.time_s, ctx.reference_dir_rad, None, 0, "clamped", event)


class RobustPlumeMapping(PlumeMapping):
    """The paper's mapping (III.B), its initial CL_dir held by rule 5."""

    def __init__(self, *, limit_deg: float, **kwargs):
        super().__init__(**kwargs)
        self.limit_deg = float(limit_deg)

    def _fit(self, ctx: PlannerContext) -> None:
        super()._fit(ctx)
        _clamp_to_upflow(ctx, self.limit_deg, "mapping")


def drift_chain(points_xy, flow_dir_rad: float, count: int, step_m: float) -> float | None:
    """Rule 6: the smallest down-flow step (m) of the last ``count`` points, in their order, when
    every step is at least ``step_m`` down the flow (along ``flow_dir_rad``); None otherwise or when
    ``count`` is 0 or there are fewer points."""
    if count < 2 or len(points_xy) < count:
        return None
    pts = np.asarray(points_xy[-count:], dtype=float)
    along = pts @ np.array([math.cos(flow_dir_rad), math.sin(flow_dir_rad)])
    smallest = float(np.diff(along).min())
    return smallest if smallest >= step_m else None


def peak_gain(track_xy, readings, points_xy, near_m: float, reference: float) -> float:
    """Rule 7: the highest of ``readings`` taken within ``near_m`` of any of ``points_xy``, over
    ``reference`` (0 when none was taken there or the reference is not positive)."""
    track = np.asarray(track_xy, dtype=float).reshape(-1, 2)
    pts = np.asarray(points_xy, dtype=float).reshape(-1, 2)
    if len(track) == 0 or len(pts) == 0 or not reference > 0.0:
        return 0.0
    d2 = ((track[:, None, :] - pts[None, :, :]) ** 2).sum(axis=2).min(axis=1)
    near = np.asarray(readings, dtype=float)[d2 <= near_m * near_m]
    return float(near.max()) / reference if len(near) else 0.0


def _upflow_offset_rad(ctx: PlannerContext) -> float:
    """How far CL_dir is from the assumed up-flow direction f_dir + 180 deg (rad, in [0, pi])."""
    return abs(wrap_angle(ctx.reference_dir_rad - ctx.flow_dir_rad - math.pi))


class RobustTrackIn(TrackIn):
    """Track-In with rule 1's fit and rule 2's watch on switchless same-side losses."""

    outcomes = ("lost", "mapping_failed", "wrong_cl_dir")

    def __init__(self, cfg: RobustPlannerConfig):
        super().__init__(**TrackIn.config_kwargs(cfg))
        self.cfg = cfg
        self.mapping = RobustPlumeMapping(
            limit_deg=cfg.max_track_offset_deg, d_f_m=cfg.d_f_m, n_fit=cfg.n_fit, reentry_limit_m=cfg.mapping_reentry_limit_m
        )
        self._switches = 0
        self.loss_sides: list[str] = []
        """The side of the centreline of each switchless loss since the last switch or mapping."""

    def _refit(self, ctx: PlannerContext):
        fit = fit_centreline_balanced(
            ctx.lt_points, self.n_fit, ctx.reference_dir_rad, self.cfg.fit_min_span_m, balanced=self.cfg.fit_balanced
        )
        if fit.ok and math.cos(fit.cl_dir_rad - ctx.flow_dir_rad - math.pi) < 0.0:
            # A line has two directions: CL_dir takes the up-flow one, as eq. 4 does by construction.
            fit = dataclasses.replace(fit, direction_rad=wrap_angle(fit.cl_dir_rad + math.pi))
        return fit

    def _activate(self, ctx: PlannerContext, side: str, reason: str) -> Result:
        _clamp_to_upflow(ctx, self.cfg.max_track_offset_deg, "activate")
        return super()._activate(ctx, side, reason)

    def enter(self, ctx: PlannerContext, inp: PlannerInput) -> Result:
        self._switches = 0
        if ctx.reference_dir_rad is None:
            self.loss_sides = []  # a new mapping: nothing is known against its CL_dir yet
        return super().enter(ctx, inp)

    def _switch(self, ctx: PlannerContext, inp: PlannerInput, side: str, count: int) -> Result:
        self._switches += 1
        self.loss_sides = []
        return super()._switch(ctx, inp, side, count)

    def step(self, ctx: PlannerContext, inp: PlannerInput) -> Result:
        result = super().step(ctx, inp)
        if result.outcome != "mapping_failed" or not self.cfg.remap_after_failed_mapping or ctx.last_detection_xy is None:
            return result
        # Rule 9: the plume was just there; search across the flow near it, toward where it was met.
        last = ctx.last_detection_xy
        ctx.find_mode = "down" if last[0] > inp.position_xy[0] else "up"  # plume frame: x runs down the flow
        _remap(ctx, last, result.reason, self.cfg.remap_search_half_width_m)
        return Result(outcome="mapping_failed", reason=f"{result.reason}: search {ctx.find_mode}-flow within "
                      f"{self.cfg.remap_search_half_width_m:g} m across the flow of the last detection")  # fmt: skip

    def _lost(self, ctx: PlannerContext) -> Result | None:
        result = super()._lost(ctx)
        if result is None or ctx.sub_behaviour == "mapping" or self._switches:
            return result
        cfg = self.cfg
        lcdp = ctx.lcdps[-1]
        if any(math.dist(lcdp, p) <= cfg.remap_ignore_near_lcdp_s_m for p in ctx.lcdp_s):
            return result
        anchor = ctx.centreline_xy if ctx.centreline_xy is not None else lcdp
        offset = signed_offset(lcdp, anchor, ctx.reference_dir_rad)
        margin = cfg.remap_side_margin_m
        side = "left" if offset > margin else ("right" if offset < -margin else "centre")
        self.loss_sides.append(side)
        recent = self.loss_sides[-cfg.remap_after_losses :]
        if len(recent) < cfg.remap_after_losses or recent[0] == "centre" or len(set(recent)) != 1:
            return result
        reason = f"{cfg.remap_after_losses} losses without a side switch, all {side} of the centreline: CL_dir is wrong"
        _remap(ctx, lcdp, reason, cfg.remap_search_half_width_m)
        self.loss_sides = []
        return Result(outcome="wrong_cl_dir", reason=reason)


class GuardedDeclareSource(Behaviour):
    """Rule 3's first half: the paper's cluster (N_D within D_D along the plume), compact across it
    too, inside the area and under a plausible CL_dir."""

    name = DECLARE_SOURCE
    outcomes = ("candidate", "not_declared", "wrong_cl_dir", "drifting", "weak_plume")

    def __init__(self, cfg: RobustPlannerConfig, area: ConvexArea):
        self.cfg = cfg
        self.area = area
        """The operational area in the plume frame."""

    def enter(self, ctx: PlannerContext, inp: PlannerInput) -> Result:
        cfg = self.cfg
        points = ctx.lcdp_s
        drift = drift_chain(points, ctx.flow_dir_rad, cfg.drift_points, cfg.drift_step_m)
        if drift is not None:
            reason = f"the last {cfg.drift_points} LCDP-S each {drift:.1f} m or more down-flow of the one before: a drifting plume end, not a source"
            _remap(ctx, points[-1], reason, cfg.remap_search_half_width_m)
            return Result(outcome="drifting", reason=reason)
        cluster = upflow_cluster(points, ctx.reference_dir_rad, cfg.n_d, cfg.d_d_m)
        if not cluster.ok:
            return Result(outcome="not_declared", reason=f"{len(points)} LCDP-S: {cluster.status}")
        chosen = tuple(points[i] for i in cluster.indices)
        offset_deg = math.degrees(_upflow_offset_rad(ctx))
        if offset_deg > cfg.max_cl_offset_deg:
            reason = f"CL_dir {offset_deg:.0f} deg from the assumed up-flow > {cfg.max_cl_offset_deg:g} deg: not a source, CL_dir is wrong"
            _remap(ctx, chosen[0], reason, cfg.remap_search_half_width_m)
            return Result(outcome="wrong_cl_dir", reason=reason)
        lateral = to_local(np.asarray(chosen), chosen[0], local_frame_axis(ctx.reference_dir_rad))[:, 1]
        spread = float(lateral.max() - lateral.min())
        if spread > cfg.max_cluster_lateral_m:
            return Result(
                outcome="not_declared", reason=f"LCDP-S spread {spread:.1f} m across the plume > {cfg.max_cluster_lateral_m:g} m"
            )
        track_xy, readings = ctx.recent_readings(cfg.estimate_memory_s)
        far_x = max(p[0] for p in chosen) + cfg.reference_min_distance_m  # plume frame: x runs down the flow
        reference = ctx.reference_reading(far_x)
        # None: the plume was first met near the candidate, there is no far plume to compare it with.
        gain = peak_gain(track_xy, readings, chosen, cfg.estimate_near_m, reference) if reference > 0.0 else None
        if gain is not None and gain < cfg.source_gain:
            reason = f"readings near the LCDP-S at most {gain:.1f} times the far plume's < {cfg.source_gain:g}: not a source"
            _remap(ctx, chosen[0], reason, cfg.remap_search_half_width_m)
            return Result(outcome="weak_plume", reason=reason)
        estimate, radius = source_estimate_robust(
            chosen,
            ctx.detections,
            ctx.reference_dir_rad,
            near_m=cfg.estimate_near_m,
            band_m=cfg.estimate_band_m,
            plume_width_m=cfg.plume_width_m,
            radius_base_m=cfg.radius_base_m,
            radius_per_m=cfg.radius_per_m,
            track=ctx.recent_track(cfg.estimate_memory_s) if cfg.estimate_from_track else None,
            track_kwargs=dict(reach_m=cfg.tip_reach_m, half_width_m=cfg.tip_half_width_m, limit_m=cfg.verify_upflow_m),
        )
        if cfg.source_estimator != "robust":
            estimate = SOURCE_ESTIMATORS[cfg.source_estimator](chosen, ctx.reference_dir_rad)
        x, y = ctx.world(estimate.xy)
        if not self.area.contains(estimate.xy):
            return Result(outcome="not_declared", reason=f"candidate ({x:.1f}, {y:.1f}) outside the operational area")
        ctx.candidate = {
            "estimate_xy": estimate.xy,
            "radius_m": radius,
            "points_xy": chosen,
            "span_m": cluster.span_m,
            "peak_gain": gain,
        }
        return Result(
            outcome="candidate",
            reason=f"{cfg.n_d} LCDP-S within {cluster.span_m:.1f} m x {spread:.1f} m: verify ({x:.1f}, {y:.1f})",
        )

    def step(self, ctx: PlannerContext, inp: PlannerInput) -> Result:
        raise RuntimeError("GuardedDeclareSource is instantaneous: it decides in enter()")


def unswept_span(track_xy, detected, estimate_xy, reference_dir_rad: float, *, near_m: float, far_m: float,
                 half_width_m: float, gap_m: float) -> tuple[float, float]:  # fmt: skip
    """Rule 3: the part (lo, hi) of [-half_width_m, half_width_m] across the plume (left positive,
    facing ``reference_dir_rad``) that samples from ``near_m`` to ``far_m`` up-flow of
    ``estimate_xy`` have not covered from either end with gaps of at most ``gap_m``; (0, 0) when
    they cover it all, the whole width when any sample up-flow of ``near_m`` within it detected."""
    whole = (-half_width_m, half_width_m)
    if len(track_xy) == 0:
        return whole
    local = to_local(np.asarray(track_xy, dtype=float), estimate_xy, local_frame_axis(reference_dir_rad))
    upflow, across = -local[:, 0], local[:, 1]
    inside = np.abs(across) <= half_width_m
    if np.any(detected & inside & (upflow > near_m)):
        return whole
    ys = np.sort(across[inside & (upflow >= near_m) & (upflow <= far_m)])
    lo = -half_width_m
    for y in ys:  # covered from the low end up to lo
        if y - lo > gap_m:
            break
        lo = max(lo, float(y))
    hi = half_width_m
    for y in ys[::-1]:  # covered from the high end down to hi
        if hi - y > gap_m:
            break
        hi = min(hi, float(y))
    return (0.0, 0.0) if hi - lo <= gap_m else (lo, hi)


class Verify(Behaviour):
    """Rule 3's second half: a leg across the plume up-flow of the candidate; plume there refutes it."""

    name = VERIFY
    outcomes = ("confirmed", "refuted")

    def __init__(self, cfg: RobustPlannerConfig):
        self.cfg = cfg
        self._end_xy: tuple[float, float] | None = None
        self._leg_dir = 0.0
        self._mark = 0.0
        self._limit_m = math.inf

    def enter(self, ctx: PlannerContext, inp: PlannerInput) -> Result:
        estimate = ctx.candidate["estimate_xy"]
        cfg = self.cfg
        axis = local_frame_axis(ctx.reference_dir_rad)  # down the plume
        lo, hi = -cfg.verify_half_width_m, cfg.verify_half_width_m
        if cfg.verify_reuse_sweeps:
            track_xy, detected = ctx.recent_track(cfg.verify_memory_s)
            lo, hi = unswept_span(track_xy, detected, estimate, ctx.reference_dir_rad, near_m=cfg.verify_margin_m,
                                  far_m=cfg.verify_upflow_m + cfg.verify_band_m, half_width_m=cfg.verify_half_width_m,
                                  gap_m=cfg.verify_gap_m)  # fmt: skip
            if hi <= lo:
                return self._declare(ctx, "the ground up-flow was just swept clean")
        # Start at the end nearer the vehicle so that the leg begins with the least turning.
        y_vehicle = to_local(np.asarray(inp.position_xy), estimate, axis)[1]
        first, last = (lo, hi) if abs(y_vehicle - lo) <= abs(y_vehicle - hi) else (hi, lo)
        local = np.array([(-cfg.verify_upflow_m, first), (-cfg.verify_upflow_m, last)])
        start, end = (tuple(float(v) for v in p) for p in from_local(local, estimate, axis))
        self._end_xy = end
        self._leg_dir = math.atan2(end[1] - start[1], end[0] - start[0])
        self._mark = ctx.mark()
        approach = math.dist(inp.position_xy, start)
        self._limit_m = 3.0 * (approach + abs(last - first))
        vertices = (inp.position_xy, start, end)
        command = PolygonCommand(vertices_xy=vertices, closed=False, speed_mps=ctx.speed_mps, depth_m=ctx.depth_m)
        return Result(
            command=command,
            reason=f"verification leg {cfg.verify_upflow_m:g} m up-flow of ({ctx.world(estimate)[0]:.1f}, {ctx.world(estimate)[1]:.1f}), {first:+.1f} to {last:+.1f} m across",
        )

    def _declare(self, ctx: PlannerContext, why: str) -> Result:
        cand = ctx.candidate
        ctx.source_estimate_xy = cand["estimate_xy"]
        ctx.log.declare(
            ctx.time_s,
            cand["estimate_xy"],
            cand["points_xy"],
            cand["span_m"],
            "GuardedDeclareSource",
            estimator=self.cfg.source_estimator,
            cl_dir_rad=ctx.reference_dir_rad,
            radius_m=cand["radius_m"],
            lcdp_s_all=ctx.lcdp_s,
            peak_gain=cand["peak_gain"],
        )
        x, y = ctx.world(cand["estimate_xy"])
        return Result(outcome="confirmed", reason=f"{why}: source at ({x:.2f}, {y:.2f}) +- {cand['radius_m']:.1f} m")

    def step(self, ctx: PlannerContext, inp: PlannerInput) -> Result:
        estimate = ctx.candidate["estimate_xy"]
        if inp.detected:
            x_local = to_local(np.asarray(inp.detection_xy), estimate, local_frame_axis(ctx.reference_dir_rad))[0]
            if x_local < -self.cfg.verify_margin_m:
                # The plume goes on up-flow: the candidate is not the source. The LCDP-S stay (a
                # cluster further up will include them), the next candidate's tip will be up-flow
                # of this detection, which joins the evidence.
                ctx.candidate = None
                ctx.cross_to = side_of_line(inp.detection_xy, estimate, ctx.reference_dir_rad)
                return Result(
                    outcome="refuted",
                    reason=f"plume {-x_local:.1f} m up-flow of the candidate: Track-In-to-{ctx.cross_to.title()}",
                )
        travelled = ctx.travelled_since(self._mark)
        past_end = math.cos(self._leg_dir) * (inp.position_xy[0] - self._end_xy[0]) + math.sin(self._leg_dir) * (
            inp.position_xy[1] - self._end_xy[1]
        )
        if past_end >= 0.0 or travelled >= self._limit_m:
            return self._declare(ctx, "no plume up-flow")
        return STAY


class RobustReacquire(Behaviour):
    """Rule 10: Reacquire-Plume (III.D) whose exhaustion searches up-flow near the last LCDP first."""

    def __init__(self, reacquire, half_width_m: float):
        self.inner = reacquire
        self.name, self.outcomes = reacquire.name, reacquire.outcomes
        self.half_width_m = float(half_width_m)

    def enter(self, ctx: PlannerContext, inp: PlannerInput) -> Result:
        return self.inner.enter(ctx, inp)

    def step(self, ctx: PlannerContext, inp: PlannerInput) -> Result:
        result = self.inner.step(ctx, inp)
        if result.outcome == "exhausted" and ctx.lcdps:
            ctx.find_mode = "up"
            ctx.find_toward_xy = ctx.lcdps[-1]
            ctx.find_y_window = (ctx.lcdps[-1][1] - self.half_width_m, ctx.lcdps[-1][1] + self.half_width_m)
            return Result(outcome="exhausted", reason=f"{result.reason}; search up-flow within {self.half_width_m:g} m "
                          "across the flow of the last LCDP first")  # fmt: skip
        return result


class RobustDualPlanner(DualSensorPlanner):
    """The paper's dual-sensor strategy with rules 1-10 (module docstring)."""

    strategy = "dual_robust"
    config_class = RobustPlannerConfig

    def __init__(self, config: RobustPlannerConfig | None = None):
        super().__init__(config)

    def _base_context(self, **kwargs):
        # Rule 3's verification reads the sensors' track of the last verify_memory_s, rules 4
        # and 7 that of the last estimate_memory_s; rule 7 the far plume's reference reading.
        cfg = self.config
        uses_estimate_memory = cfg.estimate_from_track or cfg.source_gain > 0.0
        memory = max(
            cfg.verify_memory_s if cfg.verify_reuse_sweeps else 0.0, cfg.estimate_memory_s if uses_estimate_memory else 0.0
        )
        return super()._base_context(track_memory_s=memory, reference_window_s=cfg.reference_window_s, **kwargs)

    def _build(self) -> Coordinator:
        cfg = self.config
        find, reacquire, ret = self._shared_behaviours(record_lcdp_s=True, forget_on_exhausted=True)
        if cfg.remap_after_reacquire:
            reacquire = RobustReacquire(reacquire, cfg.remap_search_half_width_m)
        track_in, track_out = RobustTrackIn(cfg), TrackOut(d_o_m=cfg.d_o_m)
        declare = GuardedDeclareSource(cfg, self.area)
        verify = Verify(cfg)
        behaviours = [find, track_in, track_out, reacquire, declare, verify, ret]
        return Coordinator(behaviours, ROBUST_TRANSITIONS, initial=FIND_PLUME)
