"""Plane geometry in the world frame (x east-ish along the plume, y left, headings CCW from +x).

One place for the angle and frame arithmetic that guidance, the planners and the plots
share. Angles are radians.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "wrap_angle",
    "unit",
    "to_local",
    "from_local",
    "signed_offset",
    "along_offset",
    "rotate_xy",
    "rectangle_corners",
    "area_corners",
    "ConvexArea",
]

_TWO_PI = 2.0 * math.pi


def wrap_angle(angle):
    """``angle`` wrapped to [-pi, pi); works on floats and arrays."""
    if isinstance(angle, float) and math.isfinite(angle):
        # The same IEEE operations as NumPy's on a float64 (its % is Python's floor remainder), without the array.
        wrapped = (angle + math.pi) % _TWO_PI - math.pi
        # A remainder within half an ulp of 2 pi rounds to pi on the subtraction: that is -pi.
        return float(wrapped - _TWO_PI if wrapped >= math.pi else wrapped)
    wrapped = (np.asarray(angle, dtype=float) + math.pi) % (2.0 * math.pi) - math.pi
    wrapped = np.where(wrapped >= math.pi, wrapped - 2.0 * math.pi, wrapped)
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


def rotate_xy(xy, angle_rad: float) -> tuple[float, float]:
    """The point ``xy`` turned by ``angle_rad`` (counter-clockwise) about the world origin."""
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    x, y = float(xy[0]), float(xy[1])
    return (x * c - y * s, x * s + y * c)


def rectangle_corners(x_range, y_range, rotation_rad: float = 0.0) -> tuple[tuple[float, float], ...]:
    """The corners of the rectangle ``x_range`` x ``y_range`` turned by ``rotation_rad`` about the world
    origin, counter-clockwise from (x_min, y_min)."""
    (x0, x1), (y0, y1) = x_range, y_range
    corners = ((x0, y0), (x1, y0), (x1, y1), (x0, y1))
    if rotation_rad == 0.0:
        return tuple((float(x), float(y)) for x, y in corners)
    return tuple(rotate_xy(c, rotation_rad) for c in corners)


def area_corners(area) -> np.ndarray:
    """An area as its corners (n, 2): ``((x0, x1), (y0, y1))`` ranges, or a polygon's vertices as they are."""
    arr = np.asarray(area, dtype=float)
    if arr.shape == (2, 2):
        return np.array(rectangle_corners(arr[0], arr[1]))
    return arr.reshape(-1, 2)


