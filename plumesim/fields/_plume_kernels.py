"""Numba kernels of the Lagrangian plume's particles: the step, the removal and the release.

Their NumPy references live in ``_plume_reference``. Particles live in preallocated arrays:
``pos`` (cap, 3) world metres and ``age`` (cap,) seconds; the first ``n`` rows are live. ``cell``
(cap,), the spatial-hash key of each particle's cell, is filled by :func:`build_hash` when a query
needs the hash (the step does not keep it).

Randomness is counter-based (``_plume_rng``, whose stream keys and constants this module
re-exports), so that a particle's increments do not depend on which thread moves it. The
turbulent increment per axis is uniform on ``[-sqrt(6 K dt), sqrt(6 K dt)]``: zero mean and
variance 2 K dt, as the random-walk model requires (the sum of many such steps is Gaussian). The
spatial hash and the sensing kernels that query it are in ``_plume_hash_kernels``, re-exported here.
"""

from __future__ import annotations

import numba
import numpy as np

from plumesim.fields._flow_kernels import bilinear_cols
from plumesim.fields._plume_hash_kernels import build_hash, count_in_spheres, gaussian_puffs_at
from plumesim.fields._plume_rng import (
    _INV21,
    CELL_OFFSET,
    GAMMA_STEP,
    MASK64,
    RELEASE_SALT,
    _centred,
    _uniforms,
    mix64,
    step_key,
)

__all__ = [
    "CHUNK",
    "BLOCK",
    "CELL_OFFSET",
    "MASK64",
    "GAMMA_STEP",
    "RELEASE_SALT",
    "MODE_ROWS",
    "MODE_GRID",
    "MODE_UNIFORM",
    "MODE_PLANAR",
    "mix64",
    "step_key",
    "step_particles",
    "step_particles_serial",
    "compact",
    "release",
    "build_hash",
    "count_in_spheres",
    "gaussian_puffs_at",
]

CHUNK = 2048
"""Particles per work item of the parallel step: fixed, so removals do not depend on the thread count."""
BLOCK = 256
"""Particles a step moves before it tests them for removal and gathering (a few kB: still in L1)."""
MODE_ROWS, MODE_GRID, MODE_UNIFORM, MODE_PLANAR = 0, 1, 2, 3
"""Where the step kernel reads each particle's current: a row per particle, a bilinear grid, one velocity for
all, a bilinear grid whose w is +0.0 everywhere (``_flow_kernels.is_planar``: its (u, v) only, w = 0, the same
numbers as MODE_GRID at every finite position)."""
_MODE_COLS = 4
"""For :func:`_move_span` only: particle ``lo + j``'s current is column j of ``rows`` (3, n), a block's."""


@numba.njit(cache=True, inline="always")
def _rise(age, rise):
    """Height risen by a buoyant particle of this age (m); ``rise = (c43, z_v, a_v, height)``, c43 = 0 for none."""
    if rise[0] <= 0.0:
        return 0.0
    return min((rise[0] * (age + rise[2])) ** 0.75 - rise[1], rise[3])


@numba.njit(cache=True, inline="always")
def _in_gather(x, y, z, inv_h, g0, g1, g2, g3, g4, g5):
    """Whether (x, y, z) lies in the cells ``[g0, g1) x [g2, g3) x [g4, g5)`` (cell units, integers as
    floats): ``floor(x * inv_h)`` is in range exactly when ``x * inv_h`` is, so no floor is needed."""
    fx = x * inv_h
    fy = y * inv_h
    fz = z * inv_h
    return fx >= g0 and fx < g1 and fy >= g2 and fy < g3 and fz >= g4 and fz < g5


@numba.njit(cache=True, inline="always")
def _move_span(flat, age, rows, row0, lo, hi, dt, s0, s1, s2, mode, u, v, w, key, buoyant, rise, reflect, zmin, zmax):
    """Move particles ``lo`` to ``hi`` (see :func:`step_particles`; ``flat``: the positions as one row,
    ``s = amp * 2**-21``, see :func:`_centred`) in the current ``(u, v, w)`` (:data:`MODE_UNIFORM`) or,
    for particle ``lo + j``, the current ``rows[row0 + j]`` (:data:`MODE_ROWS`) or ``rows[:, j]`` (:data:`_MODE_COLS`).

    The loop runs over slices indexed from 0, so numba needs no negative-index fix-up and LLVM
    can vectorise it; called with constant ``mode``, ``buoyant`` and ``reflect`` it has no branch.
    """
    p = flat[3 * lo : 3 * hi]
    ages = age[lo:hi]
    for j in range(hi - lo):
        x = p[3 * j]
        y = p[3 * j + 1]
        z = p[3 * j + 2]
        if mode == MODE_ROWS:
            r = np.uint64(row0 + j)  # unsigned: no negative-index fix-up
            u = rows[r, 0]
            v = rows[r, 1]
            w = rows[r, 2]
        elif mode == _MODE_COLS:
            u = rows[0, j]
            v = rows[1, j]
            w = rows[2, j]
        m0, m1, m2 = _centred(key, lo + j)
        a = ages[j]
        x += u * dt + s0 * m0
        y += v * dt + s1 * m1
        if buoyant:
            z += w * dt + s2 * m2 + (_rise(a + dt, rise) - _rise(a, rise))
        else:
            z += w * dt + s2 * m2 + 0.0
        a += dt
        if reflect:
            if z > zmax:
                z = max(2.0 * zmax - z, zmin)
            elif z < zmin:
                z = min(2.0 * zmin - z, zmax)
        p[3 * j] = x
        p[3 * j + 1] = y
        p[3 * j + 2] = z
        ages[j] = a


