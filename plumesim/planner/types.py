"""What goes into a planner, what comes out, and the structured log of what it decided.

A planner sees only what a real vehicle has: time, its navigation position and
heading, the two chemical readings with their detection flags, and, for the flow-sensor
baseline only, a measured current. It never reads the plume, the flow field or the source.
"""

from __future__ import annotations

import copy
import dataclasses
import math
from typing import Any

from plumesim.gnc.guidance import GuidanceCommand, LineCommand, PolygonCommand

__all__ = [
    "FIND_PLUME",
    "TRACK_IN",
    "TRACK_OUT",
    "REACQUIRE",
    "DECLARE_SOURCE",
    "VERIFY",
    "RETURN",
    "INFOTAXIS",
    "BEHAVIOURS",
    "PlannerInput",
    "PlannerOutput",
    "PlannerLog",
    "command_to_dict",
]

# Behaviour names (also the keys of a mission summary's time_in_behaviour_s).
FIND_PLUME = "find_plume"
TRACK_IN = "track_in"
TRACK_OUT = "track_out"
REACQUIRE = "reacquire"
DECLARE_SOURCE = "declare_source"
VERIFY = "verify"
"""dual_robust only: the verification leg across the plume up-flow of a candidate source."""
RETURN = "return"
INFOTAXIS = "infotaxis"
"""infotaxis only: the legs chosen on the belief over the source (plumesim.planner.infotaxis)."""
BEHAVIOURS = (FIND_PLUME, TRACK_IN, TRACK_OUT, REACQUIRE, DECLARE_SOURCE, VERIFY, RETURN, INFOTAXIS)


_FLOAT_TYPE = {float}


def _finite(name: str, value: float) -> float:
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"PlannerInput.{name} = {value!r}: must be finite")
    return value


def _xy(name: str, value) -> tuple[float, float]:
    try:
        x, y = value
    except (TypeError, ValueError):
        raise ValueError(f"PlannerInput.{name} = {value!r}: must be two finite numbers (x, y)") from None
    return (_finite(f"{name}[0]", x), _finite(f"{name}[1]", y))


@dataclasses.dataclass(frozen=True)
class PlannerInput:
    """One planning cycle's observation (every 0.1 s, one per chemical sample).

    ``position_xy`` is the navigation position (world m, the vehicle's reference point), from
    which the planner integrates the distances it flies (D_F, D_T, D_O, the rectangle laps);
    ``left_xy`` / ``right_xy`` are where the two sensors are (world m), computed by the host from
    the navigation pose and the sensors' known mounting (``plumesim.vehicle.sensors.sensor_points``):
    detections, LCDPs, boundary points and L_T points are recorded there, at the nose
    (``detection_xy``, ``nose_xy``); without them the navigation position stands in.
    ``c_left`` is the PORT sensor S_L, ``c_right`` the starboard sensor S_R; ``flow_xy`` is the
    measured current (m/s, world), read only by the baseline.
    """

    time_s: float
    position_xy: tuple[float, float]
    heading_rad: float
    c_left: float
    c_right: float
    detect_left: bool
    detect_right: bool
    flow_xy: tuple[float, float] | None = None
    left_xy: tuple[float, float] | None = None
    right_xy: tuple[float, float] | None = None

    def __post_init__(self):
        if self._is_plain():
            return  # the checks below would pass it and their conversions leave it as it is
        object.__setattr__(self, "time_s", _finite("time_s", self.time_s))
        object.__setattr__(self, "position_xy", _xy("position_xy", self.position_xy))
        object.__setattr__(self, "heading_rad", _finite("heading_rad", self.heading_rad))
        object.__setattr__(self, "c_left", _finite("c_left", self.c_left))
        object.__setattr__(self, "c_right", _finite("c_right", self.c_right))
        object.__setattr__(self, "detect_left", bool(self.detect_left))
        object.__setattr__(self, "detect_right", bool(self.detect_right))
        for name in ("flow_xy", "left_xy", "right_xy"):
            if getattr(self, name) is not None:
                object.__setattr__(self, name, _xy(name, getattr(self, name)))
        if (self.left_xy is None) != (self.right_xy is None):
            raise ValueError("PlannerInput.left_xy / right_xy: give both sensor positions or neither")

    def _is_plain(self) -> bool:
        """Whether every field already has the type ``__post_init__`` makes of it (float, bool, a tuple of two
        floats or None), the numbers are finite and the sensor positions are both given or neither:
        a host's input (``PlannerPolicy.planner_input``), tested in a few operations. The numbers'
        sum is finite only if each is (a sum that overflows merely sends them to the full checks)."""
        values = [self.time_s, self.heading_rad, self.c_left, self.c_right]
        for xy in (self.position_xy, self.flow_xy, self.left_xy, self.right_xy):
            if xy is not None:
                if type(xy) is not tuple or len(xy) != 2:
                    return False
                values += xy
        return (
            type(self.detect_left) is bool
            and type(self.detect_right) is bool
            and (self.left_xy is None) == (self.right_xy is None)
            and {*map(type, values)} == _FLOAT_TYPE
            and math.isfinite(sum(values))
        )

    @property
    def detected(self) -> bool:
        """Either sensor detects (section III.A: 'either one or both')."""
        return self.detect_left or self.detect_right

    @property
    def nose_xy(self) -> tuple[float, float]:
        """Midway between the two sensors (the navigation position when they are not given)."""
        if self.left_xy is None:
            return self.position_xy
        return (0.5 * (self.left_xy[0] + self.right_xy[0]), 0.5 * (self.left_xy[1] + self.right_xy[1]))

    @property
    def detection_xy(self) -> tuple[float, float]:
        """Where this cycle's detection was made: at the detecting sensor, midway when both detect."""
        if self.left_xy is None or self.detect_left == self.detect_right:
            return self.nose_xy
        return self.left_xy if self.detect_left else self.right_xy


