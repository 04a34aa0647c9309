"""The mission scenarios as data: one small table of config objects (seed paper, section IV).

A :class:`Scenario` says everything a host needs to set a mission up: the operational area,
the start, speed and depth, the current (``flow``: None for a uniform current, or a
:class:`~plumesim.fields.config.MeanderingFlowConfig`), the plume (its
:class:`~plumesim.fields.config.PlumeConfig`, spin-up and whether it is frozen after it), the
chemical sensors, the baseline's flow sensor and the time limit. The kinematic harness and the
MuJoCo missions read the same table, so both fly the same plume for a seed.

The paper gives none of the environment's numbers; the values below are chosen so that the
plumes look like its figures 5, 8 and 10 and the strategy behaves as its runs describe, and
every one was measured (``scripts/monte_carlo.py --vehicle kinematic`` and the README, "Kinematic harness").
The mission counts quoted below are of the point vehicle as it was then (15.6 deg/s turns, a
14.7 m circle); the 100-seed tables of today's point and MuJoCo vehicles are in the README,
"Results".

Shared by the three scenarios:
- current: 0.5 m/s along +x, the mean of ``MeanderingFlowConfig``'s presets. (The paper's
  first detections lie 234, 334 and 215 m from the start, reached at 1.94-1.96 m/s over
  ground, which suggests a weaker current or none; 0.5 m/s keeps the spin-up, the particle
  count and the presets as they are, and costs the vehicle about 8 s to the first detection.)
- eddy diffusivities K = (0.02, 0.02, 0.01) m^2/s: sigma_y = sqrt(2 K x / U) = 5.7 m 400 m
  from the source; the detectable plume is 20-32 m wide at x = 300-450 m (25 m on average,
  straight), the few tens of metres of Fig. 5 (its first detection at y = -21.3 m hints at
  about 40 m). K_y = 0.04 widens it toward that but weakens the side test (its gradient falls
  as 1/sigma_y): 18 of 20 straight missions instead of 20 of 20 (seeds 10-29);
- sensing: the Gaussian puff kernel (``PlumeConfig.sensing_kernel='gaussian'``,
  ``puff_sigma_m = 0.5``, cut at 1.5 m) read by two point sensors 0.2 m apart with a
  threshold of 1e-3 g/m^3 (``SensorConfig``: one sensor model in every scenario, the same
  vehicle). The time-mean centreline concentration at x = 450 m is 0.014 g/m^3, 14 times the
  threshold; a lone 0.01 g puff is detected within 0.91 m of its centre, so the edges are
  patchy (cross-plume transects: detected over 89 % of the plume's span, gaps of 1.9 m on
  average, below D_T = 5 m as section III.B asks of D_T). Against the top-hat sphere (2 m
  radius, threshold 4e-4 g/m^3) the puffs give the side test about twice the switches in the
  meandering plumes (meander 23 against 12 a mission, dynamic 21 against 10) and more
  successes (seeds 0-29: meander 29 against 24 of 30, dynamic 30 against 25); straight 30
  and 30. sigma = 0.5 m against 1.0 m: smaller errors (straight 1.4 m against 2.9 m: the
  puffs reach less far up-flow of the source) for as many successes;
- 100 particles/s (0.01 g each for the 1 g/s source; dynamic: 50), moving every 0.5 s on the
  0.1 s mission clock (``update_interval_s``): five times fewer plume steps, the sensors still
  sample at 10 Hz; about 1e5 live particles (dynamic: 5e4);
- a 1200 s spin-up: at t = 0 the plume reaches the domain's end (x = 550 m) at the mission
  depth, past the required x = 460 m. ``spin_up_method='auto'``: drawn in one pass in the
  uniform current (straight), stepped every ``spin_up_step_s`` = 1 s in the meandering ones.

``straight`` (Figs. 5-7): the uniform steady current.

``meander`` (Figs. 8-9): ``MeanderingFlowConfig.meander()`` (corner noise 0.084 m/s with a
140 s integral time scale), the plume frozen after its spin-up (the paper's static
meandering plume): its centreline swings by tens of metres (up to about 90 m) across the
area, and the mapping's first centreline has small angles of -41 to +46 deg, 25 deg RMS over
seeds 0-29 (paper: 36.5; straight: -5 deg mean, 9 deg RMS, paper 4.96).

``dynamic`` (Figs. 10-11): ``MeanderingFlowConfig.dynamic(noise_gain=0.4)``, corner noise of
0.057 m/s with the preset's 25 s integral time scale (the meander's is 140 s), never frozen,
and 50 particles/s (0.02 g each: a sparser plume whose readings fluctuate more). Its
centreline moves by 4.7 m RMS in 60 s at x = 250 m and 8.8 m at x = 400 m (8 seeds), so a
fixed point on its t = 0 centreline sees tracer during only 75-78 % of the next 300 s (the
straight plume's: 100 %): the paper's "more intermittent" plume "whose location changes
rapidly". The mapping's first centreline: 29 deg RMS, up to 52 deg (paper: 43.1). The
preset's full amplitude (0.14 m/s) is too much for the paper's strategy here: its plume kinks
by 60-90 deg past x = 350 m, moves while the vehicle maps it, and the LCDP-S test is fooled
again and again at the edge of a plume mapped at the wrong angle: 3 of 10 missions succeeded
(seeds 0-9; 5 with 1 m puffs). Seeds 0-29 at 0.071 m/s: 27 of 30; at 0.057 m/s: 29 of 30
with 100 particles/s, 30 of 30 with 50 (these values).

``dynamic_strong`` (issue 11): the dynamic scenario at the preset's full amplitude,
``MeanderingFlowConfig.dynamic()`` (noise gain 1.0, corner noise 0.14 m/s), 50 particles/s,
never frozen: the 3-in-10 case above, a stress test for strategies beyond the paper's three
missions (the paper's tasks stay as they are).

Seeds: ``SeedSequence(seed).spawn(4)`` gives the current and the plume (children 0 and 1, the
streams ``developed_plume(seed=seed)`` itself uses), the chemical sensors' noise (2) and the
flow sensor's noise (3).
"""

