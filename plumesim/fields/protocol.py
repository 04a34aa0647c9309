"""The environmental field protocol, and how a host holds and steps its fields.

A *field* is anything defined over the water that evolves on the simulation clock: an
ocean current (``plumesim.fields.flow``) or a chemical plume (``plumesim.fields.plume``). A host (the
dm_control Physics, the kinematic harness) owns one :class:`FieldSet` and advances it
on its own clock; a user can plug in any object that implements :class:`Field`.

Calling convention: hosts always call ``step`` with keywords, ``field.step(t=t, dt=dt)``,
where ``t`` is the host clock at the *start* of the step (seconds) and ``dt`` its length.
``sample(points)`` takes an ``(n, 3)`` array of world positions (metres, z up) and
returns one row per point: ``(n, 3)`` velocities in m/s for a current, ``(n,)``
concentrations for a plume.
"""

from __future__ import annotations

import math
from typing import Protocol, runtime_checkable

import numpy as np

from plumesim.validation import all_finite

__all__ = ["Field", "FieldSet", "as_points", "check_field", "check_current_sample", "check_plume_sample", "CheckedPlume"]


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


def _field_name(name: str, field) -> str:
    return f"{name} field {type(field).__name__}"


def check_current_sample(name: str, field, values, n: int, max_speed_mps: float) -> np.ndarray:
    """``values`` (what ``field.sample`` returned for ``n`` points) as an ``(n, 3)`` array of finite
    velocities no faster than ``max_speed_mps``; else ``ValueError`` naming the field.

    One shape test, one finiteness test and one norm per call: cheap enough for every sample a host takes.
    """
    arr = np.asarray(values, dtype=float)
    if arr.shape != (n, 3):
        raise ValueError(
            f"{_field_name(name, field)}.sample returned shape {arr.shape} for {n} point(s): must be ({n}, 3) velocities (m/s)"
        )
    if n == 1:  # the hosts' case, one point: plain floats are 3x faster than array reductions
        x, y, z = arr[0].tolist()
        finite = math.isfinite(x) and math.isfinite(y) and math.isfinite(z)
        speed = math.sqrt(x * x + y * y + z * z) if finite else 0.0
    else:
        finite = bool(np.isfinite(arr).all())
        speed = float(np.sqrt((arr * arr).sum(axis=1)).max()) if n and finite else 0.0
    if not finite:
        raise ValueError(f"{_field_name(name, field)}.sample returned {arr.tolist()}: velocities must be finite")
    if speed > max_speed_mps:
        raise ValueError(
            f"{_field_name(name, field)}.sample returned a current of {speed:g} m/s: "
            f"must be at most {max_speed_mps:g} m/s (max_current_mps)"
        )
    return arr


def check_plume_sample(name: str, field, values, n: int) -> np.ndarray:
    """``values`` (what a plume's ``sample``/``concentration`` returned for ``n`` points) as an ``(n,)``
    array of finite concentrations >= 0; else ``ValueError`` naming the field (a NaN is not "nothing
    detected", an inf not a detection, a negative value no amount of tracer, an ``(n, 1)`` or scalar
    answer no reading per point)."""
    arr = np.asarray(values, dtype=float)
    if arr.shape != (n,):
        raise ValueError(
            f"{_field_name(name, field)}.sample returned shape {arr.shape} for {n} point(s): must be ({n},) concentrations"
        )
    if not all_finite(arr):
        raise ValueError(f"{_field_name(name, field)}.sample returned {arr.tolist()}: concentrations must be finite")
    if n and (min(arr.tolist()) if n <= 8 else float(arr.min())) < 0:  # plain floats for the hosts' two points
        raise ValueError(f"{_field_name(name, field)}.sample returned {arr.tolist()}: concentrations must be >= 0")
    return arr


class CheckedPlume:
    """A plume as a sensor sees it: ``sample`` (and ``concentration``, if the plume has it) with
    their results checked by :func:`check_plume_sample`. Nothing else of the plume is exposed."""

    def __init__(self, plume, name: str = "plume"):
        self.plume = plume
        self.name = name
        if callable(getattr(plume, "concentration", None)):
            self.concentration = self._concentration

    def sample(self, points) -> np.ndarray:
        return check_plume_sample(self.name, self.plume, self.plume.sample(points), len(points))

    def _concentration(self, points, radius=None) -> np.ndarray:
        return check_plume_sample(self.name, self.plume, self.plume.concentration(points, radius=radius), len(points))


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
