"""Monte Carlo runners: one mission from a :class:`~plumesim.evaluation.batch.MissionSpec`, with its overrides.

A spec's overrides are dotted paths ``section.field`` applied to the mission's configs:

==================  ====================================================================
``planner.*``       the planner's config (PlannerConfig for 'dual', RobustPlannerConfig for
                    'dual_robust', FlowMothConfig for 'flow')
``sensor.*``        the scenario's chemical sensors (SensorConfig; ``sensor.separation_m``
                    also moves the MJCF sites ``chem_left`` / ``chem_right``)
``plume.*``         the scenario's plume (PlumeConfig)
``flow_sensor.*``   the baseline's flow sensor (FlowSensorConfig)
``scenario.*``      the scenario itself (Scenario: time limit, spin-up, current speed, ...;
                    a vector in brackets, ``scenario.start_xy=[480,-200]``)
``geometry.*``      a random task's distributions (RandomGeometry: current speed range, ...)
``vehicle.*``       the kinematic harness's point vehicle (KinematicVehicleConfig), or for the
                    MuJoCo vehicle ``vehicle.hydrodynamics`` ('prestero' or 'mujoco') and
                    ``vehicle.timestep_s`` (the physics step, VehicleConfig's)
``guidance.*``      the line-of-sight guidance (GuidanceConfig), both vehicles
``autopilot.*``     the MuJoCo vehicle's autopilots (AutopilotConfig)
==================  ====================================================================

:func:`mujoco_runner` needs the environment factory (``tasks.load``) as an argument, since
plumesim never imports ``tasks``: bind it with ``functools.partial(mujoco_runner,
make_env=tasks.load)``, which pickles for the process pool and Ray. :func:`check_specs` builds
every config a batch's missions will use, without flying, so a bad override (an unknown field,
a wrong type, a value out of range) is refused once, before the batch starts.
"""

from __future__ import annotations

import dataclasses
import json
import math
import numbers
import sys
from typing import Any, Callable, Mapping

from plumesim.gnc.config import AutopilotConfig, GuidanceConfig
from plumesim.mission.brief import MISSION_FIELDS, planner_config_for_scenario
from plumesim.mission.registry import get_scenario
from plumesim.mission.scenarios import Scenario
from plumesim.planner import config_class
from plumesim.validation import ConfigError

__all__ = [
    "SECTIONS",
    "apply_overrides",
    "split_overrides",
    "scenario_for",
    "planner_config_for",
    "mujoco_runner",
    "mujoco_flight",
    "kinematic_runner",
    "kinematic_runner_flight",
    "check_specs",
]

SECTIONS = ("planner", "sensor", "plume", "flow_sensor", "scenario", "geometry", "vehicle", "guidance", "autopilot")
DRAWN_FIELDS = {"scenario": ("start_xy", "start_heading_deg", "current_mps", "current_dir_deg", "flow_dir_prior_error_deg"),
                "plume": ("source",)}  # fmt: skip
"""The fields a random task draws for each episode: an override of them is refused there."""