from __future__ import annotations

import contextlib
import copy
import dataclasses
import math
import pathlib

import numpy as np

from plumesim.fields.config import SPIN_UP_METHODS, MeanderingFlowConfig, PlumeConfig
from plumesim.planner import config_class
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
    "SCENARIOS",
    "MISSION_FIELDS",
    "get_scenario",
    "planner_config_for_scenario",
    "scenario_streams",
    "MAX_SPEED_MPS",
    "MAX_CURRENT_MPS",
    "MAX_SPIN_UP_S",
    "MIN_SPIN_UP_STEP_S",
    "MAX_RELEASE_RATE_PER_S",
    "MAX_PARTICLES",
    "MAX_SUCCESS_RADIUS_M",
    "export_scenario",
    "reusing_plumes",
]

MAX_SPEED_MPS = round(math.sqrt(VehicleConfig().max_thrust_n / -PresteroConfig().Xuu), 2)
"""The REMUS 100's top speed through the water (m/s): full thrust against the axial drag,
sqrt(VehicleConfig.max_thrust_n / -PresteroConfig.Xuu) = sqrt(10.7 / 1.62) = 2.57 m/s (5 kn), to the cm/s."""
MISSION_FIELDS = ("area_x_m", "area_y_m", "speed_mps", "depth_m")
"""The mission's quantities a planner config repeats: the hosts take them from the scenario
(:func:`planner_config_for_scenario`), so the scenario is their one source."""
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
    """One mission set-up (section IV)."""

    name: str
    """A label (logs, results, reports): nothing is decided by it; a copy under another name flies the same."""
    area_x_m: tuple[float, float] = (0.0, 500.0)
    area_y_m: tuple[float, float] = (-250.0, 250.0)
    start_xy: tuple[float, float] = (500.0, -250.0)
    """Where Find-Plume starts (m), section IV."""
    start_heading_deg: float = 100.0
    """The vehicle's initial heading (deg): the first Find-Plume course, so no turn is wasted."""
    speed_mps: float = 2.0
    depth_m: float = 10.0
    current_mps: float = 0.5
    """Mean current along +x (m/s) of the uniform current (``flow`` None); a meandering ``flow`` has its own mean."""
    flow: MeanderingFlowConfig | None = None
    """The current: None is a uniform steady current of ``current_mps`` along +x; a
    :class:`MeanderingFlowConfig` is that meandering current."""
    plume: PlumeConfig = PlumeConfig()
    chem_sensor: SensorConfig = SensorConfig()
    flow_sensor: FlowSensorConfig = FlowSensorConfig()
    spin_up_s: float = 1200.0
    """Development time of the plume before t = 0 (s)."""
    spin_up_method: str = "auto"
    """How the plume is developed (``LagrangianPlume.spin_up``): ``'closed_form'`` draws it in one
    pass with the statistics of the stepped spin-up (a uniform steady current only: ``flow``
    None), ``'stepped'`` moves it every ``spin_up_step_s``, ``'auto'`` draws it when it can."""
    spin_up_step_s: float = 1.0
    """The stepped spin-up's step (s); coarser than the mission's moves (``plume.update_interval_s``) is fine."""
    freeze_after_spin_up: bool = False
    """Freeze the plume (particles and current) after its spin-up: the paper's meandering run uses
    a static plume (section IV, Fig. 8)."""
    time_limit_s: float = 1800.0
    success_radius_m: float = 5.0
    """A declaration within this distance of the true source is a success (issue 5)."""
    area_margin_m: float = 100.0
    """A vehicle farther than this outside the operational area ends the episode (a truncation,
    issue 12). The planner's search turns at the area's edges and its rectangles reach about
    30 m beyond them; 100 m (50 s at 2 m/s) leaves those alone and stops a vehicle that has
    lost its way (or left the plume's domain, which pads the area by 50 m) long before the time limit."""

    def __post_init__(self):
        self.validate()

    def validate(self) -> None:
        """Raise :class:`ConfigError` naming the field, the value and what is allowed."""
        if not isinstance(self.name, str) or not self.name:
            raise ConfigError("Scenario.name", self.name, "must be a non-empty string")
        check_interval(self, "area_x_m", self.area_x_m)
        check_interval(self, "area_y_m", self.area_y_m)
        check_vector(self, "start_xy", self.start_xy, 2)
        (x0, x1), (y0, y1) = self.area_x_m, self.area_y_m
        if not (x0 <= self.start_xy[0] <= x1 and y0 <= self.start_xy[1] <= y1):
            raise ConfigError("Scenario.start_xy", self.start_xy, f"must lie in the area [{x0:g}, {x1:g}] x [{y0:g}, {y1:g}] m")
        check_finite(self, "start_heading_deg", self.start_heading_deg)
        check_range(self, "speed_mps", self.speed_mps, 0.0, MAX_SPEED_MPS, low_open=True)
        for name, cls in (("plume", PlumeConfig), ("chem_sensor", SensorConfig), ("flow_sensor", FlowSensorConfig)):
            if not isinstance(getattr(self, name), cls):
                raise ConfigError(f"Scenario.{name}", getattr(self, name), f"must be a {cls.__name__}")
        if self.flow is not None and not isinstance(self.flow, MeanderingFlowConfig):
            raise ConfigError("Scenario.flow", self.flow, "must be None or a MeanderingFlowConfig")
        # Between the surface (z = 0) and the seabed: the bottom of the plume's water column
        # (PlumeConfig.domain, -30 m by default, the scene's seabed).
        seabed_m = -float(self.plume.domain[2][0])
        check_finite(self, "depth_m", self.depth_m)
        if not 0.0 < self.depth_m < seabed_m:
            raise ConfigError(
                "Scenario.depth_m", self.depth_m,
                f"must be in (0, {seabed_m:g}) m: between the surface (z = 0) and the seabed (z = -{seabed_m:g} m, PlumeConfig.domain)",
            )  # fmt: skip
        check_range(self, "current_mps", self.current_mps, 0.0, MAX_CURRENT_MPS)
        check_range(self, "plume.release_rate", self.plume.release_rate, 0.0, MAX_RELEASE_RATE_PER_S, low_open=True)
        check_int(self, "plume.max_particles", self.plume.max_particles, 1, MAX_PARTICLES)
        if self.spin_up_s is not None:
            check_range(self, "spin_up_s", self.spin_up_s, 0.0, MAX_SPIN_UP_S)
        check_choice(self, "spin_up_method", self.spin_up_method, SPIN_UP_METHODS)
        check_range(self, "spin_up_step_s", self.spin_up_step_s, MIN_SPIN_UP_STEP_S, MAX_SPIN_UP_S)
        if self.spin_up_method == "closed_form":
            from plumesim.fields.flow import UniformFlow
            from plumesim.fields.plume import closed_form_obstacle

            why = "needs a uniform steady current (flow None)" if self.flow is not None else (
                closed_form_obstacle(self.plume, UniformFlow((self.current_mps, 0.0, 0.0))))  # fmt: skip
            if why is not None:
                raise ConfigError("Scenario.spin_up_method", self.spin_up_method, why)
        check_bool(self, "freeze_after_spin_up", self.freeze_after_spin_up)
        check_range(self, "time_limit_s", self.time_limit_s, CONTROL_PERIOD_S, MAX_TIME_LIMIT_S)
        check_range(self, "success_radius_m", self.success_radius_m, 0.0, MAX_SUCCESS_RADIUS_M, low_open=True)
        check_nonnegative(self, "area_margin_m", self.area_margin_m)

    def outside_area_m(self, xy) -> float:
        """How far (m) the point ``xy`` lies outside the operational area (0 inside or on its edge)."""
        (x0, x1), (y0, y1) = self.area_x_m, self.area_y_m
        dx = max(x0 - xy[0], 0.0, xy[0] - x1)
        dy = max(y0 - xy[1], 0.0, xy[1] - y1)
        return float(np.hypot(dx, dy))

    @property
    def source_xy(self) -> tuple[float, float]:
        return (float(self.plume.source[0]), float(self.plume.source[1]))

    def build_flow(self, seed):
        """This scenario's current (its speed and meandering config) for ``seed``, not yet stepped."""
        from plumesim.fields.flow import current_from_config

        return current_from_config(self.flow, seed=seed, speed_mps=self.current_mps)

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
        return (self.plume, self.flow, self.current_mps, self.spin_up_s, self.spin_up_method, self.spin_up_step_s,
                self.freeze_after_spin_up, seed)  # fmt: skip

    def _develop_plume(self, seed, flow):
        from plumesim.fields.plume import developed_plume

        return developed_plume(
            seed=seed, config=self.plume, spin_up_s=self.spin_up_s, dt=self.spin_up_step_s, current_mps=self.current_mps,
            flow_config=self.flow, flow=flow, freeze=self.freeze_after_spin_up, spin_up_method=self.spin_up_method,
        )  # fmt: skip


