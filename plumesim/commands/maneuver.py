"""Run one manoeuvring trial of the MuJoCo REMUS 100 and print its figures.

``plumesim maneuver {speed,turn,zigzag,dive} --thrust-n T [--rudder-deg D]
[--pitch-ref-deg P] [--duration SECONDS] [--hydrodynamics prestero|mujoco] [--timestep-s S] --json``
(in a checkout also ``python scripts/maneuver.py``, the same options; the laws are in
plumesim.vehicle.maneuvers). --rudder-deg is for turn and zigzag, --pitch-ref-deg for dive:
giving one to a trial that does not use it is refused. Every value is checked before the trial
runs. Exit code 0 when the trial ran, 2 on bad arguments, 3 when MUJOCO_GL is unusable.
"""

import json

from plumesim import cli  # imports no MuJoCo; the rest is imported once MUJOCO_GL is checked

_OPTIONS = {"rudder_deg": "--rudder-deg", "pitch_ref_deg": "--pitch-ref-deg"}


def build_parser(prog: str | None = None) -> cli.ArgumentParser:
    from plumesim.vehicle.config import HYDRODYNAMICS_MODELS, VehicleConfig
    from plumesim.vehicle.maneuvers import MANEUVERS, MAX_DURATION_S, MIN_DURATION_S

    parser = cli.ArgumentParser(prog=prog, description=__doc__)
    parser.add_argument("maneuver", choices=MANEUVERS)
    parser.add_argument(
        "--thrust-n",
        type=cli.number(gt=0.0, le=VehicleConfig.max_thrust_n, why="N, up to VehicleConfig.max_thrust_n"),
        required=True,
        help="constant propeller thrust (N)",
    )
    parser.add_argument(
        "--rudder-deg",
        type=cli.number(ge=-VehicleConfig.max_fin_deg, le=VehicleConfig.max_fin_deg, why="degrees, the fins' limit"),
        default=None,
        help="turn: fixed rudder (default 10); zigzag: +-rudder (default 20)",
    )
    parser.add_argument(
        "--pitch-ref-deg",
        type=cli.number(gt=-90.0, lt=90.0, why="degrees, nose up positive"),
        default=None,
        help="dive: pitch reference, nose up positive (default 0)",
    )
    parser.add_argument(
        "--duration",
        type=cli.number(
            ge=MIN_DURATION_S,
            le=MAX_DURATION_S,
            why="seconds; the figures need a second, every trial settles well within an hour",
        ),
        default=None,
        help="seconds (defaults: speed 60, turn 120, zigzag 60, dive 30)",
    )
    parser.add_argument("--hydrodynamics", choices=HYDRODYNAMICS_MODELS, default="prestero")
    parser.add_argument(
        "--timestep-s",
        type=cli.number(gt=0.0, why="seconds"),
        default=VehicleConfig.timestep_s,
        help="the physics step (default 0.01 s; it must divide the 0.1 s control step)",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object (the default output too)")
    return parser


def main(argv=None, prog: str | None = None) -> int:
    cli.exit_on_bad_backend(renders=False, dm_control=False)  # MUJOCO_GL=egl unless set; checked before MuJoCo is imported
    parser = build_parser(prog)
    args = parser.parse_args(argv)

    from plumesim.validation import ConfigError
    from plumesim.vehicle.config import VehicleConfig
    from plumesim.vehicle.maneuvers import USES, maneuver_report

    for name, option in _OPTIONS.items():
        value = getattr(args, name)
        if value is not None and name not in USES[args.maneuver]:
            users = [k for k, used in USES.items() if name in used]
            who = f"the {users[0]} trial does" if len(users) == 1 else f"the {' and '.join(users)} trials do"
            parser.fail(cli.UsageError(option, value, f"the {args.maneuver} trial does not use it ({who})"))
    try:
        config = VehicleConfig(hydrodynamics=args.hydrodynamics, timestep_s=args.timestep_s)
    except ConfigError as exc:
        parser.fail(cli.UsageError("--timestep-s", args.timestep_s, str(exc)))
    try:
        report = maneuver_report(
            args.maneuver,
            args.thrust_n,
            rudder_deg=args.rudder_deg,
            pitch_ref_deg=args.pitch_ref_deg,
            duration_s=args.duration,
            config=config,
        )
    except (ValueError, ConfigError) as exc:
        return cli.fail(cli.EXIT_USAGE, str(exc))
    print(json.dumps(report, indent=None if args.json else 2))
    return 0
