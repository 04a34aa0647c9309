"""Sensing near the nose: the particles a plume move gathers around the sensors' last queries.

The sensors query two points a few metres from where they queried before the last move. Each
move therefore gathers, inside the step kernel, the particles in the hash cells around the
small queries (at most :data:`NEAR_MAX_POINTS` points) since the previous move, widened by the
distance a sensor covers at :data:`NEAR_SPEED_MPS` before the next move, and indexes those few
in a hash of their own (:class:`NearSet`). A query whose cells all lie in that box is answered
from it: the same particles, visited cell by cell and in the same order as through the full
hash, so the reading is bit for bit the same; any other query (a map, a sensor that jumped)
falls back to the plume's full hash.
"""

from __future__ import annotations

import numpy as np

from plumesim.fields import _near_kernels as NK
from plumesim.fields import _plume_kernels as K

__all__ = ["NEAR_SPEED_MPS", "NEAR_MAX_POINTS", "NEAR_MAX_CELLS", "NearSet", "next_pow2"]

NEAR_SPEED_MPS = 4.0
"""A move gathers the particles within the last queries' reach plus the distance a sensor at
this speed covers before the next move (faster sensors fall back to the full hash, still exact)."""
NEAR_MAX_POINTS = 8
"""Only queries of at most this many points (a sensor pair, not a map) steer what a move gathers."""
NEAR_MAX_CELLS = 48
"""A move gathers nothing when the box to gather spans more hash cells than this along an axis."""

_NO_GATHER = np.array([1.0, 0.0, 1.0, 0.0, 1.0, 0.0])  # an empty cell box: the kernel gathers nothing
_NO_MOVES = np.zeros((0, 2), dtype=np.int64)  # compact records no moves
_NO_QUERIES = np.array([np.inf, -np.inf] * 3)  # the empty query box


def next_pow2(n: int) -> int:
    return 1 << max(int(n) - 1, 1).bit_length()


class NearSet:
    """The near set of one plume: the step kernel's per-chunk lists (``near`` / ``count``), the box
    of the queries since the last move, and the small hash of the gathered particles."""

    def __init__(self, capacity: int, inv_h: float, cell_box: np.ndarray):
        self.inv_h = inv_h
        self.cell_box = cell_box
        self.near = np.zeros(capacity, dtype=np.int64)
        self.count = np.zeros((capacity + K.CHUNK - 1) // K.CHUNK, dtype=np.int64)
        self.cells = np.zeros(6, dtype=np.int64)  # the gathered cells, inclusive: (ix0, ix1, iy0, iy1, iz0, iz1)
        self.valid = False
        self.query_box = _NO_QUERIES.copy()
        self._gather = np.zeros(6)  # what gather_box returns when the move gathers
        self._moves = _NO_MOVES
        self._alloc(0)

    def _alloc(self, size: int) -> None:
        self.idx = np.zeros(size, dtype=np.int64)
        self.pos = np.zeros((size, 3))
        self.cell = np.zeros(size, dtype=np.uint64)
        self.order = np.zeros(size, dtype=np.int64)
        self.starts = np.zeros(next_pow2(max(size, 64)) + 1, dtype=np.int64)
        self.mask = np.uint64(63)

    def gather_box(self, dt: float) -> np.ndarray:
        """The step kernel's ``gather`` for a move of ``dt`` (see ``_plume_kernels._in_gather``): the cells
        the next queries will visit, the last ones' reach plus :data:`NEAR_SPEED_MPS` times ``dt``; the
        empty box when no small query came since the last move or the box is too big
        (``_near_kernels.near_gather_box``)."""
        if NK.near_gather_box(
            self.query_box, NEAR_SPEED_MPS * dt, self.inv_h, self.cell_box, NEAR_MAX_CELLS, self.cells, self._gather
        ):
            return self._gather
        return _NO_GATHER

    @staticmethod
    def gathering(gather: np.ndarray) -> bool:
        return gather is not _NO_GATHER

    def moves(self, removed_count: np.ndarray, gather: np.ndarray) -> np.ndarray:
        """The ``moves`` array for ``compact`` after a step: a row per hole when the step gathered, else none."""
        if not self.gathering(gather):
            return _NO_MOVES
        total = sum(removed_count.tolist())  # a few chunks: Python's sum of ints beats an array reduction
        if len(self._moves) < total:
            self._moves = np.zeros((max(total, 2 * len(self._moves), 64), 2), dtype=np.int64)
        return self._moves[:total]

    def index(self, pos: np.ndarray, m: int, n: int, moves: np.ndarray, gather: np.ndarray, nchunks: int) -> None:
        """Index the particles the step gathered, ``m`` left after ``compact`` and ``n`` after the release
        (the released rows ``m`` to ``n`` are tested here), as a small hash; the set is then valid.
        ``nchunks``: the chunks the step's kernel wrote (the counts of higher ones are an earlier,
        larger plume's)."""
        count = self.count[:nchunks]
        most = sum(count.tolist()) + n - m
        if len(self.order) < most:
            self._alloc(max(most, 2 * len(self.order), 1024))
        k = NK.near_candidates(pos, m, n, self.near, count, K.CHUNK, moves, self.inv_h, gather, self.idx)
        self._build(pos, k)

    def index_scan(self, pos: np.ndarray, n: int, gather: np.ndarray) -> None:
        """Index the particles of the cell box ``gather`` among the first ``n``, found by a scan of them all
        (a move made for another near set's queries: ``plumesim.fields.shared``); the set is then valid."""
        k = NK.in_gather_box(pos, n, self.inv_h, gather, self.near)  # self.near: scratch here, as long as the plume
        if len(self.order) < k:
            self._alloc(max(k, 2 * len(self.order), 1024))
        self.idx[:k] = self.near[:k]
        self._build(pos, k)

    def _build(self, pos: np.ndarray, k: int) -> None:
        """The small hash of the particles ``idx[:k]`` (increasing indices)."""
        NK.take_rows(pos, self.idx, k, self.pos)
        self.mask = np.uint64(next_pow2(max(k, 64)) - 1)
        K.build_hash(self.pos, self.cell, k, self.inv_h, self.mask, self.starts, self.order)
        self.valid = True

    def moved(self) -> None:
        """A move happened: the queries noted so far steered it; the next ones steer the next move."""
        self.query_box[:] = _NO_QUERIES

    def lookup(self, pts: np.ndarray, radius: float):
        """Note a query of ``radius`` around ``pts``; (pos, cell, mask, starts, order) of the near set's hash
        when it answers the query exactly, else None (the full hash must)."""
        if len(pts) > NEAR_MAX_POINTS:
            return None
        if NK.near_query(pts, radius, self.inv_h, self.cell_box, self.cells, self.valid, self.query_box):
            return self.pos, self.cell, self.mask, self.starts, self.order
        return None
