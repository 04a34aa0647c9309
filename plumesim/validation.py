"""Configuration: frozen, keyword-only dataclasses and their validation.

Every configurable part of plumesim is described by a ``@config`` dataclass whose
field docstrings (the string under each field) give the meaning and the unit. A config validates itself when it
is built, so an invalid one never exists; ``validate()`` raises :class:`ConfigError`
naming the field, the offending value and what is allowed.

Conventions (DESIGN.md): SI units, angles in radians inside the code; a field that a
user writes in degrees says so in its name (``theta_tr_deg``).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Iterable

import numpy as np

__all__ = [
    "ConfigError",
    "config",
    "check_finite",
    "check_positive",
    "check_nonnegative",
    "check_range",
    "check_int",
    "check_vector",
    "check_choice",
    "check_interval",
    "check_seed",
    "SEED_MAX",
]

SEED_MAX = 2**32 - 1
"""The largest seed: numpy's SeedSequence and the scenario streams take seeds in [0, 2**32 - 1]."""


class ConfigError(ValueError):
    """An invalid configuration value.

    The message always names the field, the value and what is allowed, e.g.
    ``PlumeConfig.release_rate = -1.0: must be > 0``.
    """

    def __init__(self, field: str, value: Any, allowed: str):
        self.field = field
        self.value = value
        self.allowed = allowed
        super().__init__(f"{field} = {value!r}: {allowed}")


def config(cls):
    """Decorator: a frozen, keyword-only dataclass that validates itself on creation.

    The class defines ``validate(self)``; it is called from ``__post_init__``.
    """
    user_post_init = getattr(cls, "__post_init__", None)

    def __post_init__(self):
        if user_post_init is not None:
            user_post_init(self)
        self.validate()

    cls.__post_init__ = __post_init__
    if not hasattr(cls, "validate"):
        cls.validate = lambda self: None
    return dataclasses.dataclass(frozen=True, kw_only=True)(cls)


def _name(owner: Any, field: str) -> str:
    cls = owner if isinstance(owner, str) else type(owner).__name__
    return f"{cls}.{field}"


def check_finite(owner: Any, field: str, value: float) -> None:
    """Raise unless ``value`` is a finite real number."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ConfigError(_name(owner, field), value, "must be a real number")
    if not math.isfinite(float(value)):
        raise ConfigError(_name(owner, field), value, "must be finite")


def check_positive(owner: Any, field: str, value: float) -> None:
    """Raise unless ``value`` is finite and > 0."""
    check_finite(owner, field, value)
    if not value > 0:
        raise ConfigError(_name(owner, field), value, "must be > 0")


def check_nonnegative(owner: Any, field: str, value: float) -> None:
    """Raise unless ``value`` is finite and >= 0."""
    check_finite(owner, field, value)
    if not value >= 0:
        raise ConfigError(_name(owner, field), value, "must be >= 0")


def check_range(
    owner: Any,
    field: str,
    value: float,
    low: float | None = None,
    high: float | None = None,
    *,
    low_open: bool = False,
    high_open: bool = False,
) -> None:
    """Raise unless ``low <= value <= high`` (open ends where asked)."""
    check_finite(owner, field, value)
    lo_ok = low is None or (value > low if low_open else value >= low)
    hi_ok = high is None or (value < high if high_open else value <= high)
    if not (lo_ok and hi_ok):
        lb = "(" if low_open else "["
        rb = ")" if high_open else "]"
        lo = "-inf" if low is None else f"{low:g}"
        hi = "inf" if high is None else f"{high:g}"
        raise ConfigError(_name(owner, field), value, f"must be in {lb}{lo}, {hi}{rb}")


def check_int(owner: Any, field: str, value: int, low: int | None = None, high: int | None = None) -> None:
    """Raise unless ``value`` is an integer in ``[low, high]``."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ConfigError(_name(owner, field), value, "must be an integer")
    if (low is not None and value < low) or (high is not None and value > high):
        lo = "-inf" if low is None else str(low)
        hi = "inf" if high is None else str(high)
        raise ConfigError(_name(owner, field), value, f"must be an integer in [{lo}, {hi}]")


def check_vector(owner: Any, field: str, value: Iterable[float], length: int, *, nonnegative: bool = False) -> None:
    """Raise unless ``value`` is a sequence of ``length`` finite numbers (>= 0 if asked)."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError(_name(owner, field), value, f"must be {length} real numbers") from None
    if arr.shape != (length,):
        raise ConfigError(_name(owner, field), value, f"must be {length} real numbers")
    if not np.all(np.isfinite(arr)):
        raise ConfigError(_name(owner, field), value, "must be finite")
    if nonnegative and np.any(arr < 0):
        raise ConfigError(_name(owner, field), value, "must be >= 0 in every component")


def check_seed(owner: Any, field: str, value: Any) -> None:
    """Raise unless ``value`` is an integer seed in ``[0, SEED_MAX]``."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ConfigError(_name(owner, field), value, f"must be an integer seed in [0, {SEED_MAX}]")
    if not 0 <= int(value) <= SEED_MAX:
        raise ConfigError(_name(owner, field), value, f"must be an integer seed in [0, {SEED_MAX}]")


