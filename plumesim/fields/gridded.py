"""Fields read from files: a gridded current and a gridded concentration movie (extra ``data``).

Other people's plumes and currents (a DNS or experimental concentration movie, a pompy or GADEN
run, an ocean model's currents) fly through the field protocol of :mod:`plumesim.fields` like the
built-in fields, so every strategy can fly in them::

    from plumesim.fields.gridded import GriddedCurrent, GriddedPlume
    env = tasks.load("straight", plume=GriddedPlume.open("plume.nc"), flow=GriddedCurrent.open("plume.nc"))

The file is NetCDF or Zarr, CF style: coordinates ``x``, ``y`` (``z``, ``time`` optional) in
metres and seconds, a concentration ``c`` in g m-3, a current ``u``, ``v`` (``w``) in m s-1. Its
names, units and checks are in docs/guide/fields.md, "The file format". A bad file raises
``ValueError`` naming the variable, before any work. Ocean models' files go through
:func:`plumesim.fields.ocean.open_ocean_current`.

Sampling is multilinear in x, y, z and linear in time, inside numba
(:mod:`plumesim.fields._gridded_kernels`, a NumPy reference beside it). Outside the grid a
concentration is zero and a current holds its edge value. Past the file's last time the last
frame holds (``outside_time="hold"``), the movie restarts (``"loop"``), or sampling raises
(``"error"``).

:func:`export_fields` writes any plume and current to this format by sampling them on a grid;
:func:`plumesim.mission.scenario_files.export_scenario` does it for a scenario's plume.
"""

from __future__ import annotations

import math
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np

from plumesim.atomic import atomic_path
from plumesim.fields._cf import (
    CONCENTRATION,
    CURRENT_NAMES,
    MAX_GRID_BYTES,
    VELOCITY,
    find_variable,
    open_dataset,
    read_variable,
    same,
    xarray,
)
from plumesim.fields._gridded_kernels import interpolate
from plumesim.fields.protocol import as_points, check_field

__all__ = [
    "GriddedPlume",
    "GriddedCurrent",
    "PlaneFrame",
    "export_fields",
    "OUTSIDE_TIME",
    "ON_LAND",
    "MAX_GRID_BYTES",
    "MAX_SPEED_MPS",
]

OUTSIDE_TIME = ("hold", "loop", "error")
ON_LAND = ("error", "still")
"""What a masked current gives on land: an error (a vehicle cannot be there), or still water (for a plume's particles)."""
MAX_SPEED_MPS = 10.0
"""The fastest current a gridded file may hold by default (m/s): the bound the tasks put on every
current sample (plumesim.mission.scenarios.MAX_CURRENT_MPS), checked here at open."""


