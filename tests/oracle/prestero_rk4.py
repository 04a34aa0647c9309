"""Test oracle: Prestero's (2001) REMUS 100 equations of motion, plain NumPy, RK4.

Written independently of plumesim (no import from it): the coefficients are typed here from
Prestero's tables (assets/remus100/README.md, "Disputed values", decides among disputed ones), the model is in
Prestero's NED frames (body x forward, y starboard, z down, origin at the CB; world north,
east, down) with ZYX Euler angles, and the equations are in matrix form M nu_dot = f with
M = M_RB - M_A (thesis chapter 3 and appendix B). The fins follow their commands through a
first-order lag (the MJCF's fin servo time constant) so that a comparison with the MuJoCo
vehicle checks the hydrodynamics, not the servo model; time_constant_s=0 gives Prestero's
instantaneous fins.
"""

from __future__ import annotations

import math

import numpy as np

# Mass properties (table A.4), SI.
M = 30.4791
W = 299.0
B = 306.0
ZG = 0.0196
IXX, IYY, IZZ = 0.177, 3.45, 3.45

# Hydrodynamic coefficients (tables C.1-C.10, B.1 combined values).
C = {
    "Xudot": -0.93, "Yvdot": -35.5, "Zwdot": -35.5, "Yrdot": 1.93, "Zqdot": -1.93, "Kpdot": -0.0704,
    "Mwdot": -1.93, "Mqdot": -4.88, "Nvdot": 1.93, "Nrdot": -4.88,
    "Xuu": -1.62, "Yvv": -131.0, "Zww": -131.0, "Yrr": 0.632, "Zqq": -0.632, "Mww": 3.18, "Nvv": -3.18,
    "Mqq": -188.0, "Nrr": -94.0, "Kpp": -0.130,
    "Xwq": -35.5, "Xqq": -1.93, "Xvr": 35.5, "Xrr": -1.93,
    "Yuv": -28.6, "Yur": 5.22, "Ywp": 35.5, "Ypq": 1.93,
    "Zuw": -28.6, "Zuq": -5.22, "Zvp": -35.5, "Zrp": 1.93,
    "Muw": 24.0, "Muq": -2.00, "Mvp": -1.93, "Mrp": 4.86,
    "Nuv": -24.0, "Nur": -2.00, "Nwp": -1.93, "Npq": -4.86,
    "Yuudr": 9.64, "Zuuds": -9.64, "Muuds": -6.15, "Nuudr": -6.15,
}  # fmt: skip
KPROP_PER_N = -0.543 / 3.86  # table C.9


def mass_matrix() -> np.ndarray:
    """M = M_RB - M_A (xg = yg = 0, zg = ZG)."""
    c = C
    return np.array(
        [
            [M - c["Xudot"], 0, 0, 0, M * ZG, 0],
            [0, M - c["Yvdot"], 0, -M * ZG, 0, -c["Yrdot"]],
            [0, 0, M - c["Zwdot"], 0, -c["Zqdot"], 0],
            [0, -M * ZG, 0, IXX - c["Kpdot"], 0, 0],
            [M * ZG, 0, -c["Mwdot"], 0, IYY - c["Mqdot"], 0],
            [0, -c["Nvdot"], 0, 0, 0, IZZ - c["Nrdot"]],
        ]
    )


_MINV = np.linalg.inv(mass_matrix())


