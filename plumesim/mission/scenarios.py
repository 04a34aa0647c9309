"""The mission scenarios as data: one small table of config objects (seed paper, section IV).

A :class:`Scenario` says everything a host needs to set a mission up: the operational area (a
rectangle in any orientation), the start, speed and depth, the mean current's speed and direction
and its meanders (``flow``), the plume (its :class:`~plumesim.fields.config.PlumeConfig`, spin-up
and whether it is frozen after it), the chemical sensors, the baseline's flow sensor and the time
limit. The kinematic harness and the MuJoCo missions read the same table, so both fly the same
plume for a seed. :data:`SCENARIOS` holds the paper's three missions (``straight``, ``meander``,
``dynamic``; Figs. 5-11), the stress test ``dynamic_strong`` (the dynamic preset at full amplitude)
and their random twins, whose geometry each episode draws (:class:`RandomGeometry`). The values and
why they were chosen: docs/guide/scenario_values.md.

Seeds: ``SeedSequence(seed).spawn(5)`` gives the current and the plume (children 0 and 1, the
streams ``developed_plume(seed=seed)`` itself uses), the chemical sensors' noise (2), the flow
sensor's noise (3) and a random task's geometry (4).
"""

from __future__ import annotations

import contextlib
import copy
import dataclasses
import functools
import math

import numpy as np

from plumesim.fields.config import SPIN_UP_METHODS, MeanderingFlowConfig, PlumeConfig
from plumesim.geometry import ConvexArea, rectangle_corners, rotate_xy, wrap_angle
from plumesim.mission.random_geometry import GEOMETRY_STREAM, RandomGeometry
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
    "Scenario",
    "SPIN_UP_MARGIN",
    "scenario_streams",
    "MAX_SPEED_MPS",
    "MAX_CURRENT_MPS",
    "MAX_SPIN_UP_S",
    "MIN_SPIN_UP_STEP_S",
    "MAX_RELEASE_RATE_PER_S",
    "MAX_PARTICLES",
    "MAX_SUCCESS_RADIUS_M",
    "reusing_plumes",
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


