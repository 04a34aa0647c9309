"""Run one plume-tracing mission of the REMUS 100 in the dm_control environment.

    plumesim mission --task straight --strategy dual --seed 0 --out out/straight --json

(in a checkout also ``python scripts/run_mission.py``, the same options). Prints a short account,
or with --json a last line holding the mission summary as one JSON object. With --out it writes
the log (mission.npz), summary.json and the paper's figures (trajectory over the plume, estimated
centreline direction, heading), all together or none. Every argument and --out are checked
before the mission flies. Exit code 0 when the mission ran (whatever its outcome), 2 on bad
arguments or an --out that cannot be written, 3 when MUJOCO_GL is unusable, 4 when the outputs
could not be written (a full disk: none was left).
"""

import json
import sys

from plumesim import cli  # imports no MuJoCo; the rest is imported once MUJOCO_GL is checked
from plumesim.commands._options import add_flight_options


def build_parser(prog: str | None = None) -> cli.ArgumentParser:
    from plumesim.vehicle.config import HYDRODYNAMICS_MODELS

    parser = cli.ArgumentParser(prog=prog, description=__doc__)
    add_flight_options(parser)
    parser.add_argument("--scenario", type=cli.input_path, default=None, metavar="FILE",
                        help="fly a scenario saved as a file (save_scenario's JSON or export_scenario's .nc/.zarr) instead of --task")  # fmt: skip
    parser.add_argument("--time-limit-s", type=cli.TIME_LIMIT_S, default=None, help="default: the task's (1800 s); at most a day")
    parser.add_argument("--hydrodynamics", choices=HYDRODYNAMICS_MODELS, default="prestero")
    parser.add_argument("--out", type=cli.output_path, default=None, help="folder for the log, summary and figures")
    parser.add_argument("--json", action="store_true", help="print the summary as JSON on the last line")
    return parser


def main(argv=None, prog: str | None = None) -> int:
    cli.exit_on_bad_backend(renders=False)  # MUJOCO_GL=egl unless set; checked before MuJoCo is imported
    parser = build_parser(prog)
    args = parser.parse_args(argv)

    import tasks
    from plumesim.commands.mc import scenario_files
    from plumesim.evaluation.outputs import MISSION_OUTPUTS, write_mission_outputs
    from plumesim.mission.missions import run_mission
    from plumesim.mission.policy import PlannerPolicy

    try:
        scenario, task = None, args.task
        if args.scenario is not None:
            from plumesim.mission.scenario_files import load_scenario

            (task,) = scenario_files([args.scenario])
            scenario = load_scenario(args.scenario)
        if args.out is not None:
            cli.check_output_dir("--out", args.out, files=MISSION_OUTPUTS)
    except cli.UsageError as err:
        parser.fail(err)

    # A file's scenario replaces the task's own (the task then only names the suite's entry it is loaded in).
    env = tasks.load(args.task, seed=args.seed, time_limit=args.time_limit_s, hydrodynamics=args.hydrodynamics,
                     scenario=scenario)  # fmt: skip
    policy = PlannerPolicy(args.strategy, control_timestep_s=env.control_timestep(), scenario=env.task.scenario)
    summary, recorder = run_mission(env, policy, task=task, strategy=args.strategy, seed=args.seed)
    if args.out is not None:
        try:
            paths = write_mission_outputs(recorder, args.out, plume=env.physics.plume, area=env.task.scenario.area.vertices)
        except OSError as err:
            return cli.fail(cli.EXIT_WRITE, cli.describe_write_error(err, args.out))
        for path in paths:
            print(f"wrote {path}", file=sys.stderr if args.json else sys.stdout)
    if args.json:
        print(json.dumps(summary))
    else:
        outcome = (
            f"declared ({summary['source_estimate'][0]:.1f}, {summary['source_estimate'][1]:.1f}) at "
            f"{summary['t_declared_s']:.1f} s, error {summary['error_m']:.2f} m, "
            f"{'success' if summary['success'] else 'failure'}"
            if summary["declared"]
            else "no declaration"
        )
        first, where = summary["t_first_detection_s"], summary["first_detection_xy"]
        print(f"{task} / {args.strategy} / seed {args.seed}: {outcome}")
        print("first detection: " + ("none" if first is None else f"{first:.1f} s at ({where[0]:.1f}, {where[1]:.1f})"))
        print(
            f"simulated {summary['sim_time_s']:.1f} s in {summary['wall_time_s']:.1f} s of wall time "
            f"({summary['sim_time_s'] / summary['wall_time_s']:.0f}x real time), {summary['distance_m']:.0f} m travelled"
        )
    return 0
