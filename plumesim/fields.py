"""The environmental field protocol, and how a host holds and steps its fields.

A *field* is anything defined over the water that evolves on the simulation clock: an
ocean current (``plumesim.flow``) or a chemical plume (``plumesim.plume``). A host (the
dm_control Physics, the kinematic harness) owns one :class:`FieldSet` and advances it
on its own clock; a user can plug in any object that implements :class:`Field`.

Calling convention: hosts always call ``step`` with keywords, ``field.step(t=t, dt=dt)``,
where ``t`` is the host clock at the *start* of the step (seconds) and ``dt`` its length.
``sample(points)`` takes an ``(n, 3)`` array of world positions (metres, z up) and
returns one row per point: ``(n, 3)`` velocities in m/s for a current, ``(n,)``
concentrations for a plume.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np

__all__ = ["Field", "FieldSet", "as_points", "check_field"]


@runtime_checkable
class Field(Protocol):
    """What every environmental field implements."""

    def reset(self, rng: np.random.Generator) -> None:
        """Start a new realisation, drawing every random number from ``rng``."""

    def step(self, t: float, dt: float) -> None:
        """Advance the field from time ``t`` by ``dt`` seconds."""

    def sample(self, points: np.ndarray) -> np.ndarray:
        """The field's value at ``points`` (``(n, 3)`` world metres)."""


def check_field(name: str, value, *, optional: bool = False) -> None:
    """Raise ``TypeError`` naming ``name`` unless ``value`` implements :class:`Field` (or is None, if ``optional``)."""
    if not (optional and value is None) and not isinstance(value, Field):
        raise TypeError(f"{name} = {value!r}: must implement the field protocol (reset(rng), step(t, dt), sample(points))")


def as_points(points) -> np.ndarray:
    """``points`` as a C-contiguous float64 ``(n, 3)`` array; a single point becomes ``(1, 3)``."""
    arr = np.ascontiguousarray(points, dtype=np.float64)
    if arr.ndim == 1:
        arr = arr.reshape(1, -1)
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ValueError(f"points has shape {np.shape(points)}: expected (n, 3) or (3,)")
    return arr


class FieldSet:
    """A current and a plume, stepped together on one clock.

    The current advances first, then the plume. A plume that reads a current and
    advances it itself (``LagrangianPlume`` does, so that ``plume.step`` and
    ``plume.spin_up`` develop the plume in an evolving current) exposes it as
    ``plume.flow``; when that is this set's ``flow``, the set leaves the stepping to the
    plume so the current never advances twice. ``reset`` gives each field its own child
    random stream, spawned from one ``numpy.random.SeedSequence``.
    """

    def __init__(self, flow: Field, plume: Field | None = None):
        check_field("flow", flow)
        check_field("plume", plume, optional=True)
        self.flow = flow
        self.plume = plume

    def reset(self, seed_sequence: np.random.SeedSequence) -> None:
        flow_seq, plume_seq = seed_sequence.spawn(2)
        self.flow.reset(np.random.default_rng(flow_seq))
        if self.plume is not None:
            # A plume's reset restarts its particles only, never the flow it reads.
            self.plume.reset(np.random.default_rng(plume_seq))

    @property
    def plume_advances_flow(self) -> bool:
        return self.plume is not None and getattr(self.plume, "flow", None) is self.flow

    def step(self, t: float, dt: float) -> None:
        if not self.plume_advances_flow:
            self.flow.step(t=t, dt=dt)
        if self.plume is not None:
            self.plume.step(t=t, dt=dt)

    def current(self, points) -> np.ndarray:
        """Current velocity (m/s, world frame) at ``points``."""
        return self.flow.sample(as_points(points))

    def concentration(self, points) -> np.ndarray:
        """Plume concentration at ``points``; zeros when there is no plume."""
        pts = as_points(points)
        if self.plume is None:
            return np.zeros(len(pts))
        return self.plume.sample(pts)