def _check_type(config, section: str, field: str, value):
    """``value`` for ``config.field`` if it has the field's type (a list for a tuple), else a ConfigError.

    A list or an object given to a field of one value (a number, a flag, a string) is refused
    here, as is a number too large for a float or a subnormal one (``1e-320``: no value a user means).
    """
    current = getattr(config, field)
    name = f"{section}.{field}"
    is_number = isinstance(value, numbers.Real) and not isinstance(value, bool)
    if is_number:
        try:
            tiny = 0 < abs(float(value)) < sys.float_info.min
        except OverflowError:  # an integer of hundreds of digits
            raise ConfigError(name, value, "is too large for a float (at most about 1.8e308)") from None
        if tiny:
            raise ConfigError(name, value, f"is subnormal (below {sys.float_info.min:.3g}): no value a user means")
    if isinstance(value, (list, tuple, dict)) and not isinstance(current, tuple) and not dataclasses.is_dataclass(current) \
            and current is not None:  # fmt: skip
        kind, shown = ("an object", value) if isinstance(value, dict) else ("a list", list(value))
        raise ConfigError(name, shown, f"is {kind}: the field holds one value, like {current!r}")
    if isinstance(current, bool):
        if not isinstance(value, bool):
            raise ConfigError(name, value, "must be true or false")
    elif isinstance(current, numbers.Integral):
        if not (is_number and float(value).is_integer()):
            raise ConfigError(name, value, "must be an integer")
        value = int(value)
    elif isinstance(current, numbers.Real):
        if not is_number or (math.isfinite(current) and not math.isfinite(value)):
            raise ConfigError(name, value, "must be a finite number")
        value = float(value)
    elif isinstance(current, str):
        if not isinstance(value, str):
            raise ConfigError(name, value, "must be a string")
    elif isinstance(current, tuple):
        if (
            not isinstance(value, (list, tuple))
            or (current and len(value) != len(current))
            or any(
                isinstance(c, numbers.Real) and not (isinstance(v, numbers.Real) and not isinstance(v, bool) and math.isfinite(v))
                for c, v in zip(current, value)
            )
        ):
            raise ConfigError(name, value, f"must be a list of {len(current)} finite values, like {list(current)}")
        value = tuple(value)
    elif dataclasses.is_dataclass(current):
        raise ConfigError(name, value, f"is a {type(current).__name__}: set its fields one by one")
    elif current is None:
        hint = str(next(f.type for f in dataclasses.fields(config) if f.name == field))
        if (
            value is not None
            and ("float" in hint or "int" in hint)
            and "tuple" not in hint
            and not (is_number and math.isfinite(value))
        ):
            raise ConfigError(name, value, "must be a finite number or null")
        if isinstance(value, list):
            value = tuple(value)  # the configs hold tuples
    return value


def apply_overrides(config, changes: Mapping[str, Any], section: str):
    """``config`` (a dataclass) with ``changes`` {field: value} applied.

    Raises ConfigError (naming ``section.field``) for an unknown field, a value of another type
    than the field's (a number for a number, true/false for a flag, a list for a tuple, ...),
    and, through the config's own validation, a value out of range.
    """
    if not changes:
        return config
    known = {f.name for f in dataclasses.fields(config)}
    checked = {}
    for field, value in changes.items():
        if field not in known:
            raise ConfigError(
                f"{section}.{field}", value, f"is not a field of {type(config).__name__} (fields: {', '.join(sorted(known))})"
            )
        checked[field] = _check_type(config, section, field, value)
    try:
        return dataclasses.replace(config, **checked)
    except ConfigError:
        raise
    except (TypeError, ValueError) as exc:  # a validation that met a value it did not expect
        field, value = next(iter(checked.items())) if len(checked) == 1 else (", ".join(checked), tuple(checked.values()))
        raise ConfigError(f"{section}.{field}", value, f"refused by {type(config).__name__} ({exc})") from None


def split_overrides(overrides) -> dict[str, dict[str, Any]]:
    """``{"planner.theta_tr_deg": 15}`` -> ``{"planner": {"theta_tr_deg": 15}, ...}``, checking the sections."""
    out: dict[str, dict[str, Any]] = {s: {} for s in SECTIONS}
    for path, value in dict(overrides).items():
        section, _, field = str(path).partition(".")
        if section not in out or not field:
            raise ConfigError("overrides", path, f"must be section.field with a section in {', '.join(SECTIONS)}")
        out[section][field] = value
    return out


