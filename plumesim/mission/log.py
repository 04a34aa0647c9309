"""The mission recorder: one row per control step, the planner's log, and the mission summary.

Both hosts, the kinematic harness (``plumesim.mission.kinematic``) and the MuJoCo missions of the
dm_control tasks, record through :class:`MissionRecorder`, so that Monte Carlo batches
compare like with like. ``summary()`` is the mission summary (its keys: :meth:`MissionRecorder.summary`);
``save_npz(path)`` writes the arrays, the planner log and the summary to one ``.npz``
(through a temporary file and a rename, so a reader never sees half a file).
"""

from __future__ import annotations

import json
import math
import os
import time
from typing import Any

import numpy as np

from plumesim.atomic import atomic_path
from plumesim.planner.types import BEHAVIOURS, PlannerLog

__all__ = ["BEHAVIOUR_COLOURS", "MissionRecorder", "SUMMARY_KEYS", "load_npz"]

SUMMARY_KEYS = (
    "task",
    "strategy",
    "seed",
    "declared",
    "success",
    "source_true",
    "source_estimate",
    "error_m",
    "t_first_detection_s",
    "first_detection_xy",
    "t_declared_s",
    "sim_time_s",
    "wall_time_s",
    "distance_m",
    "time_in_behaviour_s",
    "end_reason",
    "evidence",
)
"""The keys of a mission summary (:meth:`MissionRecorder.summary`), in order."""

_FLOAT_COLUMNS = ("time_s", "heading_rad", "depth_m", "c_left", "c_right")
_BOOL_COLUMNS = ("detect_left", "detect_right")


BEHAVIOUR_COLOURS = {
    "find_plume": "tab:gray",
    "track_in": "tab:green",
    "track_out": "tab:orange",
    "reacquire": "tab:purple",
    "declare_source": "tab:red",
    "verify": "gold",
    "return": "tab:blue",
    "infotaxis": "tab:cyan",
}
"""One colour per planner behaviour, shared by the figures and the videos."""