@dataclasses.dataclass(frozen=True, kw_only=True)
class Scenario:
    """One mission set-up (section IV): the area, the start, the current, the plume, the sensors and the limits.

    The geometry is data in any orientation: the area is a rectangle turned about the world origin,
    the current flows toward ``current_dir_deg``, the source (``plume.source``) and the start lie
    anywhere in the area. The plume's domain, the meandering current's grid and the spin-up are
    derived from the scenario unless given (:attr:`plume_config`, :attr:`flow_config`,
    :attr:`spin_up_time_s`). A scenario with a :class:`RandomGeometry` draws its source, current,
    start and prior error for each episode's seed (:meth:`for_seed`).

    Raises:
        ConfigError: on construction, for any value out of range (:meth:`validate`).
    """

    name: str
    """A label (logs, results, reports): nothing is decided by it; a copy under another name flies the same."""
    area_x_m: tuple[float, float] = (0.0, 500.0)
    """The area's x extent in its own frame (m), section IV."""
    area_y_m: tuple[float, float] = (-250.0, 250.0)
    """The area's y extent in its own frame (m), section IV."""
    area_rotation_deg: float = 0.0
    """The area is the rectangle ``area_x_m`` x ``area_y_m`` turned by this angle about the world origin (deg, CCW)."""
    start_xy: tuple[float, float] = (500.0, -250.0)
    """Where Find-Plume starts (m), section IV."""
    start_heading_deg: float = 100.0
    """The vehicle's initial heading (deg): the first Find-Plume course, so no turn is wasted."""
    speed_mps: float = 2.0
    depth_m: float = 10.0
    current_mps: float = 0.5
    """The mean current's speed (m/s), of the uniform and the meandering current alike."""
    current_dir_deg: float = 0.0
    """The direction the mean current flows toward (deg, world CCW from +x)."""
    flow_dir_prior_error_deg: float = 0.0
    """The vehicle's prior of the flow direction, f_dir (III.A), is ``current_dir_deg`` plus this (deg)."""
    flow: MeanderingFlowConfig | None = None
    """The current: None is a uniform steady current; a :class:`MeanderingFlowConfig` the meandering
    current of its noise, about the scenario's mean current (:attr:`flow_config`)."""
    plume: PlumeConfig = PlumeConfig()
    """The plume; its source is the mission's source, its domain is derived unless given (:attr:`plume_config`)."""
    chem_sensor: SensorConfig = SensorConfig()
    flow_sensor: FlowSensorConfig = FlowSensorConfig()
    spin_up_s: float | None = None
    """Development time of the plume before t = 0 (s); None derives it (:attr:`spin_up_time_s`)."""
    allow_short_spin_up: bool = False
    """Accept a ``spin_up_s`` too short for the plume to reach the start (quick tests); refused otherwise."""
    spin_up_method: str = "auto"
    """``LagrangianPlume.spin_up``'s method: ``'closed_form'`` (a uniform current only), ``'stepped'`` or ``'auto'``."""
    spin_up_step_s: float = 1.0
    """The stepped spin-up's step (s); coarser than the mission's moves (``plume.update_interval_s``) is fine."""
    freeze_after_spin_up: bool = False
    """Freeze the plume (particles and current) after its spin-up: the paper's meandering run uses
    a static plume (section IV, Fig. 8)."""
    time_limit_s: float = 1800.0
    success_radius_m: float = 5.0
    """A declaration within this distance of the true source is a success."""
    area_margin_m: float = 100.0
    """A vehicle farther than this outside the operational area ends the episode (a truncation): the
    search reaches about 30 m beyond the edges; 100 m stops a vehicle that has lost its way."""
    plume_pad_m: float = 50.0
    """The derived plume domain pads the area's bounding box by this much (m): no plume cut at its edges."""
    flow_grid_pad_m: float = 100.0
    """The derived meandering grid pads the area's bounding box by this much (m): no plume feels its edges."""
    geometry: RandomGeometry | None = None
    """A random task's distributions: each episode draws its source, current, start and prior
    error from its seed (:meth:`for_seed`); None flies the scenario's own."""

    def __post_init__(self):
        self.validate()

    def validate(self) -> None:
        """Raise :class:`ConfigError` naming the field, the value and what is allowed."""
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

    # --- derived geometry -------------------------------------------------------------------
    @functools.cached_property
    def area(self) -> ConvexArea:
        """The operational area in the world."""
        return ConvexArea(rectangle_corners(self.area_x_m, self.area_y_m, math.radians(self.area_rotation_deg)))

    def outside_area_m(self, xy) -> float:
        """How far (m) the point ``xy`` lies outside the operational area (0 inside or on its edge)."""
        return self.area.outside_m(xy)

    @property
    def source_xy(self) -> tuple[float, float]:
        """The source's horizontal position (``plume.source``, m)."""
        return (float(self.plume.source[0]), float(self.plume.source[1]))

    @property
    def flow_dir_prior_deg(self) -> float:
        """The vehicle's prior of the flow direction f_dir (deg, wrapped to [-180, 180))."""
        prior = self.current_dir_deg + self.flow_dir_prior_error_deg
        return prior if -180.0 <= prior < 180.0 else math.degrees(wrap_angle(math.radians(prior)))

    @property
    def mean_current_xy(self) -> tuple[float, float]:
        """The mean current (u, v) in the world (m/s)."""
        d = math.radians(self.current_dir_deg)
        return (self.current_mps * math.cos(d), self.current_mps * math.sin(d))

    def _start_reach_m(self) -> float:
        """How far down the mean current the start lies from the source (m)."""
        d, (sx, sy) = math.radians(self.current_dir_deg), self.source_xy
        return (self.start_xy[0] - sx) * math.cos(d) + (self.start_xy[1] - sy) * math.sin(d)

    @property
    def spin_up_time_s(self) -> float:
        """The plume's development time (s): ``spin_up_s``, or when None :data:`SPIN_UP_MARGIN` times the
        time the mean current takes from the source to ``plume_pad_m`` past the start, down the flow,
        to the whole second (the paper's 1200 s: 1.2 (450 + 50) m / 0.5 m/s)."""
        if self.spin_up_s is not None:
            return float(self.spin_up_s)
        reach = max(self._start_reach_m(), 0.0) + self.plume_pad_m
        return float(math.ceil(round(SPIN_UP_MARGIN * reach / self.current_mps, 6)))

    @functools.cached_property
    def plume_config(self) -> PlumeConfig:
        """The plume as flown: ``plume`` with, when its horizontal domain is PlumeConfig's default, the
        area's bounding box padded by ``plume_pad_m`` (the paper's (-50, 550) x (-300, 300) m)."""
        if tuple(self.plume.domain[:2]) != _DEFAULT_PLUME.domain[:2]:
            return self.plume
        domain = self._derived_domain(self.area)
        return self.plume if domain == tuple(self.plume.domain) else dataclasses.replace(self.plume, domain=domain)

    def _derived_domain(self, area: ConvexArea):
        (x0, x1), (y0, y1) = area.bounds
        pad = self.plume_pad_m
        return ((x0 - pad, x1 + pad), (y0 - pad, y1 + pad), tuple(self.plume.domain[2]))

    def _plume_at(self, source, area: ConvexArea) -> PlumeConfig:
        """``plume`` with its source moved to ``source`` (x, y, z), in ``area``: a derived domain goes with it
        (a source outside PlumeConfig's default box would be refused by it)."""
        if tuple(self.plume.domain[:2]) != _DEFAULT_PLUME.domain[:2]:
            return dataclasses.replace(self.plume, source=source)
        return dataclasses.replace(self.plume, source=source, domain=self._derived_domain(area))

    @functools.cached_property
    def flow_config(self) -> MeanderingFlowConfig | None:
        """The meandering current as flown (None for the uniform one): ``flow`` about the scenario's mean
        current, on the area's bounding box padded by ``flow_grid_pad_m`` where its grid is
        MeanderingFlowConfig's default, warmed up for at least one crossing of its grid.

        Raises:
            ConfigError: ``flow`` sets a mean velocity other than the default and the scenario's.
        """
        if self.flow is None:
            return None
        cfg, default = self.flow, _DEFAULT_FLOW
        mean = self.mean_current_xy
        if tuple(cfg.mean_velocity_mps) not in (tuple(default.mean_velocity_mps), mean):
            raise ConfigError(
                "Scenario.flow.mean_velocity_mps",
                cfg.mean_velocity_mps,
                f"is the scenario's mean current {mean}: set Scenario.current_mps and current_dir_deg instead",
            )
        changes = {"mean_velocity_mps": mean}
        if (cfg.x_range_m, cfg.y_range_m) == (default.x_range_m, default.y_range_m):
            (x0, x1), (y0, y1) = self.area.bounds
            pad = self.flow_grid_pad_m
            changes.update(x_range_m=(x0 - pad, x1 + pad), y_range_m=(y0 - pad, y1 + pad))
        x_range, y_range = changes.get("x_range_m", cfg.x_range_m), changes.get("y_range_m", cfg.y_range_m)
        if self.current_mps > 0.0:
            d = math.radians(self.current_dir_deg)
            crossing_m = abs(math.cos(d)) * (x_range[1] - x_range[0]) + abs(math.sin(d)) * (y_range[1] - y_range[0])
            changes["warm_up_s"] = max(cfg.warm_up_s, math.ceil(crossing_m / self.current_mps))
        if all(getattr(cfg, k) == v for k, v in changes.items()):
            return cfg
        return dataclasses.replace(cfg, **changes)

    def for_seed(self, seed) -> "Scenario":
        """The scenario an episode of ``seed`` flies: itself, or with a :class:`RandomGeometry` the source,
        current, start, start heading and prior error drawn from the seed's geometry stream
        (:data:`~plumesim.mission.random_geometry.GEOMETRY_STREAM`)."""
        if self.geometry is None:
            return self
        stream = np.random.SeedSequence(seed).spawn(GEOMETRY_STREAM + 1)[GEOMETRY_STREAM]
        drawn = self.geometry.draw(self.area_x_m, self.area_y_m, self.area_rotation_deg, np.random.default_rng(stream))
        sx, sy = drawn["source_xy"]
        plume = self._plume_at((sx, sy, float(self.plume.source[2])), self.area)
        flow, reference = self.flow, self.geometry.noise_reference_speed_mps
        if flow is not None and reference is not None:
            flow = dataclasses.replace(flow, noise_gain=flow.noise_gain * drawn["current_mps"] / reference)
        scn = dataclasses.replace(
            self,
            geometry=None,
            plume=plume,
            flow=flow,
            start_xy=drawn["start_xy"],
            current_mps=drawn["current_mps"],
            current_dir_deg=drawn["current_dir_deg"],
            flow_dir_prior_error_deg=drawn["prior_error_deg"],
        )
        from plumesim.mission.brief import first_search_heading_deg

        return dataclasses.replace(scn, start_heading_deg=first_search_heading_deg(scn))

    def turned(self, angle_deg: float) -> "Scenario":
        """The same mission turned by ``angle_deg`` about the world origin: its area, source, start, start
        heading and current (a random geometry draws in the turned area)."""
        turn = math.radians(angle_deg)
        sx, sy, sz = self.plume.source
        rotation = math.degrees(wrap_angle(math.radians(self.area_rotation_deg) + turn))
        area = ConvexArea(rectangle_corners(self.area_x_m, self.area_y_m, math.radians(rotation)))
        return dataclasses.replace(
            self,
            area_rotation_deg=rotation,
            plume=self._plume_at((*rotate_xy((sx, sy), turn), sz), area),
            start_xy=rotate_xy(self.start_xy, turn),
            start_heading_deg=self.start_heading_deg + angle_deg,
            current_dir_deg=math.degrees(wrap_angle(math.radians(self.current_dir_deg) + turn)),
        )

    # --- fields -------------------------------------------------------------------------------
    def build_flow(self, seed):
        """This scenario's current (its mean current and meandering config) for ``seed``, not yet stepped."""
        from plumesim.fields.flow import current_from_config

        return current_from_config(self.flow_config, seed=seed, velocity_xy=self.mean_current_xy)

    def build_plume(self, seed, flow=None):
        """The developed plume (and its current, ``plume.flow``) for ``seed``; ``flow`` replaces the scenario's current.

        Inside :func:`reusing_plumes` a plume of the scenario's own current is a copy of the one
        built first for the same seed and plume set-up (:meth:`plume_key`): the same plume, bit for bit.
        """
        key = self.plume_key(seed) if flow is None and _REUSE else None
        if key is not None:
            cache, lockstep = _REUSE[-1]
            if key not in cache:
                plume = self._develop_plume(seed, None)
                cache[key] = (plume, plume.step_count)
            plume, developed_at = cache[key]
            if not lockstep:
                return copy.deepcopy(plume)
            from plumesim.fields.shared import PlumeView

            if plume.step_count != developed_at:
                raise RuntimeError(
                    f"Scenario.build_plume({seed!r}) inside reusing_plumes(lockstep=True): the shared plume has moved; "
                    "every mission that shares it must be reset before any of them steps"
                )
            return PlumeView(plume)
        return self._develop_plume(seed, flow)

    def plume_key(self, seed):
        """What the plume of ``seed`` depends on (hashable): every field that shapes it and the seed; None
        for a seed that is not an int or a list of ints (a SeedSequence, a Generator)."""
        if isinstance(seed, (list, tuple)) and all(isinstance(s, (int, np.integer)) for s in seed):
            seed = tuple(int(s) for s in seed)
        elif isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
            seed = int(seed)
        else:
            return None
        return (
            self.plume_config,
            self.flow_config,
            self.mean_current_xy,
            self.spin_up_time_s,
            self.spin_up_method,
            self.spin_up_step_s,
            self.freeze_after_spin_up,
            seed,
        )

    def _develop_plume(self, seed, flow):
        from plumesim.fields.plume import developed_plume

        return developed_plume(
            seed=seed,
            config=self.plume_config,
            spin_up_s=self.spin_up_time_s,
            dt=self.spin_up_step_s,
            current_xy=self.mean_current_xy,
            flow_config=self.flow_config,
            flow=flow,
            freeze=self.freeze_after_spin_up,
            spin_up_method=self.spin_up_method,
        )


