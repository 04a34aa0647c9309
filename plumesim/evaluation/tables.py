"""Results as tables: a batch's rows as ``results.csv`` (and ``results.parquet``), a mission log per step as Parquet.

A batch's rows (``results.jsonl``, one JSON object per mission: plumesim.evaluation) become one
table row per mission with flat columns: nested dicts are flattened with dots
(``time_in_behaviour_s.track_in``, ``evidence.n_remaps``, ``overrides.planner.theta_tr_deg``),
lists become JSON strings (``"[50.1, -0.3]"``), None an empty CSV cell (a null in Parquet).
Whatever keys the rows have become columns, in the order they first appear; nothing here lists
the summary's keys (``plumesim.mission.log.SUMMARY_KEYS`` does). ``results.csv`` needs nothing
beyond the standard library; ``results.parquet`` needs pyarrow (the extra ``data``) and is
skipped with a warning without it. A mission's log (``MissionRecorder`` or its ``mission.npz``)
exports to Parquet one row per control step (:func:`write_mission_parquet`).

The units of the columns are documented once, here, in :data:`COLUMNS` (a name, or a prefix
ending in ``.`` for a flattened group); the Parquet files carry each column's unit in its field
metadata (``b"unit"``), and :func:`column_unit` looks one up.
"""

from __future__ import annotations

import csv
import json
import math
import os
import warnings
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

import numpy as np

from plumesim.atomic import atomic_path, json_default

__all__ = [
    "COLUMNS",
    "STEP_COLUMNS",
    "column_unit",
    "flatten_row",
    "results_table",
    "write_results_csv",
    "write_results_parquet",
    "write_results_tables",
    "mission_steps",
    "write_mission_parquet",
]

COLUMNS: tuple[tuple[str, str, str], ...] = (
    # --- one row per mission (results.csv / results.parquet) ---
    ("key", "-", "the mission's canonical key (JSON of task, strategy, seed, vehicle, overrides)"),
    ("task", "-", "the task / scenario name"),
    ("strategy", "-", "the planner strategy"),
    ("seed", "-", "the mission's seed"),
    ("vehicle", "-", "'mujoco' or 'kinematic'"),
    ("overrides.", "as the parameter", "one column per overridden parameter (dotted path)"),
    ("declared", "bool", "the planner declared a source"),
    ("success", "bool", "the declaration lies within the success radius (5 m) of the true source"),
    ("source_true", "m", "[x, y] of the true source (JSON)"),
    ("source_estimate", "m", "[x, y] of the declared source (JSON; empty without a declaration)"),
    ("error_m", "m", "distance from the declared to the true source"),
    ("t_first_detection_s", "s", "mission time of the first detection"),
    ("first_detection_xy", "m", "[x, y] of the first detection (JSON)"),
    ("t_declared_s", "s", "mission time of the declaration"),
    ("sim_time_s", "s", "simulated mission time"),
    ("wall_time_s", "s", "wall-clock time of the mission (the plume spin-up included)"),
    ("distance_m", "m", "distance flown over ground"),
    ("time_in_behaviour_s.", "s", "seconds spent in each planner behaviour"),
    ("end_reason", "-", "'declared', 'time_limit', or 'left_area: <detail>'"),
    (
        "evidence.",
        "-",
        "what the declaration rested on (mission_log.MissionRecorder.evidence): "
        "points in m (JSON), cl_dir_deg in deg, radius_m in m, counts",
    ),
    ("versions.", "-", "what made the row: plumesim and its commit, MuJoCo, dm_control, NumPy, numba, the CPU"),
    ("status", "-", "'ok' or 'error'"),
    ("error", "-", "the exception of a failed mission"),
    ("traceback", "-", "its traceback"),
    # --- one row per control step (a mission log's Parquet) ---
    ("time_s", "s", "mission time of the step"),
    ("x_m", "m", "vehicle position, world x (east of the area's origin)"),
    ("y_m", "m", "vehicle position, world y"),
    ("heading_rad", "rad", "heading, counter-clockwise from +x"),
    ("velocity_x_mps", "m s-1", "velocity over ground, world x"),
    ("velocity_y_mps", "m s-1", "velocity over ground, world y"),
    ("velocity_z_mps", "m s-1", "velocity over ground, world z (up)"),
    ("depth_m", "m", "depth below the surface"),
    ("c_left", "g m-3", "left (port) sensor reading"),
    ("c_right", "g m-3", "right (starboard) sensor reading"),
    ("detect_left", "bool", "left reading above the detection threshold"),
    ("detect_right", "bool", "right reading above the detection threshold"),
    ("behaviour", "-", "the planner behaviour chosen at the step"),
    ("sub_behaviour", "-", "its sub-behaviour (empty where none)"),
)
"""Every documented column: (name or ``prefix.``, unit, meaning). Units in CF / UDUNITS spelling."""

