"""Ocean-model currents as downloaded: longitude / latitude grids read into a mission's local metres.

Copernicus Marine, HYCOM, NEMO and most other ocean models write their currents CF style on a
regular longitude / latitude grid. :func:`open_ocean_current` (``GriddedCurrent.open`` calls it
for such a file) reads one into a :class:`plumesim.fields.gridded.GriddedCurrent`:

- **Variables**: the eastward / northward (and, if there, upward) velocities, found by CF
  ``standard_name`` (``eastward_sea_water_velocity``, ``sea_water_x_velocity``, ...) or by the
  usual names (:data:`NAMES`: ``uo`` / ``vo`` / ``wo`` of Copernicus Marine and NEMO, ``water_u`` /
  ``water_v`` of HYCOM, ``u`` / ``v``, ...); ``names`` picks others. Units m s-1 (or cm s-1).
- **Coordinates**: longitude (``degrees_east``; -180-180 or 0-360, a selection may cross the
  seam), latitude (``degrees_north``), depth (m, ``positive = "down"``, the CF default for
  ``standard_name = "depth"``: z = -depth; a height axis with ``positive = "up"`` is read as
  it is) and time, each found by name, CF ``standard_name``, ``axis`` or units. A curvilinear
  grid (2-D longitude / latitude, as NEMO's ``nav_lon`` or ROMS's ``lon_rho``) is refused with
  what to do (regrid it to a regular grid first).
- **Projection**: to the local tangent plane about ``origin`` (lon, lat; default the grid's
  centre) on WGS84 (plumesim.fields.geodesy.TangentPlane): world x east and y north of the
  origin, or turned by ``rotation_deg`` (the world's x axis that many degrees counter-clockwise
  from east); velocities are turned with it. The projection's error at the edges of the area
  read is measured and stated (:attr:`OceanGrid.projection_error_m`).
- **Time**: decoded by xarray (CF units "days / hours / seconds since <date>" and the calendar:
  standard, gregorian, proleptic_gregorian, noleap / 365_day, all_leap, 360_day, julian, through
  cftime where numpy's dates cannot hold them); mission time 0 is ``start`` (a date; default the
  first time read), and the file's frames are seconds from it.
- **Fill values and land**: xarray's CF decoding turns ``_FillValue`` / ``missing_value`` into
  NaN (and unpacks ``scale_factor`` / ``add_offset``); a node where a component is NaN is dry
  (land, or below the seabed at depth). The current at a point is the multilinear interpolation
  over its cell's wet nodes (their weights renormalised); a point whose cell has less than half
  its weight on wet nodes is on land, and sampling it raises ``ValueError`` naming the point,
  its longitude and latitude (``on_land="still"`` gives still water there instead, for a
  plume's particles: a vehicle's current should keep the error).
- **Before loading**: ``area`` (world metres, the mission's area with a margin), ``depth_range_m``
  and ``time_window`` (two dates) select the nodes that cover them, plus one node beyond each
  side so that the interpolation is defined up to their edges; only those are read from the
  file (xarray reads lazily: a remote dataset opened lazily, e.g. by the Copernicus Marine
  toolbox, and passed here as an ``xarray.Dataset``, downloads only them).

Everything is checked before the values are read: a missing variable or coordinate, wrong
units, an area or time window outside the file, an all-land selection: ``ValueError`` naming it.
"""

from __future__ import annotations

import dataclasses
import datetime
import math
import re

import numpy as np

from plumesim.fields._cf import VELOCITY, check_size, norm_units, open_dataset, units_factor, xarray
from plumesim.fields.geodesy import TangentPlane, wrap_longitude

__all__ = ["open_ocean_current", "is_geographic", "OceanGrid", "NAMES", "STANDARD_NAMES"]

NAMES = {
    "u": ("uo", "u", "water_u", "vozocrtx", "ucur", "u_velocity", "eastward_velocity"),
    "v": ("vo", "v", "water_v", "vomecrty", "vcur", "v_velocity", "northward_velocity"),
    "w": ("wo", "w", "water_w", "vovecrtz", "wcur", "upward_velocity"),
}
"""The usual variable names of the velocity components, by component (after the standard names)."""
STANDARD_NAMES = {
    "u": ("eastward_sea_water_velocity", "sea_water_x_velocity", "baroclinic_eastward_sea_water_velocity"),
    "v": ("northward_sea_water_velocity", "sea_water_y_velocity", "baroclinic_northward_sea_water_velocity"),
    "w": ("upward_sea_water_velocity", "sea_water_z_velocity"),
}
"""The CF standard names of the velocity components (on a regular longitude / latitude grid the
grid's x / y directions are east / north)."""

