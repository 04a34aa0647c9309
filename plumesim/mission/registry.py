"""The named scenarios: the seed paper's three missions, the stress test and their random twins.

:data:`SCENARIOS` is the one registry of tasks: the dm_control suite (``tasks``) and the Gymnasium
ids (plumesim.gym) are made from it. Why each value was chosen: docs/guide/scenario_values.md.
"""

from __future__ import annotations

from plumesim.fields.config import MeanderingFlowConfig, PlumeConfig
from plumesim.mission.random_geometry import RandomGeometry
from plumesim.mission.scenarios import Scenario
from plumesim.validation import ConfigError
from plumesim.vehicle.config import SensorConfig

__all__ = ["SCENARIOS", "PAPER_TASKS", "STRESS_TASKS", "RANDOM_TASKS", "get_scenario", "scenario_order"]

_PLUME = dict(
    release_rate=100.0,
    diffusivity=(0.02, 0.02, 0.01),
    sensing_kernel="gaussian",
    puff_sigma_m=0.5,
    update_interval_s=0.5,
)
_SENSORS = SensorConfig(threshold_gpm3=1e-3)

_RANDOM = RandomGeometry()
_RANDOM_PLUME = dict(_PLUME, max_particles=400_000)
"""A slow current holds more particles in the area (release rate times transit time): 0.25 m/s over
the 600 m domain, 2400 s, 240 000 of them at 100 a second."""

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
    "random_straight": Scenario(
        name="random_straight", plume=PlumeConfig(**_RANDOM_PLUME), chem_sensor=_SENSORS, geometry=_RANDOM
    ),
    "random_meander": Scenario(
        name="random_meander",
        flow=MeanderingFlowConfig.meander(),
        plume=PlumeConfig(**_RANDOM_PLUME),
        chem_sensor=_SENSORS,
        freeze_after_spin_up=True,
        geometry=_RANDOM,
    ),
    "random_dynamic": Scenario(
        name="random_dynamic",
        flow=MeanderingFlowConfig.dynamic(noise_gain=0.4),
        plume=PlumeConfig(**{**_RANDOM_PLUME, "release_rate": 50.0}),
        chem_sensor=_SENSORS,
        geometry=_RANDOM,
    ),
    "random_dynamic_strong": Scenario(
        name="random_dynamic_strong",
        flow=MeanderingFlowConfig.dynamic(),
        plume=PlumeConfig(**{**_RANDOM_PLUME, "release_rate": 50.0}),
        chem_sensor=_SENSORS,
        geometry=_RANDOM,
    ),
}
"""Every task's scenario by name: the one registry of the dm_control suite and the Gymnasium ids.
A scenario added here is a task of ``tasks.load`` and an id of plumesim.gym."""
PAPER_TASKS = ("straight", "meander", "dynamic")
"""The seed paper's three missions (section IV, Figs. 5-11)."""
STRESS_TASKS = ("dynamic_strong",)
"""The dynamic mission at its preset's full amplitude: a stress test past the paper's three."""
RANDOM_TASKS = tuple(name for name, scn in SCENARIOS.items() if scn.geometry is not None)
"""The randomized twins of the four: every episode draws its geometry from its seed."""


def scenario_order(name: str) -> int:
    """A sort key: the registry's order of the scenarios (the seed paper's first), other names after them.

    Args:
        name: a scenario's name.

    Returns:
        Its index in :data:`SCENARIOS`; the number of scenarios for a name not in it.
    """
    names = list(SCENARIOS)
    return names.index(name) if name in names else len(names)


def get_scenario(name: str) -> Scenario:
    """The registered scenario of a name.

    Args:
        name: one of :data:`SCENARIOS`.

    Returns:
        The scenario.

    Raises:
        ConfigError: an unknown name, listing the known ones.
    """
    if name not in SCENARIOS:
        raise ConfigError("scenario", name, f"must be one of {', '.join(map(repr, SCENARIOS))}")
    return SCENARIOS[name]