_REUSE: list[tuple[dict, bool]] = []
"""The stack of active :func:`reusing_plumes` caches and their ``lockstep`` (process-local)."""


@contextlib.contextmanager
def reusing_plumes(lockstep: bool = False):
    """Within the block, :meth:`Scenario.build_plume` develops each distinct plume once and hands
    out copies (a batch's strategies of one seed fly the same plume: one spin-up, not one each).

    ``lockstep``: hand out views of that one plume instead of copies
    (:class:`plumesim.fields.shared.PlumeView`), for missions that are all reset before any of them
    steps and then step in turn, control step by control step (``plumesim.mission.missions.fly_together``):
    each move of the plume is then made once for all of them. The cache lives as long as the block
    (nested blocks share nothing) and holds one spun-up plume per set-up; outside it every plume is computed.
    """
    _REUSE.append(({}, bool(lockstep)))
    try:
        yield
    finally:
        _REUSE.pop()


def planner_config_for_scenario(scenario: Scenario, strategy: str, config=None):
    """The planner config of ``strategy`` (``config``, default its class's) with the mission's
    area, speed and depth (:data:`MISSION_FIELDS`) taken from ``scenario``.

    A ``config`` that sets one of them to a value other than both the scenario's and its class's
    default is refused (ConfigError naming the field): the scenario is their one source.
    """
    cls = config_class(strategy)
    cfg = config if config is not None else cls()
    default = cls()
    for name in MISSION_FIELDS:
        value, wanted = getattr(cfg, name), getattr(scenario, name)
        if value != wanted and value != getattr(default, name):
            raise ConfigError(
                f"{type(cfg).__name__}.{name}", value, f"is the scenario's ({wanted!r}): set Scenario.{name} instead"
            )
    return dataclasses.replace(cfg, **{name: getattr(scenario, name) for name in MISSION_FIELDS})


