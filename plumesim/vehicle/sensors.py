"""The chemical sensor pair on the vehicle's nose (paper section IV: two sensors 0.2 m apart, 10 Hz).

A sensor reports the plume concentration in its sensing volume (a sphere: the plume's query
radius unless :class:`SensorConfig` sets one), plus additive Gaussian noise from a seeded
stream, clipped to [0, saturation]; it detects when the reading exceeds the threshold. The pair
samples at ``rate_hz``; a host that updates it more often gets the last sample held. Used by
the planner's kinematic harness (positions from :func:`sensor_points`) and by the dm_control
tasks (positions from the MJCF sites ``chem_left`` / ``chem_right``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from plumesim.vehicle.config import SensorConfig

__all__ = ["SensorReading", "ChemicalSensorPair", "sensor_points", "sensor_point_floats", "sensed_concentration"]


@dataclass(frozen=True)
class SensorReading:
    """One sample of the pair: readings C(S_L), C(S_R) (g/m^3) and detection flags, at ``time`` (s)."""

    time: float
    left: float
    right: float
    left_detected: bool
    right_detected: bool

    @property
    def detected(self) -> bool:
        """Either sensor detects (the paper's plume-detection event, section III.A)."""
        return self.left_detected or self.right_detected


def sensor_points(position_xyz, heading_rad: float, config: SensorConfig | None = None) -> np.ndarray:
    """World positions (2, 3) of the left and the right sensor for a level vehicle.

    ``position_xyz`` is the vehicle's reference point (its centre of buoyancy), ``heading_rad``
    its heading (counter-clockwise from +x); the sensors sit ``nose_offset_m`` ahead of it,
    ``separation_m / 2`` to port (left, row 0) and to starboard (right, row 1).
    """
    return np.array(sensor_point_floats(position_xyz, heading_rad, config))


def sensor_point_floats(position_xyz, heading_rad: float, config: SensorConfig | None = None):
    """:func:`sensor_points` as plain floats, ``((xl, yl, zl), (xr, yr, zr))``: the same numbers, no array."""
    cfg = config if config is not None else SensorConfig()
    p = np.asarray(position_xyz, dtype=float)
    if p.shape != (3,):
        raise ValueError(f"position_xyz = {position_xyz!r}: must be 3 finite numbers")
    x, y, z = p.tolist()
    if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(z)):
        raise ValueError(f"position_xyz = {position_xyz!r}: must be 3 finite numbers")
    c, s = math.cos(heading_rad), math.sin(heading_rad)
    # nose = p + offset (c, s, 0); left = separation / 2 (-s, c, 0); rows nose + left, nose - left
    # (element by element in floats: the same operations as on arrays, without them).
    off, half = cfg.nose_offset_m, 0.5 * cfg.separation_m
    nx, ny, nz = x + off * c, y + off * s, z + off * 0.0
    lx, ly, lz = half * -s, half * c, half * 0.0
    return (nx + lx, ny + ly, nz + lz), (nx - lx, ny - ly, nz - lz)


def sensed_concentration(plume, points, sensing_radius_m: float | None = None) -> np.ndarray:
    """What a noiseless sensor reads at each of ``points``: the plume's own sample (its kernel),
    or, when ``sensing_radius_m`` is set and the plume supports it, the mean over that sphere."""
    if sensing_radius_m is not None and hasattr(plume, "concentration"):
        return np.asarray(plume.concentration(points, radius=sensing_radius_m), dtype=float)
    return np.asarray(plume.sample(points), dtype=float)


def _clip(x: float, low: float, high: float) -> float:
    """``np.clip`` of one float, its result bit for bit: a bound replaces only a value beyond it (a NaN
    stays NaN, -0.0 clipped at 0.0 stays -0.0)."""
    x = low if x < low else x
    return high if x > high else x


class ChemicalSensorPair:
    """Two chemical sensors sampling ``plume`` (anything with ``sample(points)``; radius honoured
    when it has ``concentration(points, radius=...)``) at ``config.rate_hz``.

    Noise comes from ``seed`` (int, ``SeedSequence`` or ``Generator``): the same seed and the
    same plume give the same readings.
    """

    def __init__(self, config: SensorConfig | None = None, plume=None, *, seed=None):
        if plume is None or not callable(getattr(plume, "sample", None)):
            raise TypeError(f"plume = {plume!r}: must have sample(points) (a plume field)")
        self.config = config if config is not None else SensorConfig()
        self.plume = plume
        self.reset(np.random.default_rng(seed))

    def reset(self, rng: np.random.Generator) -> None:
        """Forget past samples; the noise stream continues from ``rng``."""
        self._rng = rng
        self._first_time = None
        self._samples = 0
        self.last: SensorReading | None = None

    def sample(self, points_lr, t: float) -> SensorReading:
        """Sample both sensors now, at world positions ``points_lr`` (2, 3): left then right."""
        pts = np.asarray(points_lr, dtype=float)
        if pts.shape != (2, 3):
            raise ValueError(f"points_lr has shape {pts.shape}: expected (2, 3), the left then the right sensor")
        cfg = self.config
        values = sensed_concentration(self.plume, pts, cfg.sensing_radius_m)
        left, right = float(values[0]), float(values[1])
        if cfg.noise_std_gpm3 > 0:
            noise_left, noise_right = self._rng.standard_normal(2).tolist()
            left, right = left + cfg.noise_std_gpm3 * noise_left, right + cfg.noise_std_gpm3 * noise_right
        high = math.inf if cfg.saturation_gpm3 is None else cfg.saturation_gpm3
        left, right = _clip(left, 0.0, high), _clip(right, 0.0, high)
        threshold = cfg.threshold_gpm3
        self.last = SensorReading(float(t), left, right, left > threshold, right > threshold)
        return self.last

    def update(self, t: float, points_lr) -> SensorReading:
        """The reading at host time ``t``: a new sample when one is due at ``rate_hz``, else the last one held.

        Samples fall at ``t0 + k / rate_hz`` from the first call's ``t0``; counting them (not
        adding periods) keeps the schedule free of drift.
        """
        if self._first_time is None:
            self._first_time = float(t)
        due = self._first_time + self._samples / self.config.rate_hz
        if self.last is None or t >= due - 1e-9:
            self._samples = int(math.floor((t - self._first_time) * self.config.rate_hz + 1e-9)) + 1
            return self.sample(points_lr, t)
        return self.last
