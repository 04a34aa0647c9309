"""Configuration of the environmental fields: the meandering current and the Lagrangian plume.

Frozen, keyword-only dataclasses validated when built (plumesim.validation).
"""

from __future__ import annotations

import math

import numpy as np

from plumesim.validation import (
    ConfigError,
    check_choice,
    check_int,
    check_interval,
    check_nonnegative,
    check_pair_tuple,
    check_positive,
    check_range,
    check_vector,
    config,
    field_name,
)

__all__ = ["MeanderingFlowConfig", "PlumeConfig", "SPIN_UP_METHODS"]

SPIN_UP_METHODS = ("auto", "closed_form", "stepped")
"""How a plume is developed before a mission (``LagrangianPlume.spin_up``, ``Scenario.spin_up_method``)."""


@config
class MeanderingFlowConfig:
    """A 2-D meandering current after Farrell, Murlis, Long, Li and Cardé (2002), section 3.

    The velocity at the four corners of a padded rectangular grid is the mean velocity plus
    coloured noise: each component at each corner is the output x of the second-order damped
    system ``x'' + 2 zeta omega x' + omega**2 x = G omega**2 w(t)`` driven by unit white noise
    (the state-space filter of Farrell et al. 2002 with gain G, damping zeta and bandwidth
    omega). Boundary values along the edges interpolate the corners linearly; the interior obeys
    ``du/dt + (u . grad) u = 0.5 K_x d2u/dx2 + 0.5 K_y d2u/dy2`` (their advection-diffusion
    equation for the large-scale flow, the 1/2 as in their paper). The grid covers the
    operational area [0, 500] x [-250, 250] m with a pad, so that a plume in it never feels the
    grid's edges.

    The noise output is stationary with standard deviation ``G * sqrt(omega / (4 zeta))``
    (:attr:`noise_std_mps`) and integral time scale ``2 zeta / omega``
    (:attr:`noise_correlation_time_s`).
    """

    mean_velocity_mps: tuple[float, float] = (0.5, 0.0)
    """Mean current (u, v) in the world frame (m/s); x is the plume development direction."""
    noise_gain: float = 1.4
    """Farrell's input gain G of the coloured-noise filter (dimensionless: output in m/s)."""
    noise_damping: float = 0.7
    """Damping ratio zeta of the coloured-noise filter (dimensionless, > 0)."""
    noise_bandwidth_radps: float = 0.01
    """Bandwidth (undamped natural frequency) omega of the coloured-noise filter (rad/s)."""
    diffusivity_m2ps: tuple[float, float] = (2.0, 2.0)
    """Eddy viscosity (K_x, K_y) of the large-scale flow in the advection-diffusion equation (m^2/s)."""
    x_range_m: tuple[float, float] = (-100.0, 600.0)
    """Grid extent along x (m): the operational area [0, 500] m plus a 100 m pad."""
    y_range_m: tuple[float, float] = (-350.0, 350.0)
    """Grid extent along y (m): the operational area [-250, 250] m plus a 100 m pad."""
    cell_size_m: float = 10.0
    """Grid spacing along x and y (m)."""
    timestep_s: float = 5.0
    """Internal step of the grid (s); the current is held between grid steps (zero-order hold)."""
    warm_up_s: float = 1500.0
    """Time the flow is advanced on reset before its clock starts (s), so that the interior is
    developed: about one crossing of the grid by the mean current."""

    def validate(self):
        """Check every field; called when the config is built.

        Raises:
            ConfigError: a value out of range, naming the field, the value and what is allowed.
        """
        check_vector(self, "mean_velocity_mps", self.mean_velocity_mps, 2)
        check_nonnegative(self, "noise_gain", self.noise_gain)
        check_positive(self, "noise_damping", self.noise_damping)
        check_positive(self, "noise_bandwidth_radps", self.noise_bandwidth_radps)
        check_vector(self, "diffusivity_m2ps", self.diffusivity_m2ps, 2, nonnegative=True)
        check_interval(self, "x_range_m", self.x_range_m)
        check_interval(self, "y_range_m", self.y_range_m)
        check_positive(self, "cell_size_m", self.cell_size_m)
        for field in ("x_range_m", "y_range_m"):
            low, high = getattr(self, field)
            if (high - low) / self.cell_size_m < 3:
                raise ConfigError(
                    field_name(self, "cell_size_m"), self.cell_size_m, f"must give at least 4 grid nodes along {field}"
                )
        check_positive(self, "timestep_s", self.timestep_s)
        # Explicit diffusion is stable while dt * (0.5 Kx/dx^2 + 0.5 Ky/dy^2) <= 1/2.
        kx, ky = self.diffusivity_m2ps
        rate = (kx + ky) / self.cell_size_m**2
        if rate > 0 and self.timestep_s > 1.0 / rate:
            raise ConfigError(
                field_name(self, "timestep_s"),
                self.timestep_s,
                f"must be <= cell_size_m**2 / (Kx + Ky) = {1.0 / rate:g} s for stable diffusion",
            )
        check_nonnegative(self, "warm_up_s", self.warm_up_s)

    @property
    def noise_std_mps(self) -> float:
        """Stationary standard deviation of each corner's velocity perturbation (m/s)."""
        return self.noise_gain * math.sqrt(self.noise_bandwidth_radps / (4.0 * self.noise_damping))

    @property
    def noise_correlation_time_s(self) -> float:
        """Integral time scale of the corner perturbation, the integral of its autocorrelation (s)."""
        return 2.0 * self.noise_damping / self.noise_bandwidth_radps

    @classmethod
    def meander(cls, **overrides) -> "MeanderingFlowConfig":
        """Preset for the paper's gently meandering plume (section IV, Fig. 8).

        Corner perturbations of 0.084 m/s (standard deviation) with a 140 s integral time scale
        on a 0.5 m/s mean current: the centreline swings by tens of metres over 400 m, slowly.

        Args:
            **overrides: fields to set in place of the preset's.

        Returns:
            The config.
        """
        return cls(**{**_MEANDER, **overrides})

    @classmethod
    def dynamic(cls, **overrides) -> "MeanderingFlowConfig":
        """Preset for the paper's dynamic plume "whose location changes rapidly" (section IV, Fig. 10).

        Corner perturbations of 0.14 m/s with a 25 s integral time scale: the plume's location
        and shape change within the time the vehicle crosses it.

        Args:
            **overrides: fields to set in place of the preset's.

        Returns:
            The config.
        """
        return cls(**{**_DYNAMIC, **overrides})

    @classmethod
    def preset(cls, name: str, **overrides) -> "MeanderingFlowConfig":
        """A preset by name.

        Args:
            name: ``'meander'`` or ``'dynamic'``.
            **overrides: fields to set in place of the preset's.

        Returns:
            The config.

        Raises:
            ConfigError: an unknown preset.
        """
        check_choice(cls.__name__, "preset", name, ("meander", "dynamic"))
        return getattr(cls, name)(**overrides)