_LON_UNITS = {"degrees_east", "degree_east", "degrees_e", "degree_e", "degreese", "degreee"}
_LAT_UNITS = {"degrees_north", "degree_north", "degrees_n", "degree_n", "degreesn", "degreen"}
_DEPTH_NAMES = {"depth", "deptht", "depthu", "depthv", "depthw", "lev", "level", "z", "depth_below_sea"}
_TIME_NAMES = {"time", "time_counter", "t", "ocean_time"}


@dataclasses.dataclass(frozen=True)
class OceanGrid:
    """What was read of an ocean-model file, and how it sits in the world."""

    source: str
    variables: tuple[str, ...]
    plane: TangentPlane
    rotation_deg: float
    lon_range_deg: tuple[float, float]
    lat_range_deg: tuple[float, float]
    depth_range_m: tuple[float, float]
    start: object
    """The date of mission time 0 (numpy datetime64 or cftime datetime)."""
    times: tuple[str, ...]
    """The frames read, as ISO dates."""
    calendar: str
    shape: tuple[int, int, int, int]
    """(time, depth, latitude, longitude) nodes read."""
    projection_error_m: float
    """The largest distance, over the corners and edge midpoints of the area read, between a
    point's projected position and its true one (geodesic distance and azimuth from the origin)."""
    dry_fraction: float
    """The fraction of the nodes read that are dry (land, or below the seabed)."""

    def describe(self) -> str:
        t0, t1 = self.times[0], self.times[-1]
        return "\n".join([
            f"{self.source}: {', '.join(self.variables)} on {self.shape[3]} x {self.shape[2]} x {self.shape[1]} nodes "
            f"(lon x lat x depth) x {self.shape[0]} frames ({t0} to {t1}, calendar {self.calendar}); "
            f"{100 * self.dry_fraction:.1f} % of them dry",
            f"longitude {self.lon_range_deg[0]:.4f} to {self.lon_range_deg[1]:.4f}, latitude {self.lat_range_deg[0]:.4f} "
            f"to {self.lat_range_deg[1]:.4f}, depth {self.depth_range_m[0]:g} to {self.depth_range_m[1]:g} m",
            f"projection: {self.plane.describe()}, world x axis {self.rotation_deg:g} deg from east; "
            f"its error at the edges of the area read: {self.projection_error_m:.2f} m",
            f"mission time 0 = {_iso(self.start)}",
        ])  # fmt: skip


def _coord_kind(ds, dim: str) -> str | None:
    """'lon', 'lat', 'depth' or 'time' for the dimension ``dim`` (name, standard_name, axis, units), else None."""
    if dim not in ds.variables:
        return None
    c = ds[dim]
    attrs = c.attrs
    name, standard, axis = dim.lower(), str(attrs.get("standard_name", "")).lower(), str(attrs.get("axis", "")).upper()
    units = norm_units(attrs.get("units", ""))
    if standard == "longitude" or units in _LON_UNITS or name in ("lon", "longitude", "nav_lon"):
        return "lon"
    if standard == "latitude" or units in _LAT_UNITS or name in ("lat", "latitude", "nav_lat"):
        return "lat"
    if np.issubdtype(c.dtype, np.datetime64) or c.dtype == object or standard == "time" or axis == "T" or name in _TIME_NAMES:
        return "time"
    if standard == "depth" or axis == "Z" or name in _DEPTH_NAMES:
        return "depth"
    return None


def is_geographic(ds) -> bool:
    """True when some data variable of ``ds`` has a longitude or latitude dimension or coordinate."""
    for var in ds.data_vars.values():
        if any(_coord_kind(ds, d) in ("lon", "lat") for d in var.dims):
            return True
        if any(str(ds[c].attrs.get("standard_name", "")) in ("longitude", "latitude") for c in var.coords if c in ds.variables):
            return True
    return False


