"""Scenarios as files: a scenario written to JSON and read back, and its fields sampled on a grid.

:func:`save_scenario` writes every field of a :class:`~plumesim.mission.scenarios.Scenario` (its plume,
current, sensors and random geometry among them) to a JSON file that :func:`load_scenario` reads back
into the same scenario; ``plumesim mission --scenario FILE`` and ``plumesim mc --scenario FILE`` fly it.
:func:`export_scenario` samples a scenario's plume and current over a time span to NetCDF or Zarr
(plumesim.fields.gridded) and stores the scenario's JSON in the file's attributes, so that
:func:`load_scenario` reads such a file as well.
"""

from __future__ import annotations

import math
import pathlib

import numpy as np

from plumesim.mission.registry import get_scenario
from plumesim.mission.scenarios import Scenario

__all__ = ["export_scenario"]


def export_scenario(path, scenario="straight", seed: int = 0, *, x=None, y=None, z=None, duration_s: float = 300.0,
                    interval_s: float = 5.0, dtype=np.float32) -> "pathlib.Path":  # fmt: skip
    """A scenario's plume and current (spun up as a mission's are) sampled every
    ``interval_s`` for ``duration_s`` on a grid (default: x over the area every 10 m, y within 100 m
    of the source every 5 m, the mission depth) and written by :func:`plumesim.fields.gridded.export_fields`."""
    from plumesim.fields.gridded import export_fields
    from plumesim.validation import check_seed

    scn = scenario if isinstance(scenario, Scenario) else get_scenario(scenario)
    check_seed("export_scenario", "seed", seed)
    if not (math.isfinite(duration_s) and duration_s >= 0):
        raise ValueError(f"duration_s = {duration_s!r}: must be finite and >= 0")
    if not (math.isfinite(interval_s) and interval_s > 0):
        raise ValueError(f"interval_s = {interval_s!r}: must be finite and > 0")
    scn = scn.for_seed(seed)
    sx, sy = scn.source_xy
    (ax0, ax1), _ = scn.area.bounds
    x = np.arange(ax0, ax1 + 1e-9, 10.0) if x is None else x
    y = np.arange(sy - 100.0, sy + 100.0 + 1e-9, 5.0) if y is None else y
    z = (-scn.depth_m,) if z is None else z
    times = np.arange(0.0, duration_s + 1e-9, interval_s)
    plume = scn.build_plume(seed)
    meta = {"scenario": scn.name, "seed": int(seed), "spin_up_s": scn.spin_up_time_s,
            "source_xyz_m": list(map(float, scn.plume.source))}  # fmt: skip
    return export_fields(path, plume, plume.flow, x=x, y=y, z=z, times_s=times, step_s=scn.plume.update_interval_s,
                         dtype=dtype, attrs={k: (str(v) if isinstance(v, list) else v) for k, v in meta.items()})  # fmt: skip
