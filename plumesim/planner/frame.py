"""The plume frame: the frame the planners' rules are written in (seed paper, section III.A).

Its x axis is f_dir, the assumed direction in which the plume develops; its y axis is x turned
+90 deg; its origin is the world origin. Every rule of the paper (Find-Plume's legs and edges,
the mapping, eq. 3-4, Track-In/Out, Reacquire, Declare-Source) and of ``dual_robust`` reads
positions and headings in this frame only. A planner turns each input into it on the way in
and each command, estimate and log record back to the world on the way out
(:class:`PlumeFrame`). With f_dir = 0 the two frames are the same and nothing is converted.
"""

from __future__ import annotations

import math

import numpy as np

from plumesim.geometry import wrap_angle
from plumesim.gnc.guidance import GuidanceCommand, LineCommand, PolygonCommand
from plumesim.planner.types import PlannerInput

__all__ = ["PlumeFrame"]


class PlumeFrame:
    """World <-> plume frame for an assumed flow direction f_dir.

    Args:
        f_dir_rad: f_dir, the plume frame's x axis in the world (rad, counter-clockwise from +x).
    """

    def __init__(self, f_dir_rad: float = 0.0):
        self.f_dir_rad = float(f_dir_rad)
        self.identity = self.f_dir_rad == 0.0
        """True when the frames coincide (f_dir = 0): every conversion returns its input."""
        self._c, self._s = math.cos(self.f_dir_rad), math.sin(self.f_dir_rad)

    def __repr__(self) -> str:
        return f"PlumeFrame(f_dir_deg={math.degrees(self.f_dir_rad):g})"

    # --- points and directions -----------------------------------------------------------
    def to_plume(self, xy) -> tuple[float, float]:
        """A world point (or vector) in the plume frame."""
        x, y = float(xy[0]), float(xy[1])
        if self.identity:
            return (x, y)
        return (x * self._c + y * self._s, -x * self._s + y * self._c)

    def to_world(self, xy) -> tuple[float, float]:
        """A plume-frame point (or vector) in the world."""
        x, y = float(xy[0]), float(xy[1])
        if self.identity:
            return (x, y)
        return (x * self._c - y * self._s, x * self._s + y * self._c)

    def to_world_array(self, xy) -> np.ndarray:
        """Plume-frame points (n, 2) in the world, (n, 2)."""
        xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        if self.identity:
            return xy.copy()
        return np.c_[xy[:, 0] * self._c - xy[:, 1] * self._s, xy[:, 0] * self._s + xy[:, 1] * self._c]

    def heading_to_plume(self, heading_rad: float) -> float:
        """A world heading in the plume frame, wrapped to [-pi, pi)."""
        return float(heading_rad) if self.identity else wrap_angle(float(heading_rad) - self.f_dir_rad)

    def heading_to_world(self, heading_rad: float) -> float:
        """A plume-frame heading in the world, wrapped to [-pi, pi)."""
        return float(heading_rad) if self.identity else wrap_angle(float(heading_rad) + self.f_dir_rad)

    # --- what a planner takes and gives ---------------------------------------------------
    def input_to_plume(self, inp: PlannerInput) -> PlannerInput:
        """One cycle's input with its pose, sensor positions and measured current in the plume frame."""
        if self.identity:
            return inp

        def opt(xy):
            return None if xy is None else self.to_plume(xy)

        return PlannerInput(
            time_s=inp.time_s,
            position_xy=self.to_plume(inp.position_xy),
            heading_rad=self.heading_to_plume(inp.heading_rad),
            c_left=inp.c_left,
            c_right=inp.c_right,
            detect_left=inp.detect_left,
            detect_right=inp.detect_right,
            flow_xy=opt(inp.flow_xy),
            left_xy=opt(inp.left_xy),
            right_xy=opt(inp.right_xy),
        )

    def command_to_world(self, command: GuidanceCommand) -> GuidanceCommand:
        """A guidance command written in the plume frame, in the world."""
        if self.identity:
            return command
        if isinstance(command, LineCommand):
            start = None if command.start_xy is None else self.to_world(command.start_xy)
            return LineCommand(
                start_xy=start,
                direction_rad=self.heading_to_world(command.direction_rad),
                speed_mps=command.speed_mps,
                depth_m=command.depth_m,
            )
        if isinstance(command, PolygonCommand):
            return PolygonCommand(
                vertices_xy=tuple(self.to_world(v) for v in command.vertices_xy),
                closed=command.closed,
                speed_mps=command.speed_mps,
                depth_m=command.depth_m,
            )
        raise TypeError(f"command = {command!r}: must be a LineCommand or a PolygonCommand")
