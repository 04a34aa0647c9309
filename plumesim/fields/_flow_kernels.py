"""Numba kernels of the current fields, each beside the NumPy reference that a test compares it with.

A gridded current is an array ``velocity[i, j, c]`` of shape ``(nx, ny, 3)`` (m/s): node
``(i, j)`` sits at ``(x0 + i dx, y0 + j dy)``, component ``c`` is u, v, w. Between nodes the
current is bilinear; beyond the grid the edge value holds (constant extrapolation). The grid
is 2-D: the current does not vary with depth.
"""

from __future__ import annotations

import math

import numba
import numpy as np

__all__ = [
    "bilinear_at",
    "bilinear_cols",
    "cell_corners",
    "is_uniform",
    "is_planar",
    "sample_grid",
    "sample_grid_reference",
    "advance_interior",
    "advance_interior_reference",
    "apply_boundary",
    "apply_boundary_reference",
]


@numba.njit(cache=True, inline="always")
def _cell_weights(nx, ny, x0, y0, inv_dx, inv_dy, x, y):
    """The cell (i, j) of an ``nx`` x ``ny`` grid holding (x, y) (clamped to the grid) and its corners'
    weights (w00, w10, w01, w11)."""
    fx = (x - x0) * inv_dx
    fy = (y - y0) * inv_dy
    fx = min(max(fx, 0.0), nx - 1.0)
    fy = min(max(fy, 0.0), ny - 1.0)
    i = min(int(fx), nx - 2)
    j = min(int(fy), ny - 2)
    tx = fx - i
    ty = fy - j
    return i, j, (1.0 - tx) * (1.0 - ty), tx * (1.0 - ty), (1.0 - tx) * ty, tx * ty


@numba.njit(cache=True, inline="always")
def _bilinear_weights(velocity, x0, y0, inv_dx, inv_dy, x, y):
    """:func:`_cell_weights` in the grid ``velocity`` (nx, ny, 3)."""
    return _cell_weights(velocity.shape[0], velocity.shape[1], x0, y0, inv_dx, inv_dy, x, y)


@numba.njit(cache=True, inline="always")
def _bilinear_component(velocity, i, j, w00, w10, w01, w11, c):
    return w00 * velocity[i, j, c] + w10 * velocity[i + 1, j, c] + w01 * velocity[i, j + 1, c] + w11 * velocity[i + 1, j + 1, c]


@numba.njit(cache=True, inline="always")
def bilinear_at(velocity, x0, y0, inv_dx, inv_dy, x, y):
    """(u, v, w) at (x, y) by bilinear interpolation; the edge value beyond the grid."""
    i, j, w00, w10, w01, w11 = _bilinear_weights(velocity, x0, y0, inv_dx, inv_dy, x, y)
    u = _bilinear_component(velocity, i, j, w00, w10, w01, w11, 0)
    v = _bilinear_component(velocity, i, j, w00, w10, w01, w11, 1)
    w = _bilinear_component(velocity, i, j, w00, w10, w01, w11, 2)
    return u, v, w


@numba.njit(cache=True)
def cell_corners(velocity, planar):
    """The grid ``velocity`` (nx, ny, 3) cell by cell, for :func:`bilinear_cols`: ``corners[i, j]`` holds
    the values of cell (i, j)'s corners (i, j), (i + 1, j), (i, j + 1), (i + 1, j + 1), u's four, then
    v's, then (unless ``planar``, see :func:`is_planar`) w's: shape (nx - 1, ny - 1, 8 or 12).

    A point's current then reads one contiguous run of 64 or 96 bytes instead of four rows of the
    grid (a plume move of 1e5 particles in the meander's 71 x 71 grid: about 2 ns a particle less)."""
    nx, ny = velocity.shape[0], velocity.shape[1]
    ncomp = 2 if planar else 3
    out = np.empty((nx - 1, ny - 1, 4 * ncomp))
    for i in range(nx - 1):
        for j in range(ny - 1):
            for c in range(ncomp):
                out[i, j, 4 * c] = velocity[i, j, c]
                out[i, j, 4 * c + 1] = velocity[i + 1, j, c]
                out[i, j, 4 * c + 2] = velocity[i, j + 1, c]
                out[i, j, 4 * c + 3] = velocity[i + 1, j + 1, c]
    return out


