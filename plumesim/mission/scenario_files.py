"""Scenarios as files: a scenario written to JSON and read back, and its fields sampled on a grid.

:func:`save_scenario` writes every field of a :class:`~plumesim.mission.scenarios.Scenario` (its plume,
current, sensors and random geometry among them) to a JSON file that :func:`load_scenario` reads back
into the same scenario; ``plumesim mission --scenario FILE`` and ``plumesim mc --scenario FILE`` fly it.
:func:`export_scenario` samples a scenario's plume and current over a time span to NetCDF or Zarr
(plumesim.fields.gridded) and stores the scenario's JSON in the file's attributes, so that
:func:`load_scenario` reads such a file as well.
"""

from __future__ import annotations

import dataclasses
import json
import math
import pathlib

import numpy as np

from plumesim.atomic import atomic_path
from plumesim.fields.config import MeanderingFlowConfig, PlumeConfig
from plumesim.mission.random_geometry import RandomGeometry
from plumesim.mission.registry import get_scenario
from plumesim.mission.scenarios import Scenario
from plumesim.planner.config import FlowSensorConfig
from plumesim.validation import ConfigError
from plumesim.vehicle.config import SensorConfig

__all__ = [
    "SCENARIO_FORMAT",
    "scenario_to_dict",
    "scenario_from_dict",
    "scenario_json",
    "save_scenario",
    "load_scenario",
    "export_scenario",
]

SCENARIO_FORMAT = "plumesim-scenario/1"
"""The ``format`` of a scenario file (JSON: ``{"format": ..., "scenario": {...}}``)."""
_NESTED = {"plume": PlumeConfig, "flow": MeanderingFlowConfig, "chem_sensor": SensorConfig,
           "flow_sensor": FlowSensorConfig, "geometry": RandomGeometry}  # fmt: skip
"""The Scenario fields that hold a config, and its class."""


def _plain(value):
    """A config's field value as JSON (tuples as lists)."""
    if isinstance(value, tuple):
        return [_plain(v) for v in value]
    return value


def _tuples(value):
    """JSON lists back as the tuples the configs hold."""
    if isinstance(value, list):
        return tuple(_tuples(v) for v in value)
    return value


def scenario_to_dict(scenario: Scenario) -> dict:
    """Every field of ``scenario`` as JSON-ready data (its configs as dicts, tuples as lists)."""
    if not isinstance(scenario, Scenario):
        raise TypeError(f"scenario = {scenario!r}: must be a Scenario")
    out = {}
    for f in dataclasses.fields(scenario):
        value = getattr(scenario, f.name)
        if dataclasses.is_dataclass(value):
            value = {g.name: _plain(getattr(value, g.name)) for g in dataclasses.fields(value)}
        out[f.name] = _plain(value)
    return out


def _build(cls, data, where: str):
    if not isinstance(data, dict):
        raise ConfigError(where, data, f"must be an object of {cls.__name__}'s fields")
    known = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(data) - known)
    if unknown:
        raise ConfigError(
            f"{where}.{unknown[0]}", data[unknown[0]], f"is not a field of {cls.__name__} (fields: {', '.join(sorted(known))})"
        )
    try:
        return cls(**{k: _tuples(v) for k, v in data.items()})
    except ConfigError:
        raise
    except (TypeError, ValueError) as exc:
        raise ConfigError(where, data, f"refused by {cls.__name__} ({exc})") from None


def scenario_from_dict(data) -> Scenario:
    """The :class:`Scenario` of :func:`scenario_to_dict`'s data; a field left out takes its default.

    Raises:
        ConfigError: an unknown field, a value of the wrong kind or out of range (naming it).
    """
    if not isinstance(data, dict):
        raise ConfigError("scenario", data, "must be an object of Scenario's fields")
    fields = dict(data)
    for name, cls in _NESTED.items():
        if fields.get(name) is not None:
            fields[name] = _build(cls, fields[name], f"scenario.{name}")
    known = {f.name for f in dataclasses.fields(Scenario)}
    unknown = sorted(set(fields) - known)
    if unknown:
        raise ConfigError(
            f"scenario.{unknown[0]}", fields[unknown[0]], f"is not a field of Scenario (fields: {', '.join(sorted(known))})"
        )
    try:
        return Scenario(**{k: (v if k in _NESTED else _tuples(v)) for k, v in fields.items()})
    except ConfigError:
        raise
    except (TypeError, ValueError) as exc:
        raise ConfigError("scenario", data, f"refused by Scenario ({exc})") from None


