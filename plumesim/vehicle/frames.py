"""NED <-> MuJoCo frames: the one place where MuJoCo's z-up frames meet Prestero's NED frames.

docs/design.md, "Frames and sign conventions". World: z up, x along the plume, heading
counter-clockwise from +x. Body: x forward, y to port, z up, origin at the centre of buoyancy.
Prestero's NED frames flip y and z of both. Roll is positive starboard side down and pitch
positive nose up in both conventions; heading (CCW) = -psi (NED yaw, clockwise).
:mod:`plumesim.vehicle.remus100` re-exports these functions.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

__all__ = ["to_ned", "from_ned", "ned_euler_from_quat", "quat_from_ned_euler"]


def to_ned(vector) -> np.ndarray:
    """A vector (or rows of vectors) from MuJoCo's z-up axes to NED axes: (x, y, z) -> (x, -y, -z).

    Valid for world vectors (positions, velocities, forces) and body vectors (velocities, angular
    velocities, forces, moments) alike, since both frames flip the same two axes.
    """
    v = np.array(vector, dtype=float)
    v[..., 1:3] *= -1.0
    return v


def from_ned(vector) -> np.ndarray:
    """Inverse of :func:`to_ned` (the flip is its own inverse)."""
    return to_ned(vector)


def ned_euler_from_quat(quat_wxyz) -> tuple[float, float, float]:
    """Prestero's (phi, theta, psi) (ZYX Euler angles in NED) from a MuJoCo body quaternion."""
    mat = np.empty(9)
    mujoco.mju_quat2Mat(mat, np.asarray(quat_wxyz, dtype=float))
    r = mat.reshape(3, 3)  # body (x fwd, y left, z up) -> world (z up)
    # R_ned = T R T with T = diag(1, -1, -1); then the usual ZYX extraction.
    phi = math.atan2(r[2, 1], r[2, 2])
    theta = math.asin(max(-1.0, min(1.0, r[2, 0])))
    psi = math.atan2(-r[1, 0], r[0, 0])
    return phi, theta, psi


def quat_from_ned_euler(phi: float, theta: float, psi: float) -> np.ndarray:
    """The MuJoCo body quaternion (w, x, y, z) of NED Euler angles (roll, pitch nose-up, yaw clockwise)."""
    cf, sf, ct, st, cp, sp = math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta), math.cos(psi), math.sin(psi)
    r_ned = np.array(
        [
            [cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf],
            [sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf],
            [-st, ct * sf, ct * cf],
        ]
    )
    t = np.diag([1.0, -1.0, -1.0])
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, (t @ r_ned @ t).ravel())
    return quat