@numba.njit(cache=True, inline="always")
def _corner_sum(c, k, w00, w10, w01, w11):
    """:func:`_bilinear_component`'s sum, in its order, over the corner values ``c[k : k + 4]``."""
    return w00 * c[k] + w10 * c[k + 1] + w01 * c[k + 2] + w11 * c[k + 3]


@numba.njit(cache=True, inline="always")
def bilinear_cols(flat, lo, hi, corners, x0, y0, inv_dx, inv_dy, planar, cols):
    """:func:`bilinear_at` at points ``lo`` to ``hi`` of ``flat`` (points as one row: x, y, z, x, ...)
    into ``cols[:, :hi - lo]`` (3, n), a row per component, the same numbers, from the grid's
    :func:`cell_corners` (made with the same ``planar``); when ``planar`` the w row is left as it is
    (bilinear_at's w is +0.0 there: the caller keeps +0.0 in it)."""
    nx, ny = corners.shape[0] + 1, corners.shape[1] + 1
    p = flat[3 * lo : 3 * hi]
    if planar:
        for j in range(hi - lo):
            i, k, w00, w10, w01, w11 = _cell_weights(nx, ny, x0, y0, inv_dx, inv_dy, p[3 * j], p[3 * j + 1])
            c = corners[i, k]
            cols[0, j] = _corner_sum(c, 0, w00, w10, w01, w11)
            cols[1, j] = _corner_sum(c, 4, w00, w10, w01, w11)
    else:
        for j in range(hi - lo):
            i, k, w00, w10, w01, w11 = _cell_weights(nx, ny, x0, y0, inv_dx, inv_dy, p[3 * j], p[3 * j + 1])
            c = corners[i, k]
            cols[0, j] = _corner_sum(c, 0, w00, w10, w01, w11)
            cols[1, j] = _corner_sum(c, 4, w00, w10, w01, w11)
            cols[2, j] = _corner_sum(c, 8, w00, w10, w01, w11)


@numba.njit(cache=True)
def is_uniform(velocity):
    """Whether every node of ``velocity`` (nx, ny, 3) holds the same (u, v, w) as the first (``==``: a NaN never does)."""
    nx, ny = velocity.shape[0], velocity.shape[1]
    for i in range(nx):
        for j in range(ny):
            for c in range(3):
                if not velocity[i, j, c] == velocity[0, 0, c]:
                    return False
    return True


@numba.njit(cache=True)
def is_planar(velocity):
    """Whether the w component of ``velocity`` (nx, ny, 3) is +0.0 at every node (not -0.0): then the
    bilinear w at any finite point is +0.0 too (non-negative weights times +0.0, summed). Every node
    is read, with no early exit, so that LLVM vectorises the loop (it runs once a plume step)."""
    bad = False
    for i in range(velocity.shape[0]):
        for j in range(velocity.shape[1]):
            w = velocity[i, j, 2]
            bad |= (w != 0.0) | (math.copysign(1.0, w) < 0.0)
    return not bad


@numba.njit(cache=True)
def sample_grid(velocity, x0, y0, dx, dy, points, out):
    """Write the bilinear current at each of ``points`` (n, 3) into ``out`` (n, 3)."""
    inv_dx = 1.0 / dx
    inv_dy = 1.0 / dy
    for k in range(points.shape[0]):
        u, v, w = bilinear_at(velocity, x0, y0, inv_dx, inv_dy, points[k, 0], points[k, 1])
        out[k, 0] = u
        out[k, 1] = v
        out[k, 2] = w


def sample_grid_reference(velocity, x0, y0, dx, dy, points):
    """NumPy reference of :func:`sample_grid`: the bilinear current at ``points``, (n, 3)."""
    nx, ny = velocity.shape[:2]
    fx = np.clip((points[:, 0] - x0) * (1.0 / dx), 0.0, nx - 1.0)
    fy = np.clip((points[:, 1] - y0) * (1.0 / dy), 0.0, ny - 1.0)
    i = np.minimum(fx.astype(np.int64), nx - 2)
    j = np.minimum(fy.astype(np.int64), ny - 2)
    tx = (fx - i)[:, None]
    ty = (fy - j)[:, None]
    return (
        (1 - tx) * (1 - ty) * velocity[i, j]
        + tx * (1 - ty) * velocity[i + 1, j]
        + (1 - tx) * ty * velocity[i, j + 1]
        + tx * ty * velocity[i + 1, j + 1]
    )