_MEANDER = dict(noise_gain=1.4, noise_damping=0.7, noise_bandwidth_radps=0.01)
_DYNAMIC = dict(noise_gain=1.0, noise_damping=0.5, noise_bandwidth_radps=0.04)


@config
class PlumeConfig:
    """A 3-D Lagrangian particle random-walk plume (the paper's plume model, its refs [9], [10]).

    Each particle carries ``source_strength_gps / release_rate`` grams of tracer; the
    concentration at a point is the tracer mass inside a sphere of radius ``query_radius_m``
    around it divided by the sphere's volume (g/m^3). Defaults are the mission set-up of
    section IV: a source of diameter 1 m at (50, 0, -10) m in the operational area
    [0, 500] x [-250, 250] m; the domain pads that area by 50 m so that the plume is not cut at
    its edges, and spans the water column from the seabed (-30 m) to the surface (0 m).
    """

    source: tuple[float, float, float] = (50.0, 0.0, -10.0)
    """Source centre (x, y, z) in world metres (z up, surface at 0)."""
    source_diameter: float = 1.0
    """Diameter of the spherical release volume (m); the paper's source is 1 m across."""
    release_rate: float = 40.0
    """Particles released per second (1/s)."""
    source_strength_gps: float = 1.0
    """Tracer mass released per second (g/s); concentrations are then in g/m^3."""
    diffusivity: tuple[float, float, float] = (0.2, 0.2, 0.01)
    """Eddy diffusivities (K_x, K_y, K_z) of the random walk (m^2/s): each step adds a
    zero-mean displacement of variance 2 K dt per axis."""
    domain: tuple[tuple[float, float], tuple[float, float], tuple[float, float]] = (
        (-50.0, 550.0),
        (-300.0, 300.0),
        (-30.0, 0.0),
    )
    """Box ((xmin, xmax), (ymin, ymax), (zmin, zmax)) in world metres; particles leaving it are removed."""
    max_particles: int = 200_000
    """Hard cap on live particles; past it the oldest are dropped (counted and warned), never the source."""
    max_age: float = 3600.0
    """Particles older than this are removed (s)."""
    query_radius_m: float = 1.0
    """Radius of the spherical sensing volume of :meth:`LagrangianPlume.concentration` (m);
    also the cell size of the spatial hash for the sphere kernel."""
    sensing_kernel: str = "sphere"
    """What the plume's ``sample(points)`` (a sensor's reading) is. ``'sphere'``: the tracer
    mass within ``query_radius_m`` of the point over the sphere's volume, a top-hat average.
    ``'gaussian'``: every particle carries its tracer as a Gaussian puff of standard deviation
    ``puff_sigma_m`` and the reading is the sum of the puffs at the point (the filament/puff
    model of Farrell, Murlis, Long, Li and Carde 2002): a continuous field with a real
    gradient at the 0.2 m scale of the sensor pair, patchy and intermittent at the plume's."""
    puff_sigma_m: float = 0.5
    """Standard deviation of each particle's puff for the gaussian kernel (m). The puff adds
    puff_sigma_m**2 to the variance of the time-averaged plume across each axis."""
    puff_cutoff_sigmas: float = 3.0
    """Puffs are truncated at this many standard deviations (the spatial hash's cell size is
    then that radius) and renormalised, so that each still carries the particle's mass."""
    vertical_boundary: str = "absorb"
    """What the surface and the seabed do to a particle that crosses them: ``'absorb'`` removes
    it (particles that leave the domain are removed), ``'reflect'`` mirrors it
    back (tracer conserved)."""
    buoyancy_flux_m4ps3: float = 0.0
    """Source buoyancy flux F0 = g' w b^2 pi (m^4/s^3) of a buoyant (hydrothermal) source; 0 turns the rise off."""
    entrainment_coefficient: float = 0.1
    """Top-hat entrainment coefficient alpha of the buoyant rise (Morton, Taylor and Turner 1956)."""
    rise_height_m: float = 10.0
    """Height above the source at which buoyant particles stop rising: the neutral-buoyancy
    level, set by the ambient stratification (m). Used only when the buoyancy flux is > 0."""
    update_interval_s: float = 0.0
    """Particles move when at least this much time has accumulated (s); 0 moves them on every
    step. A host on a 0.1 s clock may set e.g. 0.5 s to save time; the clock stays exact."""
    parallel_min_particles: int = 100_000
    """Below this many particles the step runs on the calling thread only: starting a parallel
    region costs more than it saves for a small plume (on the shared 2-core CI machine, about a
    millisecond). The result is the same either way."""

    def validate(self):
        """Check every field; called when the config is built.

        Raises:
            ConfigError: a value out of range, naming the field, the value and what is allowed.
        """
        check_vector(self, "source", self.source, 3)
        check_nonnegative(self, "source_diameter", self.source_diameter)
        check_positive(self, "release_rate", self.release_rate)
        check_positive(self, "source_strength_gps", self.source_strength_gps)
        check_vector(self, "diffusivity", self.diffusivity, 3, nonnegative=True)
        check_pair_tuple(self, "domain", self.domain, 3, "xyz")
        box = np.asarray(self.domain, dtype=float)
        src = np.asarray(self.source, dtype=float)
        radius = 0.5 * self.source_diameter
        if np.any(src - radius <= box[:, 0]) or np.any(src + radius >= box[:, 1]):
            raise ConfigError(
                field_name(self, "source"),
                self.source,
                f"must lie inside domain {self.domain} with its diameter {radius * 2:g} m",
            )
        check_int(self, "max_particles", self.max_particles, 1, 2**31 - 1)
        check_positive(self, "max_age", self.max_age)
        check_positive(self, "query_radius_m", self.query_radius_m)
        check_choice(self, "sensing_kernel", self.sensing_kernel, ("sphere", "gaussian"))
        check_positive(self, "puff_sigma_m", self.puff_sigma_m)
        check_range(self, "puff_cutoff_sigmas", self.puff_cutoff_sigmas, 1.0, 10.0)
        # The spatial hash packs cell indices into 21-bit fields (plumesim.fields._plume_kernels.CELL_OFFSET).
        if np.max(np.abs(box)) / self.hash_cell_m >= 2**20 - 1:
            sphere = self.sensing_kernel == "sphere"
            field = "query_radius_m" if sphere else "puff_sigma_m"
            raise ConfigError(
                field_name(self, field),
                getattr(self, field),
                ("must be" if sphere else "times puff_cutoff_sigmas must be")
                + f" > max|domain| / (2**20 - 1) = {np.max(np.abs(box)) / (2**20 - 1):g} m for the spatial hash",
            )
        check_choice(self, "vertical_boundary", self.vertical_boundary, ("absorb", "reflect"))
        check_nonnegative(self, "buoyancy_flux_m4ps3", self.buoyancy_flux_m4ps3)
        check_range(self, "entrainment_coefficient", self.entrainment_coefficient, 0.0, 1.0, low_open=True)
        check_positive(self, "rise_height_m", self.rise_height_m)
        if self.buoyancy_flux_m4ps3 > 0 and src[2] + self.rise_height_m >= box[2, 1]:
            raise ConfigError(
                field_name(self, "rise_height_m"),
                self.rise_height_m,
                f"must keep the rise below the domain top: source z + rise < {box[2, 1]:g} m",
            )
        check_nonnegative(self, "update_interval_s", self.update_interval_s)
        check_int(self, "parallel_min_particles", self.parallel_min_particles, 0)

    @property
    def particle_mass_g(self) -> float:
        """Tracer mass carried by one particle (g)."""
        return self.source_strength_gps / self.release_rate

    @property
    def puff_cutoff_m(self) -> float:
        """Radius at which the gaussian kernel's puffs are truncated (m)."""
        return self.puff_cutoff_sigmas * self.puff_sigma_m

    @property
    def hash_cell_m(self) -> float:
        """Cell size of the spatial hash (m): the radius the sensing kernel reaches."""
        return self.query_radius_m if self.sensing_kernel == "sphere" else self.puff_cutoff_m
