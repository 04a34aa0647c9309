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

:func:`export_fields` (:mod:`plumesim.fields.gridded_export`) writes any plume and current to
this format; :func:`plumesim.mission.scenario_files.export_scenario` a scenario's plume.
"""

from __future__ import annotations

import math

import numpy as np

from plumesim.fields._cf import (
    CONCENTRATION,
    CURRENT_NAMES,
    MAX_GRID_BYTES,
    VELOCITY,
    find_variable,
    open_dataset,
    read_variable,
    same,
)
from plumesim.fields._gridded_grid import ON_LAND, OUTSIDE_TIME
from plumesim.fields._gridded_grid import Grid as _Grid
from plumesim.fields.gridded_export import export_fields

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
