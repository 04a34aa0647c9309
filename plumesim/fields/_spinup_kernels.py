"""Numba kernel of the closed-form spin-up of a plume in a uniform steady current.

In a uniform steady current ``U`` the stepped plume gives a particle of age ``a`` the position
``x0 + U a + rise(a) + W``: ``x0`` its release point (uniform in the source sphere), ``rise`` the
buoyant rise (in closed form) and ``W`` the random walk, of variance ``2 K a`` per axis and
Gaussian in the limit. Release instants are uniform in the spin-up, ``rate`` a second. So the
developed plume is drawn particle by particle in one pass, with the stepped plume's statistics.

Removal at an absorbing face at ``b``: given the release and end points of a Brownian path of
variance ``v``, the probability that it crossed the face in between is the Brownian-bridge
crossing probability ``exp(-2 (b - x0)(b - x) / v)``. The stepped plume looks once a move
(every ``monitor_dt`` s), so the face is moved out by ``BGK_BETA * sigma * sqrt(monitor_dt)``
(Broadie, Glasserman and Kou 1997). With a buoyant rise the chord is used instead of the mean
path. A reflecting surface and seabed fold the end point into the water column by the method
of images, exact for a walk without vertical drift (the caller checks there is none).

Random words come from the step kernel's counter-based SplitMix64 stream
(``_plume_rng._uniforms``), under the plume's spin-up key: three words a particle.
"""

from __future__ import annotations

import numba
import numpy as np

from plumesim.fields._plume_kernels import _rise
from plumesim.fields._plume_rng import _uniforms, cell_hash

__all__ = ["BGK_BETA", "draw_developed"]

BGK_BETA = 0.5826
"""-zeta(1/2) / sqrt(2 pi): the continuity correction of a barrier watched at discrete times."""


@numba.njit(cache=True, inline="always")
def _survival(x0, x, var, step_sd, lo, hi):
    """Probability that a Brownian bridge from x0 to x (variance ``var``) never crossed lo or hi."""
    if var <= 0.0:
        return 1.0
    lo_eff = lo - BGK_BETA * step_sd
    hi_eff = hi + BGK_BETA * step_sd
    p = np.exp(-2.0 * (hi_eff - x0) * (hi_eff - x) / var) + np.exp(-2.0 * (x0 - lo_eff) * (x - lo_eff) / var)
    return max(0.0, 1.0 - p)


@numba.njit(cache=True, inline="always")
def _fold(z, lo, hi):
    """``z`` folded into [lo, hi] by repeated mirroring (the images of a reflected walk)."""
    span = hi - lo
    r = (z - lo) % (2.0 * span)
    return lo + (r if r <= span else 2.0 * span - r)


@numba.njit(cache=True)
def draw_developed(
    pos, age, cell, n_released, duration, source, radius, vel, diffusivity, box, max_age, rise, reflect, monitor_dt, key, inv_h
):
    """Draw the plume of ``n_released`` particles released during ``duration`` seconds; returns the live count.

    Particle j's release instant is uniform in the j-th of ``n_released`` equal slices of the
    spin-up (stratified, as the stepped release's fixed count a step is), so its age is
    ``duration - (j + u) duration / n_released``. Survivors (inside ``box``, not older than
    ``max_age``, and not removed on the way, see the module docstring) are written in release
    order into ``pos``, ``age``, ``cell``; at most ``pos.shape[0]`` are written, and a return
    value above that says the plume outgrew its capacity (the caller then steps instead).
    """
    cap = pos.shape[0]
    m = 0
    slice_s = duration / n_released if n_released > 0 else 0.0
    two_pi = 2.0 * np.pi
    sd_step = np.sqrt(2.0 * diffusivity * monitor_dt)
    for j in range(n_released):
        ua, ur, umu = _uniforms(key, 3 * j)
        uphi, g1, g2 = _uniforms(key, 3 * j + 1)
        g3, g4, us = _uniforms(key, 3 * j + 2)
        a = duration - (j + ua) * slice_s
        if a > max_age:
            continue
        r = radius * ur ** (1.0 / 3.0)
        mu = 2.0 * umu - 1.0
        sin_theta = np.sqrt(max(0.0, 1.0 - mu * mu))
        phi = two_pi * uphi
        x0 = source[0] + r * sin_theta * np.cos(phi)
        y0 = source[1] + r * sin_theta * np.sin(phi)
        z0 = source[2] + r * mu
        rad12 = np.sqrt(-2.0 * np.log(g1))
        n0 = rad12 * np.cos(two_pi * g2)
        n1 = rad12 * np.sin(two_pi * g2)
        n2 = np.sqrt(-2.0 * np.log(g3)) * np.cos(two_pi * g4)
        vx = 2.0 * diffusivity[0] * a
        vy = 2.0 * diffusivity[1] * a
        vz = 2.0 * diffusivity[2] * a
        x = x0 + vel[0] * a + np.sqrt(vx) * n0
        y = y0 + vel[1] * a + np.sqrt(vy) * n1
        z = z0 + vel[2] * a + np.sqrt(vz) * n2 + _rise(a, rise)
        if reflect:
            z = _fold(z, box[4], box[5])
        if x < box[0] or x > box[1] or y < box[2] or y > box[3] or z < box[4] or z > box[5]:
            continue
        keep = _survival(x0, x, vx, sd_step[0], box[0], box[1]) * _survival(y0, y, vy, sd_step[1], box[2], box[3])
        if not reflect:
            keep *= _survival(z0, z, vz, sd_step[2], box[4], box[5])
        if us > keep:
            continue
        if m < cap:
            pos[m, 0] = x
            pos[m, 1] = y
            pos[m, 2] = z
            age[m] = a
            cell[m] = cell_hash(int(np.floor(x * inv_h)), int(np.floor(y * inv_h)), int(np.floor(z * inv_h)))
        m += 1
    return m
