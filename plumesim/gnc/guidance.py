"""Path following: the guidance commands the planners issue, and line-of-sight guidance.

The seed paper drives the vehicle through "a path-following guidance algorithm" that
controls the direction of *movement* (course over ground), not only the heading, because
a current pushes an underactuated vehicle sideways (section III.A, its ref. [8]). Here that
is integral line-of-sight (ILOS) guidance along straight lines and closed polygons; the
integral term builds the crab angle that a steady cross current needs.

A planner says what path to follow with a :class:`LineCommand` or a :class:`PolygonCommand`;
:class:`LineOfSightGuidance` turns the vehicle's navigation position and heading into heading,
speed and depth references for the autopilots, and reports the distance travelled on the command.

A line may be given without a start (``LineCommand(start_xy=None, ...)``): "follow this
direction from where the vehicle is once it has turned onto it". The guidance then holds the
course (the direction less the crab angle it has learnt) until the heading is within
``GuidanceConfig.anchor_heading_tolerance_deg`` of it, and anchors the line at the vehicle's
position at that moment. A line anchored where the command was issued would instead pull a
vehicle that needs a U-turn back across the ground it turned over (a 14.7 m turning circle
carries a REMUS 100 about that far sideways), so the track it makes over ground would not
have the commanded direction.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Union

import numpy as np

from plumesim.geometry import along_offset, signed_offset, wrap_angle
from plumesim.gnc.config import GuidanceConfig

__all__ = [
    "LineCommand",
    "PolygonCommand",
    "GuidanceCommand",
    "GuidanceOutput",
    "LineOfSightGuidance",
]


@dataclasses.dataclass(frozen=True, kw_only=True)
class LineCommand:
    """Follow the straight line from ``start_xy`` in world direction ``direction_rad`` (CCW from +x).

    ``start_xy=None``: the line starts where the vehicle is once it has turned onto the
    direction (see the module docstring).
    """

    start_xy: tuple[float, float] | None
    direction_rad: float
    speed_mps: float = 2.0
    depth_m: float = 10.0

    def __post_init__(self):
        if self.start_xy is not None:
            object.__setattr__(self, "start_xy", (float(self.start_xy[0]), float(self.start_xy[1])))
        object.__setattr__(self, "direction_rad", float(wrap_angle(self.direction_rad)))
        start_ok = self.start_xy is None or all(map(math.isfinite, self.start_xy))
        if not (math.isfinite(self.direction_rad) and start_ok):
            raise ValueError(f"LineCommand start_xy = {self.start_xy}, direction_rad = {self.direction_rad}: must be finite")


@dataclasses.dataclass(frozen=True, kw_only=True)
class PolygonCommand:
    """Follow the legs between ``vertices_xy`` in order; a closed polygon repeats its laps."""

    vertices_xy: tuple[tuple[float, float], ...]
    closed: bool = True
    speed_mps: float = 2.0
    depth_m: float = 10.0

    def __post_init__(self):
        verts = tuple((float(x), float(y)) for x, y in self.vertices_xy)
        if len(verts) < 2:
            raise ValueError(f"PolygonCommand vertices_xy has {len(verts)} vertices: needs at least 2")
        if not np.all(np.isfinite(verts)):
            raise ValueError(f"PolygonCommand vertices_xy = {verts}: must be finite")
        object.__setattr__(self, "vertices_xy", verts)

    def legs(self) -> list[tuple[tuple[float, float], tuple[float, float]]]:
        """The (start, end) vertex pairs, in the order they are followed."""
        verts = self.vertices_xy
        pairs = list(zip(verts[:-1], verts[1:]))
        if self.closed:
            pairs.append((verts[-1], verts[0]))
        return pairs


GuidanceCommand = Union[LineCommand, PolygonCommand]


@dataclasses.dataclass(frozen=True)
class GuidanceOutput:
    """References for the autopilots, and where the vehicle is on its path."""

    heading_ref_rad: float
    speed_ref_mps: float
    depth_ref_m: float
    cross_track_m: float
    """Signed distance from the active line or leg; > 0 to its left (0 while turning onto a line without a start)."""
    leg_index: int
    laps: int
    """Completed laps of a closed polygon (0 for a line)."""
    distance_m: float
    """Distance travelled over ground since the command was set."""


class LineOfSightGuidance:
    """Integral line-of-sight guidance along lines and polygons (see :class:`GuidanceConfig`)."""

    def __init__(self, config: GuidanceConfig | None = None):
        self.config = config or GuidanceConfig()
        self.command: GuidanceCommand | None = None
        self._legs: list = []
        self._leg = 0
        self._laps = 0
        self._e_int = 0.0
        self._distance = 0.0
        self._last_xy: tuple[float, float] | None = None
        self._anchor_xy: tuple[float, float] | None = None

    def set_command(self, command: GuidanceCommand, *, keep_integral: bool = True) -> None:
        """Start following ``command``; the distance count restarts.

        The integral state (the learnt crab compensation) is kept by default: it measures
        the current, which does not change when the path does. It is expressed as a
        cross-track offset, so it is re-projected onto the new path's direction.
        """
        old_dir = self._direction() if self.command is not None else None
        self.command = command
        if isinstance(command, LineCommand):
            self._legs = []
        elif isinstance(command, PolygonCommand):
            self._legs = command.legs()
        else:
            raise TypeError(f"command = {command!r}: must be a LineCommand or a PolygonCommand")
        self._leg = 0
        self._laps = 0
        self._distance = 0.0
        self._anchor_xy = command.start_xy if isinstance(command, LineCommand) else None
        if not keep_integral:
            self._e_int = 0.0
        elif old_dir is not None:
            # The compensation is a lateral velocity ratio; its component across the new
            # direction is what still applies.
            self._e_int *= math.cos(wrap_angle(self._direction() - old_dir))

    @property
    def distance_m(self) -> float:
        return self._distance

    @property
    def line_start_xy(self) -> tuple[float, float] | None:
        """Where the active line starts: its ``start_xy``, or where it was anchored; None while turning onto it."""
        return self._anchor_xy

    def _active_line(self) -> tuple[tuple[float, float] | None, float, float]:
        """(start, direction, length) of the active line or leg; a line is infinitely long."""
        if isinstance(self.command, LineCommand):
            return self._anchor_xy, self.command.direction_rad, math.inf
        a, b = self._legs[self._leg]
        return a, math.atan2(b[1] - a[1], b[0] - a[0]), math.hypot(b[0] - a[0], b[1] - a[1])

    def _direction(self) -> float:
        return self._active_line()[1]

    def _crab_rad(self) -> float:
        """The learnt crab angle: the heading offset ILOS holds on the line (e = 0)."""
        return math.atan(self.config.kappa * self._e_int / self.config.lookahead_m)

    def update(self, position_xy, dt: float, heading_rad: float) -> GuidanceOutput:
        """References for the next control step, from the navigation position (world m) and heading (rad)."""
        if self.command is None:
            raise RuntimeError("LineOfSightGuidance.update called before set_command")
        if not math.isfinite(heading_rad):
            raise ValueError(f"heading_rad = {heading_rad!r}: must be finite")
        cfg = self.config
        x, y = float(position_xy[0]), float(position_xy[1])
        if self._last_xy is not None:
            self._distance += math.hypot(x - self._last_xy[0], y - self._last_xy[1])
        self._last_xy = (x, y)

        if isinstance(self.command, LineCommand) and self._anchor_xy is None:
            # Turning onto a line without a start: hold its course until the heading is on it.
            course_ref = wrap_angle(self.command.direction_rad - self._crab_rad())
            if abs(wrap_angle(course_ref - heading_rad)) > math.radians(cfg.anchor_heading_tolerance_deg):
                return self._output(course_ref, 0.0)
            self._anchor_xy = (x, y)

        if self._legs:
            # Advance past legs whose end the vehicle has reached (or passed).
            for _ in range(len(self._legs)):
                start, direction, length = self._active_line()
                if along_offset((x, y), start, direction) < length - cfg.acceptance_radius_m:
                    break
                self._leg += 1
                if self._leg == len(self._legs):
                    if self.command.closed:
                        self._leg = 0
                        self._laps += 1
                    else:
                        self._leg = len(self._legs) - 1
                        break

        start, direction, _ = self._active_line()
        e = signed_offset((x, y), start, direction)
        delta = cfg.lookahead_m
        # ILOS (GuidanceConfig): integral state with the saturating rate law, bounded.
        shifted = e + cfg.kappa * self._e_int
        self._e_int += dt * delta * e / (delta * delta + shifted * shifted)
        if cfg.kappa > 0:
            bound = cfg.integral_limit_m / cfg.kappa
            self._e_int = min(max(self._e_int, -bound), bound)
        return self._output(wrap_angle(direction - math.atan((e + cfg.kappa * self._e_int) / delta)), e)

    def _output(self, heading_ref_rad: float, cross_track_m: float) -> GuidanceOutput:
        return GuidanceOutput(
            heading_ref_rad=heading_ref_rad,
            speed_ref_mps=self.command.speed_mps,
            depth_ref_m=self.command.depth_m,
            cross_track_m=cross_track_m,
            leg_index=self._leg,
            laps=self._laps,
            distance_m=self._distance,
        )