@numba.njit(cache=True, inline="always")
def _any_listed(flat, age, lo, hi, box, max_age, near_box):
    """Whether a particle in ``lo`` to ``hi`` is outside ``box``, older than ``max_age`` or inside the
    metre box ``near_box`` (a loose bound of the gather cells): a branch-free, vectorised test."""
    p = flat[3 * lo : 3 * hi]
    ages = age[lo:hi]
    xmin, xmax, ymin, ymax, zmin, zmax = box[0], box[1], box[2], box[3], box[4], box[5]
    lx, hx, ly, hy, lz, hz = near_box
    found = False
    for j in range(hi - lo):
        x = p[3 * j]
        y = p[3 * j + 1]
        z = p[3 * j + 2]
        out = (x < xmin) | (x > xmax) | (y < ymin) | (y > ymax) | (z < zmin) | (z > zmax) | (ages[j] > max_age)
        found |= out | ((x >= lx) & (x < hx) & (y >= ly) & (y < hy) & (z >= lz) & (z < hz))
    return found


@numba.njit(cache=True, inline="always")
def _step_chunk(
    c,
    pos,
    age,
    n,
    dt,
    amp,
    mode,
    uvel,
    corners,
    grid,
    pvel,
    box,
    max_age,
    rise,
    reflect,
    key,
    inv_h,
    gather,
    removed,
    removed_count,
    near,
    near_count,
    cols,
):
    """Move the particles of chunk c (see :func:`step_particles`), :data:`BLOCK` at a time.

    Each block is moved by :func:`_move_span` (in a gridded current, through the rows of the block's
    current, ``_flow_kernels.bilinear_cols``: ``cols`` (3, BLOCK), a row per component, is its scratch;
    its w row holds +0.0 for a planar grid, which bilinear_cols leaves alone), then tested by
    :func:`_any_listed`; only a block with a particle to remove or possibly to gather is scanned
    particle by particle, so the lists are those of a scan of every particle, in the same order.
    """
    lo = c * CHUNK
    hi = min(n, lo + CHUNK)
    s0, s1, s2 = amp[0] * _INV21, amp[1] * _INV21, amp[2] * _INV21
    xmin, xmax, ymin, ymax, zmin, zmax = box[0], box[1], box[2], box[3], box[4], box[5]
    buoyant = rise[0] > 0.0
    plain = not buoyant and not reflect
    g0, g1, g2, g3, g4, g5 = gather[0], gather[1], gather[2], gather[3], gather[4], gather[5]
    do_gather = g0 < g1
    # a first, loose test along x that almost every particle fails, predictably (half of them fail
    # x >= g0 and the others x < g1, which a branch cannot predict)
    gxc = 0.5 * (g0 + g1)
    gxh = 0.5 * (g1 - g0) + 1.0
    if do_gather:  # the gather cells in metres, a metre wider each way: floor(x inv_h) in [g0, g1) implies x in it
        h = 1.0 / inv_h
        near_box = (g0 * h - 1.0, g1 * h + 1.0, g2 * h - 1.0, g3 * h + 1.0, g4 * h - 1.0, g5 * h + 1.0)
    else:
        near_box = (np.inf, -np.inf, np.inf, -np.inf, np.inf, -np.inf)
    x0, y0, inv_dx, inv_dy = grid[0], grid[1], grid[2], grid[3]
    u = uvel[0]
    v = uvel[1]
    w = uvel[2]
    flat = pos.reshape(pos.size)
    count = 0
    found = 0
    for b in range(lo, hi, BLOCK):
        e = min(hi, b + BLOCK)
        gridded = mode == MODE_GRID or mode == MODE_PLANAR
        if gridded:
            bilinear_cols(flat, b, e, corners, x0, y0, inv_dx, inv_dy, mode == MODE_PLANAR, cols)
        # the common cases with constant arguments, so that each is compiled without branches
        if plain and mode == MODE_UNIFORM:
            _move_span(flat, age, pvel, 0, b, e, dt, s0, s1, s2, MODE_UNIFORM, u, v, w, key, False, rise, False, zmin, zmax)
        elif plain and gridded:
            _move_span(flat, age, cols, 0, b, e, dt, s0, s1, s2, _MODE_COLS, u, v, w, key, False, rise, False, zmin, zmax)
        elif plain:
            _move_span(flat, age, pvel, b, b, e, dt, s0, s1, s2, MODE_ROWS, u, v, w, key, False, rise, False, zmin, zmax)
        elif gridded:
            _move_span(flat, age, cols, 0, b, e, dt, s0, s1, s2, _MODE_COLS, u, v, w, key, buoyant, rise, reflect, zmin, zmax)
        else:
            _move_span(flat, age, pvel, b, b, e, dt, s0, s1, s2, mode, u, v, w, key, buoyant, rise, reflect, zmin, zmax)
        if not _any_listed(flat, age, b, e, box, max_age, near_box):
            continue
        for i in range(b, e):
            x = pos[i, 0]
            y = pos[i, 1]
            z = pos[i, 2]
            if x < xmin or x > xmax or y < ymin or y > ymax or z < zmin or z > zmax or age[i] > max_age:
                removed[lo + count] = i
                count += 1
            elif do_gather and abs(x * inv_h - gxc) < gxh and _in_gather(x, y, z, inv_h, g0, g1, g2, g3, g4, g5):
                near[lo + found] = i
                found += 1
    removed_count[c] = count
    near_count[c] = found


