"""The plume particles a mission video draws: a temporally stable subsample and its colours.

A particle is known from frame to frame by a hash of its release instant (:func:`particle_keys`),
not by its index, which the plume's compaction changes; the particles of smallest key are a
uniform subsample that keeps the same particles between frames (:func:`stable_subsample`), so the
plume does not flicker. :func:`colour_lut` and :func:`log_fraction` colour them by concentration.
:mod:`plumesim.render.scene` re-exports these functions.
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib import colormaps

from plumesim.render.interfaces import ParticlePlume

__all__ = ["particle_keys", "plume_particle_keys", "stable_subsample", "colour_lut", "log_fraction"]


def _splitmix64(x: np.ndarray) -> np.ndarray:
    """SplitMix64's finaliser (Steele et al. 2014) on uint64 arrays: a bijective, well-mixed hash."""
    x = x.astype(np.uint64, copy=True)
    x ^= x >> np.uint64(30)
    x *= np.uint64(0xBF58476D1CE4E5B9)
    x ^= x >> np.uint64(27)
    x *= np.uint64(0x94D049BB133111EB)
    x ^= x >> np.uint64(31)
    return x


def particle_keys(plume_time_s: float, ages_s: np.ndarray) -> np.ndarray:
    """A hash of each particle's release instant (plume time - age, to the microsecond), constant over its life.

    The plume's compaction moves particles around its arrays, so an index does not identify a
    particle from one frame to the next; its release instant does (release instants are uniform
    within a step, so two particles share one with probability ~1e-6 per step).

    Args:
        plume_time_s: the clock at which ``ages_s`` hold (``LagrangianPlume.ages_time_s``, which
            lags ``time`` between the plume's moves and while it is frozen).
        ages_s: the particles' ages (s).

    Returns:
        One uint64 key per particle.
    """
    release_us = np.rint((plume_time_s - np.asarray(ages_s, dtype=float)) * 1e6).astype(np.int64)
    return _splitmix64(release_us.view(np.uint64))


def plume_particle_keys(plume: ParticlePlume) -> np.ndarray:
    """:func:`particle_keys` of a plume's live particles, at the clock their ages hold for (``ages_time_s``)."""
    return particle_keys(float(plume.ages_time_s), np.asarray(plume.ages))


def stable_subsample(keys: np.ndarray, count: int, candidates: np.ndarray | None = None) -> np.ndarray:
    """A subsample of particles that stays the same from frame to frame.

    The keys are uniform hashes, so the particles of smallest key are a uniform random subsample
    that keeps the same particles from frame to frame (and adds or drops a few as the candidates
    change): the plume does not flicker between frames.

    Args:
        keys: the particles' keys (:func:`particle_keys`).
        count: the most particles taken.
        candidates: a mask of the particles to choose among; None for all.

    Returns:
        The indices of at most ``count`` particles, sorted.
    """
    idx = np.arange(len(keys)) if candidates is None else np.flatnonzero(candidates)
    if len(idx) <= count:
        return idx
    if count <= 0:
        return idx[:0]
    part = np.argpartition(keys[idx], count - 1)[:count]
    return np.sort(idx[part])


def colour_lut(name: str = "plasma", low: float = 0.25, n: int = 256) -> np.ndarray:
    """A matplotlib colormap from ``low`` to 1, as a lookup table (its dark end is lost in dark water).

    Args:
        name: the colormap.
        low: where on the colormap the table starts.
        n: the table's length.

    Returns:
        ``(n, 4)`` float32 RGBA.
    """
    cmap = colormaps[name]
    return np.asarray(cmap(np.linspace(low, 1.0, n)), dtype=np.float32)


def log_fraction(values: np.ndarray, low: float, high: float) -> np.ndarray:
    """Where values fall on a log scale.

    Args:
        values: the values.
        low: the scale's bottom (> 0).
        high: its top.

    Returns:
        Each value's place on [low, high], in [0, 1]; 0 also for values <= 0.
    """
    v = np.maximum(np.asarray(values, dtype=float), low)
    return np.clip(np.log(v / low) / math.log(high / low), 0.0, 1.0)