# ---------------------------------------------------------------------------------- the grid
class PlaneFrame:
    """Where a grid's horizontal axes lie in the world: ``world_xy = origin_xy + R(rotation) grid_xy``.

    Args:
        origin_xy_m: the world position (m) of the grid's point (0, 0).
        rotation_deg: the angle of the grid's x axis from the world's x axis, counter-clockwise (deg).

    Raises:
        ValueError: an origin that is not two finite numbers, or a rotation that is not finite.
    """

    def __init__(self, origin_xy_m=(0.0, 0.0), rotation_deg: float = 0.0):
        origin = np.asarray(origin_xy_m, dtype=float)
        if origin.shape != (2,) or not np.all(np.isfinite(origin)):
            raise ValueError(f"origin_xy_m = {origin_xy_m!r}: must be two finite numbers (m)")
        if not math.isfinite(float(rotation_deg)):
            raise ValueError(f"rotation_deg = {rotation_deg!r}: must be finite")
        self.origin_xy_m = origin
        self.rotation_deg = float(rotation_deg)
        a = math.radians(self.rotation_deg)
        self._rot = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])

    @property
    def identity(self) -> bool:
        """Whether the grid's axes are the world's (no turn, no shift)."""
        return self.rotation_deg % 360.0 == 0.0 and not self.origin_xy_m.any()

    def to_grid(self, points: np.ndarray) -> np.ndarray:
        """World points as grid points.

        Args:
            points: an ``(n, 3)`` array of world positions (m).

        Returns:
            A copy in the grid's frame (z unchanged).
        """
        out = np.array(points, dtype=np.float64)
        out[:, :2] = (out[:, :2] - self.origin_xy_m) @ self._rot  # R^T (p - origin), row-wise
        return out

    def to_world(self, xy) -> np.ndarray:
        """Grid points as world points.

        Args:
            xy: an ``(n, 2)`` array of grid positions (m).

        Returns:
            The ``(n, 2)`` world positions.
        """
        return np.asarray(xy, dtype=float) @ self._rot.T + self.origin_xy_m

    def vectors_to_world(self, vectors: np.ndarray) -> np.ndarray:
        """Grid-frame vectors in the world frame.

        Args:
            vectors: an ``(n, 3)`` array of vectors in the grid's frame.

        Returns:
            A copy with the horizontal components rotated into the world's frame.
        """
        out = np.array(vectors, dtype=np.float64)
        out[:, :2] = out[:, :2] @ self._rot.T
        return out

    def __repr__(self) -> str:
        return f"PlaneFrame(origin_xy_m={tuple(self.origin_xy_m.tolist())}, rotation_deg={self.rotation_deg!r})"


class _Grid:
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


class _GriddedField:
    _grid: _Grid

    def reset(self, rng: np.random.Generator) -> None:
        """Restart the clock at mission time 0; a file draws nothing.

        Args:
            rng: unused.
        """
        self.time = 0.0

    def step(self, t: float | None = None, dt: float = 0.0) -> None:
        """Mission time becomes ``t + dt``, the host's clock at the end of the step.

        Args:
            t: the host's clock at the start of the step (s); None goes on from the field's own.
            dt: the step (s).

        Raises:
            ValueError: ``dt`` is not finite and >= 0.
        """
        dt = float(dt)
        if not (math.isfinite(dt) and dt >= 0):
            raise ValueError(f"dt = {dt!r}: must be finite and >= 0")
        self.time = (self.time if t is None else float(t)) + dt

    @property
    def grid_bounds(self) -> dict:
        """The grid's extent: ``{'x': (x0, x1), 'y': ..., 'z': ..., 'time': (t0, t1)}`` (m, s)."""
        return self._grid.bounds

    @property
    def start_time_s(self) -> float:
        """The file time (s) that mission time 0 reads."""
        return self._grid.start_time_s


