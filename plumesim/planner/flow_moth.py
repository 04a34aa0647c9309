"""The flow-sensor baseline: the original moth-inspired strategy of Li et al. (2006).

As section II of the seed paper summarises it, with a flow sensor and either chemical sensor as
its single detector:

- Find-Plume: the dual planner's zigzag, across the *measured* flow
  (``psi_c = f_dir(t) + sign(eta) Delta_psi``);
- Track-In (eq. 1): up-flow with a fixed offset toward the side being crossed,
  ``psi_c = f_dir + 180 deg + Delta_psi_Track-In``; after D_T without detection the LCDP is saved;
- Track-Out (eq. 2): across the flow back toward the plume, for at most D_O;
- Reacquire-Plume: the rectangular variant of the cloverleaf (Farrell et al. 2005) around the
  last LCDP, aligned with the measured flow;
- Declare-Source: each new LCDP activates it; the first three LCDPs along the flow within 4 m
  declare the most up-flow one as the source (Farrell, Pang and Li).

Only Track-In (:class:`~plumesim.planner.track_in.FixedOffsetTrackIn`) and the declaration rule
are its own; the other behaviours are the dual planner's classes, referred to the filtered
measured flow instead of an estimated centreline. ``FLOW_TRANSITIONS`` is listed in
docs/guide/planners.md, "Behaviours and the transition table".
"""

from __future__ import annotations

import math

import numpy as np

from plumesim.geometry import wrap_angle
from plumesim.planner.config import FlowMothConfig, FlowSensorConfig
from plumesim.planner.context import PlannerContext
from plumesim.planner.declare_source import DeclareSource, LcdpUpflowRule
from plumesim.planner.fsm import BasePlanner, Coordinator
from plumesim.planner.track_in import FixedOffsetTrackIn
from plumesim.planner.track_out import TrackOut
from plumesim.planner.types import DECLARE_SOURCE, FIND_PLUME, REACQUIRE, RETURN, TRACK_IN, TRACK_OUT, PlannerInput

__all__ = ["FlowSensorPlanner", "FlowSensor", "FLOW_TRANSITIONS"]

FLOW_TRANSITIONS: dict[tuple[str, str], str] = {
    (FIND_PLUME, "detected"): TRACK_IN,
    (TRACK_IN, "lost"): DECLARE_SOURCE,
    (DECLARE_SOURCE, "declared"): RETURN,
    (DECLARE_SOURCE, "not_declared"): TRACK_OUT,
    (TRACK_OUT, "detected"): TRACK_IN,
    (TRACK_OUT, "exhausted"): REACQUIRE,
    (REACQUIRE, "detected"): TRACK_IN,
    (REACQUIRE, "exhausted"): FIND_PLUME,
}


class FlowSensor:
    """The host's model of the baseline's current meter: true current + bias + white noise (m/s)."""

    def __init__(self, config: FlowSensorConfig | None = None, rng: np.random.Generator | None = None):
        self.config = config if config is not None else FlowSensorConfig()
        self.reset(rng if rng is not None else np.random.default_rng(0))

    def reset(self, rng: np.random.Generator) -> None:
        self._rng = rng

    def measure(self, true_flow_xy) -> tuple[float, float]:
        """One measurement of the horizontal current ``true_flow_xy`` (world m/s)."""
        cfg = self.config
        noise = self._rng.normal(0.0, cfg.noise_std_mps, size=2) if cfg.noise_std_mps > 0 else np.zeros(2)
        return (
            float(true_flow_xy[0]) + cfg.bias_xy_mps[0] + float(noise[0]),
            float(true_flow_xy[1]) + cfg.bias_xy_mps[1] + float(noise[1]),
        )


class FlowSensorPlanner(BasePlanner):
    """The baseline planner; it needs ``PlannerInput.flow_xy`` (the measured current) every cycle."""

    strategy = "flow"
    config_class = FlowMothConfig
    uses_flow_sensor = True

    def __init__(self, config: FlowMothConfig | None = None):
        config = config if config is not None else FlowMothConfig()
        if not isinstance(config, FlowMothConfig):
            raise TypeError(f"config = {config!r}: must be a FlowMothConfig")
        super().__init__(config)

    def reset(self) -> None:
        self._flow_filtered: np.ndarray | None = None
        self._flow_time: float | None = None
        super().reset()

    def _build(self) -> Coordinator:
        cfg = self.config
        find, reacquire, ret = self._shared_behaviours(record_lcdp_s=False)
        track_in = FixedOffsetTrackIn(offset_deg=cfg.track_in_offset_deg, d_t_m=cfg.d_t_m)
        track_out = TrackOut(d_o_m=cfg.d_o_m, offset_deg=cfg.track_out_offset_deg)
        declare = DeclareSource(LcdpUpflowRule(n=cfg.n_declare, span_m=cfg.declare_span_m))
        return Coordinator([find, track_in, track_out, reacquire, declare, ret], FLOW_TRANSITIONS, initial=FIND_PLUME)

    def _new_context(self) -> PlannerContext:
        ctx = self._base_context(replan_threshold_rad=math.radians(self.config.replan_threshold_deg))
        # Until a flow is measured f_dir (the plume frame's x axis) stands in for it.
        ctx.flow_dir_rad = 0.0
        ctx.reference_dir_rad = math.pi
        return ctx

    @property
    def flow_estimate_xy(self) -> tuple[float, float] | None:
        """The filtered measured current (m/s, world), None before the first measurement."""
        return None if self._flow_filtered is None else self.frame.to_world(self._flow_filtered)

    def _before_step(self, inp: PlannerInput) -> None:
        if inp.flow_xy is None:
            raise ValueError("PlannerInput.flow_xy = None: the flow-sensor planner needs the measured current every cycle")
        measured = np.asarray(inp.flow_xy, dtype=float)
        if self._flow_filtered is None:
            self._flow_filtered = measured.copy()
        else:
            # First-order low-pass with time constant tau (exact discretisation for this dt).
            dt = max(inp.time_s - self._flow_time, 0.0)
            alpha = 1.0 - math.exp(-dt / self.config.flow_filter_tau_s)
            self._flow_filtered += alpha * (measured - self._flow_filtered)
        self._flow_time = inp.time_s
        fx, fy = self._flow_filtered
        if math.hypot(fx, fy) >= self.config.min_flow_speed_mps and (fx != 0.0 or fy != 0.0):
            ctx = self.context
            ctx.flow_dir_rad = math.atan2(fy, fx)
            ctx.reference_dir_rad = wrap_angle(ctx.flow_dir_rad + math.pi)