class MissionRecorder:
    """Collects each control step of one mission and summarises it.

    Args:
        task: the task's name, recorded in the summary.
        strategy: the strategy's name, recorded in the summary.
        seed: the mission's seed, recorded in the summary.
        source_true_xy: the true source (m), for the error only; the planner never sees it.
        success_radius_m: a declaration within this distance of the source is a success (m).
        planner_log: the planner's log (``planner.log``), which holds its decisions and the
            declaration; None for an empty one.

    Raises:
        ValueError: ``success_radius_m`` is not positive.
    """

    def __init__(
        self,
        *,
        task: str,
        strategy: str,
        seed: int | None,
        source_true_xy,
        success_radius_m: float = 5.0,
        planner_log: PlannerLog | None = None,
    ):
        if not success_radius_m > 0:
            raise ValueError(f"success_radius_m = {success_radius_m!r}: must be > 0")
        self.task = task
        self.strategy = strategy
        self.seed = seed
        self.source_true_xy = (float(source_true_xy[0]), float(source_true_xy[1]))
        self.success_radius_m = float(success_radius_m)
        self.planner_log = planner_log if planner_log is not None else PlannerLog()
        self._rows: dict[str, list] = {
            name: [] for name in (*_FLOAT_COLUMNS, *_BOOL_COLUMNS, "position_xy", "velocity_xyz", "behaviour", "sub_behaviour")
        }
        self._wall_start = time.perf_counter()
        self._wall_time_s: float | None = None
        self._sim_time_s: float | None = None
        self._end_reason: str | None = None

    def __len__(self) -> int:
        return len(self._rows["time_s"])

    def record(
        self,
        *,
        time_s: float,
        position_xy,
        heading_rad: float,
        velocity_xyz,
        depth_m: float,
        c_left: float,
        c_right: float,
        detect_left: bool,
        detect_right: bool,
        behaviour: str,
        sub_behaviour: str | None = None,
    ) -> None:
        """Record one control step: the state the planner saw and the behaviour it chose.

        Args:
            time_s: the mission time (s).
            position_xy: the vehicle's position (m).
            heading_rad: its heading (rad, counter-clockwise from +x).
            velocity_xyz: its velocity over ground (m/s).
            depth_m: its depth (m).
            c_left: the port sensor's reading (g/m^3).
            c_right: the starboard sensor's reading (g/m^3).
            detect_left: whether the port sensor detects.
            detect_right: whether the starboard sensor detects.
            behaviour: the planner's behaviour.
            sub_behaviour: its sub-behaviour, if any.

        Raises:
            ValueError: ``velocity_xyz`` is not 3 numbers.
        """
        rows = self._rows
        rows["time_s"].append(float(time_s))
        rows["position_xy"].append((float(position_xy[0]), float(position_xy[1])))
        rows["heading_rad"].append(float(heading_rad))
        velocity = tuple(map(float, velocity_xyz))
        if len(velocity) != 3:
            raise ValueError(f"velocity_xyz = {velocity_xyz!r}: must be 3 numbers")
        rows["velocity_xyz"].append(velocity)
        rows["depth_m"].append(float(depth_m))
        rows["c_left"].append(float(c_left))
        rows["c_right"].append(float(c_right))
        rows["detect_left"].append(bool(detect_left))
        rows["detect_right"].append(bool(detect_right))
        rows["behaviour"].append(str(behaviour))
        rows["sub_behaviour"].append("" if sub_behaviour is None else str(sub_behaviour))

    def finish(self, *, sim_time_s: float | None = None, wall_time_s: float | None = None, end_reason: str | None = None) -> None:
        """Freeze the mission's simulated and wall times and why it ended.

        Args:
            sim_time_s: the simulated time (s); None: the last record's, plus one step.
            wall_time_s: the wall time (s); None: since the recorder was made.
            end_reason: 'declared', 'time_limit', or the host's own reason ('left_area', with the
                task's detail after a colon); None means unknown.
        """
        self._end_reason = end_reason
        self._sim_time_s = self._default_sim_time() if sim_time_s is None else float(sim_time_s)
        self._wall_time_s = (time.perf_counter() - self._wall_start) if wall_time_s is None else float(wall_time_s)

    def _default_sim_time(self) -> float:
        times = self._rows["time_s"]
        if not times:
            return 0.0
        step = times[-1] - times[-2] if len(times) > 1 else 0.0
        return times[-1] + step

    def arrays(self) -> dict[str, np.ndarray]:
        """The records as arrays.

        Returns:
            One array per column: ``position_xy`` (n, 2), ``velocity_xyz`` (n, 3), the rest (n,).
        """
        rows = self._rows
        out = {name: np.asarray(rows[name], dtype=float) for name in _FLOAT_COLUMNS}
        out.update({name: np.asarray(rows[name], dtype=bool) for name in _BOOL_COLUMNS})
        out["position_xy"] = np.asarray(rows["position_xy"], dtype=float).reshape(-1, 2)
        out["velocity_xyz"] = np.asarray(rows["velocity_xyz"], dtype=float).reshape(-1, 3)
        out["behaviour"] = np.asarray(rows["behaviour"], dtype=str)
        out["sub_behaviour"] = np.asarray(rows["sub_behaviour"], dtype=str)
        return out

    def time_in_behaviour(self) -> dict[str, float]:
        """The time spent in each behaviour; each step's interval goes to the behaviour chosen at its start.

        Returns:
            Seconds by behaviour, every behaviour of plumesim.planner.BEHAVIOURS included.
        """
        totals = {name: 0.0 for name in BEHAVIOURS}
        times = self._rows["time_s"]
        behaviours = self._rows["behaviour"]
        end = self._sim_time_s if self._sim_time_s is not None else self._default_sim_time()
        for i, name in enumerate(behaviours):
            t_next = times[i + 1] if i + 1 < len(times) else end
            totals[name] = totals.get(name, 0.0) + max(t_next - times[i], 0.0)
        return totals

    def summary(self) -> dict[str, Any]:
        """The mission summary: one JSON-ready dict with exactly :data:`SUMMARY_KEYS`.

        Returns:
            ``task``, ``strategy``, ``seed``; ``declared`` and ``success`` (within
            ``success_radius_m``); ``source_true``, ``source_estimate`` (None if not declared) and
            ``error_m``; ``t_first_detection_s`` and ``first_detection_xy``; ``t_declared_s``;
            ``sim_time_s`` and ``wall_time_s``; ``distance_m`` (the path length);
            ``time_in_behaviour_s``; ``end_reason``; and ``evidence`` (:meth:`evidence`).
        """
        rows = self._rows
        detected = [l or r for l, r in zip(rows["detect_left"], rows["detect_right"])]
        first = detected.index(True) if True in detected else None
        declaration = self.planner_log.declaration
        estimate = None if declaration is None else [float(v) for v in declaration["estimate_xy"]]
        error = None if estimate is None else math.dist(estimate, self.source_true_xy)
        positions = np.asarray(rows["position_xy"], dtype=float).reshape(-1, 2)
        distance = float(np.sum(np.hypot(*np.diff(positions, axis=0).T))) if len(positions) > 1 else 0.0
        wall = self._wall_time_s if self._wall_time_s is not None else time.perf_counter() - self._wall_start
        sim = self._sim_time_s if self._sim_time_s is not None else self._default_sim_time()
        summary = {
            "task": self.task,
            "strategy": self.strategy,
            "seed": self.seed,
            "declared": declaration is not None,
            "success": error is not None and error <= self.success_radius_m,
            "source_true": list(self.source_true_xy),
            "source_estimate": estimate,
            "error_m": error,
            "t_first_detection_s": None if first is None else rows["time_s"][first],
            "first_detection_xy": None if first is None else list(rows["position_xy"][first]),
            "t_declared_s": None if declaration is None else declaration["time_s"],
            "sim_time_s": sim,
            "wall_time_s": wall,
            "distance_m": distance,
            "time_in_behaviour_s": self.time_in_behaviour(),
            "end_reason": self._end_reason,
            "evidence": self.evidence(),
        }
        assert tuple(summary) == SUMMARY_KEYS
        return summary

    def evidence(self) -> dict[str, Any]:
        """What the declaration rested on, so that estimators can be compared without flying again.

        Returns:
            ``lcdp_s_used`` (the declaring cluster), ``lcdp_s_all`` (every LCDP-S held at the
            declaration), ``cl_dir_deg`` at the declaration, the ``estimate``, its stated
            ``radius_m`` (None where the strategy states none), the ``estimator``; the counts of
            plume mappings after the first (``n_remaps``), of forgettings (``n_forgets``), of
            side-test switches (``n_switches``) and of LCDP-S found in the mission (``n_lcdp_s``);
            the ratio of the highest reading near the declaring cluster to the far plume's
            (``peak_gain``, dual_robust's rule 7; None where the strategy has none).
        """
        log = self.planner_log
        declaration = log.declaration or {}
        return {
            "lcdp_s_used": declaration.get("points_xy"),
            "lcdp_s_all": declaration.get("lcdp_s_all"),
            "cl_dir_deg": declaration.get("cl_dir_deg"),
            "estimate": declaration.get("estimate_xy"),
            "radius_m": declaration.get("radius_m"),
            "estimator": declaration.get("estimator"),
            "n_remaps": max(len(log.mappings) - 1, 0),
            "n_forgets": len(log.forgets),
            "n_switches": sum(1 for t in log.sub_transitions if t["source"] in ("left", "right")),
            "n_lcdp_s": len(log.lcdp_s),
            "peak_gain": declaration.get("peak_gain"),
        }

    def save_npz(self, path) -> str:
        """Write the arrays, the planner log and the summary to one ``.npz``, through a temporary file.

        Args:
            path: the file to write.

        Returns:
            The path written.
        """
        path = os.fspath(path)
        payload = self.arrays()
        payload["planner_log_json"] = np.asarray(json.dumps(self.planner_log.to_dict()))
        payload["summary_json"] = np.asarray(json.dumps(self.summary()))
        with atomic_path(path) as tmp:
            with open(tmp, "wb") as handle:
                np.savez_compressed(handle, **payload)
        return path


def load_npz(path) -> dict[str, Any]:
    """Read a mission file written by :meth:`MissionRecorder.save_npz`.

    Args:
        path: the ``.npz`` file.

    Returns:
        Its arrays by name, with the ``planner_log`` and the ``summary`` as dicts.
    """
    with np.load(os.fspath(path), allow_pickle=False) as data:
        out: dict[str, Any] = {name: data[name] for name in data.files if not name.endswith("_json")}
        out["planner_log"] = json.loads(str(data["planner_log_json"]))
        out["summary"] = json.loads(str(data["summary_json"]))
    return out