def body_acceleration(nu, phi, theta, delta_r, delta_s, thrust_n) -> np.ndarray:
    """nu_dot = M^-1 (external forces - rigid-body velocity terms), still water."""
    u, v, w, p, q, r = nu
    c = C
    sf, cf, st, ct = math.sin(phi), math.cos(phi), math.sin(theta), math.cos(theta)
    # Hydrostatics (Prestero eq. 3.?), CB at the origin, CG at (0, 0, ZG).
    hs = np.array([-(W - B) * st, (W - B) * ct * sf, (W - B) * ct * cf, -ZG * W * ct * sf, -ZG * W * st, 0.0])
    tau = hs + np.array(
        [
            c["Xuu"] * u * abs(u) + c["Xwq"] * w * q + c["Xqq"] * q * q + c["Xvr"] * v * r + c["Xrr"] * r * r + thrust_n,
            c["Yvv"] * v * abs(v)
            + c["Yrr"] * r * abs(r)
            + c["Yuv"] * u * v
            + c["Yur"] * u * r
            + c["Ywp"] * w * p
            + c["Ypq"] * p * q
            + c["Yuudr"] * u * u * delta_r,
            c["Zww"] * w * abs(w)
            + c["Zqq"] * q * abs(q)
            + c["Zuw"] * u * w
            + c["Zuq"] * u * q
            + c["Zvp"] * v * p
            + c["Zrp"] * r * p
            + c["Zuuds"] * u * u * delta_s,
            c["Kpp"] * p * abs(p) + KPROP_PER_N * thrust_n,
            c["Mww"] * w * abs(w)
            + c["Mqq"] * q * abs(q)
            + c["Muw"] * u * w
            + c["Muq"] * u * q
            + c["Mvp"] * v * p
            + c["Mrp"] * r * p
            + c["Muuds"] * u * u * delta_s,
            c["Nvv"] * v * abs(v)
            + c["Nrr"] * r * abs(r)
            + c["Nuv"] * u * v
            + c["Nur"] * u * r
            + c["Nwp"] * w * p
            + c["Npq"] * p * q
            + c["Nuudr"] * u * u * delta_r,
        ]
    )
    # Rigid-body velocity terms of the left-hand side (xg = yg = 0).
    rb = np.array(
        [
            M * (-v * r + w * q + ZG * p * r),
            M * (-w * p + u * r + ZG * q * r),
            M * (-u * q + v * p - ZG * (p * p + q * q)),
            (IZZ - IYY) * q * r - M * ZG * (-w * p + u * r),
            (IXX - IZZ) * r * p + M * ZG * (-v * r + w * q),
            (IYY - IXX) * p * q,
        ]
    )
    return _MINV @ (tau - rb)


def kinematics(eta, nu) -> np.ndarray:
    """eta_dot = J(eta) nu: NED position and ZYX Euler-angle rates."""
    _, _, _, phi, theta, psi = eta
    u, v, w, p, q, r = nu
    sf, cf, st, ct, sp, cp = math.sin(phi), math.cos(phi), math.sin(theta), math.cos(theta), math.sin(psi), math.cos(psi)
    return np.array(
        [
            cp * ct * u + (cp * st * sf - sp * cf) * v + (cp * st * cf + sp * sf) * w,
            sp * ct * u + (sp * st * sf + cp * cf) * v + (sp * st * cf - cp * sf) * w,
            -st * u + ct * sf * v + ct * cf * w,
            p + (q * sf + r * cf) * st / ct,
            q * cf - r * sf,
            (q * sf + r * cf) / ct,
        ]
    )


class PresteroOracle:
    """RK4 integration of the full state (eta, nu, fin angles) at ``dt_s``."""

    def __init__(self, fin_time_constant_s: float = 0.1, dt_s: float = 0.01):
        self.tau = fin_time_constant_s
        self.dt = dt_s

    def derivative(self, s: np.ndarray, cmd_r: float, cmd_s: float, thrust_n: float) -> np.ndarray:
        eta, nu, dr, ds = s[0:6], s[6:12], s[12], s[13]
        if self.tau > 0:
            fins_dot = [(cmd_r - dr) / self.tau, (cmd_s - ds) / self.tau]
        else:
            fins_dot = [0.0, 0.0]
        return np.concatenate([kinematics(eta, nu), body_acceleration(nu, eta[3], eta[4], dr, ds, thrust_n), fins_dot])

    def simulate(self, law, thrust_n: float, duration_s: float, depth_m: float = 10.0, control_period_s: float = 0.1):
        """Start level at u = sqrt(T / 1.62), run ``law(t, state) -> (delta_r_cmd, delta_s_cmd)``
        (NED rad) held over each control period; returns a record of arrays, one row per period end."""
        s = np.zeros(14)
        s[2] = depth_m
        s[6] = math.sqrt(thrust_n / 1.62)
        n_sub = int(round(control_period_s / self.dt))
        rows = []
        t = 0.0
        for _ in range(int(round(duration_s / control_period_s))):
            cmd_r, cmd_s = law(t, s)
            if self.tau == 0:
                s[12], s[13] = cmd_r, cmd_s
            for _ in range(n_sub):
                k1 = self.derivative(s, cmd_r, cmd_s, thrust_n)
                k2 = self.derivative(s + 0.5 * self.dt * k1, cmd_r, cmd_s, thrust_n)
                k3 = self.derivative(s + 0.5 * self.dt * k2, cmd_r, cmd_s, thrust_n)
                k4 = self.derivative(s + self.dt * k3, cmd_r, cmd_s, thrust_n)
                s = s + self.dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
            t += control_period_s
            rows.append(np.concatenate([[t], s]))
        a = np.array(rows)
        names = ["t", "x", "y", "z", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r", "delta_r", "delta_s"]
        return {name: a[:, i] for i, name in enumerate(names)}
