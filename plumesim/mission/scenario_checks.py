"""The checks of a :class:`plumesim.mission.scenarios.Scenario` and the bounds they hold it to.

:class:`ScenarioChecks` is the scenario's :meth:`~ScenarioChecks.validate` (run when one is built):
every field in range, the start and the source in the area, the plume's domain around the area, a
spin-up long enough for the plume to reach the start. A bad value raises
:class:`~plumesim.validation.ConfigError` naming the field, the value and what is allowed.
:mod:`plumesim.mission.scenarios` re-exports the bounds.
"""

from __future__ import annotations

import math

from plumesim.fields.config import SPIN_UP_METHODS, MeanderingFlowConfig, PlumeConfig
from plumesim.mission.random_geometry import RandomGeometry
from plumesim.planner.config import FlowSensorConfig
from plumesim.validation import (
    MAX_TIME_LIMIT_S,
    ConfigError,
    check_bool,
    check_choice,
    check_finite,
    check_int,
    check_interval,
    check_nonnegative,
    check_range,
    check_vector,
)
from plumesim.vehicle.config import CONTROL_PERIOD_S, PresteroConfig, SensorConfig, VehicleConfig

__all__ = [
    "ScenarioChecks",
    "MAX_SPEED_MPS",
    "MAX_CURRENT_MPS",
    "MAX_SPIN_UP_S",
    "MIN_SPIN_UP_STEP_S",
    "MAX_RELEASE_RATE_PER_S",
    "MAX_PARTICLES",
    "MAX_SUCCESS_RADIUS_M",
]

MAX_SPEED_MPS = round(math.sqrt(VehicleConfig().max_thrust_n / -PresteroConfig().Xuu), 2)
"""The REMUS 100's top speed through the water (m/s): full thrust against the axial drag,
sqrt(VehicleConfig.max_thrust_n / -PresteroConfig.Xuu) = sqrt(10.7 / 1.62) = 2.57 m/s (5 kn), to the cm/s."""
MAX_CURRENT_MPS = 10.0
"""The fastest current a scenario (or a user's current field, tasks/plume_tracing.py) may have (m/s):
the strongest tidal races reach about 5 m/s."""
MAX_SPIN_UP_S = 6 * 3600.0
"""The longest plume spin-up (s): six hours. The stepped spin-up moves the plume once a
``spin_up_step_s`` (21 600 moves at 1 s: minutes of CPU), and particles older than
``PlumeConfig.max_age`` (an hour by default) are removed, so a longer one adds clock, not plume."""
MIN_SPIN_UP_STEP_S = CONTROL_PERIOD_S
"""The finest stepped spin-up (s): the mission's own control step. The scenarios move their plumes
every 0.5 s (``PlumeConfig.update_interval_s``); six hours at 0.1 s are 216 000 moves already."""
MAX_RELEASE_RATE_PER_S = 10_000.0
"""The most particles a scenario's source releases a second: a hundred times the scenarios' 100.
At the 0.5 m/s current that is 20 000 particles a metre of plume, past anything the 0.5 m puffs
resolve, and it fills the default ``max_particles`` (200 000) in 20 s; the closed-form spin-up
draws every particle released over ``spin_up_s``, so the rate times the spin-up is its work."""
MAX_PARTICLES = 10_000_000
"""The most live particles a scenario's plume may hold (``PlumeConfig.max_particles``): about a
gigabyte of particle arrays (positions, ages, the spatial hash: about 100 bytes a particle), per
plume, and a batch holds one plume per worker."""
MAX_SUCCESS_RADIUS_M = 100.0
"""The largest success radius (m): a fifth of the 500 m area's width. A larger one counts a
declaration anywhere near the plume's upstream end as the source found."""


