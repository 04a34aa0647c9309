"""Vectorised NumPy implementations of the plume kernels in ``_plume_kernels``.

They compute the same numbers as the numba kernels (the same counter-based random words, the
same arithmetic), so a test can compare the two to rounding, and the benchmark can time the
kernels against an honest vectorised NumPy version of the same step. The query reference is a
brute-force scan, independent of the spatial hash it checks.
"""

from __future__ import annotations

import numpy as np

from plumesim.fields._flow_kernels import sample_grid_reference
from plumesim.fields._plume_rng import _M1, _M2, _S27, _S30, _S31, CELL_OFFSET, GAMMA

__all__ = [
    "step_reference",
    "compact_reference",
    "release_reference",
    "count_in_spheres_reference",
    "gaussian_puffs_reference",
]

_U1 = np.uint64(1)
_BITS21 = np.uint64((1 << 21) - 1)


def _mix64(z: np.ndarray) -> np.ndarray:
    z = (z ^ (z >> _S30)) * _M1
    z = (z ^ (z >> _S27)) * _M2
    return z ^ (z >> _S31)


def _uniforms(key: np.uint64, counters: np.ndarray) -> np.ndarray:
    """(3, n) uniforms on (0, 1) for the given counters of stream ``key``."""
    h = _mix64(np.uint64(key) + (counters.astype(np.uint64) + _U1) * GAMMA)
    shifts = (np.uint64(0), np.uint64(21), np.uint64(42))
    return np.stack([((h >> s) & _BITS21).astype(np.float64) + 0.5 for s in shifts]) / float(1 << 21)


def cell_hash_reference(points: np.ndarray, inv_h: float) -> np.ndarray:
    """Hash key of the cell holding each point (cells of size ``1 / inv_h``)."""
    idx = np.floor(points * inv_h).astype(np.int64) + CELL_OFFSET
    packed = idx[:, 0].astype(np.uint64) | (idx[:, 1].astype(np.uint64) << np.uint64(21))
    return _mix64(packed | (idx[:, 2].astype(np.uint64) << np.uint64(42)))


def _rise_reference(age: np.ndarray, rise) -> np.ndarray:
    if rise[0] <= 0.0:
        return np.zeros_like(age)
    return np.minimum((rise[0] * (age + rise[2])) ** 0.75 - rise[1], rise[3])


def step_reference(pos, age, dt, amp, grid, pvel, box, max_age, rise, reflect, key, uniform=None):
    """One step of every particle in ``pos`` (n, 3): returns new (pos, age, alive mask).

    The current is ``uniform`` (3,) everywhere when given, else bilinear on ``grid`` (a
    :class:`plumesim.fields.flow.FlowGrid`) or, when that is ``None``, the rows of ``pvel``; the
    other arguments are those of ``step_particles``.
    """
    n = len(pos)
    if uniform is not None:
        vel = np.broadcast_to(np.asarray(uniform, dtype=float), (n, 3))
    elif grid is not None:
        vel = sample_grid_reference(grid.velocity, grid.x0, grid.y0, grid.dx, grid.dy, pos)
    else:
        vel = pvel
    r = _uniforms(key, np.arange(n))
    # the same association as the kernel: x + (u dt + step), z + ((w dt + step) + rise)
    disp = vel * dt + np.asarray(amp)[None, :] * (2.0 * r.T - 1.0)
    disp[:, 2] += _rise_reference(age + dt, rise) - _rise_reference(age, rise)
    new = pos + disp
    new_age = age + dt
    zmin, zmax = box[4], box[5]
    if reflect:
        z = new[:, 2]
        z = np.where(z > zmax, np.maximum(2.0 * zmax - z, zmin), z)
        new[:, 2] = np.where(z < zmin, np.minimum(2.0 * zmin - z, zmax), z)
    lo = np.array([box[0], box[2], box[4]])
    hi = np.array([box[1], box[3], box[5]])
    alive = np.all((new >= lo) & (new <= hi), axis=1) & (new_age <= max_age)
    return new, new_age, alive


def compact_reference(pos, age, alive):
    """The arrays after removing the dead rows the way ``compact`` does, vectorised.

    With m survivors, the dead rows below m (lowest first) receive the live rows at or above m
    (highest first).
    """
    m = int(alive.sum())
    holes = np.flatnonzero(~alive[:m])
    movers = (np.flatnonzero(alive[m:]) + m)[::-1]
    out = []
    for arr in (pos, age):
        kept = arr[:m].copy()
        kept[holes] = arr[movers]
        out.append(kept)
    return tuple(out)


def release_reference(n_new, source, radius, dt, vel, diffusivity, rise, key):
    """The (pos, age) of ``n_new`` particles released in one step, as ``release`` makes them."""
    j = np.arange(n_new)
    ur, umu, uphi = _uniforms(key, 3 * j)
    us = _uniforms(key, 3 * j + 1)[0]
    ux, uy, uz = _uniforms(key, 3 * j + 2)
    r = radius * ur ** (1.0 / 3.0)
    mu = 2.0 * umu - 1.0
    sin_theta = np.sqrt(np.maximum(0.0, 1.0 - mu * mu))
    phi = 2.0 * np.pi * uphi
    s = us * dt
    k = np.asarray(diffusivity, dtype=float)
    pos = np.stack(
        [
            source[0] + r * sin_theta * np.cos(phi) + vel[0] * s + np.sqrt(6.0 * k[0] * s) * (2.0 * ux - 1.0),
            source[1] + r * sin_theta * np.sin(phi) + vel[1] * s + np.sqrt(6.0 * k[1] * s) * (2.0 * uy - 1.0),
            source[2] + r * mu + vel[2] * s + np.sqrt(6.0 * k[2] * s) * (2.0 * uz - 1.0) + _rise_reference(s, rise),
        ],
        axis=1,
    )
    return pos, s


def count_in_spheres_reference(points, radius, pos) -> np.ndarray:
    """Brute force: the number of particles within ``radius`` of each point."""
    d2 = ((pos[None, :, :] - points[:, None, :]) ** 2).sum(axis=2)
    return (d2 <= radius * radius).sum(axis=1)


def gaussian_puffs_reference(points, sigma, cutoff, pos) -> np.ndarray:
    """Brute force: the sum of ``exp(-d**2 / (2 sigma**2))`` over the particles within ``cutoff`` of each point."""
    d2 = ((pos[None, :, :] - points[:, None, :]) ** 2).sum(axis=2)
    return np.where(d2 <= cutoff * cutoff, np.exp(-d2 / (2.0 * sigma * sigma)), 0.0).sum(axis=1)
