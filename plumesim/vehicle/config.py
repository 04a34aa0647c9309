"""Configuration of the vehicle: the REMUS 100 model, its hydrodynamics (Prestero or MuJoCo fluid) and its chemical sensors.

Frozen, keyword-only dataclasses validated when built (plumesim.validation).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from plumesim.validation import (
    ConfigError,
    check_choice,
    check_finite,
    check_int,
    check_nonnegative,
    check_positive,
    check_range,
    check_vector,
    config,
    field_name,
)

__all__ = [
    "SensorConfig",
    "VehicleConfig",
    "PresteroConfig",
    "MujocoFluidConfig",
    "HYDRODYNAMICS_MODELS",
    "CONTROL_PERIOD_S",
    "SENSOR_SEPARATION_M",
    "SENSOR_SEPARATION_RANGE_M",
]

CONTROL_PERIOD_S = 0.1
"""The planning and control cycle (s), Tian et al. 2015, section IV: the MuJoCo task's control
step, the policy's and the kinematic harness's step (VehicleConfig.control_period_s)."""
SENSOR_SEPARATION_M = 0.2
"""Distance between the left and the right chemical sensor (m), Tian et al. 2015, section IV."""
SENSOR_SEPARATION_RANGE_M = (0.01, 2.0)
"""The separations the nose can carry (m): the sensor pair's and the MJCF sites' one limit."""


@config
class SensorConfig:
    """A pair of chemical sensors on the vehicle's nose (paper section IV: 0.2 m apart, 10 Hz).

    A reading is the plume concentration in the sensing volume plus Gaussian noise, clipped
    to [0, saturation]; a sensor detects when its reading exceeds the threshold.
    """

    rate_hz: float = 10.0
    """Sampling frequency f of both sensors (Hz); paper section IV."""
    separation_m: float = SENSOR_SEPARATION_M
    """Distance between the left and the right sensor, across the nose (m); paper section IV.
    In [0.01, 2] m (SENSOR_SEPARATION_RANGE_M), the MJCF sites' limit."""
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
        """Check every field; called when the config is built.

        Raises:
            ConfigError: a value out of range, naming the field, the value and what is allowed.
        """
        check_positive(self, "rate_hz", self.rate_hz)
        check_range(self, "separation_m", self.separation_m, *SENSOR_SEPARATION_RANGE_M)
        check_finite(self, "nose_offset_m", self.nose_offset_m)
        if self.sensing_radius_m is not None:
            check_positive(self, "sensing_radius_m", self.sensing_radius_m)
        check_nonnegative(self, "threshold_gpm3", self.threshold_gpm3)
        check_nonnegative(self, "noise_std_gpm3", self.noise_std_gpm3)
        if self.saturation_gpm3 is not None:
            check_positive(self, "saturation_gpm3", self.saturation_gpm3)
            if self.saturation_gpm3 <= self.threshold_gpm3:
                raise ConfigError(
                    field_name(self, "saturation_gpm3"),
                    self.saturation_gpm3,
                    f"must be > threshold_gpm3 = {self.threshold_gpm3!r}",
                )


# ---------------------------------------------------------------------------------------
# Vehicle, autopilots, guidance
# ---------------------------------------------------------------------------------------


HYDRODYNAMICS_MODELS = ("prestero", "mujoco")


