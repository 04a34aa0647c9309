"""Run one plume-tracing mission of the REMUS 100 in the dm_control environment.

    python scripts/run_mission.py --task straight --strategy dual --seed 0 --out out/straight --json

Prints a short account, or with --json a last line holding the mission summary as one JSON
object. With --out it writes the log (mission.npz), summary.json and the paper's figures
(trajectory over the plume, estimated centreline direction, heading). Exit code 0 when the
mission ran (whatever its outcome), 2 on bad arguments.
"""

import argparse
import json
import sys
from pathlib import Path

from plumesim.render_backend import select_backend  # imports no MuJoCo

select_backend()  # MUJOCO_GL=egl unless set; before MuJoCo is imported

import tasks  # noqa: E402
from plumesim.missions import run_mission, write_mission_outputs  # noqa: E402
from plumesim.planner import STRATEGIES  # noqa: E402
from plumesim.policy import PlannerPolicy  # noqa: E402


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--task", choices=tasks.ALL_TASKS, default="straight")
    parser.add_argument("--strategy", choices=STRATEGIES, default="dual", help="dual: two chemical sensors; flow: the flow-sensor baseline")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--time-limit-s", type=float, default=None, help="default: the task's (1800 s)")
    parser.add_argument("--hydrodynamics", choices=("prestero", "mujoco"), default="prestero")
    parser.add_argument("--out", type=Path, default=None, help="folder for the log, summary and figures")
    parser.add_argument("--json", action="store_true", help="print the summary as JSON on the last line")
    args = parser.parse_args(argv)
    if args.seed < 0:
        parser.error(f"--seed {args.seed}: must be >= 0")
    if args.time_limit_s is not None and not args.time_limit_s > 0:
        parser.error(f"--time-limit-s {args.time_limit_s}: must be > 0")

    env = tasks.load(args.task, seed=args.seed, time_limit=args.time_limit_s, hydrodynamics=args.hydrodynamics)
    policy = PlannerPolicy(args.strategy, control_timestep_s=env.control_timestep())
    summary, recorder = run_mission(env, policy, task=args.task, strategy=args.strategy, seed=args.seed)
    if args.out is not None:
        for path in write_mission_outputs(recorder, args.out, plume=env.physics.plume):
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
        print(f"{args.task} / {args.strategy} / seed {args.seed}: {outcome}")
        print("first detection: " + ("none" if first is None else f"{first:.1f} s at ({where[0]:.1f}, {where[1]:.1f})"))
        print(f"simulated {summary['sim_time_s']:.1f} s in {summary['wall_time_s']:.1f} s of wall time "
              f"({summary['sim_time_s'] / summary['wall_time_s']:.0f}x real time), {summary['distance_m']:.0f} m travelled")
    return 0


if __name__ == "__main__":
    sys.exit(main())
