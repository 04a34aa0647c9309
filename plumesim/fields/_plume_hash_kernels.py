"""The spatial hash of the Lagrangian plume's particles and the sensing kernels that query it (numba).

:func:`build_hash` sorts the particles by the bucket of their cell's :func:`cell_hash`;
:func:`count_in_spheres` (a top-hat sensing sphere) and :func:`gaussian_puffs_at` (Gaussian puffs)
visit only the cells a query sphere touches. ``_plume_kernels`` re-exports them.
"""

from __future__ import annotations

import numba
import numpy as np

from plumesim.fields._plume_rng import cell_hash

__all__ = ["build_hash", "count_in_spheres", "gaussian_puffs_at"]


@numba.njit(cache=True)
def build_hash(pos, cell, n, inv_h, mask, starts, order):
    """The cell hash of each of the first ``n`` particles (cells of size ``1 / inv_h``) into ``cell``,
    then a counting sort of them by hash bucket ``cell & mask``, in O(n + buckets).

    Afterwards bucket b holds ``order[starts[b] : starts[b + 1]]``, particles in increasing
    index; ``starts`` needs ``mask + 2`` entries.
    """
    buckets = int(mask) + 1
    for b in range(buckets):
        starts[b] = 0
    for i in range(n):
        h = cell_hash(int(np.floor(pos[i, 0] * inv_h)), int(np.floor(pos[i, 1] * inv_h)), int(np.floor(pos[i, 2] * inv_h)))
        cell[i] = h
        starts[int(h & mask)] += 1
    for b in range(1, buckets):
        starts[b] += starts[b - 1]
    starts[buckets] = n
    for i in range(n - 1, -1, -1):
        b = int(cell[i] & mask)
        starts[b] -= 1
        order[starts[b]] = i


@numba.njit(cache=True, inline="always")
def _cell_range(px, py, pz, radius, inv_h, cell_box):
    """The cells (ix0, ix1, iy0, iy1, iz0, iz1) a query sphere of ``radius`` around (px, py, pz) visits,
    within ``cell_box``."""
    ix0 = max(int(np.floor((px - radius) * inv_h)), cell_box[0])
    ix1 = min(int(np.floor((px + radius) * inv_h)), cell_box[1])
    iy0 = max(int(np.floor((py - radius) * inv_h)), cell_box[2])
    iy1 = min(int(np.floor((py + radius) * inv_h)), cell_box[3])
    iz0 = max(int(np.floor((pz - radius) * inv_h)), cell_box[4])
    iz1 = min(int(np.floor((pz + radius) * inv_h)), cell_box[5])
    return ix0, ix1, iy0, iy1, iz0, iz1


@numba.njit(cache=True, inline="always")
def _neighbour_sum(px, py, pz, radius, inv_two_sigma2, pos, cell, mask, starts, order, inv_h, cell_box):
    """Sum over the particles within ``radius`` of (px, py, pz) of ``exp(-d**2 * inv_two_sigma2)``.

    ``inv_two_sigma2 = 0`` weighs each particle 1 (a count, exact in float64). Only the hash
    cells the sphere touches are visited; ``cell_box = (ix0, ix1, iy0, iy1, iz0, iz1)`` bounds
    the cells that can hold particles; the cell of a candidate is checked exactly (its hash),
    so a bucket shared by two visited cells is never counted twice.
    """
    r2 = radius * radius
    ix0, ix1, iy0, iy1, iz0, iz1 = _cell_range(px, py, pz, radius, inv_h, cell_box)
    total = 0.0
    for ix in range(ix0, ix1 + 1):
        for iy in range(iy0, iy1 + 1):
            for iz in range(iz0, iz1 + 1):
                h = cell_hash(ix, iy, iz)
                b = int(h & mask)
                for k in range(starts[b], starts[b + 1]):
                    i = order[k]
                    if cell[i] != h:
                        continue
                    dx = pos[i, 0] - px
                    dy = pos[i, 1] - py
                    dz = pos[i, 2] - pz
                    d2 = dx * dx + dy * dy + dz * dz
                    if d2 <= r2:
                        total += 1.0 if inv_two_sigma2 == 0.0 else np.exp(-d2 * inv_two_sigma2)
    return total


@numba.njit(cache=True)
def count_in_spheres(points, radius, pos, cell, mask, starts, order, inv_h, cell_box, out):
    """Number of particles within ``radius`` of each point (the top-hat sensing sphere), through the hash."""
    for p in range(points.shape[0]):
        out[p] = int(
            _neighbour_sum(points[p, 0], points[p, 1], points[p, 2], radius, 0.0, pos, cell, mask, starts, order, inv_h, cell_box)
        )


@numba.njit(cache=True)
def gaussian_puffs_at(points, sigma, cutoff, pos, cell, mask, starts, order, inv_h, cell_box, out):
    """``sum_i exp(-|x - x_i|**2 / (2 sigma**2))`` over the particles within ``cutoff`` of each point x.

    The unnormalised sum of Gaussian puffs of standard deviation ``sigma`` centred on the
    particles, each truncated at ``cutoff``; the plume scales it to g/m^3.
    """
    inv_two_sigma2 = 0.5 / (sigma * sigma)
    for p in range(points.shape[0]):
        out[p] = _neighbour_sum(
            points[p, 0], points[p, 1], points[p, 2], cutoff, inv_two_sigma2, pos, cell, mask, starts, order, inv_h, cell_box
        )
