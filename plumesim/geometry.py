"""Plane geometry in the world frame (x east-ish along the plume, y left, headings CCW from +x).

One place for the angle and frame arithmetic that guidance, the planners and the plots
share. Angles are radians.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["wrap_angle", "unit", "to_local", "from_local", "signed_offset", "along_offset"]

_TWO_PI = 2.0 * math.pi


def wrap_angle(angle):
    """``angle`` wrapped to [-pi, pi); works on floats and arrays."""
    if isinstance(angle, float) and math.isfinite(angle):
        # The same IEEE operations as NumPy's on a float64 (its % is Python's floor remainder), without the array.
        return float((angle + math.pi) % _TWO_PI - math.pi)
    wrapped = (np.asarray(angle, dtype=float) + math.pi) % (2.0 * math.pi) - math.pi
    return float(wrapped) if np.ndim(wrapped) == 0 else wrapped


def unit(direction_rad: float) -> np.ndarray:
    """Unit vector of a world heading (CCW from +x)."""
    return np.array([math.cos(direction_rad), math.sin(direction_rad)])


def to_local(points_xy, origin_xy, x_axis_rad: float) -> np.ndarray:
    """World points expressed in a frame at ``origin_xy`` whose x axis points along ``x_axis_rad``.

    The local y axis is the local x axis turned +90 deg (to its left, counter-clockwise).
    """
    p = np.asarray(points_xy, dtype=float) - np.asarray(origin_xy, dtype=float)
    c, s = math.cos(x_axis_rad), math.sin(x_axis_rad)
    x = p[..., 0] * c + p[..., 1] * s
    y = -p[..., 0] * s + p[..., 1] * c
    return np.stack([x, y], axis=-1)


def from_local(points_local, origin_xy, x_axis_rad: float) -> np.ndarray:
    """Inverse of :func:`to_local`."""
    p = np.asarray(points_local, dtype=float)
    c, s = math.cos(x_axis_rad), math.sin(x_axis_rad)
    x = p[..., 0] * c - p[..., 1] * s
    y = p[..., 0] * s + p[..., 1] * c
    return np.stack([x, y], axis=-1) + np.asarray(origin_xy, dtype=float)


def signed_offset(point_xy, line_start_xy, line_direction_rad: float) -> float:
    """Perpendicular distance of a point from a directed line; > 0 on the line's left (port) side."""
    dx = point_xy[0] - line_start_xy[0]
    dy = point_xy[1] - line_start_xy[1]
    return -dx * math.sin(line_direction_rad) + dy * math.cos(line_direction_rad)


def along_offset(point_xy, line_start_xy, line_direction_rad: float) -> float:
    """Distance of a point's projection along a directed line from its start."""
    dx = point_xy[0] - line_start_xy[0]
    dy = point_xy[1] - line_start_xy[1]
    return dx * math.cos(line_direction_rad) + dy * math.sin(line_direction_rad)
