"""The plume's step clock: when a step of the host's clock brings a move of the particles
(``LagrangianPlume.step`` and ``plumesim.fields.shared.PlumeView.step`` both keep it)."""

from __future__ import annotations

import math

__all__ = ["move_due"]


def move_due(clock, dt: float) -> float:
    """:meth:`LagrangianPlume.step`'s clock for ``clock`` (a plume, or a ``PlumeView``: ``time``, ``_pending``,
    ``frozen``, ``config``): ``dt`` checked, the clock advanced by it; the length of the move now due
    (the time since the last, once it reaches ``update_interval_s``), else 0.0 (none, or frozen)."""
    dt = float(dt)
    if not (math.isfinite(dt) and dt > 0):
        raise ValueError(f"dt = {dt!r}: must be finite and > 0")
    clock.time += dt
    if clock.frozen:
        return 0.0
    clock._pending += dt
    if clock._pending < clock.config.update_interval_s * (1.0 - 1e-9):
        return 0.0
    move, clock._pending = clock._pending, 0.0
    return move