class GriddedPlume(_GriddedField):
    """A concentration movie ``c[time, z, y, x]`` (g m-3) as a plume field (see the module docstring).

    Args:
        c: the concentrations, ``(time, z, y, x)``; with ``z`` or ``t`` None, fewer dimensions, in
            that order.
        x: the x nodes (m), strictly monotonic.
        y: the y nodes (m), strictly monotonic.
        z: the z nodes (m, up, <= 0); None: the same at every depth.
        t: the frame times (s); None: one frame, the same at every time.
        start_time_s: the file time mission time 0 reads (s); None for the first frame's.
        outside_time: past the last frame, ``'hold'`` it, ``'loop'`` the movie, or ``'error'``.
        name: the field's name in errors.
        frame: where the grid's x, y axes lie in the world (a :class:`PlaneFrame`); None: they are
            the world's.

    Raises:
        ValueError: a shape that does not match the axes, an axis that is not finite and strictly
            monotonic, a value that is not finite, a negative concentration, a node above the
            surface, an unknown ``outside_time``.
    """

    def __init__(
        self,
        c,
        x,
        y,
        z=None,
        t=None,
        *,
        start_time_s: float | None = None,
        outside_time: str = "hold",
        name: str = "c",
        frame: PlaneFrame | None = None,
    ):
        c = np.asarray(c)
        c = c.astype(np.float32 if c.dtype == np.float32 else np.float64, copy=False)
        shape = tuple(1 if a is None else len(np.atleast_1d(a)) for a in (t, z, y, x))
        if c.size != math.prod(shape):
            raise ValueError(f"{name}: c has shape {c.shape}: expected {shape} (time, z, y, x)")
        self._grid = _Grid(
            name,
            c.reshape(1, *shape),
            x,
            y,
            z,
            t,
            outside_zero=True,
            outside_time=outside_time,
            start_time_s=start_time_s,
            frame=frame,
        )
        if self._grid.data.min() < 0:
            raise ValueError(
                f"{name}: {int((self._grid.data < 0).sum())} concentration(s) are negative (down to "
                f"{self._grid.data.min():g} g m-3): a concentration is >= 0"
            )
        self.time = 0.0

    @classmethod
    def open(
        cls,
        path,
        *,
        variable: str | None = None,
        engine: str | None = None,
        start_time_s: float | None = None,
        outside_time: str = "hold",
    ) -> "GriddedPlume":
        """Read the concentration of a NetCDF file or Zarr store (docs/guide/fields.md, "The file format").

        Args:
            path: the file or store.
            variable: the concentration's variable; None for ``c`` or ``concentration``.
            engine: xarray's engine; None lets xarray choose.
            start_time_s: as for the class.
            outside_time: as for the class.

        Returns:
            The plume.

        Raises:
            ValueError: no concentration variable, or a file that does not hold the format.
        """
        with open_dataset(path, engine) as ds:
            name = variable if variable is not None else next((n for n in ("c", "concentration") if n in ds.data_vars), None)
            if name is None or name not in ds.data_vars:
                raise ValueError(
                    f"{path}: no concentration variable {variable or 'c'!r} (found {', '.join(map(repr, ds.data_vars)) or 'none'}): "
                    "pass variable=NAME, its units g m-3 (or kg m-3, mg m-3)"
                )
            values, coords = read_variable(ds, name, CONCENTRATION, "g m-3 (or kg m-3, mg m-3)")
        return cls(
            values,
            coords["x"],
            coords["y"],
            coords["z"],
            coords["time"],
            start_time_s=start_time_s,
            outside_time=outside_time,
            name=f"{path}:{name}",
        )

    def sample(self, points) -> np.ndarray:
        """The concentration at points at the current mission time; zero outside the grid.

        A point value: the plume has no ``concentration(points, radius)``, so a sensor's
        ``SensorConfig.sensing_radius_m`` does not apply (the grid's resolution is the averaging).

        Args:
            points: an ``(n, 3)`` array or one point of world positions (m).

        Returns:
            ``(n,)`` concentrations (g m-3).

        Raises:
            ValueError: a point that is not finite, or a time outside the file with ``'error'``.
        """
        return self._grid.at(points, self.time)[:, 0]

    def __repr__(self) -> str:
        return f"GriddedPlume({self._grid.name}, grid={self._grid.data.shape[1:]}, time={self.time:.1f} s)"


