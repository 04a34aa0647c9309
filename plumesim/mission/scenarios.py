"""The mission scenarios as data: one small table of config objects (seed paper, section IV).

A :class:`Scenario` says everything a host needs to set a mission up: the operational area (a
rectangle in any orientation), the start, speed and depth, the mean current's speed and direction
and its meanders (``flow``), the plume (its :class:`~plumesim.fields.config.PlumeConfig`, spin-up
and whether it is frozen after it), the chemical sensors, the baseline's flow sensor and the time
limit. The kinematic harness and the MuJoCo missions read the same table, so both fly the same
plume for a seed. plumesim.mission.registry.SCENARIOS holds the paper's three missions (``straight``, ``meander``,
``dynamic``; Figs. 5-11), the stress test ``dynamic_strong`` (the dynamic preset at full amplitude)
and their random twins, whose geometry each episode draws (:class:`RandomGeometry`). The values and
why they were chosen: docs/guide/scenario_values.md. The checks and the bounds (``MAX_*``) are
:mod:`plumesim.mission.scenario_checks`, re-exported here.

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

from plumesim.fields.config import MeanderingFlowConfig, PlumeConfig
from plumesim.geometry import ConvexArea, rectangle_corners, rotate_xy, wrap_angle
from plumesim.mission.random_geometry import GEOMETRY_STREAM, RandomGeometry
from plumesim.mission.scenario_checks import (
    MAX_CURRENT_MPS,
    MAX_PARTICLES,
    MAX_RELEASE_RATE_PER_S,
    MAX_SPEED_MPS,
    MAX_SPIN_UP_S,
    MAX_SUCCESS_RADIUS_M,
    MIN_SPIN_UP_STEP_S,
    ScenarioChecks,
)
from plumesim.planner.config import FlowSensorConfig
from plumesim.validation import ConfigError
from plumesim.vehicle.config import SensorConfig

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


@dataclasses.dataclass(frozen=True, kw_only=True)
class Scenario(ScenarioChecks):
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
    """The vehicle's commanded speed through the water (m/s), section IV."""
    depth_m: float = 10.0
    """The depth the vehicle holds (m), section IV."""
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
    """The two chemical sensors: rate, mounting, threshold and noise."""
    flow_sensor: FlowSensorConfig = FlowSensorConfig()
    """The flow sensor of the baseline strategy (``flow``): its bias and noise."""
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
    """The mission's time limit (s)."""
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

    # --- derived geometry -------------------------------------------------------------------
    @functools.cached_property
    def area(self) -> ConvexArea:
        """The operational area in the world."""
        return ConvexArea(rectangle_corners(self.area_x_m, self.area_y_m, math.radians(self.area_rotation_deg)))

    def outside_area_m(self, xy) -> float:
        """How far a point lies outside the operational area.

        Args:
            xy: the point (x, y) in the world (m).

        Returns:
            The distance to the area (m); 0 inside it or on its edge.
        """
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
        """The scenario an episode of a seed flies.

        Args:
            seed: the episode's seed (an int or a list of ints, as ``numpy.random.SeedSequence`` takes).

        Returns:
            The scenario itself when it has no :attr:`geometry`. Otherwise a copy without one, whose
            source, current, start, start heading and prior error are drawn from the seed's geometry
            stream (:data:`~plumesim.mission.random_geometry.GEOMETRY_STREAM`).
        """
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
        """The same mission turned about the world origin.

        Args:
            angle_deg: the turn (deg, counter-clockwise).

        Returns:
            A copy whose area, source, start, start heading and current are turned; a random
            geometry draws in the turned area.
        """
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
        """Build this scenario's current: its mean current and meandering config.

        Args:
            seed: the current's seed (an int, a ``SeedSequence`` or a ``Generator``).

        Returns:
            The current, a plumesim.fields.flow.UniformFlow or MeanderingFlow, not yet stepped.
        """
        from plumesim.fields.flow import current_from_config

        return current_from_config(self.flow_config, seed=seed, velocity_xy=self.mean_current_xy)

    def build_plume(self, seed, flow=None):
        """Build the developed plume of a seed: released, spun up and (where the scenario says) frozen.

        Inside :func:`reusing_plumes` a plume of the scenario's own current is a copy of the one
        built first for the same seed and plume set-up (:meth:`plume_key`): the same plume, bit for bit.

        Args:
            seed: the plume's seed; its current is drawn from the same seed.
            flow: a current in place of the scenario's (a field of the protocol); None for the
                scenario's own.

        Returns:
            The plume, a plumesim.fields.plume.LagrangianPlume (or, in lockstep, a
            plumesim.fields.shared.PlumeView of one); its current is ``plume.flow``.

        Raises:
            RuntimeError: in ``reusing_plumes(lockstep=True)``, the shared plume has moved already.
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
        """What the plume of a seed depends on: every field that shapes it, and the seed.

        Args:
            seed: the plume's seed.

        Returns:
            A hashable key; None for a seed that is not an int or a list of ints (a
            ``SeedSequence``, a ``Generator``), whose plume is not reused.
        """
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
    """A block in which :meth:`Scenario.build_plume` develops each distinct plume once and hands out copies.

    A batch's strategies of one seed fly the same plume: one spin-up, not one each.

    Args:
        lockstep: hand out views of that one plume (:class:`plumesim.fields.shared.PlumeView`) for
            missions all reset before any steps, then stepped in turn
            (plumesim.mission.missions.fly_together).

    Yields:
        None; the plumes are reused until the block ends.
    """
    _REUSE.append(({}, bool(lockstep)))
    try:
        yield
    finally:
        _REUSE.pop()


def scenario_streams(seed: int) -> tuple[np.random.SeedSequence, np.random.SeedSequence]:
    """The sensors' noise streams of a seed: children 2 and 3 of ``SeedSequence(seed)``.

    Args:
        seed: the mission's seed.

    Returns:
        ``(chemical, flow)``: the chemical sensors' and the flow sensor's ``SeedSequence``.
    """
    children = np.random.SeedSequence(seed).spawn(4)
    return children[2], children[3]