STEP_COLUMNS: dict[str, tuple[str, ...]] = {
    "time_s": ("time_s",),
    "position_xy": ("x_m", "y_m"),
    "heading_rad": ("heading_rad",),
    "velocity_xyz": ("velocity_x_mps", "velocity_y_mps", "velocity_z_mps"),
    "depth_m": ("depth_m",),
    "c_left": ("c_left",),
    "c_right": ("c_right",),
    "detect_left": ("detect_left",),
    "detect_right": ("detect_right",),
    "behaviour": ("behaviour",),
    "sub_behaviour": ("sub_behaviour",),
}
"""The recorder's arrays (``MissionRecorder.arrays()``) -> their step columns (one per component).
An array not named here still exports, as ``name`` (1-D) or ``name.0``, ``name.1``, ... (2-D)."""

_EXACT = {name: unit for name, unit, _ in COLUMNS if not name.endswith(".")}
_PREFIXES = tuple((name, unit) for name, unit, _ in COLUMNS if name.endswith("."))


def column_unit(name: str) -> str | None:
    """The documented unit of column ``name`` (None for a column :data:`COLUMNS` does not list)."""
    if name in _EXACT:
        return _EXACT[name]
    for prefix, unit in _PREFIXES:
        if name.startswith(prefix):
            return unit
    return None


# ------------------------------------------------------------------------------ mission rows
def _scalar(value):
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, (list, tuple, np.ndarray)):
        return json.dumps(np.asarray(value).tolist() if isinstance(value, np.ndarray) else value, default=json_default)
    return value


def flatten_row(row: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """``row`` with nested dicts flattened to dotted keys and lists as JSON strings (scalars kept)."""
    out: dict[str, Any] = {}
    for key, value in row.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            out.update(flatten_row(value, name + "."))
        else:
            out[name] = _scalar(value)
    return out


def results_table(rows: Iterable[Mapping[str, Any]]) -> tuple[list[str], list[dict[str, Any]]]:
    """(columns, flat rows): every key of every row, in the order they first appear."""
    flat = [flatten_row(r) for r in rows]
    columns: dict[str, None] = {}
    for r in flat:
        columns.update(dict.fromkeys(r))
    return list(columns), flat


def _csv_cell(value) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value) if math.isfinite(value) else ("nan" if math.isnan(value) else ("inf" if value > 0 else "-inf"))
    return str(value)


def write_results_csv(rows: Iterable[Mapping[str, Any]], path) -> Path:
    """The rows as CSV (standard library only), atomically: a header of the columns, one line per mission."""
    columns, flat = results_table(rows)
    with atomic_path(path) as tmp:
        with open(tmp, "w", newline="") as fh:
            writer = csv.writer(fh)
            writer.writerow(columns)
            for r in flat:
                writer.writerow([_csv_cell(r.get(c)) for c in columns])
    return Path(path)


def _pyarrow():
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError as exc:
        raise ImportError(f"Parquet needs pyarrow: pip install 'plumesim[data]' ({exc})") from exc
    return pa, pq


def _arrow_column(pa, name: str, values: list):
    try:
        array = pa.array(values)
    except (pa.ArrowInvalid, pa.ArrowTypeError):  # mixed types in one column (an override's values): as text
        array = pa.array([None if v is None else (v if isinstance(v, str) else json.dumps(v)) for v in values], pa.string())
    unit = column_unit(name)
    field = pa.field(name, array.type, metadata=None if unit is None else {"unit": unit})
    return field, array


