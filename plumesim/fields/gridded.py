"""Fields read from files: a gridded current and a gridded concentration movie (extra ``data``).

Other people's plumes and currents (a DNS or experimental concentration movie, a pompy or GADEN
run, an ocean model's currents) fly through the field protocol of :mod:`plumesim.fields` like the
built-in fields, so every strategy can fly in them::

    from plumesim.fields.gridded import GriddedCurrent, GriddedPlume
    env = tasks.load("straight", plume=GriddedPlume.open("plume.nc"), flow=GriddedCurrent.open("plume.nc"))

The file (NetCDF through xarray, or a Zarr store: a path ending in ``.zarr`` or a folder)
holds, CF style:

- coordinates ``x``, ``y`` (required), ``z`` and ``time`` (optional: a field without them is the
  same at every depth / at every time), found by name, by the CF ``axis`` attribute (X, Y, Z, T) or
  by ``standard_name`` (projection_x_coordinate, ...); each strictly monotonic, in ``m`` (x, y, z:
  world metres, z up; ``positive = "down"`` marks a depth axis, which is negated) and ``s``
  (time: ``s``, ``seconds``, ``minutes``, ``hours``, or ``seconds since ...``, read as offsets);
- a concentration ``c`` (or ``concentration``, or the ``variable`` named) in ``g m-3`` (also
  ``kg m-3``, ``mg m-3``: converted to g m-3);
- a current ``u``, ``v`` and optionally ``w`` (or the CF standard names
  ``eastward_sea_water_velocity``, ``northward_sea_water_velocity``, ``upward_sea_water_velocity``)
  in ``m s-1`` (also ``m/s``, ``cm s-1``), on the same grid.

A missing coordinate or variable, a missing or wrong ``units``, a NaN or an axis that is not
monotonic raises ``ValueError`` naming the variable and what is expected, before any work; so do,
at open, a file xarray cannot read (named), a variable whose declared size passes
:data:`MAX_GRID_BYTES` (checked before its values are read: a small compressed file can declare
any shape), a negative concentration, a grid point above the surface (z > 0), and a current
faster than ``max_speed_mps`` (:data:`MAX_SPEED_MPS` by default).

Files as ocean models write them (Copernicus Marine, HYCOM, regular-grid NEMO: ``longitude`` /
``latitude`` in degrees, depth positive down, CF dates and calendars, ``uo`` / ``vo``, fill values
over land) are read by :func:`plumesim.fields.ocean.open_ocean_current`, which
``GriddedCurrent.open`` calls for them: projected to local metres, masked, selected before loading.
A grid's horizontal axes may be turned and moved in the world (:class:`PlaneFrame`: the ocean
reader's ``rotation_deg``, a plume movie's placement, plumesim.fields.movie).

Interpolation: multilinear in x, y, z and linear in time, inside numba
(:mod:`plumesim._gridded_kernels`, NumPy reference beside it). Out of the grid: a concentration is
zero beyond the grid's x, y, z extent (no tracer is known there); a current holds its edge value
(as ``plumesim.flow.FlowGrid`` does). Time: mission time t reads the file at ``start_time_s + t``
(default the file's first time); past the file's last time the last frame holds
(``outside_time="hold"``), the movie restarts (``"loop"``), or sampling raises (``"error"``).
Nothing in a file is random: ``reset(rng)`` only restarts the clock.

:func:`export_fields` writes any plume and current (the built-in ones included) to this format by
sampling them on a grid over a time span; plumesim.mission.scenario_files.export_scenario does it for a scenario's plume
(so a user can see the format, and the round trip is a test).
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

__all__ = ["GriddedPlume", "GriddedCurrent", "PlaneFrame", "export_fields", "OUTSIDE_TIME", "ON_LAND", "MAX_GRID_BYTES",
           "MAX_SPEED_MPS"]  # fmt: skip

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
        return self.rotation_deg % 360.0 == 0.0 and not self.origin_xy_m.any()

    def to_grid(self, points: np.ndarray) -> np.ndarray:
        """World points (n, 3) as grid points (a copy; z unchanged)."""
        out = np.array(points, dtype=np.float64)
        out[:, :2] = (out[:, :2] - self.origin_xy_m) @ self._rot  # R^T (p - origin), row-wise
        return out

    def to_world(self, xy) -> np.ndarray:
        """Grid points (n, 2) as world points (n, 2)."""
        return np.asarray(xy, dtype=float) @ self._rot.T + self.origin_xy_m

    def vectors_to_world(self, vectors: np.ndarray) -> np.ndarray:
        """Grid-frame vectors (n, 3) in the world frame (the horizontal components rotated)."""
        out = np.array(vectors, dtype=np.float64)
        out[:, :2] = out[:, :2] @ self._rot.T
        return out

    def __repr__(self) -> str:
        return f"PlaneFrame(origin_xy_m={tuple(self.origin_xy_m.tolist())}, rotation_deg={self.rotation_deg!r})"


class _Grid:
    """Values ``(nc, nt, nz, ny, nx)`` on the axes, and the time mapping (see the module docstring)."""

    def __init__(self, name: str, data, x, y, z, t, *, outside_zero: bool, outside_time: str, start_time_s,
                 frame: "PlaneFrame | None" = None, wet=None, on_land: str = "error", where=None):  # fmt: skip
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
            raise ValueError(f"{name}: coordinate z reaches {axes['z'][-1]:g} m, above the surface (z = 0, up): heights are "
                             "<= 0, or a depth axis says positive = 'down' (depths >= 0)")  # fmt: skip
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
        """Restart the clock at mission time 0 (a file draws nothing)."""
        self.time = 0.0

    def step(self, t: float | None = None, dt: float = 0.0) -> None:
        """Mission time becomes ``t + dt`` (the host clock at the end of the step)."""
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
        return self._grid.start_time_s


class GriddedPlume(_GriddedField):
    """A concentration movie ``c[time, z, y, x]`` (g m-3) as a plume field (see the module docstring).

    ``z`` and ``t`` may be None (one level / one frame: the same at every depth / time); ``c`` may
    then have fewer dimensions, in the order (time, z, y, x) of those given. ``frame`` places the
    grid's x, y axes in the world (a :class:`PlaneFrame`; default: they are the world's).
    """

    def __init__(self, c, x, y, z=None, t=None, *, start_time_s: float | None = None, outside_time: str = "hold",
                 name: str = "c", frame: PlaneFrame | None = None):  # fmt: skip
        c = np.asarray(c)
        c = c.astype(np.float32 if c.dtype == np.float32 else np.float64, copy=False)
        shape = tuple(1 if a is None else len(np.atleast_1d(a)) for a in (t, z, y, x))
        if c.size != math.prod(shape):
            raise ValueError(f"{name}: c has shape {c.shape}: expected {shape} (time, z, y, x)")
        self._grid = _Grid(name, c.reshape(1, *shape), x, y, z, t, outside_zero=True, outside_time=outside_time,
                           start_time_s=start_time_s, frame=frame)  # fmt: skip
        if self._grid.data.min() < 0:
            raise ValueError(f"{name}: {int((self._grid.data < 0).sum())} concentration(s) are negative (down to "
                             f"{self._grid.data.min():g} g m-3): a concentration is >= 0")  # fmt: skip
        self.time = 0.0

    @classmethod
    def open(cls, path, *, variable: str | None = None, engine: str | None = None, start_time_s: float | None = None,
             outside_time: str = "hold") -> "GriddedPlume":  # fmt: skip
        """Read the concentration of a NetCDF file or Zarr store (module docstring); ``variable``
        names it (default ``c`` or ``concentration``)."""
        with open_dataset(path, engine) as ds:
            name = variable if variable is not None else next((n for n in ("c", "concentration") if n in ds.data_vars), None)
            if name is None or name not in ds.data_vars:
                raise ValueError(
                    f"{path}: no concentration variable {variable or 'c'!r} (found {', '.join(map(repr, ds.data_vars)) or 'none'}): "
                    "pass variable=NAME, its units g m-3 (or kg m-3, mg m-3)"
                )
            values, coords = read_variable(ds, name, CONCENTRATION, "g m-3 (or kg m-3, mg m-3)")
        return cls(values, coords["x"], coords["y"], coords["z"], coords["time"], start_time_s=start_time_s,
                   outside_time=outside_time, name=f"{path}:{name}")  # fmt: skip

    def sample(self, points) -> np.ndarray:
        """Concentration (g m-3) at ``points`` at the current mission time; zero outside the grid.

        A point value: the plume has no ``concentration(points, radius)``, so a sensor's
        ``SensorConfig.sensing_radius_m`` does not apply (the grid's resolution is the averaging)."""
        return self._grid.at(points, self.time)[:, 0]

    def __repr__(self) -> str:
        return f"GriddedPlume({self._grid.name}, grid={self._grid.data.shape[1:]}, time={self.time:.1f} s)"


class GriddedCurrent(_GriddedField):
    """A current ``u, v[, w][time, z, y, x]`` (m s-1) as a flow field (see the module docstring).

    ``frame`` places the grid's x, y axes (and its u, v) in the world (a :class:`PlaneFrame`).
    ``wet`` (booleans broadcast to (time, z, y, x)) marks the nodes in water: the others (land,
    below the seabed) take no part, and a point whose cell has less than half of its weight on wet
    nodes is on land: sampling it raises ``ValueError`` (``on_land="error"``, naming the point,
    and ``where(point)`` if given) or gives still water (``"still"``).
    """

    def __init__(self, u, v, x, y, z=None, t=None, *, w=None, start_time_s: float | None = None,
                 outside_time: str = "hold", name: str = "u,v,w", frame: PlaneFrame | None = None, wet=None,
                 on_land: str = "error", where=None, max_speed_mps: float = MAX_SPEED_MPS):  # fmt: skip
        shape = tuple(1 if a is None else len(np.atleast_1d(a)) for a in (t, z, y, x))
        comps = []
        for label, comp in (("u", u), ("v", v), ("w", w)):
            arr = np.zeros(shape) if comp is None else np.asarray(comp, dtype=np.float64)
            if arr.size != math.prod(shape):
                raise ValueError(f"{name}: {label} has shape {arr.shape}: expected {shape} (time, z, y, x)")
            comps.append(arr.reshape(shape))
        self._grid = _Grid(name, np.stack(comps), x, y, z, t, outside_zero=False, outside_time=outside_time,
                           start_time_s=start_time_s, frame=frame, wet=wet, on_land=on_land, where=where)  # fmt: skip
        speed = float(np.sqrt((self._grid.data[:3].astype(np.float64) ** 2).sum(axis=0)).max())  # u, v, w (0 on dry nodes)
        if not speed <= max_speed_mps:
            raise ValueError(f"{name}: a current of {speed:g} m/s: must be at most max_speed_mps = {max_speed_mps:g} m/s "
                             "(the tasks' max_current_mps; pass a larger max_speed_mps for a faster current)")  # fmt: skip
        self.time = 0.0
        self.geo = None

    @classmethod
    def open(cls, path, *, engine: str | None = None, start_time_s: float | None = None, outside_time: str = "hold",
             names: dict | None = None, max_speed_mps: float = MAX_SPEED_MPS, **geographic) -> "GriddedCurrent":  # fmt: skip
        """Read ``u``, ``v`` and, if there, ``w`` (or their CF standard names; ``names`` maps
        ``'u'``/``'v'``/``'w'`` to other variable names) from a NetCDF file or Zarr store.

        A file on longitude / latitude (an ocean model's, as downloaded) is read by
        :func:`plumesim.fields.ocean.open_ocean_current`, with the keywords ``geographic`` (``origin``,
        ``rotation_deg``, ``area``, ``depth_range_m``, ``time_window``, ``start``, ``on_land``): the
        current's :attr:`geo` then says what was read and the projection's error.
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
        return cls(found["u"], found["v"], coords["x"], coords["y"], coords["z"], coords["time"], w=found.get("w"),
                   start_time_s=start_time_s, outside_time=outside_time, name=f"{path}:{','.join(found)}",
                   max_speed_mps=max_speed_mps)  # fmt: skip

    def sample(self, points) -> np.ndarray:
        """Velocity (m s-1, world frame) at ``points`` at the current mission time; the edge value outside the grid."""
        values = self._grid.at(points, self.time)
        return values if self._grid.frame is None else self._grid.frame.vectors_to_world(values)

    def __repr__(self) -> str:
        return f"GriddedCurrent({self._grid.name}, grid={self._grid.data.shape[2:]}, time={self.time:.1f} s)"


# ----------------------------------------------------------------------------- writing files
def export_fields(path, plume, flow=None, *, x, y, z=(-10.0,), times_s, step_s: float = 0.5, dtype=np.float32,
                  attrs: dict | None = None) -> Path:  # fmt: skip
    """Sample ``plume`` (``sample(points)``, g m-3) and ``flow`` (m s-1; default ``plume.flow``) on
    the grid ``x`` x ``y`` x ``z`` (m) at ``times_s`` (s, increasing; the first is now), stepping
    them in between in steps of at most ``step_s``, and write them in the format of this module:
    NetCDF (``.nc``) or Zarr (``.zarr``), atomically. ``dtype`` is the stored type (float32 keeps
    files small; float64 keeps every bit). The fields are advanced: pass ones you no longer need."""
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