@numba.njit(cache=True, inline="always")
def _check_lengths(pos, n, mode, pvel, removed, removed_count, near, near_count):
    if (
        n > pos.shape[0]
        or (mode == MODE_ROWS and pvel.shape[0] < n)
        or removed.shape[0] < n
        or near.shape[0] < n
        or min(removed_count.shape[0], near_count.shape[0]) * CHUNK < n
    ):
        raise ValueError("step_particles: arrays shorter than the particle count")


@numba.njit(cache=True, inline="always")
def _scratch(k):
    """``k`` of :func:`_step_chunk`'s scratch ``cols``, one per chunk moved at once (zeroed: a planar grid's w)."""
    return np.zeros((k, 3, BLOCK))


@numba.njit(cache=True, parallel=True)
def step_particles(
    pos,
    age,
    n,
    dt,
    amp,
    mode,
    uvel,
    corners,
    grid,
    pvel,
    box,
    max_age,
    rise,
    reflect,
    key,
    inv_h,
    gather,
    removed,
    removed_count,
    near,
    near_count,
):
    """Move the first ``n`` particles by one step of ``dt`` seconds, in parallel over fixed chunks.

    Each particle is advected by the current (``mode``: :data:`MODE_UNIFORM`, the velocity
    ``uvel`` everywhere; :data:`MODE_GRID`, bilinear on a grid given by its cells' ``corners``
    (``_flow_kernels.cell_corners(velocity, False)``) with ``grid = (x0, y0, 1/dx, 1/dy)``, or
    :data:`MODE_PLANAR` on a grid whose w is +0.0 everywhere (``cell_corners(velocity, True)``);
    :data:`MODE_ROWS`, the row of ``pvel``), takes a turbulent step uniform on ``[-amp, amp]`` per
    axis (``amp = sqrt(6 K dt)``) drawn from the stream ``key`` (one step's key, see
    :func:`step_key`), and rises if buoyant. Particles that leave ``box = (xmin, xmax,
    ymin, ymax, zmin, zmax)`` or outgrow ``max_age`` are listed in ``removed[c * CHUNK : c * CHUNK
    + removed_count[c]]`` for chunk c, in increasing order; the survivors whose cell (of size
    ``1 / inv_h``) lies in the cell box ``gather`` (see :func:`_in_gather`; empty when
    ``gather[0] >= gather[1]``) are listed the same way in ``near`` / ``near_count``.
    """
    _check_lengths(pos, n, mode, pvel, removed, removed_count, near, near_count)
    nchunks = (n + CHUNK - 1) // CHUNK
    cols = _scratch(nchunks)
    for c in numba.prange(nchunks):
        _step_chunk(
            c,
            pos,
            age,
            n,
            dt,
            amp,
            mode,
            uvel,
            corners,
            grid,
            pvel,
            box,
            max_age,
            rise,
            reflect,
            key,
            inv_h,
            gather,
            removed,
            removed_count,
            near,
            near_count,
            cols[c],
        )


