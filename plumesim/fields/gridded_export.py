"""Writing the gridded fields' file format: any plume and current sampled on a grid over time.

:func:`export_fields` writes NetCDF or Zarr in the format :mod:`plumesim.fields.gridded` reads
(docs/guide/fields.md, "The file format"), atomically.
"""

from __future__ import annotations

import math
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np

from plumesim.atomic import atomic_path
from plumesim.fields._cf import xarray
from plumesim.fields.protocol import check_field

__all__ = ["export_fields"]


def export_fields(
    path, plume, flow=None, *, x, y, z=(-10.0,), times_s, step_s: float = 0.5, dtype=np.float32, attrs: dict | None = None
) -> Path:
    """Sample a plume and a current on a grid over time, and write them in the gridded fields' format.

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