@numba.njit(cache=True, inline="always")
def _lagrange4(t):
    """Weights of 4-point (cubic) Lagrange interpolation at nodes -1, 0, 1, 2 for 0 <= t <= 1."""
    return (
        -t * (t - 1.0) * (t - 2.0) / 6.0,
        (t + 1.0) * (t - 1.0) * (t - 2.0) / 2.0,
        -(t + 1.0) * t * (t - 2.0) / 2.0,
        (t + 1.0) * t * (t - 1.0) / 6.0,
    )


@numba.njit(cache=True, inline="always")
def _cubic_at(field, fi, fj, c):
    """Bicubic Lagrange interpolation of component ``c`` at fractional node (fi, fj), stencil clamped to the grid."""
    nx = field.shape[0]
    ny = field.shape[1]
    fi = min(max(fi, 0.0), nx - 1.0)
    fj = min(max(fj, 0.0), ny - 1.0)
    i = min(int(fi), nx - 2)
    j = min(int(fj), ny - 2)
    a0, a1, a2, a3 = _lagrange4(fi - i)
    b0, b1, b2, b3 = _lagrange4(fj - j)
    im = max(i - 1, 0)
    ip = min(i + 2, nx - 1)
    jm = max(j - 1, 0)
    jp = min(j + 2, ny - 1)
    return (
        b0 * (a0 * field[im, jm, c] + a1 * field[i, jm, c] + a2 * field[i + 1, jm, c] + a3 * field[ip, jm, c])
        + b1 * (a0 * field[im, j, c] + a1 * field[i, j, c] + a2 * field[i + 1, j, c] + a3 * field[ip, j, c])
        + b2 * (a0 * field[im, j + 1, c] + a1 * field[i, j + 1, c] + a2 * field[i + 1, j + 1, c] + a3 * field[ip, j + 1, c])
        + b3 * (a0 * field[im, jp, c] + a1 * field[i, jp, c] + a2 * field[i + 1, jp, c] + a3 * field[ip, jp, c])
    )


@numba.njit(cache=True)
def advance_interior(old, new, dt, dx, dy, half_kx, half_ky):
    """One step of ``du/dt + (u . grad) u = half_kx u_xx + half_ky u_yy`` on the interior nodes.

    Advection is semi-Lagrangian (departure point by one midpoint iteration, bicubic Lagrange
    interpolation: unconditionally stable and far less diffusive than upwinding on a coarse
    grid); diffusion is explicit central differences of the old field. Boundary nodes of
    ``new`` are left for the caller. Only the u and v components evolve.
    """
    nx = old.shape[0]
    ny = old.shape[1]
    inv_dx = 1.0 / dx
    inv_dy = 1.0 / dy
    cx = half_kx * dt * inv_dx * inv_dx
    cy = half_ky * dt * inv_dy * inv_dy
    for i in range(1, nx - 1):
        for j in range(1, ny - 1):
            # departure point in node units: x_d = x - dt u(x - dt u / 2)
            ui = old[i, j, 0] * dt * inv_dx
            vj = old[i, j, 1] * dt * inv_dy
            um, vm, _ = bilinear_at(old, 0.0, 0.0, 1.0, 1.0, i - 0.5 * ui, j - 0.5 * vj)
            fi = i - um * dt * inv_dx
            fj = j - vm * dt * inv_dy
            for c in range(2):
                lap = cx * (old[i + 1, j, c] - 2.0 * old[i, j, c] + old[i - 1, j, c]) + cy * (
                    old[i, j + 1, c] - 2.0 * old[i, j, c] + old[i, j - 1, c]
                )
                new[i, j, c] = _cubic_at(old, fi, fj, c) + lap


def _lagrange4_reference(t):
    return np.stack(
        [-t * (t - 1) * (t - 2) / 6, (t + 1) * (t - 1) * (t - 2) / 2, -(t + 1) * t * (t - 2) / 2, (t + 1) * t * (t - 1) / 6]
    )


