"""The vehicle's navigation state: what its navigation tells guidance and the autopilots.

It lives in the vehicle layer because the vehicle produces it (``Remus100Sim.nav_state``, the
task's Physics); guidance and control (plumesim.gnc) read it, so the import points down.
"""

from __future__ import annotations

import dataclasses

import numpy as np

__all__ = ["NavState"]


@dataclasses.dataclass(frozen=True)
class NavState:
    """What the vehicle's navigation tells the autopilots and guidance (world frame, z up)."""

    position_xyz: np.ndarray
    """CB position (m)."""
    heading_rad: float
    """Heading, counter-clockwise from +x (rad)."""
    pitch_rad: float
    """Pitch, positive nose up (rad)."""
    roll_rad: float
    """Roll, positive starboard down (rad)."""
    depth_m: float
    """Depth below the surface (m)."""
    speed_mps: float
    """Forward speed through the water (m/s)."""
    yaw_rate_rad_s: float
    """Turn rate, counter-clockwise positive (rad/s)."""
    pitch_rate_rad_s: float
    """Pitch rate, nose-up positive (rad/s)."""
    course_rad: float
    """Direction of movement over ground, CCW from +x (rad)."""
    ground_speed_mps: float
    """Horizontal speed over ground (m/s)."""
