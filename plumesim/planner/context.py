"""What the behaviours share: the planner's memory, the behaviour interface, and its result.

A behaviour is an object with ``name``, its possible ``outcomes``, ``enter(ctx, inp)`` and
``step(ctx, inp)``; both return a :class:`Result` that either carries a new guidance command
(the behaviour goes on) or names an outcome (the coordinator looks up the next behaviour in
its transition table). The memory a behaviour needs after it ends (the last cross-plume
direction, the LCDPs, the centreline estimate) lives in :class:`PlannerContext`.

Distances (D_F, D_T, D_O, the rectangle laps) are path lengths that the planner integrates
itself from the navigation positions it receives, as a vehicle would from its navigation.
"""

from __future__ import annotations

import collections
import dataclasses
import math

import numpy as np

from plumesim.geometry import wrap_angle
from plumesim.gnc.guidance import GuidanceCommand, LineCommand
from plumesim.planner.types import PlannerInput, PlannerLog

__all__ = ["Result", "STAY", "Behaviour", "PlannerContext", "toward", "opposite", "cross_side"]


@dataclasses.dataclass(frozen=True)
class Result:
    """A behaviour's answer for one cycle: an ``outcome`` ends it; a ``command`` replaces the current one."""

    outcome: str | None = None
    reason: str = ""
    command: GuidanceCommand | None = None


STAY = Result()


class Behaviour:
    """Base class: a named behaviour with a fixed set of outcomes."""

    name: str = ""
    outcomes: tuple[str, ...] = ()

    def enter(self, ctx: "PlannerContext", inp: PlannerInput) -> Result:
        raise NotImplementedError

    def step(self, ctx: "PlannerContext", inp: PlannerInput) -> Result:
        raise NotImplementedError


def toward(reference_rad: float, side: str, angle_rad: float) -> float:
    """World heading ``angle_rad`` off ``reference_rad`` toward the vehicle's ``side`` ('right' = starboard).

    This is the one place where the paper's NED-style offsets become z-up headings: to the
    right (a positive paper offset) is clockwise, ``reference - angle``.
    """
    if side == "right":
        return wrap_angle(reference_rad - abs(angle_rad))
    if side == "left":
        return wrap_angle(reference_rad + abs(angle_rad))
    raise ValueError(f"side = {side!r}: must be 'right' or 'left'")


def opposite(side: str) -> str:
    """The other cross-plume direction."""
    return {"right": "left", "left": "right"}[side]


def cross_side(heading_rad: float, reference_rad: float) -> str:
    """Which way a heading crosses a reference direction: 'right' (to starboard of it) or 'left'."""
    return "right" if math.sin(heading_rad - reference_rad) < 0.0 else "left"