def advance_interior_reference(old, dt, dx, dy, half_kx, half_ky):
    """NumPy reference of :func:`advance_interior`: returns the new field (boundary copied from ``old``)."""
    nx, ny = old.shape[:2]
    new = old.copy()
    ii, jj = np.meshgrid(np.arange(1, nx - 1), np.arange(1, ny - 1), indexing="ij")
    ii = ii.ravel()
    jj = jj.ravel()
    u = old[ii, jj, 0] * dt / dx
    v = old[ii, jj, 1] * dt / dy
    mid = np.stack([ii - 0.5 * u, jj - 0.5 * v, np.zeros_like(u)], axis=1)
    vel_mid = sample_grid_reference(old, 0.0, 0.0, 1.0, 1.0, mid)
    fi = np.clip(ii - vel_mid[:, 0] * dt / dx, 0.0, nx - 1.0)
    fj = np.clip(jj - vel_mid[:, 1] * dt / dy, 0.0, ny - 1.0)
    i0 = np.minimum(fi.astype(np.int64), nx - 2)
    j0 = np.minimum(fj.astype(np.int64), ny - 2)
    a = _lagrange4_reference(fi - i0)
    b = _lagrange4_reference(fj - j0)
    for c in range(2):
        total = np.zeros(len(ii))
        for q in range(4):
            jq = np.clip(j0 - 1 + q, 0, ny - 1)
            row = np.zeros(len(ii))
            for p in range(4):
                ip = np.clip(i0 - 1 + p, 0, nx - 1)
                row += a[p] * old[ip, jq, c]
            total += b[q] * row
        lap = half_kx * dt / dx**2 * (old[ii + 1, jj, c] - 2 * old[ii, jj, c] + old[ii - 1, jj, c]) + half_ky * dt / dy**2 * (
            old[ii, jj + 1, c] - 2 * old[ii, jj, c] + old[ii, jj - 1, c]
        )
        new[ii, jj, c] = total + lap
    return new


@numba.njit(cache=True)
def apply_boundary(velocity, noise, mean, ramp_x, ramp_y):
    """The edges' (u, v) of ``velocity`` (nx, ny, 3), each the linear blend of its corners' (u, v) = ``noise[k] + mean[0],
    noise[4 + k] + mean[1]`` (corner k = (x0, y0), (x1, y0), (x0, y1), (x1, y1)) along ``ramp_x`` (nx,) or ``ramp_y``
    (ny,): :func:`apply_boundary_reference`'s numbers, edge after edge in its order (the x edges overwrite the corners)."""
    nx, ny = velocity.shape[0], velocity.shape[1]
    c = np.empty((4, 2))
    for k in range(4):
        c[k, 0] = noise[k] + mean[0]
        c[k, 1] = noise[4 + k] + mean[1]
    for a in range(2):
        for i in range(nx):
            velocity[i, 0, a] = c[0, a] + ramp_x[i] * (c[1, a] - c[0, a])
    for a in range(2):
        for i in range(nx):
            velocity[i, ny - 1, a] = c[2, a] + ramp_x[i] * (c[3, a] - c[2, a])
    for a in range(2):
        for j in range(ny):
            velocity[0, j, a] = c[0, a] + ramp_y[j] * (c[2, a] - c[0, a])
    for a in range(2):
        for j in range(ny):
            velocity[nx - 1, j, a] = c[1, a] + ramp_y[j] * (c[3, a] - c[1, a])


def apply_boundary_reference(velocity, noise, mean, ramp_x, ramp_y):
    """NumPy reference of :func:`apply_boundary` (what ``MeanderingFlow._apply_boundary`` ran before it)."""
    c = np.stack([noise[:4], noise[4:]], axis=1) + np.asarray(mean, dtype=float)
    rx = ramp_x[:, None]
    ry = ramp_y[:, None]
    velocity[:, 0, :2] = c[0] + rx * (c[1] - c[0])  # edge y = y0
    velocity[:, -1, :2] = c[2] + rx * (c[3] - c[2])  # edge y = y1
    velocity[0, :, :2] = c[0] + ry * (c[2] - c[0])  # edge x = x0
    velocity[-1, :, :2] = c[1] + ry * (c[3] - c[1])  # edge x = x1
