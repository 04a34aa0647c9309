"""The REMUS 100 hull as a Myring body of revolution (Prestero 2001, section 2.2 and table 2.1).

One definition of the hull's shape for the two places that need it: the mesh the MJCF draws
(``assets/remus100/make_hull_mesh.py`` writes ``remus100_hull.obj`` from :func:`myring_radius`)
and the free surface of the hydrodynamics (:func:`hull_stations`: the hull cut into thin slices,
whose submerged parts give the buoyancy and scale the hydrodynamic forces near the surface).

Profile: nose r(x) = d/2 (1 - ((x + a_off - a)/a)^2)^(1/n) for 0 <= x <= a - a_off, a cylinder
of diameter d up to l_f, and the tail r(x) = d/2 - (3d/(2c^2) - tan(theta)/c) (x - l_f)^2 +
(d/c^3 - tan(theta)/c^2) (x - l_f)^3, with x measured aft from the (truncated) nose tip; the
truncated nose and tail (offsets a_off, c_off) give the 1.33 m length. Body frame: x forward,
origin at the centre of buoyancy 0.611 m aft of the nose (table A.3).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "A_NOSE",
    "A_OFFSET",
    "B_MID",
    "C_TAIL",
    "C_OFFSET",
    "N_NOSE",
    "THETA_TAIL",
    "DIAMETER",
    "LENGTH",
    "L_F",
    "CB_FROM_NOSE",
    "myring_radius",
    "hull_stations",
]

# Prestero (2001) table 2.1, metres and radians.
A_NOSE = 0.191
A_OFFSET = 0.0165
B_MID = 0.654
C_TAIL = 0.541
C_OFFSET = 0.0368
N_NOSE = 2.0
THETA_TAIL = 0.436
DIAMETER = 0.191
LENGTH = A_NOSE + B_MID + C_TAIL - A_OFFSET - C_OFFSET  # 1.3327 m
L_F = A_NOSE - A_OFFSET + B_MID  # start of the tail section, 0.8285 m from the nose
CB_FROM_NOSE = 0.611  # table A.3


def myring_radius(x_from_nose: float) -> float:
    """Hull radius (m) at ``x_from_nose`` metres aft of the (truncated) nose tip."""
    x = min(max(x_from_nose, 0.0), LENGTH)
    if x <= A_NOSE - A_OFFSET:
        s = (x + A_OFFSET - A_NOSE) / A_NOSE
        return 0.5 * DIAMETER * max(1.0 - s * s, 0.0) ** (1.0 / N_NOSE)
    if x <= L_F:
        return 0.5 * DIAMETER
    t = x - L_F
    tan_t = math.tan(THETA_TAIL)
    return (
        0.5 * DIAMETER
        - (3.0 * DIAMETER / (2.0 * C_TAIL**2) - tan_t / C_TAIL) * t * t
        + (DIAMETER / C_TAIL**3 - tan_t / C_TAIL**2) * t**3
    )


def hull_stations(n: int) -> np.ndarray:
    """The hull cut into ``n`` slices of equal length: rows (x, r, w).

    ``x`` is the slice's centre on the body axis (m, forward of the CB), ``r`` its radius (m)
    and ``w`` its share of the hull's volume (pi r^2 dx, normalised to sum to 1: midpoint rule).
    """
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise ValueError(f"n = {n!r}: must be an integer >= 1")
    dx = LENGTH / n
    s = (np.arange(n) + 0.5) * dx
    r = np.array([myring_radius(v) for v in s])
    w = r * r
    return np.ascontiguousarray(np.stack([CB_FROM_NOSE - s, r, w / w.sum()], axis=1))