def _find(ds, comp: str, names: dict) -> str | None:
    if comp in names:
        if names[comp] not in ds.data_vars:
            raise ValueError(f"names[{comp!r}] = {names[comp]!r}: no such variable (found {', '.join(map(repr, ds.data_vars))})")
        return names[comp]
    for standard in STANDARD_NAMES[comp]:
        for n, var in ds.data_vars.items():
            if str(var.attrs.get("standard_name", "")) == standard:
                return n
    return next((n for n in NAMES[comp] if n in ds.data_vars), None)


def _axes(ds, name: str, source: str) -> dict:
    """{'lon': dim, 'lat': dim, 'depth': dim or None, 'time': dim or None} of the variable ``name``."""
    var = ds[name]
    for c in var.coords:
        if c in ds.variables and ds[c].ndim >= 2 and _coord_kind(ds, c) in ("lon", "lat"):
            raise ValueError(
                f"{source}: {name!r} is on a curvilinear grid ({c!r} is {ds[c].ndim}-D over {tuple(ds[c].dims)}): only "
                "regular longitude / latitude grids are read; regrid it first (e.g. CDO remapbil, or xESMF)"
            )
    found = {}
    for dim in var.dims:
        kind = _coord_kind(ds, dim)
        if kind is None:
            raise ValueError(
                f"{source}: {name!r} has dimension {dim!r}, none of longitude, latitude, depth, time (by name, "
                "standard_name, axis or units)" + (" and no coordinate values" if dim not in ds.variables else "")
            )
        if kind in found:
            raise ValueError(f"{source}: {name!r} has two {kind} dimensions ({found[kind]!r}, {dim!r})")
        found[kind] = dim
    for kind in ("lon", "lat"):
        if kind not in found:
            raise ValueError(
                f"{source}: {name!r} has no {'longitude' if kind == 'lon' else 'latitude'} dimension (dims {var.dims})"
            )
    return {k: found.get(k) for k in ("lon", "lat", "depth", "time")}


def _bracket(values: np.ndarray, lo: float, hi: float, what: str, source: str) -> np.ndarray:
    """Indices (in increasing order of ``values``) of the nodes in [lo, hi] and one beyond each end."""
    order = np.argsort(values, kind="stable")
    v = values[order]
    if hi < v[0] or lo > v[-1]:
        raise ValueError(f"{source}: {what} [{lo:g}, {hi:g}] lies outside the file's [{v[0]:g}, {v[-1]:g}]")
    i0 = max(int(np.searchsorted(v, lo, side="right")) - 1, 0)
    i1 = min(int(np.searchsorted(v, hi, side="left")), len(v) - 1)
    return order[i0 : i1 + 1]


def _indexer(idx: np.ndarray):
    """A slice where the indices are consecutive and increasing (a backend reads a box), else the array."""
    if len(idx) and np.all(np.diff(idx) == 1):
        return slice(int(idx[0]), int(idx[-1]) + 1)
    return idx


_ISO = re.compile(r"^\s*(-?\d{1,4})-(\d{1,2})-(\d{1,2})(?:[T ](\d{1,2}):(\d{2})(?::(\d{2}(?:\.\d*)?))?)?\s*(?:Z|UTC)?\s*$")


def _as_time(value, like, calendar: str, label: str):
    """``value`` (ISO string, datetime, numpy datetime64, cftime datetime) as the type of the file's times ``like``."""
    if isinstance(like, np.datetime64):
        try:
            if hasattr(value, "calendar"):  # a cftime date: only a real-world calendar converts
                value = value.isoformat()
            return np.datetime64(value, "ns")
        except (ValueError, TypeError) as exc:
            raise ValueError(f"{label} = {value!r}: not a date ({exc})") from None
    import cftime

    if isinstance(value, cftime.datetime):
        if value.calendar != calendar and not (value.calendar in _STANDARD and calendar in _STANDARD):
            raise ValueError(f"{label} = {value!r}: its calendar {value.calendar!r} is not the file's {calendar!r}")
        return cftime.datetime(*_fields(value), calendar=calendar)
    if isinstance(value, (datetime.datetime, np.datetime64)):
        value = str(np.datetime64(value, "us")) if isinstance(value, np.datetime64) else value.isoformat()
    m = _ISO.match(str(value))
    if not m:
        raise ValueError(f"{label} = {value!r}: must be a date, e.g. '2024-03-01' or '2024-03-01T06:00:00'")
    y, mo, d, h, mi, sec = (float(g) if g else 0.0 for g in m.groups())
    try:
        return cftime.datetime(int(y), int(mo), int(d), int(h), int(mi), int(sec),
                               int(round((sec % 1) * 1e6)), calendar=calendar)  # fmt: skip
    except ValueError as exc:
        raise ValueError(f"{label} = {value!r}: not a date of the {calendar!r} calendar ({exc})") from None