def scenario_streams(seed: int) -> tuple[np.random.SeedSequence, np.random.SeedSequence]:
    """The chemical-sensor and flow-sensor noise streams of ``seed`` (children 2 and 3, see the module docstring)."""
    children = np.random.SeedSequence(seed).spawn(4)
    return children[2], children[3]


_PLUME = dict(
    release_rate=100.0,
    diffusivity=(0.02, 0.02, 0.01),
    sensing_kernel="gaussian",
    puff_sigma_m=0.5,
    update_interval_s=0.5,
)
_SENSORS = SensorConfig(threshold_gpm3=1e-3)

SCENARIOS: dict[str, Scenario] = {
    "straight": Scenario(name="straight", plume=PlumeConfig(**_PLUME), chem_sensor=_SENSORS),
    "meander": Scenario(
        name="meander",
        flow=MeanderingFlowConfig.meander(),
        plume=PlumeConfig(**_PLUME),
        chem_sensor=_SENSORS,
        freeze_after_spin_up=True,
    ),
    "dynamic": Scenario(
        name="dynamic",
        flow=MeanderingFlowConfig.dynamic(noise_gain=0.4),
        plume=PlumeConfig(**{**_PLUME, "release_rate": 50.0}),
        chem_sensor=_SENSORS,
    ),
    "dynamic_strong": Scenario(
        name="dynamic_strong",
        flow=MeanderingFlowConfig.dynamic(),
        plume=PlumeConfig(**{**_PLUME, "release_rate": 50.0}),
        chem_sensor=_SENSORS,
    ),
}


