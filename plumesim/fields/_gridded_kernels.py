"""numba kernel of the gridded fields (plumesim.fields.gridded): multilinear interpolation in x, y, z and time.

``data`` is ``(nc, nt, nz, ny, nx)`` float64 (nc components: 1 for a concentration, 3 for a
current), on strictly increasing axes ``xs``, ``ys``, ``zs``; an axis of one node is constant
along it (and every coordinate is inside it). The time interpolation is chosen by the caller (two frame indices and a weight, once
per call). A point beyond an axis's ends (by more than :data:`EDGE_TOLERANCE` of its span) takes
the edge value (``outside_zero=False``, the currents) or zero (``outside_zero=True``, the concentrations). :func:`interpolate_reference`
is the NumPy version the tests compare with.
"""

from __future__ import annotations

import numba
import numpy as np

__all__ = ["interpolate", "interpolate_reference", "EDGE_TOLERANCE"]

EDGE_TOLERANCE = 1e-9
"""A point this fraction of an axis's span beyond its end is on the end (a grid turned and moved
into the world puts its edge nodes there by rounding)."""


@numba.njit(cache=True, inline="always")
def _locate(axis, q):
    """(index, weight, inside) of ``q`` on ``axis``: the cell [axis[i], axis[i+1]] and q's fraction in it."""
    n = axis.shape[0]
    if n == 1:  # a single node: constant along this axis, everywhere inside it
        return 0, 0.0, True
    tol = EDGE_TOLERANCE * (axis[n - 1] - axis[0])
    if q <= axis[0]:
        return 0, 0.0, q >= axis[0] - tol
    if q >= axis[n - 1]:
        return n - 2, 1.0, q <= axis[n - 1] + tol
    i = np.searchsorted(axis, q, side="right") - 1
    return i, (q - axis[i]) / (axis[i + 1] - axis[i]), True


@numba.njit(cache=True)
def interpolate(data, xs, ys, zs, t0, t1, tw, points, outside_zero, out):
    """``out[p, c]``: component c of the field at ``points[p]`` between frames t0 and t1 (weight tw on t1)."""
    nc = data.shape[0]
    nx, ny, nz = xs.shape[0], ys.shape[0], zs.shape[0]
    for p in range(points.shape[0]):
        ix, wx, inx = _locate(xs, points[p, 0])
        iy, wy, iny = _locate(ys, points[p, 1])
        iz, wz, inz = _locate(zs, points[p, 2])
        if outside_zero and not (inx and iny and inz):
            for c in range(nc):
                out[p, c] = 0.0
            continue
        jx = ix + 1 if nx > 1 else 0
        jy = iy + 1 if ny > 1 else 0
        jz = iz + 1 if nz > 1 else 0
        for c in range(nc):
            acc = 0.0
            for k in range(2):
                ti = t0 if k == 0 else t1
                wt = 1.0 - tw if k == 0 else tw
                if wt == 0.0:
                    continue
                f = data[c, ti]
                c00 = f[iz, iy, ix] * (1.0 - wx) + f[iz, iy, jx] * wx
                c01 = f[iz, jy, ix] * (1.0 - wx) + f[iz, jy, jx] * wx
                c10 = f[jz, iy, ix] * (1.0 - wx) + f[jz, iy, jx] * wx
                c11 = f[jz, jy, ix] * (1.0 - wx) + f[jz, jy, jx] * wx
                lower = c00 * (1.0 - wy) + c01 * wy
                upper = c10 * (1.0 - wy) + c11 * wy
                acc += wt * (lower * (1.0 - wz) + upper * wz)
            out[p, c] = acc


def _locate_reference(axis: np.ndarray, q: np.ndarray):
    n = len(axis)
    if n == 1:
        return np.zeros(len(q), dtype=int), np.zeros(len(q)), np.ones(len(q), dtype=bool), 0
    tol = EDGE_TOLERANCE * (axis[-1] - axis[0])
    inside = (q >= axis[0] - tol) & (q <= axis[-1] + tol)
    qc = np.clip(q, axis[0], axis[-1])
    i = np.clip(np.searchsorted(axis, qc, side="right") - 1, 0, n - 2)
    w = (qc - axis[i]) / (axis[i + 1] - axis[i])
    return i, w, inside, 1


def interpolate_reference(data, xs, ys, zs, t0, t1, tw, points, outside_zero):
    """NumPy version of :func:`interpolate`: the ``(n, nc)`` values."""
    points = np.asarray(points, dtype=float)
    (ix, wx, inx, sx), (iy, wy, iny, sy), (iz, wz, inz, sz) = (
        _locate_reference(np.asarray(a, dtype=float), points[:, k]) for k, a in enumerate((xs, ys, zs))
    )
    frames = (1.0 - tw) * data[:, t0] + tw * data[:, t1] if tw else data[:, t0]  # (nc, nz, ny, nx)
    out = 0.0
    for dz, fz in ((0, 1.0 - wz), (sz, wz)):
        for dy, fy in ((0, 1.0 - wy), (sy, wy)):
            for dx, fx in ((0, 1.0 - wx), (sx, wx)):
                out = out + (fz * fy * fx)[:, None] * frames[:, iz + dz, iy + dy, ix + dx].T
    out = np.array(out, dtype=float).reshape(len(points), data.shape[0])
    if outside_zero:
        out[~(inx & iny & inz)] = 0.0
    return out
