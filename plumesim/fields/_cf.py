"""Reading CF-convention files through xarray: the unit tables, finding variables and axes, one variable read.

Shared by the gridded fields in world metres (plumesim.fields.gridded) and the ocean-model
currents on longitude / latitude (plumesim.fields.ocean). Importing it imports no xarray
(:func:`xarray` does, with a clear error when the ``data`` extra is missing).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

MAX_GRID_BYTES = 2**30
"""The largest variable read from a file (1 GiB as float64, 134 million values): the
interpolation holds the whole grid in memory; a larger movie or current is cut (in time or space)
first. Checked on the declared shape, before any value is read (a small compressed file can declare any)."""

__all__ = ["xarray", "open_dataset", "norm_units", "units_factor", "find_variable", "axis_of", "read_variable",
           "same", "check_size", "MAX_GRID_BYTES", "LENGTH", "TIME", "VELOCITY", "CONCENTRATION", "CURRENT_NAMES"]  # fmt: skip

AXES = {
    "x": ({"x"}, "X", {"projection_x_coordinate"}),
    "y": ({"y"}, "Y", {"projection_y_coordinate"}),
    "z": ({"z"}, "Z", {"height", "depth", "altitude", "height_above_reference_ellipsoid"}),
    "time": ({"time", "t"}, "T", {"time"}),
}
LENGTH = {"m": 1.0, "meter": 1.0, "meters": 1.0, "metre": 1.0, "metres": 1.0}
TIME = {"s": 1.0, "sec": 1.0, "second": 1.0, "seconds": 1.0, "min": 60.0, "minute": 60.0, "minutes": 60.0,
         "h": 3600.0, "hour": 3600.0, "hours": 3600.0}  # fmt: skip
VELOCITY = {"ms-1": 1.0, "m/s": 1.0, "cms-1": 0.01, "cm/s": 0.01}
CONCENTRATION = {"gm-3": 1.0, "g/m3": 1.0, "kgm-3": 1e3, "kg/m3": 1e3, "mgm-3": 1e-3, "mg/m3": 1e-3}
CURRENT_NAMES = {
    "u": ("u", {"eastward_sea_water_velocity", "sea_water_x_velocity", "x_sea_water_velocity"}),
    "v": ("v", {"northward_sea_water_velocity", "sea_water_y_velocity", "y_sea_water_velocity"}),
    "w": ("w", {"upward_sea_water_velocity", "sea_water_z_velocity", "z_sea_water_velocity"}),
}


def norm_units(units) -> str:
    return str(units).strip().replace(" ", "").replace("**", "").replace("^", "").replace(".", "").lower()


def xarray():
    try:
        import xarray as xr
    except ImportError as exc:
        raise ImportError(
            f"plumesim.fields.gridded reads and writes files through xarray: pip install 'plumesim[data]' ({exc})"
        ) from exc
    return xr


class open_dataset:
    """``with open_dataset(path, engine) as ds``: a NetCDF file, a Zarr store (a folder or ``.zarr``)
    or an ``xarray.Dataset`` already open (left open); times as numbers unless ``decode_times``."""

    def __init__(self, path, engine, decode_times: bool = False):
        self.given = None
        if hasattr(path, "data_vars"):  # an xarray.Dataset
            self.given = path
            self.path = "<dataset>"
        else:
            self.path = Path(path)
            if not self.path.exists():
                raise FileNotFoundError(f"{self.path}: no such file or Zarr store")
        self.engine = engine
        self.decode_times = decode_times

    def __enter__(self):
        if self.given is not None:
            self.ds = self.given
            return self.ds
        xr = xarray()
        zarr = self.path.is_dir() or self.path.suffix == ".zarr"
        try:
            if zarr:
                self.ds = xr.open_zarr(self.path, decode_times=self.decode_times)
            else:
                self.ds = xr.open_dataset(self.path, engine=self.engine, decode_times=self.decode_times)
        except Exception as exc:  # noqa: BLE001 - each backend fails its own way (ValueError, OSError, zarr's errors)
            what = "a Zarr store" if zarr else "a NetCDF file"
            raise ValueError(f"{self.path}: not {what} xarray can read ({type(exc).__name__}: {exc})") from None
        return self.ds

    def __exit__(self, *exc):
        if self.given is None:
            self.ds.close()


def same(a, b) -> bool:
    return (a is None and b is None) or (a is not None and b is not None and np.array_equal(a, b))


def find_variable(ds, name, standard_names):
    if name in ds.data_vars:
        return name
    for n, var in ds.data_vars.items():
        if var.attrs.get("standard_name") in standard_names:
            return n
    return None


def axis_of(ds, dim: str):
    """Which of x, y, z, time the dimension ``dim`` is (name, CF axis or standard_name), or None."""
    attrs = ds[dim].attrs if dim in ds.variables else {}
    for axis, (names, cf_axis, standard) in AXES.items():
        if dim.lower() in names or str(attrs.get("axis", "")).upper() == cf_axis or attrs.get("standard_name") in standard:
            return axis
    return None


def units_factor(label: str, units, table: dict, expected: str) -> float:
    if units is None:
        raise ValueError(f"{label} has no units attribute: must be {expected}")
    key = norm_units(units)
    if label.endswith("coordinate time") and " since " in str(units):
        key = norm_units(str(units).split(" since ")[0])
    if key not in table:
        raise ValueError(f"{label} has units {units!r}: must be {expected}")
    return table[key]


def check_size(name: str, var) -> None:
    """Raise unless ``var`` (an xarray variable, not yet read) holds at most MAX_GRID_BYTES as float64."""
    if var.size * 8 > MAX_GRID_BYTES:
        raise ValueError(f"variable {name!r} declares {var.size} values ({'x'.join(map(str, var.shape))}, {var.size * 8 / 2**30:.1f} "
                         f"GiB as float64): at most {MAX_GRID_BYTES // 2**30} GiB (MAX_GRID_BYTES) is read; cut it first")  # fmt: skip


def read_variable(ds, name: str, unit_table: dict, expected_units: str):
    """``name``'s values as (time, z, y, x) float64 in the project's units, and its coordinates."""
    var = ds[name]
    check_size(name, var)
    factor = units_factor(f"variable {name!r}", var.attrs.get("units"), unit_table, expected_units)
    mapping = {}
    for dim in var.dims:
        axis = axis_of(ds, dim)
        if axis is None:
            hint = (
                " (longitude / latitude grids: project them to metres first)"
                if dim.lower() in ("lon", "lat", "longitude", "latitude")
                else ""
            )
            raise ValueError(
                f"variable {name!r} has dimension {dim!r}, none of x, y, z, time (by name, CF axis attribute X/Y/Z/T "
                f"or standard_name){hint}"
            )
        if axis in mapping.values():
            raise ValueError(f"variable {name!r} has two {axis} dimensions")
        mapping[dim] = axis
    for axis in ("x", "y"):
        if axis not in mapping.values():
            raise ValueError(
                f"variable {name!r} has no {axis} dimension (dims {tuple(var.dims)}): expected (time, z, y, x), z and time optional"
            )
    coords = {"x": None, "y": None, "z": None, "time": None}
    for dim, axis in mapping.items():
        if dim not in ds.variables:
            raise ValueError(f"variable {name!r}: dimension {dim!r} has no coordinate values")
        c = ds[dim]
        label = f"coordinate {axis}" if dim == axis else f"coordinate {axis} ({dim!r})"
        if axis == "time":
            f = units_factor(f"coordinate time ({dim!r})" if dim != "time" else "coordinate time", c.attrs.get("units"),
                              TIME, "s (seconds; also minutes, hours, or 'seconds since ...')")  # fmt: skip
        else:
            f = units_factor(label, c.attrs.get("units"), LENGTH, "m")
        values = np.asarray(c.values, dtype=np.float64) * f
        if axis == "z":
            positive = str(c.attrs.get("positive", "up")).lower()
            if positive not in ("up", "down"):
                raise ValueError(f"{label} has positive = {positive!r}: must be 'up' (height, z up) or 'down' (depth)")
            if positive == "down":
                values = -values
        coords[axis] = values
    order = [d for axis in ("time", "z", "y", "x") for d, a in mapping.items() if a == axis]
    values = np.asarray(var.transpose(*order).values, dtype=np.float64) * factor
    shape = tuple(1 if coords[a] is None else len(coords[a]) for a in ("time", "z", "y", "x"))
    return values.reshape(shape), coords
