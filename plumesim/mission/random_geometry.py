"""The geometry a random task draws for each episode: source, current, start and the f_dir prior.

A :class:`RandomGeometry` turns an episode's seed into the parts of a scenario that a planner must
find out or is told with an error: where the source is, which way and how fast the current flows,
where the vehicle starts and how wrong its prior of the flow direction is. The draw is a rejection
sampler: every quantity is drawn from its range, in a fixed order, until the start falls inside
the area; the same seed always gives the same geometry.
"""

from __future__ import annotations

import math

import numpy as np

from plumesim.geometry import ConvexArea, rotate_xy, wrap_angle
from plumesim.validation import ConfigError, check_int, check_nonnegative, check_positive, check_vector, config

__all__ = ["RandomGeometry", "GEOMETRY_STREAM"]

GEOMETRY_STREAM = 4
"""The child of ``SeedSequence(seed)`` the geometry is drawn from; children 0-3 are the current, the
plume and the two sensors' noise (plumesim.mission.scenarios)."""


def _check_span(owner, field: str, value) -> None:
    """A range (low, high) with low <= high: equal ends fix the value."""
    check_vector(owner, field, value, 2)
    if not value[0] <= value[1]:
        raise ConfigError(f"RandomGeometry.{field}", value, "must be (low, high) with low <= high")


@config
class RandomGeometry:
    """The distributions of a random task's geometry (all uniform).

    The source lies anywhere in the area at least ``source_margin_m`` from its edges; the current
    flows toward any direction of ``current_dir_deg`` at a speed in ``current_speed_mps``; the start
    lies ``start_distance_m`` down-flow of the source and ``start_offset_m`` across the flow, at least
    ``start_margin_m`` inside the area; the vehicle's prior of the flow direction is the true mean
    direction plus an error in [-``prior_error_deg``, ``prior_error_deg``]. A range with equal ends fixes
    its value.
    """

    source_margin_m: float = 50.0
    """The source's least distance from the area's edges (m)."""
    current_speed_mps: tuple[float, float] = (0.25, 1.0)
    """The mean current's speed range (m/s)."""
    current_dir_deg: tuple[float, float] = (0.0, 360.0)
    """The range of the direction the mean current flows toward (deg, world CCW from +x)."""
    start_distance_m: tuple[float, float] = (150.0, 400.0)
    """How far down-flow of the source the vehicle starts, along the mean current (m)."""
    start_offset_m: tuple[float, float] = (-150.0, 150.0)
    """How far across the mean current from the source's line the vehicle starts (m, + to its left)."""
    start_margin_m: float = 20.0
    """The start's least distance from the area's edges (m)."""
    prior_error_deg: float = 10.0
    """The largest error of the vehicle's prior of the flow direction (deg)."""
    prior_error_fixed: bool = False
    """True: the prior's error is exactly ``prior_error_deg``, its sign drawn (a prior off by a stated angle, for
    a sensitivity study); False: uniform in [-``prior_error_deg``, ``prior_error_deg``]. The draws are the same
    either way, so the other fields of a seed's geometry do not change."""
    noise_reference_speed_mps: float | None = 0.5
    """A meandering current's noise gain is scaled by the drawn speed over this one (m/s), the mean of the
    presets it was set for, so that its meanders keep their strength relative to the mean current
    (the ratio of a turbulence intensity); None keeps the gain as it is."""
    max_draws: int = 10_000
    """Draws tried before giving up (a geometry no start fits in is a configuration error)."""

    def validate(self):
        """Check every field; called when the config is built.

        Raises:
            ConfigError: a value out of range, naming the field, the value and what is allowed.
        """
        check_nonnegative(self, "source_margin_m", self.source_margin_m)
        _check_span(self, "current_speed_mps", self.current_speed_mps)
        if self.current_speed_mps[0] <= 0.0:
            raise ConfigError(
                "RandomGeometry.current_speed_mps", self.current_speed_mps, "must be > 0 (a current to develop the plume)"
            )
        _check_span(self, "current_dir_deg", self.current_dir_deg)
        _check_span(self, "start_distance_m", self.start_distance_m)
        if self.start_distance_m[0] <= 0.0:
            raise ConfigError("RandomGeometry.start_distance_m", self.start_distance_m, "must be > 0 (down-flow of the source)")
        _check_span(self, "start_offset_m", self.start_offset_m)
        check_nonnegative(self, "start_margin_m", self.start_margin_m)
        check_nonnegative(self, "prior_error_deg", self.prior_error_deg)
        if not isinstance(self.prior_error_fixed, bool):
            raise ConfigError("RandomGeometry.prior_error_fixed", self.prior_error_fixed, "must be True or False")
        if self.prior_error_deg >= 90.0:
            raise ConfigError(
                "RandomGeometry.prior_error_deg", self.prior_error_deg, "must be < 90 (a prior that points up the flow)"
            )
        if self.noise_reference_speed_mps is not None:
            check_positive(self, "noise_reference_speed_mps", self.noise_reference_speed_mps)
        check_int(self, "max_draws", self.max_draws, low=1)

    def draw(self, area_x_m, area_y_m, area_rotation_deg: float, rng: np.random.Generator) -> dict:
        """One geometry in the area (the rectangle ``area_x_m`` x ``area_y_m`` turned by ``area_rotation_deg``).

        Args:
            area_x_m: the area's x extent in its own frame (m).
            area_y_m: its y extent (m).
            area_rotation_deg: the rectangle's turn about the world origin (deg).
            rng: the episode's geometry stream.

        Returns:
            ``source_xy``, ``current_mps``, ``current_dir_deg``, ``start_xy`` and ``prior_error_deg``.

        Raises:
            ConfigError: no start fitted inside the area in ``max_draws`` draws.
        """
        (x0, x1), (y0, y1) = area_x_m, area_y_m
        m = self.source_margin_m
        if x1 - x0 <= 2 * m or y1 - y0 <= 2 * m:
            raise ConfigError(
                "RandomGeometry.source_margin_m", m, f"leaves no room for a source in the area {area_x_m} x {area_y_m} m"
            )
        turn = math.radians(area_rotation_deg)
        corners = ((x0, y0), (x1, y0), (x1, y1), (x0, y1))
        area = ConvexArea([rotate_xy(c, turn) for c in corners])
        for _ in range(self.max_draws):
            source = rotate_xy((rng.uniform(x0 + m, x1 - m), rng.uniform(y0 + m, y1 - m)), turn)
            direction_deg = float(rng.uniform(*self.current_dir_deg))
            speed = float(rng.uniform(*self.current_speed_mps))
            distance = float(rng.uniform(*self.start_distance_m))
            offset = float(rng.uniform(*self.start_offset_m))
            error = float(rng.uniform(-self.prior_error_deg, self.prior_error_deg))
            if self.prior_error_fixed:
                error = math.copysign(self.prior_error_deg, error)
            d = math.radians(direction_deg)
            start = (
                source[0] + distance * math.cos(d) - offset * math.sin(d),
                source[1] + distance * math.sin(d) + offset * math.cos(d),
            )
            if area.contains(start, self.start_margin_m):
                return {
                    "source_xy": (float(source[0]), float(source[1])),
                    "current_mps": speed,
                    "current_dir_deg": math.degrees(wrap_angle(d)),
                    "start_xy": start,
                    "prior_error_deg": error,
                }
        raise ConfigError("RandomGeometry", self, f"found no start inside the area in {self.max_draws} draws")
