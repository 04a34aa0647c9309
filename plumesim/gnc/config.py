"""Configuration of guidance and control: the line-of-sight guidance and the speed, heading and depth autopilots.

Frozen, keyword-only dataclasses validated when built (plumesim.validation).
"""

from __future__ import annotations

import dataclasses
import math

from plumesim.validation import check_nonnegative, check_positive, check_range, config
from plumesim.vehicle.config import PresteroConfig

__all__ = ["AutopilotConfig", "GuidanceConfig", "MAX_GAIN_FACTOR"]

MAX_GAIN_FACTOR = 1000.0
"""A gain is at most this many times its tuned default: a thousand times the gain saturates the
actuator at a thousandth of the error, a switch (bang-bang) rather than a loop, and past that a
number such as 1e300 means nothing (the loops' products overflow)."""
_GAINS = ("speed_kp", "speed_ki", "drag_feedforward_kg_m", "heading_kp", "heading_kd", "heading_ki", "depth_kp",
          "depth_ki", "pitch_kp", "pitch_kd")  # fmt: skip


@config
class AutopilotConfig:
    """Speed, heading and depth autopilots (plumesim.gnc.control.Autopilot); gains in SI, angles in rad.

    The paper does not give its controllers (Tian et al. 2015 only say the vehicle keeps 2.0 m/s
    through a path-following law); these are PI/PID loops tuned on the MuJoCo vehicle at 2.0 m/s
    (README 'Autopilots' gives the measured step responses).
    """

    speed_kp: float = 8.0
    """Thrust per m/s of speed error (N s/m), on top of the drag feed-forward."""
    speed_ki: float = 2.0
    """Thrust per m of integrated speed error (N/m)."""
    drag_feedforward_kg_m: float = -PresteroConfig.Xuu
    """Feed-forward thrust = this * u_ref^2 (kg/m), Prestero's -Xuu (PresteroConfig.Xuu, 1.62)."""
    heading_kp: float = 1.2
    """Rudder per rad of heading error (rad/rad)."""
    heading_kd: float = 1.6
    """Rudder per rad/s of yaw rate (rad s/rad): damps the Munk-moment yaw instability."""
    heading_ki: float = 0.02
    """Rudder per rad s of integrated heading error (rad/(rad s))."""
    heading_integral_limit_rad: float = 0.1
    """Bound on the heading integrator's rudder contribution (rad): anti-windup."""
    depth_kp: float = 0.15
    """Pitch reference per m of depth error (rad/m)."""
    depth_ki: float = 0.01
    """Pitch reference per m s of integrated depth error (rad/(m s)); trims the net buoyancy."""
    depth_integral_limit_rad: float = 0.15
    """Bound on the depth integrator's pitch contribution (rad): anti-windup."""
    max_pitch_deg: float = 20.0
    """Largest pitch reference the depth loop commands (deg)."""
    pitch_kp: float = 2.0
    """Stern plane per rad of pitch error (rad/rad)."""
    pitch_kd: float = 1.0
    """Stern plane per rad/s of pitch rate (rad s/rad)."""
    fin_limit_deg: float = 15.0
    """Deflection the autopilots use at most (deg), within VehicleConfig.max_fin_deg."""
    max_turn_rate_deg_s: float | None = 12.0
    """Slew-rate limit of the heading reference (deg/s): the heading loop tracks a reference that
    turns toward the guidance's at most this fast, with that rate fed forward; None: no limit.
    The paper flies at a constant 2.0 m/s (section IV). Without a limit the Prestero REMUS turns at
    up to 24 deg/s and sheds speed to 1.48 m/s in a 180 deg turn; at 12 deg/s (a 19 m circle at
    2 m/s) it keeps 1.88 m/s (measured: README, 'Autopilots'). Without the limit the tight,
    slow turns also trapped the dual-sensor planner in Track-In/Track-Out loops over the
    source (README, 'Missions')."""

    def validate(self):
        for f in dataclasses.fields(self):
            if f.name != "max_turn_rate_deg_s":
                check_nonnegative(self, f.name, getattr(self, f.name))
        for name in _GAINS:
            check_range(self, name, getattr(self, name), 0.0, MAX_GAIN_FACTOR * getattr(AutopilotConfig, name))
        for name in ("heading_integral_limit_rad", "depth_integral_limit_rad"):  # a contribution past pi rad means nothing
            check_range(self, name, getattr(self, name), 0.0, math.pi)
        if self.max_turn_rate_deg_s is not None:
            check_range(self, "max_turn_rate_deg_s", self.max_turn_rate_deg_s, 0.0, 360.0, low_open=True)
        check_range(self, "max_pitch_deg", self.max_pitch_deg, 0.0, 45.0, low_open=True)
        check_range(self, "fin_limit_deg", self.fin_limit_deg, 0.0, 45.0, low_open=True)


@config
class GuidanceConfig:
    """Integral line-of-sight path following (Borhaug, Pavlov and Pettersen 2008; Fossen 2011, ch. 10).

    The desired heading is ``alpha - atan((e + kappa * e_int) / lookahead_m)`` for a line of
    direction ``alpha`` and cross-track error ``e`` (positive left of the line); the integral
    state obeys ``de_int/dt = lookahead_m * e / (lookahead_m**2 + (e + kappa * e_int)**2)``, so a
    steady current is compensated by a crab angle and the course over ground converges to ``alpha``.
    """

    lookahead_m: float = 8.0
    """Lookahead distance Delta (m): smaller turns onto the line harder."""
    kappa: float = 0.6
    """Integral gain (dimensionless); 0 gives plain (proportional) LOS."""
    integral_limit_m: float = 60.0
    """Bound on kappa * e_int (m), an anti-windup limit on the compensable crab angle."""
    acceptance_radius_m: float = 4.0
    """A polygon leg is complete when the vehicle is this close to its end, or past it (m)."""
    anchor_heading_tolerance_deg: float = 5.0
    """A line without a start is anchored at the vehicle once its heading is within this of the
    line's course (direction less the learnt crab angle) (deg). 5 deg: the heading autopilots
    settle to it in about a second after a turn (a REMUS 100 overshoots a 90 deg step by about
    5 deg), and a residual 5 deg error displaces the track by well under a metre."""

    def validate(self):
        check_positive(self, "lookahead_m", self.lookahead_m)
        check_range(self, "kappa", self.kappa, 0.0, MAX_GAIN_FACTOR * GuidanceConfig.kappa)
        check_positive(self, "integral_limit_m", self.integral_limit_m)
        check_positive(self, "acceptance_radius_m", self.acceptance_radius_m)
        check_range(self, "anchor_heading_tolerance_deg", self.anchor_heading_tolerance_deg, 0.0, 90.0, low_open=True)
