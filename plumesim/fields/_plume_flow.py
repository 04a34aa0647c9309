"""The current as a plume move reads it (``LagrangianPlume._advance``): what the step kernel and the
release take from the flow's grid, worked out once per grid.

A flow with ``grid()`` (:class:`plumesim.fields.flow.FlowGrid`) is read inside the kernel: one velocity
when the grid is the same at every node (a uniform current), else bilinear, on the (u, v) only when its w
is +0.0 everywhere; the release moves the new particles with the current at the source. All of that
depends on the grid alone. A flow that says when its grid changes, through ``grid_version`` (an int
that changes whenever ``grid()`` would describe another current: the currents of
:mod:`plumesim.fields.flow` offer it), has it worked out at its first move on each grid and kept while
the flow and its version stay the same; any other flow has it worked out at every move.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from plumesim.fields import _plume_kernels as K
from plumesim.fields._flow_kernels import cell_corners, is_planar, is_uniform

__all__ = ["FlowTerms", "FlowReader", "flow_terms"]

_NO_GRID = np.zeros((1, 1, 12))
_NO_GRIDP = np.zeros(4)
_ZERO3 = np.zeros(3)


class FlowTerms(NamedTuple):
    """What a move reads from its flow (every array read only by the kernels)."""

    grid: object
    """The flow's ``FlowGrid``; None for a flow without one (then sampled at the particles every move)."""
    uniform: np.ndarray | None
    """The velocity at every node of a uniform grid, else None."""
    source_velocity: np.ndarray | None
    """The current at the source (None without a grid: it is sampled with the particles)."""
    mode: int
    """The step kernel's ``mode`` (``_plume_kernels.MODE_*``), and its ``uvel``, ``corners`` and ``grid`` arguments
    (``corners``: the grid's ``_flow_kernels.cell_corners`` in a gridded mode)."""
    uvel: np.ndarray
    corners: np.ndarray
    gridp: np.ndarray


def _uniform_velocity(grid) -> np.ndarray | None:
    """The velocity of a gridded current that is the same at every node (a uniform current), else None."""
    if not is_uniform(grid.velocity):
        return None
    return np.array(grid.velocity[0, 0], dtype=float)


def flow_terms(flow, source: np.ndarray) -> FlowTerms:
    """The :class:`FlowTerms` of ``flow`` as it is now, for a plume whose source is at ``source`` (3,)."""
    grid_fn = getattr(flow, "grid", None)
    grid = grid_fn() if callable(grid_fn) else None
    if grid is None:
        return FlowTerms(None, None, None, K.MODE_ROWS, _ZERO3, _NO_GRID, _NO_GRIDP)
    uniform = _uniform_velocity(grid)
    if uniform is not None:
        return FlowTerms(grid, uniform, uniform, K.MODE_UNIFORM, uniform, _NO_GRID, _NO_GRIDP)
    planar = is_planar(grid.velocity)
    mode = K.MODE_PLANAR if planar else K.MODE_GRID
    gridp = np.array([grid.x0, grid.y0, 1.0 / grid.dx, 1.0 / grid.dy])
    return FlowTerms(grid, None, grid.sample(source)[0], mode, _ZERO3, cell_corners(grid.velocity, planar), gridp)


class FlowReader:
    """:func:`flow_terms` for one plume's moves, kept while its flow (the same object) keeps its ``grid_version``."""

    def __init__(self, source: np.ndarray):
        self._source = source
        self._flow = None
        self._version = None
        self._terms = None

    def terms(self, flow) -> FlowTerms:
        version = getattr(flow, "grid_version", None)
        if version is not None and flow is self._flow and version == self._version:
            return self._terms
        terms = flow_terms(flow, self._source)
        if version is None:
            self._flow = self._version = self._terms = None
        else:
            self._flow, self._version, self._terms = flow, version, terms
        return terms
