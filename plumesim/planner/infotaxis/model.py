"""``infotaxis``'s plume model: the mean advection-diffusion plume of a point source, read as a hit rate.

In a current U along the plume's axis a continuous source releasing R particles a second spreads
them, at a distance d down-flow, over a Gaussian cross-section of variances ``sigma^2`` across and
``sigma_z^2`` up and down (the slender-plume limit of advection-diffusion, Peclet number U d / K in
the thousands here):

- ``sigma^2 = sigma_0^2 + 2 K_h d / U + (beta d)^2``: the release volume and the puffs (``sigma_0``),
  diffusion over the travel time d / U, and a growth past diffusion;
- ``sigma_z^2 = sigma_0^2 + 2 K_z d / U`` (the vehicle flies at the source's depth);
- the particle density on the axis is ``R / (2 pi U sigma sigma_z)``.

A sensor detects when a particle's puff within ``r_d`` of it reads above the threshold (r_d from
the puff's peak and the threshold, :attr:`InfotaxisConfig.detection_radius_m`), so a window in
which the sensors sweep a volume v expects ``lambda = v * density`` particles within reach and
detects with probability ``1 - exp(-lambda)`` (a Poisson count), bounded by the false-alarm and
miss floors; the density is the puff-smoothed one, so that where many puffs overlap (near the
source) the edge is where the mean concentration crosses the threshold. This is the hit model of Vergassola, Villermaux and Shraiman (2007) in the limit of
a strong current: their rate ``R / ln(lambda / a) exp(...) K_0(...)`` becomes the Gaussian plume.
"""

from __future__ import annotations

import math

import numpy as np

from plumesim.planner.infotaxis import _kernels as k
from plumesim.planner.infotaxis.config import InfotaxisConfig

__all__ = ["model_array", "cross_section_m2", "upflow_reach_m", "wander_states"]


def _sigma0_sq(cfg: InfotaxisConfig) -> float:
    """sigma_0^2: a uniform release sphere's variance per axis (a^2 / 5) and the puffs' (sigma_p^2): the
    tracer a sensor reads is the particles' density smoothed by their puffs."""
    a = 0.5 * cfg.model_source_diameter_m
    return a * a / 5.0 + cfg.model_puff_sigma_m**2


def upflow_reach_m(cfg: InfotaxisConfig) -> float:
    """d0: beyond this distance up-flow of the source's centre the model reads no tracer (m): the release
    volume's Gaussian tail, ``exp(-d^2 / (2 sigma_0^2))``, below exp(-30)."""
    return math.sqrt(2.0 * k._CUTOFF * _sigma0_sq(cfg))


def model_array(cfg: InfotaxisConfig) -> np.ndarray:
    """The model's constants in the layout of :mod:`plumesim.planner.infotaxis._kernels`."""
    u = cfg.model_current_mps
    kh, kz = cfg.model_diffusivity_m2ps
    m = np.zeros(k.MODEL_SIZE)
    m[k.D0] = upflow_reach_m(cfg)
    m[k.SIG0SQ] = _sigma0_sq(cfg)
    m[k.TWOK_U] = 2.0 * kh / u
    m[k.BETASQ] = cfg.model_spread**2
    m[k.SIGZ0SQ] = _sigma0_sq(cfg)
    m[k.TWOKZ_U] = 2.0 * kz / u
    m[k.RATE] = cfg.model_release_rate_hz / (2.0 * math.pi * u)
    m[k.EPS_FA] = cfg.false_alarm
    m[k.CORE] = 1.0 - cfg.false_alarm - cfg.miss_floor
    m[k.GMAX] = cfg.speed_spread
    m[k.POWER] = cfg.likelihood_power
    return m


def cross_section_m2(cfg: InfotaxisConfig, separation_m: float) -> float:
    """The cross-section the two sensors sweep (m^2): a disc of radius r_d about each, ``separation_m`` apart."""
    r = cfg.detection_radius_m
    return math.pi * r * r + 2.0 * r * float(separation_m)


def wander_states(cfg: InfotaxisConfig) -> tuple[np.ndarray, np.ndarray]:
    """The hidden wander's values (rad) and their prior: ``wander_states`` points evenly over +-2 standard
    deviations of ``wander_deg``, weighted as a Gaussian (one state, 0, when there is one)."""
    n = cfg.wander_states
    z = np.linspace(-2.0, 2.0, n) if n > 1 else np.zeros(1)
    prior = np.exp(-0.5 * z * z)
    return z * math.radians(cfg.wander_deg), prior / prior.sum()