def _write_parquet(pa, pq, fields, arrays, path, metadata: Mapping[str, str] | None = None) -> Path:
    table = pa.Table.from_arrays(arrays, schema=pa.schema(fields, metadata=dict(metadata or {})))
    with atomic_path(path) as tmp:
        pq.write_table(table, tmp)
    return Path(path)


def write_results_parquet(rows: Iterable[Mapping[str, Any]], path) -> Path:
    """The rows as Parquet (needs pyarrow), atomically; each field's unit in its metadata."""
    pa, pq = _pyarrow()
    columns, flat = results_table(rows)
    pairs = [_arrow_column(pa, c, [r.get(c) for r in flat]) for c in columns]
    return _write_parquet(pa, pq, [f for f, _ in pairs], [a for _, a in pairs], path)


def write_results_tables(rows: Sequence[Mapping[str, Any]], out_dir) -> list[Path]:
    """``results.csv`` in ``out_dir``, and ``results.parquet`` where pyarrow is installed (else a
    warning says it was skipped and why); returns the paths written."""
    out_dir = Path(out_dir)
    paths = [write_results_csv(rows, out_dir / "results.csv")]
    try:
        paths.append(write_results_parquet(rows, out_dir / "results.parquet"))
    except ImportError as exc:
        warnings.warn(f"results.parquet not written: {exc}; results.csv holds the same table", RuntimeWarning, stacklevel=2)
    return paths


# ------------------------------------------------------------------------------ mission logs
def mission_steps(source) -> tuple[dict[str, np.ndarray], dict[str, Any] | None]:
    """The per-step columns of a mission log and its summary: ``source`` is a ``MissionRecorder``,
    the dict of ``mission_log.load_npz`` or the path of a ``mission.npz``."""
    from plumesim.mission.log import MissionRecorder, load_npz

    if isinstance(source, MissionRecorder):
        arrays, summary = source.arrays(), source.summary()
    elif isinstance(source, Mapping):
        arrays, summary = source, source.get("summary")
    elif isinstance(source, (str, os.PathLike)):
        loaded = load_npz(source)
        arrays, summary = loaded, loaded["summary"]
    else:
        raise TypeError(f"source = {source!r}: must be a MissionRecorder, a load_npz dict or the path of a mission .npz")
    columns: dict[str, np.ndarray] = {}
    names_in_order = [n for n in STEP_COLUMNS if n in arrays] + [n for n in arrays if n not in STEP_COLUMNS]
    for name in names_in_order:
        values = arrays[name]
        if name in ("planner_log", "summary"):
            continue
        values = np.asarray(values)
        names = STEP_COLUMNS.get(name)
        if values.ndim == 1:
            columns[names[0] if names else name] = values
        elif values.ndim == 2:
            names = names or tuple(f"{name}.{i}" for i in range(values.shape[1]))
            if len(names) != values.shape[1]:
                raise ValueError(
                    f"mission array {name!r} has {values.shape[1]} columns: expected {len(names)} ({', '.join(names)})"
                )
            for i, col in enumerate(names):
                columns[col] = values[:, i]
        else:
            raise ValueError(f"mission array {name!r} has shape {values.shape}: only 1-D and 2-D arrays export")
    lengths = {len(v) for v in columns.values()}
    if len(lengths) > 1:
        raise ValueError(f"mission arrays of different lengths {sorted(lengths)}: not one row per step")
    return columns, summary


def write_mission_parquet(source, path) -> Path:
    """A mission log (see :func:`mission_steps`) as Parquet, one row per control step (needs pyarrow);
    the mission summary is the file's metadata (``b"summary"``, JSON), each field's unit its own."""
    pa, pq = _pyarrow()
    columns, summary = mission_steps(source)
    fields, arrays = [], []
    for name, values in columns.items():
        array = pa.array(values.tolist() if values.dtype.kind == "U" else values)
        unit = column_unit(name)
        fields.append(pa.field(name, array.type, metadata=None if unit is None else {"unit": unit}))
        arrays.append(array)
    meta = {} if summary is None else {"summary": json.dumps(summary, default=json_default)}
    return _write_parquet(pa, pq, fields, arrays, path, meta)
