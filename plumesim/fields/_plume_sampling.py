"""What a sensor reads from the Lagrangian plume: counts, concentrations and Gaussian puffs at points.

:class:`PlumeSampling` holds the queries of :class:`plumesim.fields.plume.LagrangianPlume` (which
inherits them): through the particles the last move gathered near the sensors
(:mod:`plumesim.fields._plume_near`), or else through the spatial hash of every particle
(``_plume_hash_kernels``), with the same result bit for bit. :func:`puff_normaliser` scales the
puff sum of Farrell et al. (2002) to g/m^3.
"""

from __future__ import annotations

import math

import numpy as np

from plumesim.fields._plume_hash_kernels import build_hash, count_in_spheres, gaussian_puffs_at
from plumesim.fields._plume_near import NearSet, next_pow2
from plumesim.fields.protocol import as_points
from plumesim.validation import all_finite

__all__ = ["PlumeSampling", "puff_normaliser"]


class PlumeSampling:
    """The sensing queries of :class:`plumesim.fields.plume.LagrangianPlume`, which builds the state they read."""

    def _ensure_hash(self) -> None:
        if not self._hash_valid:
            self._mask = np.uint64(next_pow2(max(self._n, 64)) - 1)
            build_hash(self._pos, self._cell, self._n, self._inv_h, self._mask, self._starts, self._order)
            self._hash_valid = True

    def _index(self, pts: np.ndarray, radius: float, near: NearSet) -> tuple:
        """(pos, cell, mask, starts, order) of a hash that answers the queries of ``radius`` around ``pts`` exactly.

        The particles the last move gathered near the sensors, when every cell these queries visit
        lies in the gathered box (they then meet the same particles in the same order as through
        the full hash, so the sums are bit for bit the same); else the full hash, rebuilt if the
        particles moved. A small query also widens the box the next move gathers (not while frozen:
        no move comes, and the full hash, built once, answers).
        """
        # a frozen plume does not move: its full hash, built once, answers every query
        hashed = None if self._frozen else near.lookup(pts, radius)
        if hashed is not None:
            self.near_queries += 1
            return hashed
        self.hash_queries += 1
        self._ensure_hash()
        return self._pos, self._cell, self._mask, self._starts, self._order

    def count_within(self, points, radius: float | None = None) -> np.ndarray:
        """The number of particles within a radius of each point.

        Args:
            points: an ``(n, 3)`` array or one point of world positions (m).
            radius: the sphere's radius (m); None for ``query_radius_m``.

        Returns:
            ``(n,)`` counts.

        Raises:
            ValueError: a point that is not finite, or a radius that is not finite and positive.
        """
        return self._count_within(points, radius, self._near)

    def _count_within(self, points, radius: float | None, near: NearSet) -> np.ndarray:
        pts = as_points(points)
        if not all_finite(pts):
            raise ValueError("points must be finite")
        radius = self.config.query_radius_m if radius is None else float(radius)
        if not (math.isfinite(radius) and radius > 0):
            raise ValueError(f"radius = {radius!r}: must be finite and > 0")
        out = np.zeros(len(pts), dtype=np.int64)
        if self._n:
            pos, cell, mask, starts, order = self._index(pts, radius, near)
            count_in_spheres(pts, radius, pos, cell, mask, starts, order, self._inv_h, self._cell_box, out)
        return out

    def concentration(self, points, radius: float | None = None) -> np.ndarray:
        """The mean concentration in a sphere around each point.

        Args:
            points: an ``(n, 3)`` array or one point of world positions (m).
            radius: the sphere's radius (m); None for ``query_radius_m``.

        Returns:
            ``(n,)`` concentrations (g/m^3).

        Raises:
            ValueError: a point that is not finite, or a radius that is not finite and positive.
        """
        return self._concentration(points, radius, self._near)

    def _concentration(self, points, radius: float | None, near: NearSet) -> np.ndarray:
        radius = self.config.query_radius_m if radius is None else float(radius)
        counts = self._count_within(points, radius, near)
        return counts * (self.config.particle_mass_g / (4.0 / 3.0 * math.pi * radius**3))

    def puff_concentration(self, points) -> np.ndarray:
        """The Gaussian puff field at each point: every particle a puff of ``puff_sigma_m``.

        Args:
            points: an ``(n, 3)`` array or one point of world positions (m).

        Returns:
            ``(n,)`` concentrations (g/m^3).

        Raises:
            ValueError: a point that is not finite.
        """
        return self._puff_concentration(points, self._near)

    def _puff_concentration(self, points, near: NearSet) -> np.ndarray:
        pts = as_points(points)
        if not all_finite(pts):
            raise ValueError("points must be finite")
        cfg = self.config
        out = np.zeros(len(pts))
        if self._n:
            pos, cell, mask, starts, order = self._index(pts, cfg.puff_cutoff_m, near)
            gaussian_puffs_at(
                pts, cfg.puff_sigma_m, cfg.puff_cutoff_m, pos, cell, mask, starts, order, self._inv_h, self._cell_box, out
            )
        out *= self._puff_scale  # in place: the same products, no second array
        return out

    def sample(self, points) -> np.ndarray:
        """What a sensor reads at each point: :meth:`concentration` or :meth:`puff_concentration`.

        ``PlumeConfig.sensing_kernel`` chooses.

        Args:
            points: an ``(n, 3)`` array or one point of world positions (m).

        Returns:
            ``(n,)`` concentrations (g/m^3).
        """
        return self._sample(points, self._near)

    def _sample(self, points, near: NearSet) -> np.ndarray:
        if self.config.sensing_kernel == "gaussian":
            return self._puff_concentration(points, near)
        return self._concentration(points, None, near)


def puff_normaliser(sigma_m: float, cutoff_sigmas: float) -> float:
    """The integral of ``exp(-r**2 / (2 sigma**2))`` over the ball of radius ``c sigma``.

    Args:
        sigma_m: the puff's standard deviation sigma (m).
        cutoff_sigmas: c.

    Returns:
        ``(2 pi)**1.5 sigma**3 F`` (m^3), with F the Gaussian's mass inside the ball.
    """
    c = float(cutoff_sigmas)
    inside = math.erf(c / math.sqrt(2.0)) - math.sqrt(2.0 / math.pi) * c * math.exp(-0.5 * c * c)
    return (2.0 * math.pi) ** 1.5 * sigma_m**3 * inside