SPIN_UP_MARGIN = 1.2
"""The derived spin-up's margin over the mean current's transit (:attr:`Scenario.spin_up_time_s`): the
meanders carry the plume's front less far along the mean flow than the mean current alone."""
_DEFAULT_PLUME = PlumeConfig()
_DEFAULT_FLOW = MeanderingFlowConfig()


_REUSE: list[tuple[dict, bool]] = []
"""The stack of active :func:`reusing_plumes` caches and their ``lockstep`` (process-local)."""


@contextlib.contextmanager
def reusing_plumes(lockstep: bool = False):
    """Within the block, :meth:`Scenario.build_plume` develops each distinct plume once and hands out
    copies (a batch's strategies of one seed fly the same plume: one spin-up, not one each).

    Args:
        lockstep: hand out views of that one plume (:class:`plumesim.fields.shared.PlumeView`) for missions
            all reset before any steps, then stepped in turn (``plumesim.mission.missions.fly_together``).
    """
    _REUSE.append(({}, bool(lockstep)))
    try:
        yield
    finally:
        _REUSE.pop()


def scenario_streams(seed: int) -> tuple[np.random.SeedSequence, np.random.SeedSequence]:
    """The chemical-sensor and flow-sensor noise streams of ``seed`` (children 2 and 3, see the module docstring)."""
    children = np.random.SeedSequence(seed).spawn(4)
    return children[2], children[3]
