"""Frames per second of the mission videos: ``python scripts/render_benchmark.py [--quick] [--fly-to S]``.

Flies the straight mission (dual strategy, seed 0) to --fly-to seconds (default 200 s, inside
the plume), then times every view at 640 x 480 and the composite at three sizes, with and
without the plume, and the H.264 encoder; prints the figures as one JSON object
(plumesim.benchmarks.render). GL_RENDERER is in the output: llvmpipe is software rendering.
Exit code 0 when the figures were printed, 2 on bad arguments (checked before anything flies),
3 when the OpenGL backend cannot start (MUJOCO_GL unusable, no EGL).
"""

import json
import sys

from plumesim import cli  # imports no MuJoCo

cli.exit_on_bad_backend(renders=True)  # MUJOCO_GL=egl unless set; checked (and started) before anything imports MuJoCo

from plumesim.mission.scenarios import get_scenario  # noqa: E402

MAX_FLY_TO_S = get_scenario("straight").time_limit_s
"""The straight mission's time limit: the mission ends there, so a later --fly-to has nothing to fly to."""


def main(argv=None) -> int:
    parser = cli.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true", help="5 frames per case instead of 15")
    parser.add_argument("--fly-to", type=cli.number(ge=0.0, le=MAX_FLY_TO_S, why="seconds; the straight mission's time limit"),
                        default=200.0, help="simulated time to fly to before timing (s)")  # fmt: skip
    args = parser.parse_args(argv)

    import tasks
    from plumesim.benchmarks.render import frame_rates
    from plumesim.mission.policy import PlannerPolicy

    env = tasks.load("straight", seed=0)
    figures = frame_rates(env, PlannerPolicy("dual"), fly_to_s=args.fly_to, repeats=5 if args.quick else 15)
    print(json.dumps(figures, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
