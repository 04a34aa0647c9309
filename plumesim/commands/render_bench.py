"""Frames per second of the mission videos: ``plumesim render-bench [--quick] [--fly-to S]``.

(In a checkout also ``python scripts/render_benchmark.py``, the same options.) Flies the straight
mission (dual strategy, seed 0) to --fly-to seconds (default 200 s, inside the plume), then times
every view at 640 x 480 and the composite at three sizes, with and without the plume, and the
H.264 encoder; prints the figures as one JSON object (plumesim.benchmarks.render). GL_RENDERER is
in the output: llvmpipe is software rendering. Exit code 0 when the figures were printed, 2 on
bad arguments (checked before anything flies), 3 when the OpenGL backend cannot start
(MUJOCO_GL unusable, no EGL).
"""

import json

from plumesim import cli  # imports no MuJoCo; the rest is imported once MUJOCO_GL is checked (and started)


def build_parser(prog: str | None = None) -> cli.ArgumentParser:
    from plumesim.mission.registry import get_scenario

    max_fly_to_s = get_scenario("straight").time_limit_s  # the mission ends there: a later --fly-to has nothing to fly to
    parser = cli.ArgumentParser(prog=prog, description=__doc__)
    parser.add_argument("--quick", action="store_true", help="5 frames per case instead of 15")
    parser.add_argument(
        "--fly-to",
        type=cli.number(ge=0.0, le=max_fly_to_s, why="seconds; the straight mission's time limit"),
        default=200.0,
        help="simulated time to fly to before timing (s)",
    )
    return parser


def main(argv=None, prog: str | None = None) -> int:
    cli.exit_on_bad_backend(renders=True)  # MUJOCO_GL=egl unless set; checked (and started) before anything imports MuJoCo
    parser = build_parser(prog)
    args = parser.parse_args(argv)

    import tasks
    from plumesim.benchmarks.render import frame_rates
    from plumesim.mission.policy import PlannerPolicy

    env = tasks.load("straight", seed=0)
    figures = frame_rates(env, PlannerPolicy("dual"), fly_to_s=args.fly_to, repeats=5 if args.quick else 15)
    print(json.dumps(figures, indent=2))
    return 0