def scenario_json(scenario: Scenario) -> str:
    """The scenario as one canonical line of JSON (sorted keys): equal scenarios give equal text."""
    return json.dumps({"format": SCENARIO_FORMAT, "scenario": scenario_to_dict(scenario)}, sort_keys=True, separators=(",", ":"))


MAX_SCENARIO_BYTES = 1 << 24
"""The largest JSON scenario file read (16 MiB): a scenario is a few kilobytes."""


def _from_json(text: str, where: str) -> Scenario:
    try:
        data = json.loads(text)
    except (ValueError, RecursionError) as exc:  # JSONDecodeError, and an integer of more digits than Python converts
        raise ConfigError(where, "...", f"is not JSON ({exc})") from None
    if not isinstance(data, dict) or data.get("format") != SCENARIO_FORMAT or "scenario" not in data:
        raise ConfigError(where, "...", f'must hold {{"format": "{SCENARIO_FORMAT}", "scenario": {{...}}}}')
    return scenario_from_dict(data["scenario"])


def save_scenario(path, scenario: Scenario) -> pathlib.Path:
    """Write ``scenario`` to a JSON file (through a temporary file and a rename); returns its path."""
    path = pathlib.Path(path)
    text = json.dumps(json.loads(scenario_json(scenario)), indent=2, sort_keys=True) + "\n"
    with atomic_path(path) as tmp:
        pathlib.Path(tmp).write_text(text)
    return path


def load_scenario(path) -> Scenario:
    """The scenario of a file: the JSON of :func:`save_scenario`, or a NetCDF or Zarr written by
    :func:`export_scenario` (its ``scenario_json`` attribute).

    Raises:
        ConfigError: the file holds no scenario, or a bad one (naming the file and the field).
        OSError: the file cannot be read.
    """
    path = pathlib.Path(path)
    where = f"scenario file {str(path)!r}"
    if path.suffix in (".nc", ".zarr"):
        try:
            import xarray as xr
        except ImportError:
            raise ConfigError(where, path.name, "needs xarray to be read: pip install 'plumesim[data]'") from None
        if not path.exists():
            raise FileNotFoundError(f"{path}: no such file or Zarr store")
        try:
            with xr.open_zarr(path) if path.suffix == ".zarr" else xr.open_dataset(path) as ds:
                attrs = dict(ds.attrs)
        except Exception as exc:  # noqa: BLE001 - each backend fails its own way (a text or empty .nc, an empty folder)
            raise ConfigError(where, path.name, f"is not a file xarray can read ({type(exc).__name__}: {exc})") from None
        if "scenario_json" not in attrs:
            raise ConfigError(where, path.name, "has no scenario_json attribute (not written by export_scenario)")
        return _from_json(str(attrs["scenario_json"]), where)
    if path.is_dir():
        raise ConfigError(where, path.name, "is a folder: give a .json scenario or an export_scenario .nc/.zarr")
    if path.stat().st_size > MAX_SCENARIO_BYTES:
        raise ConfigError(where, path.name, f"is larger than {MAX_SCENARIO_BYTES} bytes: not a scenario's JSON (a few kilobytes)")
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise ConfigError(where, path.name, "is not text (expected a JSON scenario)") from None
    return _from_json(text, where)


def export_scenario(path, scenario="straight", seed: int = 0, *, x=None, y=None, z=None, duration_s: float = 300.0,
                    interval_s: float = 5.0, dtype=np.float32) -> "pathlib.Path":  # fmt: skip
    """A scenario's plume and current (spun up as a mission's are) sampled every
    ``interval_s`` for ``duration_s`` on a grid (default: x over the area every 10 m, y within 100 m
    of the source every 5 m, the mission depth) and written by :func:`plumesim.fields.gridded.export_fields`,
    with the scenario flown (a random one's draw for ``seed``) in its ``scenario_json`` attribute."""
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
            "source_xyz_m": list(map(float, scn.plume.source)), "scenario_json": scenario_json(scn)}  # fmt: skip
    return export_fields(path, plume, plume.flow, x=x, y=y, z=z, times_s=times, step_s=scn.plume.update_interval_s,
                         dtype=dtype, attrs={k: (str(v) if isinstance(v, list) else v) for k, v in meta.items()})  # fmt: skip
