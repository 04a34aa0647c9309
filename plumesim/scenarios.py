"""The mission scenarios as data: one small table of config objects (seed paper, section IV).

A :class:`Scenario` says everything a host needs to set a mission up: the operational area,
the start, speed and depth, which current and plume (by the name ``plumesim.plume.plume_for_scenario``
knows, with this scenario's :class:`~plumesim.config.PlumeConfig` and spin-up), the chemical
sensors, the baseline's flow sensor and the time limit. The kinematic harness and the MuJoCo
missions read the same table, so both fly the same plume for a seed.

``straight`` (Figs. 5-7): a uniform steady current of 0.5 m/s along +x (``flow_for_scenario``)
and the 1 m source at (50, 0, -10). The values chosen, and why (the paper gives none; checked
with ``scripts/kinematic_sweep.py``, README "Kinematic harness"):
- eddy diffusivities K = (0.02, 0.02, 0.01) m^2/s: sigma_y = sqrt(2 K x / U) is 5.7 m at
  400 m from the source, so the detectable plume is about 30 m wide at x ~ 450 m, the few tens
  of metres of Fig. 5 (K_y = 0.2 gives an 80 m wide plume, wider than the figure);
- 100 particles/s (0.01 g each): about 47 particles in a sensing sphere on the centreline at
  x = 450 m, one or two at the edges, so the core is solid and the edges patchy;
- a sensing sphere of 2 m radius and a threshold of 4e-4 g/m^3 (two particles or more): the
  spheres of the two sensors, 0.2 m apart, then differ in the tracer of two crescents a few
  metres apart across the nose, and C(S_L) > C(S_R) follows the side of the centreline often
  enough for the side test (30 of 50) to fire; with a 1 m sphere the two readings are equal in
  most samples and the test almost never does. One particle alone does not count as a detection;
- particles move every 0.5 s (``update_interval_s``) on the 0.1 s mission clock: five times
  fewer plume steps, the sensors still sample at 10 Hz;
- a 1200 s spin-up: the plume front is past x = 600 m (beyond the area) at t = 0.

Seeds: ``SeedSequence(seed).spawn(4)`` gives the current and the plume (children 0 and 1, the
streams ``plume_for_scenario(seed=seed)`` itself uses), the chemical sensors' noise (2) and the
flow sensor's noise (3).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from plumesim.config import ConfigError, PlumeConfig, SensorConfig
from plumesim.planner.config import FlowSensorConfig

__all__ = ["Scenario", "SCENARIOS", "get_scenario", "scenario_streams"]


@dataclasses.dataclass(frozen=True, kw_only=True)
class Scenario:
    """One mission set-up (section IV)."""

    name: str
    """Also the name of the current and plume preset of ``plume_for_scenario``."""
    area_x_m: tuple[float, float] = (0.0, 500.0)
    area_y_m: tuple[float, float] = (-250.0, 250.0)
    start_xy: tuple[float, float] = (500.0, -250.0)
    """Where Find-Plume starts (m), section IV."""
    start_heading_deg: float = 100.0
    """The vehicle's initial heading (deg): the first Find-Plume course, so no turn is wasted."""
    speed_mps: float = 2.0
    depth_m: float = 10.0
    plume: PlumeConfig = PlumeConfig()
    chem_sensor: SensorConfig = SensorConfig()
    flow_sensor: FlowSensorConfig = FlowSensorConfig()
    spin_up_s: float = 1200.0
    """Development time of the plume before t = 0 (s)."""
    time_limit_s: float = 1800.0
    success_radius_m: float = 5.0
    """A declaration within this distance of the true source is a success (issue 5)."""

    @property
    def source_xy(self) -> tuple[float, float]:
        return (float(self.plume.source[0]), float(self.plume.source[1]))

    def build_plume(self, seed: int):
        """The developed plume (and its current, ``plume.flow``) for ``seed``."""
        from plumesim.plume import plume_for_scenario

        return plume_for_scenario(self.name, seed=seed, config=self.plume, spin_up_s=self.spin_up_s)


def scenario_streams(seed: int) -> tuple[np.random.SeedSequence, np.random.SeedSequence]:
    """The chemical-sensor and flow-sensor noise streams of ``seed`` (children 2 and 3, see the module docstring)."""
    children = np.random.SeedSequence(seed).spawn(4)
    return children[2], children[3]


SCENARIOS: dict[str, Scenario] = {
    "straight": Scenario(
        name="straight",
        plume=PlumeConfig(release_rate=100.0, diffusivity=(0.02, 0.02, 0.01), update_interval_s=0.5),
        chem_sensor=SensorConfig(sensing_radius_m=2.0, threshold_gpm3=4e-4),
    ),
    "meander": Scenario(
        name="meander",
        plume=PlumeConfig(release_rate=100.0, diffusivity=(0.02, 0.02, 0.01), update_interval_s=0.5),
        chem_sensor=SensorConfig(sensing_radius_m=2.0, threshold_gpm3=4e-4),
    ),
    "dynamic": Scenario(
        name="dynamic",
        plume=PlumeConfig(release_rate=100.0, diffusivity=(0.02, 0.02, 0.01), update_interval_s=0.5),
        chem_sensor=SensorConfig(sensing_radius_m=2.0, threshold_gpm3=4e-4),
    ),
}


def get_scenario(name: str) -> Scenario:
    """The scenario called ``name``; an unknown name raises ``ConfigError`` listing the known ones."""
    if name not in SCENARIOS:
        raise ConfigError("scenario", name, f"must be one of {', '.join(map(repr, SCENARIOS))}")
    return SCENARIOS[name]
