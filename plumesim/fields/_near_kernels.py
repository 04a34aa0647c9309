"""Numba kernels of the near set (``_plume_near``): the gather box a move collects, the gathered
particles' final indices after compaction, their rows, and whether the near set answers a query.

They read the step kernel's per-chunk lists and ``compact``'s moves (``_plume_kernels``).
"""

from __future__ import annotations

import numba
import numpy as np

from plumesim.fields._plume_hash_kernels import _cell_range
from plumesim.fields._plume_kernels import _in_gather

__all__ = ["near_gather_box", "near_candidates", "in_gather_box", "take_rows", "near_query"]


@numba.njit(cache=True)
def near_gather_box(query_box, margin, inv_h, cell_box, max_cells, cells, gather):
    """The cells a move gathers for the queries in ``query_box`` (see ``_plume_near.NearSet.gather_box``).

    The box widened by ``margin`` (m), in cells clipped to ``cell_box`` (and at most one past it),
    written into ``cells`` (inclusive) and, as the step kernel's half-open float box, ``gather``;
    returns False, writing neither, when no query came (an empty ``query_box``) or the box is
    empty or ``max_cells`` or more cells long along an axis.
    """
    if not query_box[0] <= query_box[1]:
        return False
    box = np.empty(6, dtype=np.int64)
    for a in range(3):
        lo, hi = cell_box[2 * a], cell_box[2 * a + 1]
        c0 = min(max(np.floor((query_box[2 * a] - margin) * inv_h), lo), hi + 1)
        c1 = min(max(np.floor((query_box[2 * a + 1] + margin) * inv_h), lo - 1), hi)
        box[2 * a], box[2 * a + 1] = int(c0), int(c1)
        if c1 - c0 < 0 or c1 - c0 >= max_cells:
            return False
    for k in range(6):
        cells[k] = box[k]
        gather[k] = float(box[k]) + (1.0 if k % 2 else 0.0)
    return True


@numba.njit(cache=True)
def near_candidates(pos, m, n, near, near_count, chunk, moves, inv_h, gather, out):
    """The final indices of the particles in the cell box ``gather`` after a step, increasing; returns their count k.

    ``near`` / ``near_count`` are the step's per-chunk lists (indices before :func:`compact`),
    ``m`` the count after it and ``moves`` its (from, to) rows, one per hole it filled; the
    particles released since, rows ``m`` to ``n``, are tested here. ``out`` receives the k indices.
    """
    k = 0
    nmoves = moves.shape[0]
    for c in range(near_count.shape[0]):
        for q in range(near_count[c]):
            i = near[c * chunk + q]
            if i >= m:  # a survivor above the new count: compact moved it (``from`` decreases along moves)
                a, b = 0, nmoves - 1
                while a < b:
                    mid = (a + b) // 2
                    if moves[mid, 0] > i:
                        a = mid + 1
                    else:
                        b = mid
                if nmoves == 0 or moves[a, 0] != i:
                    raise ValueError("near_candidates: a survivor above the count that compact did not move")
                i = moves[a, 1]
            out[k] = i
            k += 1
    for i in range(m, n):
        if _in_gather(pos[i, 0], pos[i, 1], pos[i, 2], inv_h, gather[0], gather[1], gather[2], gather[3], gather[4], gather[5]):
            out[k] = i
            k += 1
    out[:k].sort()
    return k


@numba.njit(cache=True)
def in_gather_box(pos, n, inv_h, gather, out):
    """The indices of those of the first ``n`` particles that lie in the cell box ``gather``, increasing,
    into ``out``; returns their count (what :func:`near_candidates` lists, by a scan of every particle)."""
    g0, g1, g2, g3, g4, g5 = gather[0], gather[1], gather[2], gather[3], gather[4], gather[5]
    k = 0
    for i in range(n):
        if _in_gather(pos[i, 0], pos[i, 1], pos[i, 2], inv_h, g0, g1, g2, g3, g4, g5):
            out[k] = i
            k += 1
    return k


@numba.njit(cache=True)
def take_rows(pos, idx, k, out):
    """``out[:k] = pos[idx[:k]]``, without the temporary of fancy indexing."""
    for q in range(k):
        i = idx[q]
        out[q, 0] = pos[i, 0]
        out[q, 1] = pos[i, 1]
        out[q, 2] = pos[i, 2]


@numba.njit(cache=True)
def near_query(points, radius, inv_h, cell_box, cells, valid, query_box):
    """Note a small query and say whether the near set answers it.

    Widens ``query_box = (xmin, xmax, ymin, ymax, zmin, zmax)`` to the spheres of ``radius``
    around ``points`` (what the next move gathers around), then returns whether ``valid`` and
    every cell those spheres visit lies in the cell box ``cells = (ix0, ix1, iy0, iy1, iz0, iz1)``
    (inclusive), the cells whose every particle the near set holds: then it answers them exactly.
    """
    inside = valid
    for p in range(points.shape[0]):
        px, py, pz = points[p, 0], points[p, 1], points[p, 2]
        query_box[0] = min(query_box[0], px - radius)
        query_box[1] = max(query_box[1], px + radius)
        query_box[2] = min(query_box[2], py - radius)
        query_box[3] = max(query_box[3], py + radius)
        query_box[4] = min(query_box[4], pz - radius)
        query_box[5] = max(query_box[5], pz + radius)
        ix0, ix1, iy0, iy1, iz0, iz1 = _cell_range(px, py, pz, radius, inv_h, cell_box)
        if ix0 > ix1 or iy0 > iy1 or iz0 > iz1:
            continue  # outside the domain: visits nothing
        if ix0 < cells[0] or ix1 > cells[1] or iy0 < cells[2] or iy1 > cells[3] or iz0 < cells[4] or iz1 > cells[5]:
            inside = False
    return inside
