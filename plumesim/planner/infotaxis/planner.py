"""``infotaxis``: a searcher that keeps a posterior over the source and flies where it expects to learn most.

Two behaviours and the Return leg (``INFOTAXIS_TRANSITIONS``):

================  ============  ==============  ===============================================
behaviour         outcome       next            what
================  ============  ==============  ===============================================
infotaxis         concentrated  declare_source  ``declare_mass`` of the belief within
                                                ``declare_radius_m`` of its estimate, and the
                                                test of ``verify_pattern`` passed
declare_source    declared      return          the estimate and the stated radius, logged
================  ============  ==============  ===============================================

Every cycle the readings of both sensors go into the open observation window; a window closes
after ``window_m`` over ground and updates the belief (:class:`~plumesim.planner.infotaxis.belief.ParticleBelief`).
A leg (:mod:`plumesim.planner.infotaxis.moves`) ends at its length, or at the first window after
``min_leg_m`` whose state differs from the one it started in. A concentrated belief is tested
first: cross-flow passes up-flow of the estimate, or a leg up-flow through it (``verify_pattern``;
the documentation's infotaxis page, "The declaration").
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from plumesim.gnc.guidance import LineCommand
from plumesim.planner.context import Behaviour, PlannerContext, Result
from plumesim.planner.declare_source import Return
from plumesim.planner.fsm import BasePlanner, Coordinator
from plumesim.planner.infotaxis.belief import ParticleBelief, area_planes
from plumesim.planner.infotaxis.config import InfotaxisConfig
from plumesim.planner.infotaxis.model import cross_section_m2
from plumesim.planner.infotaxis.moves import candidate_legs, choose_leg
from plumesim.planner.types import DECLARE_SOURCE, INFOTAXIS, RETURN, PlannerInput

__all__ = ["InfotaxisPlanner", "InfotaxisSearch", "PosteriorDeclare", "INFOTAXIS_TRANSITIONS", "DecisionRecord"]

INFOTAXIS_TRANSITIONS = {(INFOTAXIS, "concentrated"): DECLARE_SOURCE, (DECLARE_SOURCE, "declared"): RETURN}


@dataclasses.dataclass(frozen=True)
class DecisionRecord:
    """One chosen leg, in the plume frame: when, from where, which, why, and the belief then."""

    time_s: float
    position_xy: tuple[float, float]
    heading_rad: float
    length_m: float
    score: float
    reason: str
    estimate_xy: tuple[float, float]
    spread_m: float
    n_windows: int
    n_hits: int


class _Window:
    """The open observation window: the nose positions and times of its cycles, and whether any detected."""

    def __init__(self, odometer_m: float):
        self.start_m = odometer_m
        self.points: list[tuple[float, float]] = []
        self.times: list[float] = []
        self.hit = False

    def add(self, inp: PlannerInput) -> None:
        self.points.append(inp.nose_xy)
        self.times.append(inp.time_s)
        self.hit = self.hit or inp.detected


class InfotaxisSearch(Behaviour):
    """Update the belief window by window and fly the legs of the best score, until the belief is concentrated."""

    name = INFOTAXIS
    outcomes = ("concentrated",)

    def __init__(self, config: InfotaxisConfig, area):
        self.config = config
        self.area = area
        self.belief = ParticleBelief(config, area)
        self._planes = area_planes(area)
        self.decisions: list[DecisionRecord] = []
        self._window: _Window | None = None
        self._last_hit = False
        self._leg: dict | None = None
        self._separation_m = 0.0
        self._passes: dict | None = None

    # --- observation ------------------------------------------------------------------------
    def _observe(self, ctx: PlannerContext, inp: PlannerInput) -> bool:
        """Put the cycle into the window; close it when it is long enough. True when a window closed."""
        if inp.left_xy is not None:
            self._separation_m = math.dist(inp.left_xy, inp.right_xy)
        if self._window is None:
            self._window = _Window(ctx.odometer_m)
        win = self._window
        win.add(inp)
        if ctx.odometer_m - win.start_m < self.config.window_m:
            return False
        cfg = self.config
        n = len(win.points)
        idx = [min(int((j + 0.5) * n / cfg.window_points), n - 1) for j in range(cfg.window_points)]
        pts = np.array([win.points[i] for i in idx])
        duration = max(win.times[-1] - win.times[0], 1.0 / cfg.sample_rate_hz) + 1.0 / cfg.sample_rate_hz
        volume = cross_section_m2(cfg, self._separation_m) * cfg.speed_mps * duration / cfg.window_points
        self.belief.update(pts[:, 0], pts[:, 1], np.full(cfg.window_points, volume), win.hit, duration)
        self._last_hit = win.hit
        self._window = _Window(ctx.odometer_m)
        return True

    def _concentrated(self) -> tuple[float, float] | None:
        cfg, belief = self.config, self.belief
        if belief.n_hits < cfg.declare_min_hits or belief.spread_m() > 2.0 * cfg.declare_radius_m:
            return None
        estimate = belief.estimate(2.0 * cfg.declare_radius_m)
        return estimate if belief.mass_within(estimate, cfg.declare_radius_m) >= cfg.declare_mass else None

    # --- moves ------------------------------------------------------------------------------
    def _decide(self, ctx: PlannerContext, inp: PlannerInput, reason: str) -> Result:
        cfg = self.config
        nose = inp.nose_xy
        legs = candidate_legs(nose[0], nose[1], inp.heading_rad, cfg, self._planes, cross_section_m2(cfg, self._separation_m))
        if legs is None:  # no leg fits inside the area: back toward its centre
            cx, cy = self.area.centroid
            heading = math.atan2(cy - nose[1], cx - nose[0])
            length, score, reason = 0.5 * math.hypot(cx - nose[0], cy - nose[1]), math.nan, f"{reason}, no room"
        else:
            decision = choose_leg(self.belief, legs, self._last_hit, nose, cfg)
            heading, length, score = decision.heading_rad, decision.length_m, decision.score
        if legs is not None and not score > 0.0:  # nothing to learn on any leg: toward the estimate
            ex, ey = self.belief.mean()
            heading = math.atan2(ey - nose[1], ex - nose[0])
            length, reason = max(math.hypot(ex - nose[0], ey - nose[1]), cfg.window_m), f"{reason}, no information"
            score = 0.0
        self._leg = {"start_m": ctx.odometer_m, "length_m": length, "z0": self._last_hit}
        self._record(inp, heading, length, score, reason, self.belief.mean())
        return Result(command=ctx.line_after_turn(heading), reason=f"{reason}: leg of {length:.0f} m")

    def _record(self, inp: PlannerInput, heading: float, length: float, score: float, reason: str, estimate) -> None:
        """Append the decision just taken, with the belief's spread and counts, to ``decisions``."""
        belief = self.belief
        self.decisions.append(
            DecisionRecord(
                inp.time_s,
                inp.nose_xy,
                heading,
                length,
                score,
                reason,
                estimate,
                belief.spread_m(),
                belief.n_windows,
                belief.n_hits,
            )
        )

    def enter(self, ctx: PlannerContext, inp: PlannerInput) -> Result:
        self._observe(ctx, inp)
        return self._decide(ctx, inp, "start")

    def _verified(self, estimate) -> bool:
        """Whether ``verify_misses`` miss windows lie in the band up-flow of ``estimate`` (from 1 m to
        ``verify_upflow_m`` up the belief's flow direction, ``verify_halfwidth_m`` either side)."""
        cfg = self.config
        if cfg.verify_misses == 0:
            return True
        th = self.belief.direction()
        c, s = math.cos(th), math.sin(th)
        misses = 0
        for x, y, hit in self.belief.windows:
            dx, dy = x - estimate[0], y - estimate[1]
            along, across = dx * c + dy * s, -dx * s + dy * c
            if not hit and -cfg.verify_upflow_m <= along <= -1.0 and abs(across) <= cfg.verify_halfwidth_m:
                misses += 1
        return misses >= cfg.verify_misses

    def _verify(self, ctx: PlannerContext, inp: PlannerInput, estimate) -> Result:
        """A leg up-flow through the estimate to the far end of the verification band."""
        cfg = self.config
        th = self.belief.direction()
        tx = estimate[0] - cfg.verify_upflow_m * math.cos(th)
        ty = estimate[1] - cfg.verify_upflow_m * math.sin(th)
        nose = inp.nose_xy
        heading = math.atan2(ty - nose[1], tx - nose[0])
        length = max(math.hypot(tx - nose[0], ty - nose[1]), cfg.window_m)
        self._leg = {"start_m": ctx.odometer_m, "length_m": length, "z0": self._last_hit, "verify": True}
        self._record(inp, heading, length, math.nan, "verify", estimate)
        return Result(command=ctx.line_after_turn(heading), reason=f"verify: leg of {length:.0f} m up-flow through the estimate")

    def _start_passes(self, ctx: PlannerContext, inp: PlannerInput, estimate) -> Result:
        """The cross-flow passes up-flow of ``estimate`` (``verify_passes_m``), the first one now."""
        th = self.belief.direction()
        self._passes = {
            "estimate": estimate, "direction": th, "left": list(self.config.verify_passes_m), "first": self.belief.n_windows,
        }  # fmt: skip
        return self._next_pass(ctx, inp)

    def _next_pass(self, ctx: PlannerContext, inp: PlannerInput) -> Result:
        """A line across the belief's axis at the next pass's distance up-flow of the verified estimate, from the
        side the vehicle is on to ``verify_pass_halfwidth_m`` past the axis on the other."""
        cfg, passes = self.config, self._passes
        (ex, ey), th = passes["estimate"], passes["direction"]
        d = passes["left"].pop(0)
        cx, cy = ex - d * math.cos(th), ey - d * math.sin(th)
        nx, ny = -math.sin(th), math.cos(th)
        nose = inp.nose_xy
        side = 1.0 if (nose[0] - cx) * nx + (nose[1] - cy) * ny >= 0.0 else -1.0
        half = cfg.verify_pass_halfwidth_m
        start = (cx + side * half * nx, cy + side * half * ny)
        heading = math.atan2(-side * ny, -side * nx)
        length = math.dist(nose, start) + 2.0 * half + 2.0 * math.pi * cfg.turn_radius_m
        self._leg = {
            "start_m": ctx.odometer_m, "length_m": length, "z0": self._last_hit, "verify": True,
            "pass": (cx, cy, -side * nx, -side * ny),
        }  # fmt: skip
        self._record(inp, heading, length, math.nan, f"verify: cross-flow pass {d:g} m up-flow", passes["estimate"])
        command = LineCommand(start_xy=start, direction_rad=heading, speed_mps=ctx.speed_mps, depth_m=ctx.depth_m)
        return Result(command=command, reason=f"verify: cross-flow pass {d:g} m up-flow of the estimate")

    def _pass_done(self, inp: PlannerInput) -> bool:
        """Whether the nose is ``verify_pass_halfwidth_m`` past the axis along the pass in flight."""
        cx, cy, ux, uy = self._leg["pass"]
        nose = inp.nose_xy
        return (nose[0] - cx) * ux + (nose[1] - cy) * uy >= self.config.verify_pass_halfwidth_m

    def _upflow_hits(self) -> int:
        """Hit windows of the passes farther than ``declare_radius_m`` up-flow of the estimate they tested."""
        done = self._passes
        (ex, ey), th = done["estimate"], done["direction"]
        c, s = math.cos(th), math.sin(th)
        r = self.config.declare_radius_m
        return sum(hit and (x - ex) * c + (y - ey) * s < -r for x, y, hit in self.belief.windows[done["first"] :])

    def _tested(self, estimate) -> bool:
        """Whether the passes were flown, all of them, for an estimate within ``declare_radius_m`` of ``estimate``."""
        done = self._passes
        return done is not None and not done["left"] and math.dist(done["estimate"], estimate) <= self.config.declare_radius_m

    def _near_hit(self, estimate) -> bool:
        """Whether a hit window lies within ``verify_near_m`` of ``estimate`` (always, when that is 0)."""
        r = self.config.verify_near_m
        return r == 0.0 or any(hit and math.dist((x, y), estimate) <= r for x, y, hit in self.belief.windows)

    def _crossflow(self, ctx: PlannerContext, inp: PlannerInput, estimate, reason: str) -> Result:
        """The 'crossflow' test of a concentrated belief: declare, fly the passes, or draw the belief again."""
        if not self._near_hit(estimate):
            self.belief.redraw()
            return self._decide(ctx, inp, f"{reason}, no hit near the estimate: belief drawn again")
        if not self._tested(estimate):
            return self._start_passes(ctx, inp, estimate)
        if self._upflow_hits() == 0:
            ctx.candidate = {"estimate_xy": estimate}
            return Result(outcome="concentrated", reason="the belief is concentrated where the passes met no hit up-flow")
        self._passes = None
        self.belief.redraw()
        return self._decide(ctx, inp, f"{reason}, a hit up-flow of the estimate: belief drawn again")

    def step(self, ctx: PlannerContext, inp: PlannerInput) -> Result:
        closed = self._observe(ctx, inp)
        leg = self._leg
        if "pass" in leg:
            if self._pass_done(inp) or ctx.odometer_m - leg["start_m"] >= leg["length_m"]:
                if self._passes["left"]:
                    return self._next_pass(ctx, inp)
                estimate = self._concentrated()
                if estimate is not None:
                    return self._crossflow(ctx, inp, estimate, "passes flown")
                return self._decide(ctx, inp, "passes flown")
            return Result()
        if closed:
            estimate = self._concentrated()
            if estimate is not None:
                if self.config.verify_pattern == "crossflow":
                    return self._crossflow(ctx, inp, estimate, "concentrated")
                if self._verified(estimate):
                    ctx.candidate = {"estimate_xy": estimate}
                    return Result(outcome="concentrated", reason=f"the belief is within {self.config.declare_radius_m:g} m")
                if not leg.get("verify"):
                    return self._verify(ctx, inp, estimate)
        flown = ctx.odometer_m - leg["start_m"]
        if flown >= leg["length_m"]:
            return self._decide(ctx, inp, "leg flown")
        if closed and not leg.get("verify") and flown >= self.config.min_leg_m and self._last_hit != leg["z0"]:
            return self._decide(ctx, inp, "plume entered" if self._last_hit else "plume left")
        return Result()