@config
class VehicleConfig:
    """The REMUS 100 model as built for MuJoCo: geometry choices, actuators and the physics step.

    Deflection limit: Prestero (2001) fixes none; 20 deg is taken so that the validation's 20 deg
    zigzag rudder is reachable (assets/remus100/README.md, "Disputed values"); the validation's
    feedback laws clip at 15 deg.
    Maximum thrust: -PresteroConfig.Xuu * (2.57 m/s)^2 = 1.62 * 6.6 = 10.7 N, the REMUS 100's 5 kn
    top speed; the scenarios' speed limit is derived back from the two (plumesim.mission.scenarios.MAX_SPEED_MPS).
    """

    sensor_separation_m: float = SENSOR_SEPARATION_M
    """Distance between chem_left and chem_right (m): a task builds it from its SensorConfig.separation_m."""
    hydrodynamics: str = "prestero"
    """'prestero' (Prestero 2001 6-DOF kernel, default) or 'mujoco' (MuJoCo's ellipsoid fluid model)."""
    timestep_s: float = 0.01
    """MuJoCo physics step (s); the hydrodynamics kernel runs before each (assets/remus100/README.md, "Time step")."""
    control_period_s: float = CONTROL_PERIOD_S
    """Control/planning cycle (s); Tian et al. 2015, section IV: 0.1 s. A whole number of timesteps."""
    max_fin_deg: float = 20.0
    """Mechanical fin deflection limit (deg): actuator ctrl 1 = this deflection."""
    fin_time_constant_s: float = 0.1
    """First-order servo lag of the fins (s), MuJoCo position-actuator timeconst (Prestero 2001)."""
    max_thrust_n: float = 10.7
    """Propeller thrust at ctrl 1 (N); negative ctrl reverses it."""

    def validate(self):
        """Check every field; called when the config is built.

        Raises:
            ConfigError: a value out of range, naming the field, the value and what is allowed.
        """
        check_range(self, "sensor_separation_m", self.sensor_separation_m, *SENSOR_SEPARATION_RANGE_M)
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
    Table numbers are the thesis's. Among disputed values: Yvv = -131, Nrr as printed, the
    combined coefficients of table B.1 (Yuv, Yur, Muw, Muq, ...): assets/remus100/README.md,
    "Disputed values". Names are Prestero's symbols.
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
    """Model the sea surface at z = 0 (docs/guide/vehicle.md, "Hydrodynamics"): buoyancy, hydrodynamic forces,
    added mass and thrust scale with the submerged part of the hull. Fully submerged, the forces
    are exactly Prestero's; False gives his model everywhere (a vehicle that flies out of the sea)."""
    hull_stations: int = 40
    """Slices of the Myring hull (plumesim.vehicle.hull, Prestero table 2.1) integrated for its submerged
    volume near the surface: with 40 slices of 3.3 cm the floating draft (CB 82.6 mm below the
    water line) is within 0.01 mm of a 2000-slice integration, 0.05 mm at 17 deg of pitch."""
    propeller_radius_m: float = 0.076
    """Propeller tip radius (m), the MJCF's blades: the thrust scales with the submerged part of this disc."""

    def validate(self):
        """Check every field; called when the config is built.

        Raises:
            ConfigError: a value out of range, naming the field, the value and what is allowed.
        """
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
    Yuv; each fin's Kutta lift so that a pair gives Yuudr; see plumesim.vehicle.fluid_fit.fit_mujoco_fluid,
    which computes them, and assets/remus100/README.md for the figures.
    """

    density_kg_m3: float = 1025.0
    """Sea-water density (kg/m^3)."""
    hull_fluidcoef: tuple = (0.0551613, 0.0, 2.90611, 0.0411678, 0.0)
    """(blunt, slender, angular, Kutta, Magnus) of the hull ellipsoid, from fit_mujoco_fluid()."""
    fin_fluidcoef: tuple = (0.0, 0.0, 0.0, 0.637872, 0.0)
    """(blunt, slender, angular, Kutta, Magnus) of each fin ellipsoid, from fit_mujoco_fluid()."""

    def validate(self):
        """Check every field; called when the config is built.

        Raises:
            ConfigError: a value out of range, naming the field, the value and what is allowed.
        """
        check_positive(self, "density_kg_m3", self.density_kg_m3)
        check_vector(self, "hull_fluidcoef", self.hull_fluidcoef, 5, nonnegative=True)
        check_vector(self, "fin_fluidcoef", self.fin_fluidcoef, 5, nonnegative=True)