def check_interval(owner: Any, field: str, value: tuple[float, float]) -> None:
    """Raise unless ``value`` is ``(low, high)`` with finite ``low < high``."""
    check_vector(owner, field, value, 2)
    if not value[0] < value[1]:
        raise ConfigError(_name(owner, field), value, "must be (low, high) with low < high")


def check_choice(owner: Any, field: str, value: Any, choices: Iterable[Any]) -> None:
    """Raise unless ``value`` is one of ``choices``."""
    choices = tuple(choices)
    if value not in choices:
        raise ConfigError(_name(owner, field), value, f"must be one of {', '.join(map(repr, choices))}")


# ---------------------------------------------------------------------------------------
# Fields: current, plume, chemical sensors
# ---------------------------------------------------------------------------------------


def _check_pair_tuple(owner: Any, field: str, value: Any, length: int, names: str) -> None:
    """Raise unless ``value`` is ``length`` (low, high) intervals with low < high, one per axis in ``names``."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        arr = None
    pattern = ", ".join(f"({a}min, {a}max)" for a in names)
    if arr is None or arr.shape != (length, 2):
        raise ConfigError(_name(owner, field), value, f"must be ({pattern})")
    if not np.all(np.isfinite(arr)):
        raise ConfigError(_name(owner, field), value, "must be finite")
    for axis, (low, high) in zip(names, arr):
        if not low < high:
            raise ConfigError(_name(owner, field), value, f"{axis} interval must have low < high")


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
    """Grid spacing along x and y (m); the issue asks for 5-10 m cells."""
    time_step_s: float = 5.0
    """Internal step of the grid (s); the current is held between grid steps (zero-order hold)."""
    warm_up_s: float = 1500.0
    """Time the flow is advanced on reset before its clock starts (s), so that the interior is
    developed: about one crossing of the grid by the mean current."""

    def validate(self):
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
                    _name(self, "cell_size_m"), self.cell_size_m, f"must give at least 4 grid nodes along {field}"
                )
        check_positive(self, "time_step_s", self.time_step_s)
        # Explicit diffusion is stable while dt * (0.5 Kx/dx^2 + 0.5 Ky/dy^2) <= 1/2.
        kx, ky = self.diffusivity_m2ps
        rate = (kx + ky) / self.cell_size_m**2
        if rate > 0 and self.time_step_s > 1.0 / rate:
            raise ConfigError(
                _name(self, "time_step_s"),
                self.time_step_s,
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
        """
        return cls(**{**_MEANDER, **overrides})

    @classmethod
    def dynamic(cls, **overrides) -> "MeanderingFlowConfig":
        """Preset for the paper's dynamic plume "whose location changes rapidly" (section IV, Fig. 10).

        Corner perturbations of 0.14 m/s with a 25 s integral time scale: the plume's location
        and shape change within the time the vehicle crosses it.
        """
        return cls(**{**_DYNAMIC, **overrides})

    @classmethod
    def preset(cls, name: str, **overrides) -> "MeanderingFlowConfig":
        """The preset called ``name`` (``'meander'`` or ``'dynamic'``)."""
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
    it (the issue's rule: particles that leave the domain are removed), ``'reflect'`` mirrors it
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
        check_vector(self, "source", self.source, 3)
        check_nonnegative(self, "source_diameter", self.source_diameter)
        check_positive(self, "release_rate", self.release_rate)
        check_positive(self, "source_strength_gps", self.source_strength_gps)
        check_vector(self, "diffusivity", self.diffusivity, 3, nonnegative=True)
        _check_pair_tuple(self, "domain", self.domain, 3, "xyz")
        box = np.asarray(self.domain, dtype=float)
        src = np.asarray(self.source, dtype=float)
        radius = 0.5 * self.source_diameter
        if np.any(src - radius <= box[:, 0]) or np.any(src + radius >= box[:, 1]):
            raise ConfigError(
                _name(self, "source"), self.source, f"must lie inside domain {self.domain} with its diameter {radius * 2:g} m"
            )
        check_int(self, "max_particles", self.max_particles, 1, 2**31 - 1)
        check_positive(self, "max_age", self.max_age)
        check_positive(self, "query_radius_m", self.query_radius_m)
        check_choice(self, "sensing_kernel", self.sensing_kernel, ("sphere", "gaussian"))
        check_positive(self, "puff_sigma_m", self.puff_sigma_m)
        check_range(self, "puff_cutoff_sigmas", self.puff_cutoff_sigmas, 1.0, 10.0)
        # The spatial hash packs cell indices into 21-bit fields (plumesim._plume_kernels.CELL_OFFSET).
        if np.max(np.abs(box)) / self.hash_cell_m >= 2**20 - 1:
            sphere = self.sensing_kernel == "sphere"
            field = "query_radius_m" if sphere else "puff_sigma_m"
            raise ConfigError(
                _name(self, field),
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
                _name(self, "rise_height_m"),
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


@config
class SensorConfig:
    """A pair of chemical sensors on the vehicle's nose (paper section IV: 0.2 m apart, 10 Hz).

    A reading is the plume concentration in the sensing volume plus Gaussian noise, clipped
    to [0, saturation]; a sensor detects when its reading exceeds the threshold.
    """

    rate_hz: float = 10.0
    """Sampling frequency f of both sensors (Hz); paper section IV."""
    separation_m: float = 0.2
    """Distance between the left and the right sensor, across the nose (m); paper section IV."""
    nose_offset_m: float = 0.58
    """Distance from the vehicle's reference point (its centre of buoyancy) forward to the
    sensors on the nose (m): Prestero (2001) Table A.3 puts the CB 0.611 m behind the nose tip;
    the sensors sit 3 cm behind the tip. The MJCF's chem_left / chem_right sites use this value."""
    sensing_radius_m: float | None = None
    """Radius of the sensing volume (m); ``None`` uses the plume's own query radius."""
    threshold_gpm3: float = 0.0
    """A sensor detects when its reading is above this (g/m^3); 0 means any tracer at all."""
    noise_std_gpm3: float = 0.0
    """Standard deviation of the additive Gaussian noise on each reading (g/m^3)."""
    saturation_gpm3: float | None = None
    """Highest reading a sensor can give (g/m^3); ``None`` for no saturation."""

    def validate(self):
        check_positive(self, "rate_hz", self.rate_hz)
        check_positive(self, "separation_m", self.separation_m)
        check_finite(self, "nose_offset_m", self.nose_offset_m)
        if self.sensing_radius_m is not None:
            check_positive(self, "sensing_radius_m", self.sensing_radius_m)
        check_nonnegative(self, "threshold_gpm3", self.threshold_gpm3)
        check_nonnegative(self, "noise_std_gpm3", self.noise_std_gpm3)
        if self.saturation_gpm3 is not None:
            check_positive(self, "saturation_gpm3", self.saturation_gpm3)
            if self.saturation_gpm3 <= self.threshold_gpm3:
                raise ConfigError(
                    _name(self, "saturation_gpm3"), self.saturation_gpm3, f"must be > threshold_gpm3 = {self.threshold_gpm3!r}"
                )


# ---------------------------------------------------------------------------------------
# Vehicle, autopilots, guidance
# ---------------------------------------------------------------------------------------


HYDRODYNAMICS_MODELS = ("prestero", "mujoco")


@config
class VehicleConfig:
    """The REMUS 100 model as built for MuJoCo: geometry choices, actuators and the physics step.

    Deflection limit: Prestero (2001) fixes none; re-implementations use 13.6, 15, 20 or 30 deg
    (remus100_prestero.md). 20 deg is taken so that the manoeuvring validation's 20 deg zigzag
    rudder (vehicle issue, section 3) is reachable; the validation's feedback laws clip at 15 deg.
    Maximum thrust: Xuu * (2.57 m/s)^2 = 10.7 N, the REMUS 100's 5 kn top speed.
    """

    sensor_separation_m: float = 0.2
    """Distance between chem_left and chem_right (m); Tian et al. 2015, section IV: 0.2 m."""
    hydrodynamics: str = "prestero"
    """'prestero' (Prestero 2001 6-DOF kernel, default) or 'mujoco' (MuJoCo's ellipsoid fluid model)."""
    timestep_s: float = 0.01
    """MuJoCo physics step (s); the hydrodynamics kernel runs before each (README, 'Time step')."""
    control_period_s: float = 0.1
    """Control/planning cycle (s); Tian et al. 2015, section IV: 0.1 s. A whole number of timesteps."""
    max_fin_deg: float = 20.0
    """Mechanical fin deflection limit (deg): actuator ctrl 1 = this deflection."""
    fin_time_constant_s: float = 0.1
    """First-order servo lag of the fins (s), MuJoCo position-actuator timeconst (Prestero 2001)."""
    max_thrust_n: float = 10.7
    """Propeller thrust at ctrl 1 (N); negative ctrl reverses it."""

    def validate(self):
        check_range(self, "sensor_separation_m", self.sensor_separation_m, 0.01, 2.0)
        check_choice(self, "hydrodynamics", self.hydrodynamics, HYDRODYNAMICS_MODELS)
        check_range(self, "timestep_s", self.timestep_s, 0.0005, 0.02)
        check_range(self, "control_period_s", self.control_period_s, 0.01, 1.0)
        ratio = self.control_period_s / self.timestep_s
        if abs(ratio - round(ratio)) > 1e-9 * ratio:
            raise ConfigError(
                "VehicleConfig.control_period_s",
                self.control_period_s,
                f"must be a whole multiple of timestep_s = {self.timestep_s}",
            )
        check_range(self, "max_fin_deg", self.max_fin_deg, 0.0, 45.0, low_open=True)
        check_range(self, "fin_time_constant_s", self.fin_time_constant_s, 0.0, 1.0, low_open=True)
        check_positive(self, "max_thrust_n", self.max_thrust_n)

    @property
    def substeps(self) -> int:
        """Physics steps per control step."""
        return int(round(self.control_period_s / self.timestep_s))


@config
class PresteroConfig:
    """Prestero's (2001) REMUS 100 model: mass properties and hydrodynamic coefficients.

    NED body frame (x forward, y starboard, z down), origin at the centre of buoyancy, SI units.
    Table numbers are the thesis's; the values and the choices among disputed ones follow
    reference/remus100_prestero.md ("use" notes): Yvv = -131, Nrr as printed, the combined
    coefficients of table B.1 (Yuv, Yur, Muw, Muq, ...). Names are Prestero's symbols.
    """

    mass_kg: float = 30.4791
    """Dry mass m (kg), table A.4; the weight is m g = 299 N with g = 9.81 m/s^2."""
    buoyancy_n: float = 306.0
    """Buoyancy B (N), thesis text: slightly positive, the vehicle rises when stopped."""
    zg_m: float = 0.0196
    """CG below the CB (m, NED z), table A.4: the roll and pitch righting arm."""
    Ixx: float = 0.177
    """Roll inertia about the origin (kg m^2), table A.4."""
    Iyy: float = 3.45
    """Pitch inertia about the origin (kg m^2), table A.4."""
    Izz: float = 3.45
    """Yaw inertia about the origin (kg m^2), table A.4."""
    Xudot: float = -0.93
    """Added mass (kg), table C.5."""
    Yvdot: float = -35.5
    """Added mass (kg), table C.5."""
    Zwdot: float = -35.5
    """Added mass (kg), table C.5."""
    Yrdot: float = 1.93
    """Added mass (kg m/rad), table C.5."""
    Zqdot: float = -1.93
    """Added mass (kg m/rad), table C.5."""
    Kpdot: float = -0.0704
    """Added inertia (kg m^2/rad), table C.5."""
    Mwdot: float = -1.93
    """Added mass (kg m), table C.5."""
    Mqdot: float = -4.88
    """Added inertia (kg m^2/rad), table C.5."""
    Nvdot: float = 1.93
    """Added mass (kg m), table C.5."""
    Nrdot: float = -4.88
    """Added inertia (kg m^2/rad), table C.5."""
    Xuu: float = -1.62
    """Axial drag (kg/m), table C.1."""
    Yvv: float = -131.0
    """Cross-flow drag (kg/m), table C.2 (the printed -1.31e3 is a typo)."""
    Zww: float = -131.0
    """Cross-flow drag (kg/m), table C.2."""
    Yrr: float = 0.632
    """Cross-flow drag (kg m/rad^2), table C.2."""
    Zqq: float = -0.632
    """Cross-flow drag (kg m/rad^2), table C.2."""
    Mww: float = 3.18
    """Cross-flow drag moment (kg), table C.2."""
    Nvv: float = -3.18
    """Cross-flow drag moment (kg), table C.2."""
    Mqq: float = -188.0
    """Cross-flow drag moment (kg m^2/rad^2), table C.2, as printed."""
    Nrr: float = -94.0
    """Cross-flow drag moment (kg m^2/rad^2), table C.2, as printed."""
    Kpp: float = -0.130
    """Roll drag (kg m^2/rad^2), table C.3."""
    Xwq: float = -35.5
    """Added-mass cross term (kg/rad), table C.6."""
    Xqq: float = -1.93
    """Added-mass cross term (kg m/rad), table C.6."""
    Xvr: float = 35.5
    """Added-mass cross term (kg/rad), table C.6."""
    Xrr: float = -1.93
    """Added-mass cross term (kg m/rad), table C.6."""
    Yuv: float = -28.6
    """Body lift (kg/m), table B.1 combined coefficient."""
    Yur: float = 5.22
    """Added mass + fin lift (kg/rad), table B.1."""
    Ywp: float = 35.5
    """Added-mass cross term (kg/rad), table C.6."""
    Ypq: float = 1.93
    """Added-mass cross term (kg m/rad), table C.6."""
    Zuw: float = -28.6
    """Body lift (kg/m), table B.1."""
    Zuq: float = -5.22
    """Added mass + fin lift (kg/rad), table B.1."""
    Zvp: float = -35.5
    """Added-mass cross term (kg/rad), table C.6."""
    Zrp: float = 1.93
    """Added-mass cross term (kg/rad), table C.6."""
    Muw: float = 24.0
    """Added mass + fin + body-lift moment (kg), table B.1."""
    Muq: float = -2.00
    """Added mass + fin (kg m/rad), table B.1."""
    Mvp: float = -1.93
    """Added-mass cross term (kg m/rad), table C.6."""
    Mrp: float = 4.86
    """Added-mass cross term (kg m^2/rad^2), table B.1."""
    Nuv: float = -24.0
    """Added mass + fin + body-lift moment (kg), table B.1."""
    Nur: float = -2.00
    """Added mass + fin (kg m/rad), table B.1."""
    Nwp: float = -1.93
    """Added-mass cross term (kg m/rad), table C.6."""
    Npq: float = -4.86
    """Added-mass cross term (kg m^2/rad^2), table B.1."""
    Yuudr: float = 9.64
    """Rudder lift (kg/(m rad)), table C.10."""
    Zuuds: float = -9.64
    """Stern-plane lift (kg/(m rad)), table C.10."""
    Muuds: float = -6.15
    """Stern-plane moment (kg/rad), table C.10: positive delta_s pitches the nose down."""
    Nuudr: float = -6.15
    """Rudder moment (kg/rad), table C.10: positive delta_r yaws the nose to port."""
    prop_roll_ratio_m: float = -0.543 / 3.86
    """Propeller roll torque per newton of thrust, Kprop / Xprop (m), table C.9."""
    thrust_per_rpm2: float = 1.5698e-4
    """Thrust per (rad/s)^2 of propeller speed (N s^2), the rpm model of re-implementations; only
    spins the propeller geom in the videos."""
    free_surface: bool = True
    """Model the sea surface at z = 0 (README, "The sea surface"): buoyancy, hydrodynamic forces,
    added mass and thrust scale with the submerged part of the hull. Fully submerged, the forces
    are exactly Prestero's; False gives his model everywhere (a vehicle that flies out of the sea)."""
    hull_stations: int = 40
    """Slices of the Myring hull (plumesim.hull, Prestero table 2.1) integrated for its submerged
    volume near the surface: with 40 slices of 3.3 cm the floating draft (CB 82.6 mm below the
    water line) is within 0.01 mm of a 2000-slice integration, 0.05 mm at 17 deg of pitch."""
    propeller_radius_m: float = 0.076
    """Propeller tip radius (m), the MJCF's blades: the thrust scales with the submerged part of this disc."""

    def validate(self):
        for f in dataclasses.fields(self):
            if f.name in ("free_surface", "hull_stations"):
                continue
            check_finite(self, f.name, getattr(self, f.name))
        if not isinstance(self.free_surface, (bool, np.bool_)):
            raise ConfigError("PresteroConfig.free_surface", self.free_surface, "must be True or False")
        check_int(self, "hull_stations", self.hull_stations, 8, 2000)
        check_positive(self, "propeller_radius_m", self.propeller_radius_m)
        for name in ("mass_kg", "buoyancy_n", "Ixx", "Iyy", "Izz", "thrust_per_rpm2"):
            check_positive(self, name, getattr(self, name))
        # The full mass matrix M_RB - M_A must stay positive definite (Prestero eq. 3.?).
        for name in ("Xudot", "Yvdot", "Zwdot", "Kpdot", "Mqdot", "Nrdot"):
            check_range(self, name, getattr(self, name), None, 0.0)
        for name in ("Xuu", "Yvv", "Zww", "Kpp", "Mqq", "Nrr"):
            check_range(self, name, getattr(self, name), None, 0.0)


@config
class MujocoFluidConfig:
    """Coefficients of MuJoCo's ellipsoid fluid model for the 'mujoco' hydrodynamics alternative.

    ``fluidcoef`` = (blunt drag, slender drag, angular drag, Kutta lift, Magnus lift) per geom
    (MuJoCo documentation, "Ellipsoid model"). The hull's are fitted so that the model's axial and
    cross-flow drag equal Prestero's Xuu and Yvv at 2 m/s and its lift at 2 deg incidence equals
    Yuv; each fin's Kutta lift so that a pair gives Yuudr; see plumesim.vehicle.fit_mujoco_fluid,
    which computes them, and README.md for the figures.
    """

    density_kg_m3: float = 1025.0
    """Sea-water density (kg/m^3)."""
    hull_fluidcoef: tuple = (0.0551613, 0.0, 2.90611, 0.0411678, 0.0)
    """(blunt, slender, angular, Kutta, Magnus) of the hull ellipsoid, from fit_mujoco_fluid()."""
    fin_fluidcoef: tuple = (0.0, 0.0, 0.0, 0.637872, 0.0)
    """(blunt, slender, angular, Kutta, Magnus) of each fin ellipsoid, from fit_mujoco_fluid()."""

    def validate(self):
        check_positive(self, "density_kg_m3", self.density_kg_m3)
        check_vector(self, "hull_fluidcoef", self.hull_fluidcoef, 5, nonnegative=True)
        check_vector(self, "fin_fluidcoef", self.fin_fluidcoef, 5, nonnegative=True)


@config
class AutopilotConfig:
    """Speed, heading and depth autopilots (plumesim.control.Autopilot); gains in SI, angles in rad.

    The paper does not give its controllers (Tian et al. 2015 only say the vehicle keeps 2.0 m/s
    through a path-following law); these are PI/PID loops tuned on the MuJoCo vehicle at 2.0 m/s
    (README 'Autopilots' gives the measured step responses).
    """

    speed_kp: float = 8.0
    """Thrust per m/s of speed error (N s/m), on top of the drag feed-forward."""
    speed_ki: float = 2.0
    """Thrust per m of integrated speed error (N/m)."""
    drag_feedforward_kg_m: float = 1.62
    """Feed-forward thrust = this * u_ref^2 (kg/m), Prestero's -Xuu."""
    heading_kp: float = 1.2
    """Rudder per rad of heading error (rad/rad)."""
    heading_kd: float = 1.6
    """Rudder per rad/s of yaw rate (rad s/rad): damps the Munk-moment yaw instability."""
    heading_ki: float = 0.02
    """Rudder per rad s of integrated heading error (rad/(rad s))."""
    heading_integral_limit_rad: float = 0.1
    """Bound on the heading integrator's rudder contribution (rad): anti-windup."""
    depth_kp: float = 0.15
    """Pitch reference per m of depth error (rad/m)."""
    depth_ki: float = 0.01
    """Pitch reference per m s of integrated depth error (rad/(m s)); trims the net buoyancy."""
    depth_integral_limit_rad: float = 0.15
    """Bound on the depth integrator's pitch contribution (rad): anti-windup."""
    max_pitch_deg: float = 20.0
    """Largest pitch reference the depth loop commands (deg)."""
    pitch_kp: float = 2.0
    """Stern plane per rad of pitch error (rad/rad)."""
    pitch_kd: float = 1.0
    """Stern plane per rad/s of pitch rate (rad s/rad)."""
    fin_limit_deg: float = 15.0
    """Deflection the autopilots use at most (deg), within VehicleConfig.max_fin_deg."""
    max_turn_rate_deg_s: float | None = 12.0
    """Slew-rate limit of the heading reference (deg/s): the heading loop tracks a reference that
    turns toward the guidance's at most this fast, with that rate fed forward; None: no limit.
    The paper flies at a constant 2.0 m/s (section IV). Without a limit the Prestero REMUS turns at
    up to 24 deg/s and sheds speed to 1.48 m/s in a 180 deg turn; at 12 deg/s (a 19 m circle at
    2 m/s) it keeps 1.88 m/s (measured: README, 'Autopilots'). Without the limit the tight,
    slow turns also trapped the dual-sensor planner in Track-In/Track-Out loops over the
    source (README, 'Missions')."""

    def validate(self):
        for f in dataclasses.fields(self):
            if f.name != "max_turn_rate_deg_s":
                check_nonnegative(self, f.name, getattr(self, f.name))
        if self.max_turn_rate_deg_s is not None:
            check_positive(self, "max_turn_rate_deg_s", self.max_turn_rate_deg_s)
        check_range(self, "max_pitch_deg", self.max_pitch_deg, 0.0, 45.0, low_open=True)
        check_range(self, "fin_limit_deg", self.fin_limit_deg, 0.0, 45.0, low_open=True)


@config
class GuidanceConfig:
    """Integral line-of-sight path following (Borhaug, Pavlov and Pettersen 2008; Fossen 2011, ch. 10).

    The desired heading is ``alpha - atan((e + kappa * e_int) / lookahead_m)`` for a line of
    direction ``alpha`` and cross-track error ``e`` (positive left of the line); the integral
    state obeys ``de_int/dt = lookahead_m * e / (lookahead_m**2 + (e + kappa * e_int)**2)``, so a
    steady current is compensated by a crab angle and the course over ground converges to ``alpha``.
    """

    lookahead_m: float = 8.0
    """Lookahead distance Delta (m): smaller turns onto the line harder."""
    kappa: float = 0.6
    """Integral gain (dimensionless); 0 gives plain (proportional) LOS."""
    integral_limit_m: float = 60.0
    """Bound on kappa * e_int (m), an anti-windup limit on the compensable crab angle."""
    acceptance_radius_m: float = 4.0
    """A polygon leg is complete when the vehicle is this close to its end, or past it (m)."""
    anchor_heading_tolerance_deg: float = 5.0
    """A line without a start is anchored at the vehicle once its heading is within this of the
    line's course (direction less the learnt crab angle) (deg). 5 deg: the heading autopilots
    settle to it in about a second after a turn (a REMUS 100 overshoots a 90 deg step by about
    5 deg), and a residual 5 deg error displaces the track by well under a metre."""

    def validate(self):
        check_positive(self, "lookahead_m", self.lookahead_m)
        check_nonnegative(self, "kappa", self.kappa)
        check_positive(self, "integral_limit_m", self.integral_limit_m)
        check_positive(self, "acceptance_radius_m", self.acceptance_radius_m)
        check_range(self, "anchor_heading_tolerance_deg", self.anchor_heading_tolerance_deg, 0.0, 90.0, low_open=True)


# ---------------------------------------------------------------------------------------
# Rendering: mission videos (plumesim/render.py, plumesim/video.py)
# ---------------------------------------------------------------------------------------


RENDER_VIEWS = ("composite", "overview", "chase", "topdown")
"""The views a mission video can show: the three MJCF cameras, or all three side by side."""
PARTICLE_COLOURINGS = ("concentration", "age")


@config
class RenderConfig:
    """What a mission frame shows and how (issue 6): size, view, plume particles, trail, markers, HUD.

    The sizes are per view because one world size cannot suit both: the overview shows 500 m in
    a few hundred pixels (a particle must be about a metre to cover two pixels), the chase camera
    a few metres around the vehicle (a metre-wide particle would hide it).
    """

    width_px: int = 1280
    """Frame width (px); even, for H.264's 4:2:0 chroma."""
    height_px: int = 720
    """Frame height (px); even. The composite puts the square overview (height x height) on the
    left and the chase (top) and top-down (bottom) views in the column to its right."""
    view: str = "composite"
    """One of RENDER_VIEWS."""
    draw_plume: bool = True
    """Draw the plume's particles (off: the scene without them, e.g. to see what they add)."""
    max_particles_overview: int = 5000
    """Particles drawn in the overview, a fixed random subsample of the whole plume (count)."""
    max_particles_local: int = 3000
    """Particles drawn in each following view (chase, top-down), from those within
    ``local_radius_m`` of the vehicle (count)."""
    local_radius_m: float = 45.0
    """Radius around the vehicle from which the following views draw their particles (m)."""
    particle_colour_by: str = "concentration"
    """'concentration': the tracer concentration a chemical sensor would read at the particle (the
    scenario's sensing radius), on the HUD bars' log scale, so colour means reading; 'age': time
    since release, over ``age_range_s``."""
    colour_range_gpm3: tuple[float, float] = (1e-4, 0.3)
    """Log colour scale of concentrations, shared by the particles and the HUD sensor bars
    (g/m^3): in the straight plume one particle in a 2 m sensing sphere reads 3e-4, the core near
    the source about 0.3."""
    age_range_s: tuple[float, float] = (0.0, 1200.0)
    """Colour scale of particle ages for ``particle_colour_by='age'`` (s)."""
    particle_radius_overview_m: float = 0.9
    """Particle radius in the overview (m): about two pixels at 720 px over the 530 m view."""
    particle_radius_topdown_m: float = 0.22
    """Particle radius in the top-down follow view (m)."""
    particle_radius_chase_m: float = 0.05
    """Particle radius in the chase view (m); the vehicle is 0.19 m across."""
    particle_alpha: float = 1.0
    """Particle opacity in (0, 1]; below 1 the particles read as a cloud, and a software renderer
    takes about 30 % longer (MuJoCo sorts and blends transparent geoms)."""
    trail_spacing_m: float = 1.0
    """A trail point is kept every this many metres travelled (m)."""
    trail_max_points: int = 3000
    """Most trail points kept; past it every other point is dropped, so the whole mission stays drawn."""
    detection_spacing_m: float = 2.0
    """A detection marker is kept every this many metres along the path while detecting (m)."""
    max_detections: int = 1500
    """Most detection markers kept (count); past it every other one is dropped."""
    msaa_samples: int | None = None
    """Multisample anti-aliasing samples of the off-screen buffer; None: 4 on a GPU, 0 on a
    software renderer (llvmpipe takes about three times as long per frame with 4)."""
    sphere_slices: int = 8
    """Slices (and half as many stacks, at least 4) of MuJoCo's built-in sphere mesh: the
    model's 28 x 16 costs a software renderer most of its time once thousands of particles are
    drawn, and particles a few pixels wide show no facets at 8."""
    fog: bool = True
    """Underwater fog in the chase view (from 30 m to 150 m)."""
    hud: bool = True
    """Overlay the heads-up display: time, behaviour, sensor bars, CL_dir, distance to source."""

    def validate(self):
        for name in ("width_px", "height_px"):
            value = getattr(self, name)
            check_int(self, name, value, 16, 8192)
            if value % 2:
                raise ConfigError(_name(self, name), value, "must be even (H.264 4:2:0 needs even frame sizes)")
        check_choice(self, "view", self.view, RENDER_VIEWS)
        if self.view == "composite" and self.width_px < self.height_px + 16:
            raise ConfigError(
                _name(self, "width_px"), self.width_px, f"must be >= height_px + 16 = {self.height_px + 16} for the composite view"
            )
        check_int(self, "max_particles_overview", self.max_particles_overview, 0, 100_000)
        check_int(self, "max_particles_local", self.max_particles_local, 0, 100_000)
        check_positive(self, "local_radius_m", self.local_radius_m)
        check_choice(self, "particle_colour_by", self.particle_colour_by, PARTICLE_COLOURINGS)
        check_interval(self, "colour_range_gpm3", self.colour_range_gpm3)
        if not self.colour_range_gpm3[0] > 0:
            raise ConfigError(_name(self, "colour_range_gpm3"), self.colour_range_gpm3, "must be > 0 (a log scale)")
        check_interval(self, "age_range_s", self.age_range_s)
        for name in ("particle_radius_overview_m", "particle_radius_topdown_m", "particle_radius_chase_m"):
            check_positive(self, name, getattr(self, name))
        check_range(self, "particle_alpha", self.particle_alpha, 0.0, 1.0, low_open=True)
        check_positive(self, "trail_spacing_m", self.trail_spacing_m)
        check_int(self, "trail_max_points", self.trail_max_points, 2, 100_000)
        check_positive(self, "detection_spacing_m", self.detection_spacing_m)
        check_int(self, "max_detections", self.max_detections, 2, 100_000)
        if self.msaa_samples is not None:
            check_choice(self, "msaa_samples", self.msaa_samples, (0, 2, 4, 8))
        check_int(self, "sphere_slices", self.sphere_slices, 6, 64)
        for name in ("draw_plume", "fog", "hud"):
            if not isinstance(getattr(self, name), bool):
                raise ConfigError(_name(self, name), getattr(self, name), "must be True or False")


@config
class VideoConfig:
    """When frames are taken and how the video is encoded (issue 6).

    Frame k shows the simulated time ``start_s + k * speedup / fps``: it is rendered after the
    first control step that reaches that time (0.1 s steps; when frames are due faster than the
    steps come, a step's frame is repeated).
    """

    fps: float = 30.0
    """Frames per second of video."""
    speedup: float = 10.0
    """Simulated seconds per second of video: 10 shows the paper's 570-1100 s straight missions in 1-2 min."""
    start_s: float = 0.0
    """Simulated time of the first frame (s)."""
    duration_s: float | None = None
    """Simulated time covered (s); None: to the end of the mission."""
    hold_end_s: float = 3.0
    """Seconds of video the last frame is held (the declaration stays readable)."""
    crf: int = 26
    """x264 constant rate factor: 0 lossless, 51 worst. The moving particles are fine detail: the
    default video of the straight mission (1280 x 720, 70 s) is 38 MB at 26, 50 MB at x264's 23."""
    preset: str = "medium"
    """x264 speed preset."""

    def validate(self):
        check_range(self, "fps", self.fps, 1.0, 240.0)
        check_positive(self, "speedup", self.speedup)
        check_nonnegative(self, "start_s", self.start_s)
        if self.duration_s is not None:
            check_positive(self, "duration_s", self.duration_s)
        check_nonnegative(self, "hold_end_s", self.hold_end_s)
        check_int(self, "crf", self.crf, 0, 51)
        check_choice(self, "preset", self.preset, X264_PRESETS)

    @property
    def frame_interval_s(self) -> float:
        """Simulated seconds between frames."""
        return self.speedup / self.fps


X264_PRESETS = ("ultrafast", "superfast", "veryfast", "faster", "fast", "medium", "slow", "slower", "veryslow")


# ---------------------------------------------------------------------------------------
# Missions
# ---------------------------------------------------------------------------------------