class PosteriorDeclare(Behaviour):
    """Declare the belief's estimate with the radius that holds ``stated_mass`` of it; instantaneous."""

    name = DECLARE_SOURCE
    outcomes = ("declared",)

    def __init__(self, search: InfotaxisSearch):
        self.search = search

    def enter(self, ctx: PlannerContext, inp: PlannerInput) -> Result:
        cfg, belief = self.search.config, self.search.belief
        estimate = ctx.candidate["estimate_xy"]
        radius = math.hypot(belief.radius_holding(estimate, cfg.stated_mass), cfg.stated_model_error_m)
        ctx.source_estimate_xy = estimate
        ctx.log.declare(
            ctx.time_s, estimate, (), belief.spread_m(), "posterior_mass", estimator="posterior",
            cl_dir_rad=math.pi + belief.direction(), radius_m=radius,
        )  # fmt: skip
        mass = belief.mass_within(estimate, cfg.declare_radius_m)
        return Result(outcome="declared", reason=f"{100 * mass:.0f} % within {cfg.declare_radius_m:g} m, radius {radius:.2f} m")

    def step(self, ctx: PlannerContext, inp: PlannerInput) -> Result:
        raise RuntimeError("PosteriorDeclare is instantaneous: it decides in enter()")


class InfotaxisPlanner(BasePlanner):
    """The Bayesian searcher (module docstring)."""

    strategy = "infotaxis"
    config_class = InfotaxisConfig

    def __init__(self, config: InfotaxisConfig | None = None):
        config = config if config is not None else InfotaxisConfig()
        if not isinstance(config, InfotaxisConfig):
            raise TypeError(f"config = {config!r}: must be an InfotaxisConfig")
        super().__init__(config)

    def _build(self) -> Coordinator:
        self.search = InfotaxisSearch(self.config, self.area)
        declare = PosteriorDeclare(self.search)
        ret = Return(return_xy=self.frame.to_plume(self.config.return_xy))
        return Coordinator([self.search, declare, ret], INFOTAXIS_TRANSITIONS, initial=INFOTAXIS)

    def _new_context(self) -> PlannerContext:
        ctx = self._base_context()
        ctx.reference_dir_rad = math.pi  # up-flow in the plume frame, for the log
        return ctx

    def belief_world(self) -> tuple[np.ndarray, np.ndarray]:
        """The posterior's particles in the world (n, 2) and their weights (n,), summing to 1."""
        b = self.search.belief
        return self.frame.to_world_array(np.c_[b.x, b.y]), b.weights

    @property
    def belief(self) -> ParticleBelief:
        """The posterior (plume frame): its particles, weights and windows."""
        return self.search.belief