@numba.njit(cache=True)
def step_particles_serial(
    pos,
    age,
    n,
    dt,
    amp,
    mode,
    uvel,
    corners,
    grid,
    pvel,
    box,
    max_age,
    rise,
    reflect,
    key,
    inv_h,
    gather,
    removed,
    removed_count,
    near,
    near_count,
):
    """:func:`step_particles` on the calling thread only: the same chunks, the same result, no thread start-up."""
    _check_lengths(pos, n, mode, pvel, removed, removed_count, near, near_count)
    cols = _scratch(1)
    for c in range((n + CHUNK - 1) // CHUNK):
        _step_chunk(
            c,
            pos,
            age,
            n,
            dt,
            amp,
            mode,
            uvel,
            corners,
            grid,
            pvel,
            box,
            max_age,
            rise,
            reflect,
            key,
            inv_h,
            gather,
            removed,
            removed_count,
            near,
            near_count,
            cols[0],
        )


@numba.njit(cache=True)
def compact(pos, age, n, removed, removed_count, chunk, moves):
    """Remove the listed particles, moving survivors from the tail into the holes; returns the new count m.

    ``removed[c * chunk : c * chunk + removed_count[c]]`` lists the holes of chunk c in
    increasing order (chunks in order, so the whole list increases). The holes below m, lowest
    first, receive the surviving rows at or above m, highest first: O(removed) work, no
    reallocation, and a result that does not depend on the thread count. Unless ``moves`` is
    empty, its row k records the k-th move as (from, to), ``from`` decreasing, and the rows
    after the last move are (-1, -1): it needs a row per listed hole.
    """
    nchunks = removed_count.shape[0]
    total = 0
    for c in range(nchunks):
        total += removed_count[c]
    record = moves.shape[0] > 0
    if record and moves.shape[0] < total:
        raise ValueError("compact: moves has fewer rows than the holes")
    m = n - total
    cf, kf = 0, 0  # front cursor: next hole
    cb = nchunks - 1  # back cursor: the highest listed hole not yet passed by j
    kb = removed_count[cb] - 1 if nchunks > 0 else -1
    j = n - 1  # next candidate survivor, from the top
    k = 0
    while True:
        while cf < nchunks and kf >= removed_count[cf]:
            cf += 1
            kf = 0
        if cf >= nchunks:
            break
        hole = removed[cf * chunk + kf]
        if hole >= m:
            break
        kf += 1
        while True:  # step j down past listed holes
            while cb >= 0 and kb < 0:
                cb -= 1
                if cb >= 0:
                    kb = removed_count[cb] - 1
            if cb >= 0 and removed[cb * chunk + kb] == j:
                kb -= 1
                j -= 1
            else:
                break
        pos[hole, 0] = pos[j, 0]
        pos[hole, 1] = pos[j, 1]
        pos[hole, 2] = pos[j, 2]
        age[hole] = age[j]
        if record:
            moves[k, 0] = j
            moves[k, 1] = hole
        k += 1
        j -= 1
    if record:
        for q in range(k, total):  # the holes at or above m were not filled
            moves[q, 0] = -1
            moves[q, 1] = -1
    return m


@numba.njit(cache=True)
def release(pos, age, n, n_new, source, radius, dt, vel, diffusivity, rise, key):
    """Append ``n_new`` particles released during the last ``dt`` seconds; returns the new count.

    Each is placed uniformly in the source sphere of ``radius``, given a release instant
    uniform in the step (age ``s`` uniform on [0, dt]) and moved for that age by the source
    current ``vel``, a turbulent step of variance 2 K s per axis and the buoyant rise, so that a
    coarse step releases a continuous stream, not puffs. ``key`` is the step's release stream.
    """
    for j in range(n_new):
        ur, umu, uphi = _uniforms(key, 3 * j)
        us, _, _ = _uniforms(key, 3 * j + 1)
        ux, uy, uz = _uniforms(key, 3 * j + 2)
        r = radius * ur ** (1.0 / 3.0)
        mu = 2.0 * umu - 1.0
        sin_theta = np.sqrt(max(0.0, 1.0 - mu * mu))
        phi = 2.0 * np.pi * uphi
        s = us * dt
        i = n + j
        pos[i, 0] = source[0] + r * sin_theta * np.cos(phi) + vel[0] * s + np.sqrt(6.0 * diffusivity[0] * s) * (2.0 * ux - 1.0)
        pos[i, 1] = source[1] + r * sin_theta * np.sin(phi) + vel[1] * s + np.sqrt(6.0 * diffusivity[1] * s) * (2.0 * uy - 1.0)
        pos[i, 2] = source[2] + r * mu + vel[2] * s + np.sqrt(6.0 * diffusivity[2] * s) * (2.0 * uz - 1.0) + _rise(s, rise)
        age[i] = s
    return n + n_new