@dataclasses.dataclass(frozen=True)
class PlannerOutput:
    """The guidance command to follow, and the declaration when there is one."""

    command: GuidanceCommand
    """The guidance command to follow (in the world frame)."""
    new_command: bool
    """True on the cycles where ``command`` changed: the host calls ``guidance.set_command``."""
    behaviour: str
    """The active behaviour, one of BEHAVIOURS."""
    declared: bool
    """True once the planner has declared the source."""
    source_estimate_xy: tuple[float, float] | None
    """The declared source (m, world frame); None before a declaration."""
    sub_behaviour: str | None = None
    """Within Track-In: 'mapping', 'right' (Track-In-to-Right) or 'left' (Track-In-to-Left)."""


def command_to_dict(command: GuidanceCommand) -> dict[str, Any]:
    """A JSON-ready description of a guidance command."""
    if isinstance(command, LineCommand):
        return {
            "kind": "line",
            "start_xy": None if command.start_xy is None else list(command.start_xy),
            "direction_deg": math.degrees(command.direction_rad),
            "speed_mps": command.speed_mps,
            "depth_m": command.depth_m,
        }
    if isinstance(command, PolygonCommand):
        return {
            "kind": "polygon",
            "vertices_xy": [list(v) for v in command.vertices_xy],
            "closed": command.closed,
            "speed_mps": command.speed_mps,
            "depth_m": command.depth_m,
        }
    raise TypeError(f"command = {command!r}: must be a LineCommand or a PolygonCommand")


def _point(xy) -> list[float]:
    return [float(xy[0]), float(xy[1])]


