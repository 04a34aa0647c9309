"""Manoeuvring trials of the MuJoCo REMUS 100 (docs/validation.md, "The vehicle against Prestero").

Prestero's vehicle is open-loop unstable in yaw and pitch with fixed fins (Munk moments), so each
trial runs under simple laws in Prestero's NED body frame (theta nose-up positive, psi clockwise
positive), fins clipped to +-15 deg:

- pitch hold on the stern planes: delta_s = 2.0 (theta - theta_ref) + 1.0 q;
- heading hold on the rudder: delta_r = 1.0 (psi - psi_0) + 1.0 r;
- constant thrust T with its roll torque (the propeller actuator's gear), starting straight and
  level at u = sqrt(T / 1.62).

Trials: ``speed`` (heading hold), ``turn`` (rudder fixed, pitch hold), ``zigzag`` (pitch hold,
rudder +-D reversed each time the heading passes +-20 deg; D = 20 deg by default: the zigzag's
open-loop rudder is not one of the clipped feedback laws) and ``dive`` (pitch hold to theta_ref,
heading hold). :func:`maneuver_metrics` reduces a record (NED arrays, one row per control step)
to the figures the validation compares; the test oracle's records use the same layout.
"""

from __future__ import annotations

import math

import numpy as np

from plumesim.geometry import wrap_angle
from plumesim.vehicle.config import PresteroConfig, VehicleConfig

__all__ = [
    "MANEUVERS",
    "DEFAULT_DURATION_S",
    "MIN_DURATION_S",
    "MAX_DURATION_S",
    "USES",
    "LAW_FIN_LIMIT_RAD",
    "ZIGZAG_SWITCH_RAD",
    "pitch_hold",
    "heading_hold",
    "ZigzagRudder",
    "initial_speed_mps",
    "run_maneuver",
    "maneuver_metrics",
]

