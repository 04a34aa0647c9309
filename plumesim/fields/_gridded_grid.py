"""The grid under the gridded fields: values on x, y, z, time axes, checked, and sampled in numba.

:class:`Grid` holds a field's components ``(nc, nt, nz, ny, nx)`` on its axes, maps mission time
to the file's frames (``OUTSIDE_TIME``), masks land (``ON_LAND``) and samples multilinearly through
:func:`plumesim.fields._gridded_kernels.interpolate`. :mod:`plumesim.fields.gridded` builds its
plume and current on it.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from plumesim.fields._gridded_kernels import interpolate
from plumesim.fields.protocol import as_points

if TYPE_CHECKING:
    from plumesim.fields.gridded import PlaneFrame

__all__ = ["Grid", "OUTSIDE_TIME", "ON_LAND"]

OUTSIDE_TIME = ("hold", "loop", "error")
ON_LAND = ("error", "still")
"""What a masked current gives on land: an error (a vehicle cannot be there), or still water (for a plume's particles)."""


class Grid:
    """Values ``(nc, nt, nz, ny, nx)`` on the axes, and the time mapping (see the module docstring)."""

    def __init__(
        self,
        name: str,
        data,
        x,
        y,
        z,
        t,
        *,
        outside_zero: bool,
        outside_time: str,
        start_time_s,
        frame: "PlaneFrame | None" = None,
        wet=None,
        on_land: str = "error",
        where=None,
    ):
        if outside_time not in OUTSIDE_TIME:
            raise ValueError(f"outside_time = {outside_time!r}: must be one of {', '.join(map(repr, OUTSIDE_TIME))}")
        if on_land not in ON_LAND:
            raise ValueError(f"on_land = {on_land!r}: must be one of {', '.join(map(repr, ON_LAND))}")
        axes = {}
        data = np.asarray(data)
        data = data.astype(np.float32 if data.dtype == np.float32 else np.float64, copy=False)  # float32: a long movie's half
        if wet is not None:  # the wet mask becomes the last component; values on dry nodes do not count
            wet = np.broadcast_to(np.asarray(wet, dtype=bool), data.shape[1:])
            data = np.concatenate([np.where(wet, data, 0.0), wet[None].astype(np.float64)])
        for k, (label, values) in enumerate((("time", t), ("z", z), ("y", y), ("x", x))):
            a = np.atleast_1d(np.asarray([0.0] if values is None else values, dtype=np.float64))
            if a.ndim != 1 or not np.all(np.isfinite(a)):
                raise ValueError(f"{name}: coordinate {label} must be a finite 1-D array, got shape {a.shape}")
            if len(a) > 1:
                steps = np.diff(a)
                if np.all(steps < 0):  # decreasing: flip the axis and the data along it
                    a = a[::-1]
                    data = np.flip(data, axis=1 + k)
                elif not np.all(steps > 0):
                    raise ValueError(f"{name}: coordinate {label} must be strictly monotonic (increasing or decreasing)")
            axes[label] = np.ascontiguousarray(a)
        if axes["z"][-1] > 0:
            raise ValueError(
                f"{name}: coordinate z reaches {axes['z'][-1]:g} m, above the surface (z = 0, up): heights are "
                "<= 0, or a depth axis says positive = 'down' (depths >= 0)"
            )
        shape = tuple(len(axes[a]) for a in ("time", "z", "y", "x"))
        if data.shape[1:] != shape:
            raise ValueError(f"{name}: values have shape {data.shape[1:]}: expected (time, z, y, x) = {shape}")
        bad = ~np.isfinite(data)
        if bad.any():
            raise ValueError(
                f"{name}: {int(bad.sum())} value(s) are not finite (NaN or inf): a field must be defined on its whole grid"
                + ("" if wet is None else " (on its wet nodes)")
            )
        if wet is not None and not wet.any():
            raise ValueError(f"{name}: every node is dry (land or below the seabed in the mask): no water to fly in")
        self.name = name
        self.frame = frame if frame is not None and not frame.identity else None
        self.masked = wet is not None
        self.on_land = on_land
        self.where = where
        self.data = np.ascontiguousarray(data)
        self.data.flags.writeable = False
        self.x, self.y, self.z, self.times = axes["x"], axes["y"], axes["z"], axes["time"]
        self.outside_zero = bool(outside_zero)
        self.outside_time = outside_time
        start = float(self.times[0]) if start_time_s is None else float(start_time_s)
        if not math.isfinite(start):
            raise ValueError(f"{name}: start_time_s = {start_time_s!r}: must be finite")
        self.start_time_s = start

    def frames(self, mission_time_s: float) -> tuple[int, int, float]:
        """The two frames around file time ``start_time_s + mission_time_s`` and the weight of the second."""
        t = self.times
        ft = self.start_time_s + float(mission_time_s)
        if len(t) == 1:
            return 0, 0, 0.0
        if ft < t[0] or ft > t[-1]:
            if self.outside_time == "error":
                raise ValueError(
                    f"{self.name}: time {ft:g} s is outside the file's [{t[0]:g}, {t[-1]:g}] s "
                    f"(outside_time='error'; 'hold' holds the edge frame, 'loop' restarts the movie)"
                )
            if self.outside_time == "loop":
                ft = t[0] + (ft - t[0]) % (t[-1] - t[0])
            else:
                ft = min(max(ft, t[0]), t[-1])
        i = int(np.clip(np.searchsorted(t, ft, side="right") - 1, 0, len(t) - 2))
        return i, i + 1, float((ft - t[i]) / (t[i + 1] - t[i]))

    def at(self, points, mission_time_s: float) -> np.ndarray:
        """The components at world ``points`` (grid-frame components: :attr:`frame` rotates vectors back)."""
        pts = as_points(points)
        if not np.all(np.isfinite(pts)):
            raise ValueError("points must be finite")
        if self.frame is not None:
            pts = self.frame.to_grid(pts)
        t0, t1, tw = self.frames(mission_time_s)
        out = np.empty((len(pts), self.data.shape[0]))
        interpolate(self.data, self.x, self.y, self.z, t0, t1, tw, pts, self.outside_zero, out)
        if not self.masked:
            return out
        wet = out[:, -1]
        dry = wet < 0.5
        if dry.any():
            if self.on_land == "error":
                k = int(np.flatnonzero(dry)[0])
                point = as_points(points)[k]
                where = "" if self.where is None else f" ({self.where(point)})"
                raise ValueError(
                    f"{self.name}: the point ({point[0]:.1f}, {point[1]:.1f}, {point[2]:.1f}) m{where} is on land or below "
                    f"the seabed: {wet[k]:.2f} of its grid cell's weight is on wet nodes (< 0.5); a vehicle cannot be there"
                )
            wet = np.where(dry, 1.0, wet)
            out[dry] = 0.0
        return out[:, :-1] / wet[:, None]

    @property
    def bounds(self) -> dict:
        return {a: (float(v[0]), float(v[-1])) for a, v in (("x", self.x), ("y", self.y), ("z", self.z), ("time", self.times))}