class PlannerLog:
    """Everything a planner decides, in order, as plain JSON-ready records, in the world frame.

    The behaviours record in the plume frame; ``frame`` (a :class:`plumesim.planner.frame.PlumeFrame`,
    None for the world itself) turns every point and direction back into the world as it is recorded.

    - ``transitions``: behaviour changes ``{time_s, position_xy, source, target, outcome, reason}``;
    - ``sub_transitions``: Track-In sub-behaviour changes (mapping -> right/left, right <-> left);
    - ``commands``: every new guidance command ``{time_s, behaviour, sub_behaviour, command}``;
    - ``lt_points``: the list L_T ``{time_s, position_xy, kind}``, kind 'boundary' (mapping) or 'switch';
    - ``cl_estimates``: ``{time_s, cl_dir_deg, cl_angle_deg, slope, n_points, status, source}`` (eq. 3-4);
      ``cl_angle_deg = degrees(atan2(k, 1))`` is the small angle the paper's figures report;
    - ``lcdps``, ``lcdp_s``: ``{time_s, position_xy}``;
    - ``declaration``: ``{time_s, estimate_xy, points_xy, span_m, rule, ...}`` or None;
    - ``forgets``: ``{time_s, position_xy, reason}`` each time the plume was forgotten (III.D);
    - ``mappings``: ``{time_s, position_xy}`` each time the plume mapping started (III.B).
    """

    def __init__(self, frame=None):
        self.frame = frame
        self.clear()

    def _pt(self, xy) -> list[float]:
        return _point(xy if self.frame is None else self.frame.to_world(xy))

    def _dir_deg(self, direction_rad: float) -> float:
        return math.degrees(direction_rad if self.frame is None else self.frame.heading_to_world(direction_rad))

    def clear(self) -> None:
        self.transitions: list[dict] = []
        self.sub_transitions: list[dict] = []
        self.commands: list[dict] = []
        self.lt_points: list[dict] = []
        self.cl_estimates: list[dict] = []
        self.lcdps: list[dict] = []
        self.lcdp_s: list[dict] = []
        self.declaration: dict | None = None
        self.forgets: list[dict] = []
        self.mappings: list[dict] = []

    def transition(self, time_s, position_xy, source, target, outcome, reason) -> None:
        self.transitions.append(
            {
                "time_s": float(time_s),
                "position_xy": self._pt(position_xy),
                "source": source,
                "target": target,
                "outcome": outcome,
                "reason": reason,
            }
        )

    def sub_transition(self, time_s, position_xy, source, target, reason) -> None:
        self.sub_transitions.append(
            {"time_s": float(time_s), "position_xy": self._pt(position_xy), "source": source, "target": target, "reason": reason}
        )

    def command(self, time_s, behaviour, sub_behaviour, command: GuidanceCommand) -> None:
        """Record a new guidance command, given in the world frame (as the planner hands it to the guidance)."""
        self.commands.append(
            {"time_s": float(time_s), "behaviour": behaviour, "sub_behaviour": sub_behaviour, "command": command_to_dict(command)}
        )

    def lt_point(self, time_s, position_xy, kind: str) -> None:
        self.lt_points.append({"time_s": float(time_s), "position_xy": self._pt(position_xy), "kind": kind})

    def cl_estimate(self, time_s, cl_dir_rad, slope, n_points, status, source) -> None:
        cl_angle = math.degrees(math.atan(slope)) if slope is not None else None
        self.cl_estimates.append(
            {
                "time_s": float(time_s),
                "cl_dir_deg": self._dir_deg(cl_dir_rad),
                "cl_angle_deg": cl_angle,
                "slope": None if slope is None else float(slope),
                "n_points": int(n_points),
                "status": status,
                "source": source,
            }
        )

    def forget(self, time_s, position_xy, reason: str) -> None:
        self.forgets.append({"time_s": float(time_s), "position_xy": self._pt(position_xy), "reason": reason})

    def mapping(self, time_s, position_xy) -> None:
        self.mappings.append({"time_s": float(time_s), "position_xy": self._pt(position_xy)})

    def lcdp(self, time_s, position_xy) -> None:
        self.lcdps.append({"time_s": float(time_s), "position_xy": self._pt(position_xy)})

    def add_lcdp_s(self, time_s, position_xy) -> None:
        self.lcdp_s.append({"time_s": float(time_s), "position_xy": self._pt(position_xy)})

    def declare(
        self,
        time_s,
        estimate_xy,
        points_xy,
        span_m,
        rule,
        *,
        estimator: str,
        cl_dir_rad: float,
        radius_m: float | None = None,
        lcdp_s_all=(),
        peak_gain: float | None = None,
    ) -> None:
        self.declaration = {
            "time_s": float(time_s),
            "estimate_xy": self._pt(estimate_xy),
            "points_xy": [self._pt(p) for p in points_xy],
            "span_m": float(span_m),
            "rule": rule,
            "estimator": estimator,
            "cl_dir_deg": self._dir_deg(cl_dir_rad),
            "radius_m": None if radius_m is None else float(radius_m),
            "lcdp_s_all": [self._pt(p) for p in lcdp_s_all],
            "peak_gain": None if peak_gain is None else float(peak_gain),
        }

    def behaviours_used(self) -> list[str]:
        """Every behaviour that was entered, in order of first use."""
        seen: list[str] = []
        for t in self.transitions:
            for name in (t["source"], t["target"]):
                if name is not None and name not in seen:
                    seen.append(name)
        return seen

    def to_dict(self) -> dict[str, Any]:
        """The whole log as JSON-serialisable lists and dicts (a deep copy)."""
        return copy.deepcopy(
            {
                "transitions": self.transitions,
                "sub_transitions": self.sub_transitions,
                "commands": self.commands,
                "lt_points": self.lt_points,
                "cl_estimates": self.cl_estimates,
                "lcdps": self.lcdps,
                "lcdp_s": self.lcdp_s,
                "declaration": self.declaration,
                "forgets": self.forgets,
                "mappings": self.mappings,
            }
        )