def scenario_order(name: str) -> int:
    """Sort key: the seed paper's order of the scenarios (section IV), other names after them."""
    names = list(SCENARIOS)
    return names.index(name) if name in names else len(names)


def get_scenario(name: str) -> Scenario:
    """The scenario called ``name``; an unknown name raises ``ConfigError`` listing the known ones."""
    if name not in SCENARIOS:
        raise ConfigError("scenario", name, f"must be one of {', '.join(map(repr, SCENARIOS))}")
    return SCENARIOS[name]


def export_scenario(path, scenario="straight", seed: int = 0, *, x=None, y=None, z=None, duration_s: float = 300.0,
                    interval_s: float = 5.0, dtype=np.float32) -> "pathlib.Path":  # fmt: skip
    """A scenario's plume and current (spun up as a mission's are) sampled every
    ``interval_s`` for ``duration_s`` on a grid (default: x over the area every 10 m, y within 100 m
    of the source every 5 m, the mission depth) and written by :func:`plumesim.fields.gridded.export_fields`."""
    from plumesim.fields.gridded import export_fields
    from plumesim.validation import check_seed

    scn = scenario if isinstance(scenario, Scenario) else get_scenario(scenario)
    check_seed("export_scenario", "seed", seed)
    if not (math.isfinite(duration_s) and duration_s >= 0):
        raise ValueError(f"duration_s = {duration_s!r}: must be finite and >= 0")
    if not (math.isfinite(interval_s) and interval_s > 0):
        raise ValueError(f"interval_s = {interval_s!r}: must be finite and > 0")
    sx, sy = scn.source_xy
    x = np.arange(scn.area_x_m[0], scn.area_x_m[1] + 1e-9, 10.0) if x is None else x
    y = np.arange(sy - 100.0, sy + 100.0 + 1e-9, 5.0) if y is None else y
    z = (-scn.depth_m,) if z is None else z
    times = np.arange(0.0, duration_s + 1e-9, interval_s)
    plume = scn.build_plume(seed)
    meta = {"scenario": scn.name, "seed": int(seed), "spin_up_s": float(scn.spin_up_s),
            "source_xyz_m": list(map(float, scn.plume.source))}  # fmt: skip
    return export_fields(path, plume, plume.flow, x=x, y=y, z=z, times_s=times, step_s=scn.plume.update_interval_s,
                         dtype=dtype, attrs={k: (str(v) if isinstance(v, list) else v) for k, v in meta.items()})  # fmt: skip
