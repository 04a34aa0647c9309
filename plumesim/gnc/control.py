"""Speed, heading and depth autopilots of the REMUS 100 (propeller, rudder, stern planes).

Action units: every actuator's command is normalised to [-1, 1] (the MJCF's ctrlrange, which is
the dm_control action spec): propeller 1 = ``VehicleConfig.max_thrust_n`` forward, rudder and
stern planes 1 = ``VehicleConfig.max_fin_deg`` of Prestero's positive delta_r (nose to port) and
delta_s (nose down). :class:`ActuatorCommand` carries both the normalised values and the
physical ones.

Loops (gains in AutopilotConfig):
- speed through the water: thrust = -Xuu u_ref^2 (the steady-state drag) + PI on the error;
- heading: rudder = kp e + ki int(e) - kd r, e the wrapped heading error (CCW), r the yaw rate;
  the rate term damps the open-loop yaw instability (Munk moment);
- depth: a depth PI gives a pitch reference (bounded), a PD on pitch and pitch rate the stern
  planes, in the sign of the manoeuvring laws (delta_s = kp (theta - theta_ref) + kd q).
Anti-windup: each integrator is bounded and stops integrating while its actuator saturates
in the direction of the error. Deflections never exceed ``fin_limit_deg``.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from plumesim.geometry import wrap_angle
from plumesim.gnc.config import AutopilotConfig
from plumesim.vehicle.config import VehicleConfig
from plumesim.vehicle.state import NavState

__all__ = ["ActuatorCommand", "Autopilot"]


@dataclasses.dataclass(frozen=True)
class ActuatorCommand:
    """One control step's actuator commands, normalised and physical."""

    propeller: float
    rudder: float
    stern_planes: float
    thrust_n: float
    rudder_rad: float
    """Prestero's delta_r: positive turns the nose to port (heading CCW increases)."""
    stern_planes_rad: float
    """Prestero's delta_s: positive pitches the nose down."""

    def as_ctrl(self) -> np.ndarray:
        """MuJoCo ``data.ctrl`` order: (propeller, rudder, stern_planes)."""
        return np.array([self.propeller, self.rudder, self.stern_planes])


def _clip(x: float, bound: float) -> float:
    """``min(max(x, -bound), bound)`` in two comparisons, without the calls: the same result, bit for bit
    (a bound replaces only a value beyond it; a NaN stays NaN)."""
    x = -bound if -bound > x else x
    return bound if bound < x else x


def _integrate(state: float, error: float, dt: float, output: float, output_limit: float, bound: float) -> float:
    """Anti-windup integration: hold while the output saturates in the error's direction; bound it."""
    if abs(output) < output_limit or (output > 0) != (error > 0):
        state += error * dt
    return _clip(state, bound)


class Autopilot:
    """Speed, heading and depth autopilots; ``update`` once per control step."""

    def __init__(self, config: AutopilotConfig | None = None, vehicle: VehicleConfig | None = None):
        self.config = config or AutopilotConfig()
        self.vehicle = vehicle or VehicleConfig()
        if self.config.fin_limit_deg > self.vehicle.max_fin_deg:
            raise ValueError(
                f"AutopilotConfig.fin_limit_deg = {self.config.fin_limit_deg}: must be <= "
                f"VehicleConfig.max_fin_deg = {self.vehicle.max_fin_deg}"
            )
        self.reset()

    def reset(self) -> None:
        """Clear the integrators."""
        self._speed_int = 0.0
        self._heading_int = 0.0
        self._depth_int = 0.0
        self._heading_cmd: float | None = None

    def update(self, nav: NavState, speed_ref: float, heading_ref: float, depth_ref: float, dt: float) -> ActuatorCommand:
        """Commands for the next ``dt`` seconds from references in m/s, rad (CCW) and m (depth)."""
        cfg, veh = self.config, self.vehicle
        fin_limit = math.radians(cfg.fin_limit_deg)

        # Speed: drag feed-forward plus PI.
        e_u = speed_ref - nav.speed_mps
        thrust_ff = cfg.drag_feedforward_kg_m * speed_ref * abs(speed_ref)
        thrust = thrust_ff + cfg.speed_kp * e_u + cfg.speed_ki * self._speed_int
        self._speed_int = _integrate(self._speed_int, e_u, dt, thrust, veh.max_thrust_n, math.inf)
        thrust = _clip(thrust, veh.max_thrust_n)

        # Heading: PID with the yaw rate as the derivative, on a rate-limited reference if asked.
        rate_ref = 0.0
        if cfg.max_turn_rate_deg_s is not None:
            if self._heading_cmd is None:
                self._heading_cmd = nav.heading_rad
            max_step = math.radians(cfg.max_turn_rate_deg_s) * dt
            step = _clip(wrap_angle(heading_ref - self._heading_cmd), max_step)
            self._heading_cmd = wrap_angle(self._heading_cmd + step)
            heading_ref, rate_ref = self._heading_cmd, step / dt
        e_psi = wrap_angle(heading_ref - nav.heading_rad)
        rudder = cfg.heading_kp * e_psi + cfg.heading_kd * (rate_ref - nav.yaw_rate_rad_s) + cfg.heading_ki * self._heading_int
        bound = cfg.heading_integral_limit_rad / cfg.heading_ki if cfg.heading_ki > 0 else math.inf
        self._heading_int = _integrate(self._heading_int, e_psi, dt, rudder, fin_limit, bound)
        rudder = _clip(rudder, fin_limit)

        # Depth -> pitch reference (nose down to go deeper) -> stern planes.
        e_z = nav.depth_m - depth_ref  # > 0: too deep, pitch up
        max_pitch = math.radians(cfg.max_pitch_deg)
        pitch_ref = cfg.depth_kp * e_z + cfg.depth_ki * self._depth_int
        bound = cfg.depth_integral_limit_rad / cfg.depth_ki if cfg.depth_ki > 0 else math.inf
        self._depth_int = _integrate(self._depth_int, e_z, dt, pitch_ref, max_pitch, bound)
        pitch_ref = _clip(pitch_ref, max_pitch)
        stern = cfg.pitch_kp * (nav.pitch_rad - pitch_ref) + cfg.pitch_kd * nav.pitch_rate_rad_s
        stern = _clip(stern, fin_limit)

        max_fin = math.radians(veh.max_fin_deg)
        return ActuatorCommand(
            propeller=thrust / veh.max_thrust_n,
            rudder=rudder / max_fin,
            stern_planes=stern / max_fin,
            thrust_n=thrust,
            rudder_rad=rudder,
            stern_planes_rad=stern,
        )