class GriddedCurrent(_GriddedField):
    """A current ``u, v[, w][time, z, y, x]`` (m s-1) as a flow field (see the module docstring).

    Args:
        u: the eastward (grid x) velocity, ``(time, z, y, x)`` (m s-1); with ``z`` or ``t`` None,
            fewer dimensions, in that order.
        v: the northward (grid y) velocity, the same shape.
        x: the x nodes (m), strictly monotonic.
        y: the y nodes (m), strictly monotonic.
        z: the z nodes (m, up, <= 0); None: the same at every depth.
        t: the frame times (s); None: one frame.
        w: the upward velocity; None for 0.
        start_time_s: the file time mission time 0 reads (s); None for the first frame's.
        outside_time: past the last frame, ``'hold'`` it, ``'loop'`` the movie, or ``'error'``.
        name: the field's name in errors.
        frame: where the grid's x, y axes (and its u, v) lie in the world (a :class:`PlaneFrame`).
        wet: booleans broadcast to (time, z, y, x), marking the nodes in water; the others (land,
            below the seabed) take no part. None: every node is wet.
        on_land: for a point whose cell has less than half of its weight on wet nodes,
            ``'error'`` raises ``ValueError`` naming the point; ``'still'`` gives still water.
        where: ``where(point) -> str``, named in the error of a point on land (its longitude and
            latitude).
        max_speed_mps: the fastest current allowed (m s-1).

    Raises:
        ValueError: a shape that does not match the axes, an axis that is not finite and strictly
            monotonic, a value that is not finite (on a wet node), every node dry, a current
            faster than ``max_speed_mps``, an unknown ``outside_time`` or ``on_land``.
    """

    def __init__(
        self,
        u,
        v,
        x,
        y,
        z=None,
        t=None,
        *,
        w=None,
        start_time_s: float | None = None,
        outside_time: str = "hold",
        name: str = "u,v,w",
        frame: PlaneFrame | None = None,
        wet=None,
        on_land: str = "error",
        where=None,
        max_speed_mps: float = MAX_SPEED_MPS,
    ):
        shape = tuple(1 if a is None else len(np.atleast_1d(a)) for a in (t, z, y, x))
        comps = []
        for label, comp in (("u", u), ("v", v), ("w", w)):
            arr = np.zeros(shape) if comp is None else np.asarray(comp, dtype=np.float64)
            if arr.size != math.prod(shape):
                raise ValueError(f"{name}: {label} has shape {arr.shape}: expected {shape} (time, z, y, x)")
            comps.append(arr.reshape(shape))
        self._grid = _Grid(
            name,
            np.stack(comps),
            x,
            y,
            z,
            t,
            outside_zero=False,
            outside_time=outside_time,
            start_time_s=start_time_s,
            frame=frame,
            wet=wet,
            on_land=on_land,
            where=where,
        )
        speed = float(np.sqrt((self._grid.data[:3].astype(np.float64) ** 2).sum(axis=0)).max())  # u, v, w (0 on dry nodes)
        if not speed <= max_speed_mps:
            raise ValueError(
                f"{name}: a current of {speed:g} m/s: must be at most max_speed_mps = {max_speed_mps:g} m/s "
                "(the tasks' max_current_mps; pass a larger max_speed_mps for a faster current)"
            )
        self.time = 0.0
        self.geo = None

    @classmethod
    def open(
        cls,
        path,
        *,
        engine: str | None = None,
        start_time_s: float | None = None,
        outside_time: str = "hold",
        names: dict | None = None,
        max_speed_mps: float = MAX_SPEED_MPS,
        **geographic,
    ) -> "GriddedCurrent":
        """Read ``u``, ``v`` and, if there, ``w`` (or their CF standard names) from a NetCDF file or Zarr store.

        A file on longitude / latitude (an ocean model's, as downloaded) is read by
        :func:`plumesim.fields.ocean.open_ocean_current`; the current's :attr:`geo` then says what
        was read and the projection's error.

        Args:
            path: the file or store.
            engine: xarray's engine; None lets xarray choose.
            start_time_s: as for the class (not for a longitude / latitude file, which starts at a
                date: ``start``).
            outside_time: as for the class.
            names: maps ``'u'``, ``'v'``, ``'w'`` to other variable names.
            max_speed_mps: as for the class.
            **geographic: for a longitude / latitude file, the keywords of
                :func:`plumesim.fields.ocean.open_ocean_current` (``origin``, ``rotation_deg``,
                ``area``, ``depth_range_m``, ``time_window``, ``start``, ``on_land``).

        Returns:
            The current.

        Raises:
            ValueError: a missing component, components on different grids, a file that does not
                hold the format, or geographic keywords for a file in metres.
        """
        from plumesim.fields import ocean

        with open_dataset(path, engine) as ds:
            lon_lat = ocean.is_geographic(ds)
        if lon_lat:
            if start_time_s is not None:
                raise ValueError("start_time_s: a file on longitude / latitude starts at a date: pass start='YYYY-MM-DDThh:mm'")
            return ocean.open_ocean_current(path, engine=engine, outside_time=outside_time, names=names, **geographic)
        if geographic:
            raise ValueError(
                f"{', '.join(sorted(geographic))}: {path}'s grid is in metres (x, y), not longitude / latitude; "
                "these options apply to longitude / latitude files"
            )
        names = dict(names or {})
        with open_dataset(path, engine) as ds:
            found, coords = {}, None
            for comp, (default, standard) in CURRENT_NAMES.items():
                name = names.get(comp) or find_variable(ds, default, standard)
                if name is None:
                    if comp == "w":
                        continue
                    raise ValueError(
                        f"{path}: no current component {comp!r} (a variable {names.get(comp, default)!r} or with standard_name "
                        f"{' / '.join(sorted(standard))}; found {', '.join(map(repr, ds.data_vars)) or 'none'}), units m s-1"
                    )
                values, c = read_variable(ds, name, VELOCITY, "m s-1 (or m/s, cm s-1)")
                if coords is not None and not all(same(c[a], coords[a]) for a in c):
                    raise ValueError(f"{path}: {name} is not on the grid of the other current components")
                found[comp], coords = values, c
        return cls(
            found["u"],
            found["v"],
            coords["x"],
            coords["y"],
            coords["z"],
            coords["time"],
            w=found.get("w"),
            start_time_s=start_time_s,
            outside_time=outside_time,
            name=f"{path}:{','.join(found)}",
            max_speed_mps=max_speed_mps,
        )

    def sample(self, points) -> np.ndarray:
        """The current at points at the current mission time; the edge value outside the grid.

        Args:
            points: an ``(n, 3)`` array or one point of world positions (m).

        Returns:
            ``(n, 3)`` velocities (m s-1, world frame).

        Raises:
            ValueError: a point that is not finite or on land (``on_land='error'``), or a time
                outside the file with ``'error'``.
        """
        values = self._grid.at(points, self.time)
        return values if self._grid.frame is None else self._grid.frame.vectors_to_world(values)

    def __repr__(self) -> str:
        return f"GriddedCurrent({self._grid.name}, grid={self._grid.data.shape[2:]}, time={self.time:.1f} s)"