class ScenarioChecks:
    """The field checks of :class:`plumesim.mission.scenarios.Scenario`, which inherits them."""

    def validate(self) -> None:
        """Check every field; called when the scenario is built.

        Raises:
            ConfigError: a value out of range, naming the field, the value and what is allowed.
        """
        if not isinstance(self.name, str) or not self.name:
            raise ConfigError("Scenario.name", self.name, "must be a non-empty string")
        check_interval(self, "area_x_m", self.area_x_m)
        check_interval(self, "area_y_m", self.area_y_m)
        check_range(self, "area_rotation_deg", self.area_rotation_deg, -360.0, 360.0)
        check_vector(self, "start_xy", self.start_xy, 2)
        area = self.area
        if area.outside_m(self.start_xy) > 0.0:
            raise ConfigError("Scenario.start_xy", self.start_xy, f"must lie in the area {self._area_text()}")
        check_finite(self, "start_heading_deg", self.start_heading_deg)
        check_range(self, "speed_mps", self.speed_mps, 0.0, MAX_SPEED_MPS, low_open=True)
        for name, cls in (("plume", PlumeConfig), ("chem_sensor", SensorConfig), ("flow_sensor", FlowSensorConfig)):
            if not isinstance(getattr(self, name), cls):
                raise ConfigError(f"Scenario.{name}", getattr(self, name), f"must be a {cls.__name__}")
        if self.flow is not None and not isinstance(self.flow, MeanderingFlowConfig):
            raise ConfigError("Scenario.flow", self.flow, "must be None or a MeanderingFlowConfig")
        if self.geometry is not None and not isinstance(self.geometry, RandomGeometry):
            raise ConfigError("Scenario.geometry", self.geometry, "must be None or a RandomGeometry")
        # Between the surface (z = 0) and the seabed (the plume domain's bottom, -30 m by default).
        seabed_m = -float(self.plume.domain[2][0])
        check_finite(self, "depth_m", self.depth_m)
        if not 0.0 < self.depth_m < seabed_m:
            raise ConfigError(
                "Scenario.depth_m",
                self.depth_m,
                f"must be in (0, {seabed_m:g}) m: between the surface (z = 0) and the seabed "
                f"(z = -{seabed_m:g} m, PlumeConfig.domain)",
            )
        sx, sy, sz = self.plume.source
        if sz + 0.5 * self.plume.source_diameter >= 0.0:
            raise ConfigError("Scenario.plume.source", self.plume.source, "must lie below the surface (z < 0, with its diameter)")
        if area.outside_m((sx, sy)) > 0.0:
            raise ConfigError("Scenario.plume.source", self.plume.source, f"must lie in the area {self._area_text()}")
        check_range(self, "current_mps", self.current_mps, 0.0, MAX_CURRENT_MPS)
        if self.current_mps >= self.speed_mps:
            raise ConfigError(
                "Scenario.current_mps",
                self.current_mps,
                f"must be < speed_mps = {self.speed_mps:g} m/s: a vehicle no faster than the current cannot make way up-flow",
            )
        check_range(self, "current_dir_deg", self.current_dir_deg, -360.0, 360.0)
        check_range(self, "flow_dir_prior_error_deg", self.flow_dir_prior_error_deg, -90.0, 90.0, high_open=True, low_open=True)
        check_nonnegative(self, "plume_pad_m", self.plume_pad_m)
        check_nonnegative(self, "flow_grid_pad_m", self.flow_grid_pad_m)
        self._check_domain()
        check_range(self, "plume.release_rate", self.plume.release_rate, 0.0, MAX_RELEASE_RATE_PER_S, low_open=True)
        check_int(self, "plume.max_particles", self.plume.max_particles, 1, MAX_PARTICLES)
        if self.spin_up_s is not None:
            check_range(self, "spin_up_s", self.spin_up_s, 0.0, MAX_SPIN_UP_S)
        check_bool(self, "allow_short_spin_up", self.allow_short_spin_up)
        self._check_spin_up()
        check_choice(self, "spin_up_method", self.spin_up_method, SPIN_UP_METHODS)
        check_range(self, "spin_up_step_s", self.spin_up_step_s, MIN_SPIN_UP_STEP_S, MAX_SPIN_UP_S)
        if self.spin_up_method == "closed_form":
            from plumesim.fields.plume import closed_form_obstacle

            why = (
                "needs a uniform steady current (flow None)"
                if self.flow is not None
                else (closed_form_obstacle(self.plume_config, self.build_flow(None)))
            )
            if why is not None:
                raise ConfigError("Scenario.spin_up_method", self.spin_up_method, why)
        check_bool(self, "freeze_after_spin_up", self.freeze_after_spin_up)
        check_range(self, "time_limit_s", self.time_limit_s, CONTROL_PERIOD_S, MAX_TIME_LIMIT_S)
        check_range(self, "success_radius_m", self.success_radius_m, 0.0, MAX_SUCCESS_RADIUS_M, low_open=True)
        check_nonnegative(self, "area_margin_m", self.area_margin_m)
        self.flow_config  # noqa: B018 - a conflicting flow config is refused here, before anything is built

    def _area_text(self) -> str:
        (x0, x1), (y0, y1), turn = self.area_x_m, self.area_y_m, self.area_rotation_deg
        return f"[{x0:g}, {x1:g}] x [{y0:g}, {y1:g}] m" + (f" turned {turn:g} deg about the origin" if turn else "")

    def _check_domain(self) -> None:
        """The plume's domain must hold the area (a domain of the user's; a derived one always does)."""
        (ax0, ax1), (ay0, ay1) = self.area.bounds
        (dx0, dx1), (dy0, dy1), _ = self.plume_config.domain
        if not (dx0 <= ax0 and ax1 <= dx1 and dy0 <= ay0 and ay1 <= dy1):
            raise ConfigError(
                "Scenario.plume.domain",
                self.plume.domain,
                f"must hold the area, whose bounding box is [{ax0:g}, {ax1:g}] x [{ay0:g}, {ay1:g}] m",
            )

    def _check_spin_up(self) -> None:
        """A spin-up long enough for the plume to reach the start at the mean current (or derivable)."""
        reach = self._start_reach_m()
        if self.spin_up_s is None and self.current_mps == 0.0:
            raise ConfigError("Scenario.spin_up_s", None, "must be given when current_mps is 0 (nothing to derive it from)")
        if self.spin_up_s is None or self.allow_short_spin_up or self.current_mps == 0.0 or reach <= 0.0:
            return
        if self.spin_up_s < (needed := reach / self.current_mps):
            raise ConfigError(
                "Scenario.spin_up_s",
                self.spin_up_s,
                f"must be >= {needed:.0f} s for the plume to reach the start ({reach:.0f} m down-flow of the source at "
                f"{self.current_mps:g} m/s); None derives it, allow_short_spin_up=True accepts it",
            )