_STANDARD = ("standard", "gregorian", "proleptic_gregorian")


def _fields(t):
    return t.year, t.month, t.day, t.hour, t.minute, t.second, t.microsecond


def _seconds(times: np.ndarray, start) -> np.ndarray:
    if np.issubdtype(times.dtype, np.datetime64):
        return (times - start) / np.timedelta64(1, "s")
    return np.array([(t - start).total_seconds() for t in times], dtype=float)


def _iso(t) -> str:
    return str(np.datetime64(t, "s")) if isinstance(t, np.datetime64) else t.isoformat()


def _calendar(ds, dim: str) -> str:
    c = ds[dim]
    cal = c.encoding.get("calendar") or c.attrs.get("calendar")
    if cal is None and c.dtype == object and len(c):
        cal = getattr(c.values.flat[0], "calendar", None)
    return str(cal or "standard")


def open_ocean_current(path, *, origin=None, rotation_deg: float = 0.0, area=None, depth_range_m=None, time_window=None,
                       start=None, names: dict | None = None, engine: str | None = None, outside_time: str = "hold",
                       on_land: str = "error"):  # fmt: skip
    """A :class:`~plumesim.fields.gridded.GriddedCurrent` of an ocean-model file on longitude / latitude (module docstring).

    Args:
        path: a NetCDF file, a Zarr store, or an ``xarray.Dataset`` (lazy: only the selection is read).
        origin: (longitude, latitude) in degrees of the world's point (0, 0); default the grid's centre.
        rotation_deg: the world's x axis, counter-clockwise from east (deg).
        area: ((x0, x1), (y0, y1)) in world metres to read (with a node beyond each side); default the whole grid.
        depth_range_m: (shallowest, deepest) depth to read (m, positive down); default every level.
        time_window: (first, last) dates to read; default every frame.
        start: the date of mission time 0; default the first date of ``time_window``, else the first frame.
        names: {'u': ..., 'v': ..., 'w': ...} variable names, where the file's are not found by standard name.
        engine: xarray's engine for a file (default xarray's choice).
        outside_time: past the frames read: 'hold' the last, 'loop', or 'error'.
        on_land: 'error' (a vehicle cannot be on land) or 'still' (no current there).

    Returns:
        The current, with :attr:`geo` (an :class:`OceanGrid`) saying what was read and the projection's error.

    Raises:
        ValueError: a variable, coordinate or unit that is missing or wrong, a selection outside the
            file or all on land (before any value is read).
    """
    from plumesim.fields.gridded import GriddedCurrent, PlaneFrame

    names = dict(names or {})
    unknown = set(names) - {"u", "v", "w"}
    if unknown:
        raise ValueError(f"names has {sorted(unknown)}: its keys must be 'u', 'v', 'w'")
    frame = PlaneFrame((0.0, 0.0), -float(rotation_deg))  # the grid's east is -rotation_deg from the world's x axis
    xr = xarray()
    with open_dataset(path, engine, decode_times=True) as ds:
        if hasattr(path, "data_vars"):  # a dataset given: decoded as a file is (a decoded one is left as it is)
            ds = xr.decode_cf(ds)
        source = str(getattr(path, "encoding", {}).get("source", "<dataset>") if hasattr(path, "data_vars") else path)
        found = {}
        for comp in ("u", "v", "w"):
            name = _find(ds, comp, names)
            if name is None and comp != "w":
                raise ValueError(
                    f"{source}: no {'eastward' if comp == 'u' else 'northward'} velocity (standard_name "
                    f"{' / '.join(STANDARD_NAMES[comp])}, or a variable named {' / '.join(NAMES[comp])}; found "
                    f"{', '.join(map(repr, ds.data_vars)) or 'none'}): pass names={{'{comp}': NAME}}"
                )
            if name is not None:
                found[comp] = name
        axes = _axes(ds, found["u"], source)
        for comp, name in found.items():
            if _axes(ds, name, source) != axes or ds[name].shape != ds[found["u"]].shape:
                raise ValueError(f"{source}: {name!r} is not on the grid of {found['u']!r}")
            units_factor(f"{source}: variable {name!r}", ds[name].attrs.get("units"), VELOCITY, "m s-1 (or m/s, cm s-1)")
        lon_dim, lat_dim, depth_dim, time_dim = axes["lon"], axes["lat"], axes["depth"], axes["time"]
        lon = np.asarray(ds[lon_dim].values, dtype=float)
        lat = np.asarray(ds[lat_dim].values, dtype=float)
        for label, values in (("longitude", lon), ("latitude", lat)):
            if not np.all(np.isfinite(values)):
                raise ValueError(f"{source}: coordinate {label} has values that are not finite")
        if origin is None:
            lon_span = wrap_longitude(np.max(lon) - np.min(lon)) if np.ptp(lon) < 360 else 0.0
            origin = (float(np.min(lon) + lon_span / 2.0), float((np.min(lat) + np.max(lat)) / 2.0))
        plane = TangentPlane(*origin)
        xs, ys = plane.x_of(lon), plane.y_of(lat)
        if area is None:
            ix, iy = np.argsort(xs, kind="stable"), np.argsort(ys, kind="stable")
        else:
            (x0, x1), (y0, y1) = _check_area(area)
            corners = frame.to_grid(np.array([[x0, y0, 0.0], [x1, y0, 0.0], [x1, y1, 0.0], [x0, y1, 0.0]]))
            lo, hi = corners[:, :2].min(axis=0), corners[:, :2].max(axis=0)
            ix = _bracket(xs, lo[0], hi[0], "the area's x (east of the origin, m)", source)
            iy = _bracket(ys, lo[1], hi[1], "the area's y (north of the origin, m)", source)
        z, iz = None, None
        if depth_dim is not None:
            c = ds[depth_dim]
            f = units_factor(f"{source}: coordinate {depth_dim!r}", c.attrs.get("units"), {"m": 1.0, "meter": 1.0, "meters": 1.0,
                             "metre": 1.0, "metres": 1.0, "km": 1000.0}, "m")  # fmt: skip
            positive = str(c.attrs.get("positive", "down")).lower()
            if positive not in ("up", "down"):
                raise ValueError(
                    f"{source}: coordinate {depth_dim!r} has positive = {positive!r}: must be 'down' (depth) or 'up'"
                )
            depth = np.asarray(c.values, dtype=float) * f * (1.0 if positive == "down" else -1.0)
            lo_d, hi_d = (-math.inf, math.inf) if depth_range_m is None else _check_range(depth_range_m, "depth_range_m")
            if hi_d < depth.min() or lo_d > depth.max():
                raise ValueError(
                    f"{source}: depth_range_m {depth_range_m!r} lies outside the file's depths [{depth.min():g}, {depth.max():g}] m"
                )
            iz = _bracket(depth, max(lo_d, depth.min()), min(hi_d, depth.max()), "depth_range_m", source)
            z = -depth[iz]
        t_s, it, start_t, calendar, iso = None, None, None, "standard", ("",)
        if time_dim is not None:
            times = np.asarray(ds[time_dim].values)
            if not (np.issubdtype(times.dtype, np.datetime64) or times.dtype == object):
                raise ValueError(
                    f"{source}: time {time_dim!r} was not decoded to dates: it needs CF units 'days / hours / seconds since "
                    f"<date>' (found units {ds[time_dim].attrs.get('units')!r})"
                )
            calendar = _calendar(ds, time_dim)
            like = times.flat[0]
            if time_window is None:
                it = np.arange(len(times))
            else:
                first, last = (_as_time(v, like, calendar, f"time_window[{k}]") for k, v in enumerate(time_window))
                if not last >= first:
                    raise ValueError(f"time_window = {time_window!r}: the last date must not precede the first")
                sec = _seconds(times, first)
                it = _bracket(
                    sec,
                    0.0,
                    _seconds(np.array([last]), first)[0],
                    f"time_window {tuple(map(str, time_window))} (s from its start)",
                    source,
                )
            if start is not None:
                start_t = _as_time(start, like, calendar, "start")
            elif time_window is not None:
                start_t = first
            else:
                start_t = times[it[0]]
            t_s = _seconds(times[it], start_t)
            iso = tuple(_iso(t) for t in times[it])
        elif time_window is not None or start is not None:
            raise ValueError(f"{source}: the file has no time axis: time_window and start do not apply")
        selection = {lon_dim: _indexer(ix), lat_dim: _indexer(iy)}
        if depth_dim is not None:
            selection[depth_dim] = _indexer(iz)
        if time_dim is not None:
            selection[time_dim] = _indexer(it)
        order = [d for d in (time_dim, depth_dim, lat_dim, lon_dim) if d is not None]
        values = {}
        for comp, name in found.items():  # the one read of the values: the selection only
            f = units_factor(f"variable {name!r}", ds[name].attrs.get("units"), VELOCITY, "m s-1")
            check_size(name, ds[name].isel(selection))  # the selection's declared size, before its values are read
            values[comp] = np.asarray(ds[name].isel(selection).transpose(*order).values, dtype=np.float64) * f
    shape = tuple(1 if i is None else len(i) for i in (it, iz, iy, ix))
    wet = np.ones(shape, dtype=bool)
    for comp in values:
        values[comp] = values[comp].reshape(shape)
        wet &= np.isfinite(values[comp])
    lon_read, lat_read = lon[ix], lat[iy]
    corners_lon = np.array([lon_read[0], lon_read[-1], lon_read[-1], lon_read[0], lon_read[len(ix) // 2], lon_read[len(ix) // 2],
                            lon_read[0], lon_read[-1]])  # fmt: skip
    corners_lat = np.array([lat_read[0], lat_read[0], lat_read[-1], lat_read[-1], lat_read[0], lat_read[-1],
                            lat_read[len(iy) // 2], lat_read[len(iy) // 2]])  # fmt: skip
    geo = OceanGrid(
        source=source, variables=tuple(found.values()), plane=plane, rotation_deg=float(rotation_deg),
        lon_range_deg=(float(lon_read[0]), float(lon_read[-1])), lat_range_deg=(float(lat_read[0]), float(lat_read[-1])),
        depth_range_m=(0.0, 0.0) if z is None else (float(-z[0]), float(-z[-1])), start=start_t, times=iso, calendar=calendar,
        shape=shape, projection_error_m=float(plane.error_m(corners_lon, corners_lat).max()),
        dry_fraction=float(1.0 - wet.mean()),
    )  # fmt: skip

    def where(point) -> str:
        e, n = frame.to_grid(np.asarray(point, dtype=float).reshape(1, 3))[0, :2]
        lon_p, lat_p = plane.inverse(e, n)
        return f"{float(lon_p):.5f} E, {float(lat_p):.5f} N"

    current = GriddedCurrent(values["u"], values["v"], xs[ix], ys[iy], z, t_s, w=values.get("w"), start_time_s=0.0,
                             outside_time=outside_time, name=f"{source}:{','.join(found.values())}", frame=frame, wet=wet,
                             on_land=on_land, where=where)  # fmt: skip
    current.geo = geo
    return current


def _check_range(value, label: str) -> tuple[float, float]:
    try:
        lo, hi = (float(v) for v in value)
    except (TypeError, ValueError):
        raise ValueError(f"{label} = {value!r}: must be two numbers (low, high)") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
        raise ValueError(f"{label} = {value!r}: must be finite with low <= high")
    return lo, hi


def _check_area(area) -> tuple[tuple[float, float], tuple[float, float]]:
    try:
        xr_, yr_ = area
    except (TypeError, ValueError):
        raise ValueError(f"area = {area!r}: must be ((x0, x1), (y0, y1)) in world metres") from None
    return _check_range(xr_, "area x"), _check_range(yr_, "area y")