# ----------------------------------------------------------------------------- writing files
def export_fields(
    path, plume, flow=None, *, x, y, z=(-10.0,), times_s, step_s: float = 0.5, dtype=np.float32, attrs: dict | None = None
) -> Path:
    """Sample a plume and a current on a grid over time, and write them in this module's format.

    The fields are stepped between the times, so they are advanced: pass ones you no longer need.
    The file is written atomically.

    Args:
        path: the NetCDF file (``.nc``) or Zarr store (``.zarr``) to write.
        plume: the plume (its ``sample(points)``, g m-3).
        flow: the current (m s-1); None for ``plume.flow``.
        x: the grid's x nodes (m), strictly increasing.
        y: the grid's y nodes (m), strictly increasing.
        z: the grid's z nodes (m, up), strictly increasing.
        times_s: the frame times (s), strictly increasing; the first is now.
        step_s: the fields' largest step between frames (s).
        dtype: the stored type (float32 keeps files small; float64 keeps every bit).
        attrs: the file's attributes.

    Returns:
        The path written.

    Raises:
        ValueError: no current, an axis that is not finite and strictly increasing, a bad step or
            a path that does not end in ``.nc`` or ``.zarr``.
        TypeError: a plume or current that is not a field.
    """
    xr = xarray()
    flow = getattr(plume, "flow", None) if flow is None else flow
    if flow is None:
        raise ValueError("flow = None and the plume has no .flow: pass the current to export")
    axes = {}
    for label, values in (("x", x), ("y", y), ("z", z), ("times_s", times_s)):
        a = np.atleast_1d(np.asarray(values, dtype=np.float64))
        if a.ndim != 1 or len(a) == 0 or not np.all(np.isfinite(a)) or np.any(np.diff(a) <= 0):
            raise ValueError(f"{label} = {values!r}: must be finite, strictly increasing, at least one value")
        axes[label] = a
    if not (math.isfinite(step_s) and step_s > 0):
        raise ValueError(f"step_s = {step_s!r}: must be finite and > 0")
    xs, ys, zs, ts = axes["x"], axes["y"], axes["z"], axes["times_s"]
    suffix = Path(path).suffix
    if suffix not in (".nc", ".zarr"):
        raise ValueError(f"path = {os.fspath(path)!r}: must end in .nc (NetCDF) or .zarr (Zarr)")
    check_field("plume", plume)
    check_field("flow", flow)
    zz, yy, xx = np.meshgrid(zs, ys, xs, indexing="ij")
    nodes = np.c_[xx.ravel(), yy.ravel(), zz.ravel()]
    shape = (len(ts), len(zs), len(ys), len(xs))
    c = np.empty(shape)
    uvw = np.empty((3, *shape))
    plume_moves_flow = getattr(plume, "flow", None) is flow
    clock = 0.0
    for k, t in enumerate(ts):
        if k:
            span = t - ts[k - 1]
            n = max(1, math.ceil(span / step_s - 1e-9))
            for _ in range(n):
                if not plume_moves_flow:
                    flow.step(t=clock, dt=span / n)
                plume.step(t=clock, dt=span / n)
                clock += span / n
        c[k] = np.asarray(plume.sample(nodes), dtype=float).reshape(shape[1:])
        velocity = np.asarray(flow.sample(nodes), dtype=float)
        for i in range(3):
            uvw[i, k] = velocity[:, i].reshape(shape[1:])
    dims = ("time", "z", "y", "x")
    ds = xr.Dataset(
        {
            "c": (dims, c.astype(dtype), {"units": "g m-3", "long_name": "tracer concentration (what a sensor reads)"}),
            "u": (dims, uvw[0].astype(dtype), {"units": "m s-1", "standard_name": "eastward_sea_water_velocity"}),
            "v": (dims, uvw[1].astype(dtype), {"units": "m s-1", "standard_name": "northward_sea_water_velocity"}),
            "w": (dims, uvw[2].astype(dtype), {"units": "m s-1", "standard_name": "upward_sea_water_velocity"}),
        },
        coords={
            "time": (
                "time",
                ts,
                {"units": "s", "axis": "T", "standard_name": "time", "long_name": "time from the start of the mission"},
            ),
            "z": (
                "z",
                zs,
                {
                    "units": "m",
                    "axis": "Z",
                    "positive": "up",
                    "standard_name": "height",
                    "long_name": "height above the surface (z = 0)",
                },
            ),
            "y": ("y", ys, {"units": "m", "axis": "Y", "standard_name": "projection_y_coordinate"}),
            "x": ("x", xs, {"units": "m", "axis": "X", "standard_name": "projection_x_coordinate"}),
        },
        attrs={"Conventions": "CF-1.8", "source": "plumesim (plumesim.fields.gridded.export_fields)", **(attrs or {})},
    )
    return _write_dataset(ds, Path(path))


def _write_dataset(ds, path: Path) -> Path:
    if path.suffix == ".zarr":
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{path.stem}.", suffix=".zarr", dir=path.parent))
        try:
            ds.to_zarr(tmp, mode="w")
            if path.exists():
                shutil.rmtree(path)
            os.replace(tmp, path)
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise
        return path
    try:  # NetCDF4 through h5netcdf (and h5py); else NetCDF3 through scipy
        import h5netcdf  # noqa: F401
        import h5py  # noqa: F401

        engine = "h5netcdf"
    except ImportError:
        engine = "scipy"
    with atomic_path(path) as tmp:
        ds.to_netcdf(tmp, engine=engine)
    return path