class ConvexArea:
    """A convex polygon (the operational area) given by its vertices in counter-clockwise order.

    Args:
        vertices_xy: three or more (x, y) points (m), counter-clockwise, convex.

    Raises:
        ValueError: fewer than three vertices, a non-finite one, or a polygon that is not convex
            and counter-clockwise.
    """

    def __init__(self, vertices_xy):
        v = np.asarray(vertices_xy, dtype=float).reshape(-1, 2)
        if len(v) < 3 or not np.all(np.isfinite(v)):
            raise ValueError(f"vertices_xy = {vertices_xy!r}: need three or more finite (x, y) points")
        edges = np.roll(v, -1, axis=0) - v
        cross = edges[:, 0] * np.roll(edges, -1, axis=0)[:, 1] - edges[:, 1] * np.roll(edges, -1, axis=0)[:, 0]
        if not np.all(cross > 0.0):
            raise ValueError(f"vertices_xy = {vertices_xy!r}: must be a convex polygon in counter-clockwise order")
        self.vertices = v
        self.vertices.flags.writeable = False
        length = np.hypot(edges[:, 0], edges[:, 1])
        self._normals = np.stack([edges[:, 1], -edges[:, 0]], axis=1) / length[:, None]  # outward
        self._offsets = np.einsum("ij,ij->i", self._normals, v)
        self._edges = [(float(a[0]), float(a[1]), float(b[0]), float(b[1])) for a, b in zip(v, np.roll(v, -1, axis=0))]
        self._planes = [(float(n[0]), float(n[1]), float(o)) for n, o in zip(self._normals, self._offsets)]
        self.tolerance_m = 1e-9 * max(1.0, float(np.abs(v).max()))
        """Points this close outside an edge count as on it: a corner turned and turned back is still a corner."""

    def __repr__(self) -> str:
        return f"ConvexArea({[tuple(map(float, p)) for p in self.vertices]})"

    def transformed(self, to_frame) -> "ConvexArea":
        """The same polygon with every vertex mapped by ``to_frame`` (a rotation or translation)."""
        return ConvexArea([to_frame(p) for p in self.vertices])

    @property
    def bounds(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """((x_min, x_max), (y_min, y_max)) of the vertices."""
        lo, hi = self.vertices.min(axis=0), self.vertices.max(axis=0)
        return ((float(lo[0]), float(hi[0])), (float(lo[1]), float(hi[1])))

    def _cross(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        x, y = self.vertices[:, 0], self.vertices[:, 1]
        xn, yn = np.roll(x, -1), np.roll(y, -1)
        return x, y, xn, yn, x * yn - xn * y

    @property
    def area_m2(self) -> float:
        """The polygon's area (m^2), by the shoelace formula."""
        return float(0.5 * self._cross()[4].sum())

    @property
    def centroid(self) -> tuple[float, float]:
        """The polygon's centre of area."""
        x, y, xn, yn, cross = self._cross()
        area = 0.5 * cross.sum()
        return (float(((x + xn) * cross).sum() / (6.0 * area)), float(((y + yn) * cross).sum() / (6.0 * area)))

    def _inside(self, x: float, y: float, margin_m: float = 0.0) -> bool:
        return all(nx * x + ny * y - o <= self.tolerance_m - margin_m for nx, ny, o in self._planes)

    def nearest(self, xy) -> tuple[float, float]:
        """The point of the polygon nearest to ``xy``: ``xy`` itself inside or on the boundary."""
        x, y = float(xy[0]), float(xy[1])
        if self._inside(x, y):
            return (x, y)
        best, point = math.inf, (x, y)
        for xa, ya, xb, yb in self._edges:
            ex, ey = xb - xa, yb - ya
            t = min(max(((x - xa) * ex + (y - ya) * ey) / (ex * ex + ey * ey), 0.0), 1.0)
            qx, qy = xa + t * ex, ya + t * ey
            d = math.hypot(x - qx, y - qy)
            if d < best:
                best, point = d, (qx, qy)
        return point

    def outside_m(self, xy) -> float:
        """How far the point ``xy`` lies outside the polygon (m); 0 inside or on its boundary."""
        qx, qy = self.nearest(xy)
        return math.hypot(float(xy[0]) - qx, float(xy[1]) - qy)

    def contains(self, xy, margin_m: float = 0.0) -> bool:
        """Whether ``xy`` lies inside the polygon at least ``margin_m`` from every edge (on the edge counts for 0)."""
        return self._inside(float(xy[0]), float(xy[1]), margin_m)

    def extent_along(self, direction_rad: float, origin_xy=(0.0, 0.0)) -> tuple[float, float]:
        """The least and greatest distance of the vertices from ``origin_xy`` along ``direction_rad``."""
        along = (self.vertices - np.asarray(origin_xy, dtype=float)) @ unit(direction_rad)
        return (float(along.min()), float(along.max()))

    def chord_y(self, x: float) -> tuple[float, float] | None:
        """The y interval (y_lo, y_hi) where the vertical line at ``x`` crosses the polygon; None when it misses it."""
        lo, hi = math.inf, -math.inf
        for xa, ya, xb, yb in self._edges:
            if (xa - x) * (xb - x) > 0.0:
                continue
            if xa == xb:
                lo, hi = min(lo, ya, yb), max(hi, ya, yb)
            else:
                y = ya + (x - xa) / (xb - xa) * (yb - ya)
                lo, hi = min(lo, y), max(hi, y)
        return None if lo > hi else (lo, hi)