def scenario_for(name: str, sections: Mapping[str, Mapping[str, Any]], scenario_json: str | None = None) -> Scenario:
    """The named scenario (or the one of ``scenario_json``, a file's) with the ``scenario``, ``geometry``,
    ``sensor``, ``plume`` and ``flow_sensor`` overrides applied.

    Raises:
        ConfigError: an override that is not a field, of the wrong type or out of range; an override of a
            field a random task draws; ``geometry.*`` on a scenario without a random geometry.
    """
    if scenario_json is None:
        scn = get_scenario(name)
    else:
        from plumesim.mission.scenario_files import scenario_from_dict

        scn = scenario_from_dict(json.loads(scenario_json)["scenario"])
    if scn.geometry is not None:
        for section, fields in DRAWN_FIELDS.items():
            for field in fields:
                if field in sections.get(section, {}):
                    raise ConfigError(f"{section}.{field}", sections[section][field],
                                      f"is drawn for each episode of {name!r} (a random task): set geometry.* instead")  # fmt: skip
    if sections.get("geometry"):
        if scn.geometry is None:
            raise ConfigError(
                "geometry", dict(sections["geometry"]), f"applies to random tasks only ({name!r} has its own geometry)"
            )
        scn = dataclasses.replace(scn, geometry=apply_overrides(scn.geometry, sections["geometry"], "geometry"))
    scn = dataclasses.replace(
        scn,
        chem_sensor=apply_overrides(scn.chem_sensor, sections.get("sensor", {}), "sensor"),
        plume=apply_overrides(scn.plume, sections.get("plume", {}), "plume"),
        flow_sensor=apply_overrides(scn.flow_sensor, sections.get("flow_sensor", {}), "flow_sensor"),
    )
    return apply_overrides(scn, sections.get("scenario", {}), "scenario")


def planner_config_for(strategy: str, sections: Mapping[str, Mapping[str, Any]], scenario: Scenario):
    """The strategy's planner config with the ``planner`` overrides applied and the mission's area,
    speed and depth from ``scenario`` (an override of those is refused: they are ``scenario.*``)."""
    changes = sections.get("planner", {})
    for name in MISSION_FIELDS:
        if name in changes:
            raise ConfigError(f"planner.{name}", changes[name], f"is the scenario's: set scenario.{name} instead")
    return planner_config_for_scenario(scenario, strategy, apply_overrides(config_class(strategy)(), changes, "planner"))


MUJOCO_VEHICLE_FIELDS = ("hydrodynamics", "timestep_s")
"""The ``vehicle.*`` overrides of a MuJoCo mission (VehicleConfig's fields the task builds its scene from)."""


def _mujoco_configs(spec) -> dict[str, Any]:
    """What :func:`mujoco_runner` builds from a spec before it makes the environment."""
    sections = split_overrides(spec.overrides)
    vehicle = dict(sections["vehicle"])
    known = {k: vehicle.pop(k) for k in MUJOCO_VEHICLE_FIELDS if k in vehicle}
    if vehicle:
        raise ConfigError(
            "overrides", sorted(f"vehicle.{k}" for k in vehicle),
            f"the MuJoCo runner knows {' and '.join(f'vehicle.{k}' for k in MUJOCO_VEHICLE_FIELDS)} only",
        )  # fmt: skip
    from plumesim.validation import check_choice
    from plumesim.vehicle.config import HYDRODYNAMICS_MODELS, VehicleConfig

    check_choice("vehicle", "hydrodynamics", known.get("hydrodynamics", "prestero"), HYDRODYNAMICS_MODELS)
    vehicle_config = apply_overrides(VehicleConfig(), known, "vehicle")
    scenario = scenario_for(spec.task, sections, spec.scenario)
    return {
        "scenario": scenario,
        "hydrodynamics": vehicle_config.hydrodynamics,
        "timestep_s": vehicle_config.timestep_s,
        "planner": planner_config_for(spec.strategy, sections, scenario),
        "guidance": apply_overrides(GuidanceConfig(), sections["guidance"], "guidance"),
        "autopilot": apply_overrides(AutopilotConfig(), sections["autopilot"], "autopilot"),
    }


