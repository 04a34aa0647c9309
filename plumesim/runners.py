"""Monte Carlo runners: one mission from a :class:`~plumesim.evaluation.MissionSpec`, with its overrides.

A spec's overrides are dotted paths ``section.field`` applied to the mission's configs:

==================  ====================================================================
``planner.*``       the planner's config (PlannerConfig for 'dual', RobustPlannerConfig for
                    'dual_robust', FlowMothConfig for 'flow')
``sensor.*``        the scenario's chemical sensors (SensorConfig; ``sensor.separation_m``
                    also moves the MJCF sites ``chem_left`` / ``chem_right``)
``plume.*``         the scenario's plume (PlumeConfig)
``flow_sensor.*``   the baseline's flow sensor (FlowSensorConfig)
``scenario.*``      the scenario itself (Scenario: time limit, spin-up, current speed, ...)
``vehicle.*``       the kinematic harness's point vehicle (KinematicVehicleConfig), or for the
                    MuJoCo vehicle ``vehicle.hydrodynamics`` ('prestero' or 'mujoco')
``guidance.*``      the line-of-sight guidance (GuidanceConfig), both vehicles
``autopilot.*``     the MuJoCo vehicle's autopilots (AutopilotConfig)
==================  ====================================================================

:func:`mujoco_runner` needs the environment factory (``tasks.load``) as an argument, since
plumesim never imports ``tasks``: bind it with ``functools.partial(mujoco_runner,
make_env=tasks.load)``, which pickles for the process pool and Ray.
"""

from __future__ import annotations

import dataclasses
from typing import Any, Callable, Mapping

from plumesim.config import AutopilotConfig, ConfigError, GuidanceConfig
from plumesim.planner import config_class
from plumesim.scenarios import Scenario, get_scenario

__all__ = [
    "SECTIONS",
    "apply_overrides",
    "split_overrides",
    "scenario_for",
    "planner_config_for",
    "mujoco_runner",
    "kinematic_runner",
]

SECTIONS = ("planner", "sensor", "plume", "flow_sensor", "scenario", "vehicle", "guidance", "autopilot")


def apply_overrides(config, changes: Mapping[str, Any], section: str):
    """``config`` (a dataclass) with ``changes`` {field: value} applied; unknown fields raise ConfigError."""
    if not changes:
        return config
    known = {f.name for f in dataclasses.fields(config)}
    for field, value in changes.items():
        if field not in known:
            raise ConfigError(f"{section}.{field}", value, f"is not a field of {type(config).__name__} (fields: {', '.join(sorted(known))})")
    return dataclasses.replace(config, **{k: tuple(v) if isinstance(v, list) else v for k, v in changes.items()})


def split_overrides(overrides) -> dict[str, dict[str, Any]]:
    """``{"planner.theta_tr_deg": 15}`` -> ``{"planner": {"theta_tr_deg": 15}, ...}``, checking the sections."""
    out: dict[str, dict[str, Any]] = {s: {} for s in SECTIONS}
    for path, value in dict(overrides).items():
        section, _, field = str(path).partition(".")
        if section not in out or not field:
            raise ConfigError("overrides", path, f"must be section.field with a section in {', '.join(SECTIONS)}")
        out[section][field] = value
    return out


def scenario_for(name: str, sections: Mapping[str, Mapping[str, Any]]) -> Scenario:
    """The named scenario with the ``scenario``, ``sensor``, ``plume`` and ``flow_sensor`` overrides applied."""
    scn = get_scenario(name)
    scn = dataclasses.replace(
        scn,
        chem_sensor=apply_overrides(scn.chem_sensor, sections.get("sensor", {}), "sensor"),
        plume=apply_overrides(scn.plume, sections.get("plume", {}), "plume"),
        flow_sensor=apply_overrides(scn.flow_sensor, sections.get("flow_sensor", {}), "flow_sensor"),
    )
    return apply_overrides(scn, sections.get("scenario", {}), "scenario")


def planner_config_for(strategy: str, sections: Mapping[str, Mapping[str, Any]]):
    """The strategy's planner config with the ``planner`` overrides applied."""
    return apply_overrides(config_class(strategy)(), sections.get("planner", {}), "planner")


def mujoco_runner(spec, *, make_env: Callable[..., Any]) -> dict:
    """One mission of the MuJoCo REMUS 100 in ``make_env(spec.task, seed=spec.seed, scenario=..., ...)``."""
    from plumesim.missions import run_mission
    from plumesim.policy import PlannerPolicy

    sections = split_overrides(spec.overrides)
    vehicle = dict(sections["vehicle"])
    hydrodynamics = vehicle.pop("hydrodynamics", "prestero")
    if vehicle:
        raise ConfigError("overrides", sorted(f"vehicle.{k}" for k in vehicle), "the MuJoCo runner knows vehicle.hydrodynamics only")
    scenario = scenario_for(spec.task, sections)
    env = make_env(spec.task, seed=spec.seed, scenario=scenario, hydrodynamics=hydrodynamics)
    policy = PlannerPolicy(
        spec.strategy,
        planner_config_for(spec.strategy, sections),
        guidance_config=apply_overrides(GuidanceConfig(), sections["guidance"], "guidance"),
        autopilot_config=apply_overrides(AutopilotConfig(), sections["autopilot"], "autopilot"),
        control_timestep_s=env.control_timestep(),
        sensor_config=scenario.chem_sensor,
    )
    summary, _ = run_mission(env, policy, task=spec.task, strategy=spec.strategy, seed=spec.seed)
    return summary


def kinematic_runner(spec) -> dict:
    """One mission of the kinematic harness's point vehicle (plumesim.kinematic), the same plume and sensors."""
    from plumesim.kinematic import KinematicVehicleConfig, run_kinematic_mission

    sections = split_overrides(spec.overrides)
    if sections["autopilot"]:
        raise ConfigError("overrides", sorted(f"autopilot.{k}" for k in sections["autopilot"]), "the point vehicle has no autopilots")
    scenario = scenario_for(spec.task, sections)
    vehicle = apply_overrides(KinematicVehicleConfig(speed_mps=scenario.speed_mps), sections["vehicle"], "vehicle")
    summary, _ = run_kinematic_mission(
        scenario,
        spec.strategy,
        spec.seed,
        planner_config=planner_config_for(spec.strategy, sections),
        vehicle_config=vehicle,
        guidance_config=apply_overrides(GuidanceConfig(), sections["guidance"], "guidance"),
    )
    return summary