class PlannerContext:
    """The planner's memory during one mission."""

    def __init__(
        self,
        *,
        speed_mps: float,
        depth_m: float,
        log: PlannerLog,
        replan_threshold_rad: float = math.inf,
        track_memory_s: float = 0.0,
        reference_window_s: float = 0.0,
    ):
        self.speed_mps = speed_mps
        self.depth_m = depth_m
        self.log = log
        self.replan_threshold_rad = replan_threshold_rad
        """How far the reference may drift before a line built on it is re-issued (inf: never)."""

        self.time_s = 0.0
        self.position_xy = (0.0, 0.0)
        self.heading_rad = 0.0
        self.odometer_m = 0.0
        self._last_xy: tuple[float, float] | None = None
        self.last_detection_xy: tuple[float, float] | None = None
        self.detections: list[tuple[float, float]] = []
        """Every detection point of the mission, in order (dual_robust's source estimate reads them)."""
        self._odometer_at_detection: float | None = None
        self.track_memory_s = float(track_memory_s)
        """How long the sensors' track is kept (s); 0: not kept (only dual_robust's verification reads it)."""
        self._track: collections.deque[tuple[float, float, float, bool, float]] = collections.deque()
        """(time, x, y, detected, reading) at the nose every cycle of the last ``track_memory_s``
        (reading: the higher of the two sensors' readings, g/m^3)."""
        self.reference_window_s = float(reference_window_s)
        """How long after the first detection the reference reading is gathered (s); 0: not gathered."""
        self.first_detection_s: float | None = None
        self.reference_samples: list[tuple[float, float, float]] = []
        """(x, y, reading) at the nose of every positive reading of the first ``reference_window_s`` after
        the first detection: the far plume's level, which dual_robust's rule 7 compares a candidate's with
        (:meth:`reference_reading`)."""

        self.flow_dir_rad = 0.0
        """f_dir: the (assumed or measured) direction the plume develops along, for Find-Plume."""
        self.reference_dir_rad: float | None = None
        """The direction Track-In, Track-Out and Reacquire work from: CL_dir, or the measured up-flow."""
        self.prior_reference_dir_rad: float | None = None
        """The CL_dir known before the mission (PlannerConfig.initial_cl_dir_deg), kept when the plume is forgotten."""
        self.cross_to: str | None = None
        """The cross-plume direction of the last Track-In or Track-Out: 'right' or 'left'."""
        self.sub_behaviour: str | None = None

        self.find_mode: str = "up"
        self.find_sign: int = 1
        self.find_heading_rad: float | None = None
        """The Find-Plume leg direction at the moment of detection (the mapping continues it)."""

        self.find_toward_xy: tuple[float, float] | None = None
        """Where the next Find-Plume leg should head first (dual_robust's re-mapping); None: sign(eta)."""
        self.find_y_window: tuple[float, float] | None = None
        """The y interval within which Find-Plume's legs reverse until the next detection (re-mapping); None: the area."""
        self.centreline_xy: tuple[float, float] | None = None
        """A point of the latest centreline fit (the fitted points' centroid); None before a fit."""

        self.lt_points: list[tuple[float, float]] = []
        self.lcdps: list[tuple[float, float]] = []
        self.lcdp_s: list[tuple[float, float]] = []
        self.source_estimate_xy: tuple[float, float] | None = None
        self.candidate: dict | None = None
        """dual_robust: the source candidate being verified (estimate_xy, radius_m, points_xy, span_m)."""

    def world(self, xy) -> tuple[float, float]:
        """A plume-frame point in the world, for the words of a decision (its log's frame)."""
        frame = self.log.frame
        return (float(xy[0]), float(xy[1])) if frame is None else frame.to_world(xy)

    # --- navigation bookkeeping --------------------------------------------------------
    def observe(self, inp: PlannerInput) -> None:
        """Take in one cycle's observation: time, pose, the path length, the last detection."""
        self.time_s = inp.time_s
        self.position_xy = inp.position_xy
        self.heading_rad = inp.heading_rad
        if self._last_xy is not None:
            self.odometer_m += math.hypot(inp.position_xy[0] - self._last_xy[0], inp.position_xy[1] - self._last_xy[1])
        self._last_xy = inp.position_xy
        reading = max(inp.c_left, inp.c_right)
        if self.track_memory_s > 0.0:
            nose = inp.nose_xy
            self._track.append((inp.time_s, nose[0], nose[1], bool(inp.detected), reading))
            while self._track[0][0] < inp.time_s - self.track_memory_s:
                self._track.popleft()
        if inp.detected and self.first_detection_s is None:
            self.first_detection_s = inp.time_s
        if (
            self.first_detection_s is not None
            and inp.time_s <= self.first_detection_s + self.reference_window_s
            and reading > 0.0
        ):
            nose = inp.nose_xy
            self.reference_samples.append((nose[0], nose[1], reading))
        if inp.detected:
            # Section III.B: the detected location is where the detecting sensor was (the nose).
            self.last_detection_xy = inp.detection_xy
            self.detections.append(inp.detection_xy)
            self._odometer_at_detection = self.odometer_m

    def recent_track(self, memory_s: float | None = None) -> tuple[np.ndarray, np.ndarray]:
        """The sensors' midpoints of the last ``memory_s`` seconds (default and at most
        ``track_memory_s``; n x 2) and whether each cycle detected."""
        rows = self._recent_rows(memory_s)
        return rows[:, 1:3], rows[:, 3] > 0.5

    def recent_readings(self, memory_s: float | None = None) -> tuple[np.ndarray, np.ndarray]:
        """The nose positions of the last ``memory_s`` seconds (as :meth:`recent_track`) and the
        higher of the two readings at each (g/m^3)."""
        rows = self._recent_rows(memory_s)
        return rows[:, 1:3], rows[:, 4]

    def _recent_rows(self, memory_s: float | None) -> np.ndarray:
        rows = np.array(self._track, dtype=float).reshape(-1, 5)
        if memory_s is not None:
            rows = rows[rows[:, 0] >= self.time_s - memory_s]
        return rows

    def reference_reading(self, down_flow_of_x: float = -math.inf) -> float:
        """The highest reading of the reference window (g/m^3) among those taken at plume-frame x of at least
        ``down_flow_of_x`` (down the flow of a point there); 0 when there are none."""
        return max((r for x, _, r in self.reference_samples if x >= down_flow_of_x), default=0.0)

    @property
    def distance_since_detection_m(self) -> float:
        """Path length since the most recent detection by either sensor (inf before any)."""
        if self._odometer_at_detection is None:
            return math.inf
        return self.odometer_m - self._odometer_at_detection

    def mark(self) -> float:
        """The odometer now; ``travelled_since(mark)`` measures from here."""
        return self.odometer_m

    def travelled_since(self, mark: float) -> float:
        return self.odometer_m - mark

    # --- commands ----------------------------------------------------------------------
    def line(self, direction_rad: float) -> LineCommand:
        """A line from the vehicle's position in ``direction_rad`` at the mission speed and depth."""
        return LineCommand(start_xy=self.position_xy, direction_rad=direction_rad, speed_mps=self.speed_mps, depth_m=self.depth_m)

    def line_after_turn(self, direction_rad: float) -> LineCommand:
        """A line in ``direction_rad`` from where the vehicle will be once it has turned onto it (``start_xy=None``)."""
        return LineCommand(start_xy=None, direction_rad=direction_rad, speed_mps=self.speed_mps, depth_m=self.depth_m)

    def drifted(self, basis_rad: float | None, now_rad: float | None) -> bool:
        """Whether a reference has moved more than the replanning threshold since a command used it."""
        if basis_rad is None or now_rad is None or math.isinf(self.replan_threshold_rad):
            return False
        return abs(wrap_angle(now_rad - basis_rad)) > self.replan_threshold_rad

    # --- events ------------------------------------------------------------------------
    def forget_plume(self, reason: str) -> None:
        """Section III.D: after N_R rectangles without detection "the plume shape and location has
        changed dramatically": drop CL_dir (back to the prior, if any), L_T and the LCDP-S, so that
        the next detection maps the plume anew. The LCDPs stay in the log (they are history, and
        the dual strategy's rules read only the LCDP-S and the most recent LCDP)."""
        self.reference_dir_rad = self.prior_reference_dir_rad
        self.centreline_xy = None
        self.lt_points = []
        self.lcdp_s = []
        self.cross_to = None
        self.log.forget(self.time_s, self.position_xy, reason)

    def save_lcdp(self) -> tuple[float, float]:
        """Section III.B: the most recent detected location becomes an LCDP."""
        if self.last_detection_xy is None:
            raise RuntimeError("save_lcdp: no detection yet")
        self.lcdps.append(self.last_detection_xy)
        self.log.lcdp(self.time_s, self.last_detection_xy)
        return self.last_detection_xy