MANEUVERS = ("speed", "turn", "zigzag", "dive")
DEFAULT_DURATION_S = {"speed": 60.0, "turn": 120.0, "zigzag": 60.0, "dive": 30.0}
MIN_DURATION_S = 1.0
"""The shortest trial: its figures are means over its last second (speed) or more."""
MAX_DURATION_S = 3600.0
"""The longest trial: each settles within a few minutes, and the record grows with every
control step (an hour is 36 000 steps, about a minute and a half of wall time on one core)."""
USES = {"speed": (), "turn": ("rudder_deg",), "zigzag": ("rudder_deg",), "dive": ("pitch_ref_deg",)}
"""The optional settings each trial uses; giving another is refused (it would be silently ignored)."""
LAW_FIN_LIMIT_RAD = math.radians(15.0)
ZIGZAG_SWITCH_RAD = math.radians(20.0)
RECORD_FIELDS = ("t", "x", "y", "z", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r", "delta_r", "delta_s")


def _clip(x: float, bound: float = LAW_FIN_LIMIT_RAD) -> float:
    return min(max(x, -bound), bound)


def pitch_hold(theta: float, q: float, theta_ref: float = 0.0) -> float:
    """Stern-plane command (rad): delta_s = 2.0 (theta - theta_ref) + 1.0 q, clipped to +-15 deg."""
    return _clip(2.0 * (theta - theta_ref) + 1.0 * q)


def heading_hold(psi: float, r: float, psi_0: float = 0.0) -> float:
    """Rudder command (rad): delta_r = 1.0 (psi - psi_0) + 1.0 r, clipped to +-15 deg."""
    return _clip(1.0 * wrap_angle(psi - psi_0) + 1.0 * r)


class ZigzagRudder:
    """Rudder +-``rudder_rad``, reversed each time the heading change passes +-20 deg.

    Positive delta_r turns the nose to port (psi decreasing), so the trial starts with +D and
    reverses to -D when psi - psi_0 <= -20 deg, then back to +D at >= +20 deg.
    """

    def __init__(self, rudder_rad: float = math.radians(20.0), switch_rad: float = ZIGZAG_SWITCH_RAD):
        self.rudder_rad = rudder_rad
        self.switch_rad = switch_rad
        self.sign = 1.0

    def __call__(self, psi_change: float) -> float:
        if self.sign > 0 and psi_change <= -self.switch_rad:
            self.sign = -1.0
        elif self.sign < 0 and psi_change >= self.switch_rad:
            self.sign = 1.0
        return self.sign * self.rudder_rad


def initial_speed_mps(thrust_n: float) -> float:
    """Steady speed of thrust ``thrust_n`` against Prestero's axial drag (PresteroConfig.Xuu = -1.62 kg/m)."""
    return math.sqrt(thrust_n / -PresteroConfig.Xuu)


def run_maneuver(
    kind: str,
    thrust_n: float,
    *,
    rudder_deg: float | None = None,
    pitch_ref_deg: float | None = None,
    duration_s: float | None = None,
    config: VehicleConfig | None = None,
    sim=None,
) -> dict[str, np.ndarray]:
    """Run one trial on the MuJoCo vehicle; returns the NED record (arrays named RECORD_FIELDS)."""
    from plumesim.vehicle.remus100 import Remus100Sim  # here, not at the top: vehicle imports nothing of this

    if kind not in MANEUVERS:
        raise ValueError(f"maneuver = {kind!r}: must be one of {', '.join(MANEUVERS)}")
    if not (math.isfinite(thrust_n) and thrust_n > 0):
        raise ValueError(f"thrust_n = {thrust_n!r}: must be > 0")
    config = config or VehicleConfig()
    if thrust_n > config.max_thrust_n:
        raise ValueError(f"thrust_n = {thrust_n!r}: must be <= VehicleConfig.max_thrust_n = {config.max_thrust_n}")
    for name, value in (("rudder_deg", rudder_deg), ("pitch_ref_deg", pitch_ref_deg)):
        if value is None:
            continue
        if name not in USES[kind]:
            users = [k for k, used in USES.items() if name in used]
            who = f"the {users[0]} trial does" if len(users) == 1 else f"the {' and '.join(users)} trials do"
            raise ValueError(f"{name} = {value!r}: the {kind} trial does not use it ({who})")
        if not math.isfinite(value):
            raise ValueError(f"{name} = {value!r}: must be a finite angle in degrees")
    if pitch_ref_deg is not None and not -90.0 < pitch_ref_deg < 90.0:
        raise ValueError(f"pitch_ref_deg = {pitch_ref_deg!r}: must be in (-90, 90) degrees")
    duration_s = DEFAULT_DURATION_S[kind] if duration_s is None else float(duration_s)
    if not MIN_DURATION_S <= duration_s <= MAX_DURATION_S:
        raise ValueError(
            f"duration_s = {duration_s!r}: must be in [{MIN_DURATION_S:g}, {MAX_DURATION_S:g}] s "
            "(the figures need a second; an hour is far past where every trial settles)"
        )
    max_fin = math.radians(config.max_fin_deg)
    default_rudder = {"turn": 10.0, "zigzag": 20.0}.get(kind, 0.0)
    rudder = math.radians(default_rudder if rudder_deg is None else rudder_deg)
    if abs(rudder) > max_fin + 1e-12:
        raise ValueError(f"rudder_deg = {rudder_deg!r}: must be within +-{config.max_fin_deg} (VehicleConfig.max_fin_deg)")
    theta_ref = math.radians(pitch_ref_deg or 0.0)
    zigzag = ZigzagRudder(abs(rudder)) if kind == "zigzag" else None

    sim = sim or Remus100Sim(config=config)
    sim.reset(position=(0.0, 0.0, -10.0), heading_rad=0.0, speed_mps=initial_speed_mps(thrust_n))
    state = sim.ned_state()
    psi_0 = state[5]
    rows = []
    for _ in range(int(round(duration_s / config.control_period_s))):
        theta, psi, q, r = state[4], state[5], state[10], state[11]
        delta_s = pitch_hold(theta, q, theta_ref)
        if kind in ("speed", "dive"):
            delta_r = heading_hold(psi, r, psi_0)
        elif kind == "turn":
            delta_r = rudder
        else:
            delta_r = zigzag(wrap_angle(psi - psi_0))
        sim.step((thrust_n / config.max_thrust_n, delta_r / max_fin, delta_s / max_fin))
        state = sim.ned_state()
        rows.append((sim.time, *state, *sim.vehicle.fin_angles(sim.data)))
    a = np.array(rows)
    return {name: a[:, i] for i, name in enumerate(RECORD_FIELDS)}


def _window(record, seconds: float) -> np.ndarray:
    t = record["t"]
    return t >= t[-1] - seconds + 1e-9


def maneuver_metrics(kind: str, record: dict[str, np.ndarray]) -> dict[str, float]:
    """The trial's figures; angles in degrees, magnitudes where the sign is a convention.

    speed: final speed (mean of the last 1 s). turn, over the last quarter: yaw rate, turning
    diameter 2 V / r and drift angle atan2(v, u). zigzag: the first overshoot angle (the heading
    change past 20 deg after the first rudder reversal). dive, over the last 5 s: mean stern-plane
    angle, pitch and depth rate (positive downwards).
    """
    speed = np.sqrt(record["u"] ** 2 + record["v"] ** 2 + record["w"] ** 2)
    out: dict[str, float] = {}
    if kind == "speed":
        out["speed_mps"] = float(np.mean(speed[_window(record, 1.0)]))
    elif kind == "turn":
        t = record["t"]
        sel = t >= t[-1] - 0.25 * (t[-1] - t[0]) - 1e-9
        r = float(np.mean(record["r"][sel]))
        v_mean = float(np.mean(speed[sel]))
        out["speed_mps"] = v_mean
        out["yaw_rate_deg_s"] = abs(math.degrees(r))
        out["turn_diameter_m"] = 2.0 * v_mean / abs(r) if r != 0 else math.inf
        out["drift_angle_deg"] = abs(math.degrees(float(np.mean(np.arctan2(record["v"][sel], record["u"][sel])))))
    elif kind == "zigzag":
        psi = np.unwrap(record["psi"])
        change = psi - psi[0]
        rudder = record["delta_r"]
        # The first reversal: the commanded rudder changes sign when the change passes -20 deg.
        passed = np.nonzero(change <= -ZIGZAG_SWITCH_RAD)[0]
        if len(passed) == 0:
            out["overshoot_deg"] = math.nan
        else:
            i0 = passed[0]
            back = np.nonzero(change[i0:] >= ZIGZAG_SWITCH_RAD)[0]
            i1 = i0 + back[0] if len(back) else len(change)
            out["overshoot_deg"] = math.degrees(float(-np.min(change[i0:i1])) - ZIGZAG_SWITCH_RAD)
        out["speed_mps"] = float(np.mean(speed))
        out["rudder_max_deg"] = math.degrees(float(np.max(np.abs(rudder))))
    elif kind == "dive":
        sel = _window(record, 5.0)
        t, z = record["t"][sel], record["z"][sel]
        out["stern_plane_deg"] = abs(math.degrees(float(np.mean(record["delta_s"][sel]))))
        out["pitch_deg"] = abs(math.degrees(float(np.mean(record["theta"][sel]))))
        out["depth_rate_mps"] = float((z[-1] - z[0]) / (t[-1] - t[0]))
        out["stern_plane_signed_deg"] = math.degrees(float(np.mean(record["delta_s"][sel])))
        out["pitch_nose_up_deg"] = math.degrees(float(np.mean(record["theta"][sel])))
        out["speed_mps"] = float(np.mean(speed[sel]))
    else:
        raise ValueError(f"maneuver = {kind!r}: must be one of {', '.join(MANEUVERS)}")
    return out


def maneuver_report(kind: str, thrust_n: float, **kwargs) -> dict:
    """Run a trial and return its metrics with the settings (what scripts/maneuver.py prints)."""
    config = kwargs.get("config") or VehicleConfig()
    record = run_maneuver(kind, thrust_n, **kwargs)
    report = {
        "maneuver": kind,
        "thrust_n": thrust_n,
        "hydrodynamics": config.hydrodynamics,
        "timestep_s": config.timestep_s,
        "duration_s": float(record["t"][-1]),
    }
    for key in ("rudder_deg", "pitch_ref_deg"):
        if kwargs.get(key) is not None:
            report[key] = kwargs[key]
    report.update(maneuver_metrics(kind, record))
    return report