def mujoco_runner(spec, *, make_env: Callable[..., Any]) -> dict:
    """One mission of the MuJoCo REMUS 100 in ``make_env(spec.task, seed=spec.seed, scenario=..., ...)``."""
    from plumesim.mission.missions import drive

    return drive(mujoco_flight(spec, make_env=make_env))


def mujoco_flight(spec, *, make_env: Callable[..., Any]):
    """:func:`mujoco_runner`'s mission as a flight (``plumesim.mission.missions.flight``): a generator that
    yields after the reset and each control step and returns the summary. The batch flies the missions
    that share a plume together this way (``plumesim.evaluation.batch``)."""
    from plumesim.mission.missions import flight
    from plumesim.mission.policy import PlannerPolicy

    configs = _mujoco_configs(spec)
    # A file's scenario replaces a task's own: the name then only picks a task of the suite to load it in.
    task = spec.task if spec.scenario is None else "straight"
    env = make_env(task, seed=spec.seed, scenario=configs["scenario"], hydrodynamics=configs["hydrodynamics"],
                   timestep_s=configs["timestep_s"])  # fmt: skip
    policy = PlannerPolicy(
        spec.strategy,
        configs["planner"],
        guidance_config=configs["guidance"],
        autopilot_config=configs["autopilot"],
        control_timestep_s=env.control_timestep(),
        scenario=configs["scenario"],
    )
    summary, _ = yield from flight(env, policy, task=spec.task, strategy=spec.strategy, seed=spec.seed)
    return summary


mujoco_runner.flight = mujoco_flight
"""The batch finds a runner's flight form here (``plumesim.evaluation.batch``)."""


def _kinematic_configs(spec) -> dict[str, Any]:
    """What :func:`kinematic_runner` builds from a spec before it flies."""
    from plumesim.mission.kinematic import KinematicVehicleConfig

    sections = split_overrides(spec.overrides)
    if sections["autopilot"]:
        raise ConfigError(
            "overrides", sorted(f"autopilot.{k}" for k in sections["autopilot"]), "the point vehicle has no autopilots"
        )
    scenario = scenario_for(spec.task, sections, spec.scenario)
    return {
        "scenario": scenario,
        "planner": planner_config_for(spec.strategy, sections, scenario),
        "vehicle": apply_overrides(KinematicVehicleConfig(speed_mps=scenario.speed_mps), sections["vehicle"], "vehicle"),
        "guidance": apply_overrides(GuidanceConfig(), sections["guidance"], "guidance"),
    }


def kinematic_runner(spec) -> dict:
    """One mission of the kinematic harness's point vehicle (plumesim.mission.kinematic), the same plume and sensors."""
    from plumesim.mission.missions import drive

    return drive(kinematic_runner_flight(spec))


def kinematic_runner_flight(spec):
    """:func:`kinematic_runner`'s mission as a flight (see :func:`mujoco_flight`)."""
    from plumesim.mission.kinematic import kinematic_flight

    configs = _kinematic_configs(spec)
    summary, _ = yield from kinematic_flight(
        configs["scenario"],
        spec.strategy,
        spec.seed,
        planner_config=configs["planner"],
        vehicle_config=configs["vehicle"],
        guidance_config=configs["guidance"],
    )
    return summary


kinematic_runner.flight = kinematic_runner_flight


def check_specs(specs) -> None:
    """Build every config the specs' missions will use, without flying: a bad override raises its ConfigError.

    Each distinct (task, strategy, vehicle, overrides) is built once, so a batch of many seeds
    costs no more than its combinations.
    """
    seen = set()
    for spec in specs:
        kind = json.dumps(
            [spec.task, spec.strategy, spec.vehicle, spec.overrides, spec.scenario], default=repr
        )  # values may be lists
        if kind in seen:
            continue
        seen.add(kind)
        (_kinematic_configs if spec.vehicle == "kinematic" else _mujoco_configs)(spec)
