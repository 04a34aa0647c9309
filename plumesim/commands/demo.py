"""The demonstration that ``make demo`` runs: ``plumesim demo --out DIR [--task T] [--strategy S] [--seed N]``.

(In a checkout also ``python scripts/demo.py``, the same options.) Flies one whole mission of the
REMUS 100 (default: the seed paper's straight plume with the dual-sensor strategy, seed 0) and
writes its log, summary and figures (trajectory over the plume, estimated centreline direction,
heading) to DIR, with a figure of the developed plume and a video of the mission
(``mission.mp4``: the composite view at 960 x 540, 24x real time, 15 fps, rendered off-screen
while the mission flies; a few minutes on two CPU cores with software rendering).
``--no-video`` skips it (then --video-speedup and --video-fps are refused: they would do
nothing); if the OpenGL backend cannot start (MUJOCO_GL unusable, no EGL), the video is skipped
with the reason and the figures are still written. Every argument and DIR are checked before
the mission flies, and the files appear together at the end, or none. Exit code 0 when the
mission ran, 2 on bad arguments or a DIR that cannot be written, 4 when the outputs could not
be written (a full disk: none was left).
"""

import contextlib
import dataclasses
import os
import sys

from plumesim import cli  # imports no MuJoCo; the rest is imported once MUJOCO_GL is checked
from plumesim.commands._options import add_flight_options

VIDEO_SPEEDUP = 24.0
VIDEO_FPS = 15.0
_VIDEO_OPTIONS = {"VideoConfig.speedup": "--video-speedup", "VideoConfig.fps": "--video-fps"}


def build_parser(prog: str | None = None) -> cli.ArgumentParser:

    parser = cli.ArgumentParser(prog=prog, description=__doc__)
    parser.add_argument("--out", type=cli.output_path, default="out/demo", help="output folder (default out/demo)")
    add_flight_options(parser)
    parser.add_argument("--no-video", action="store_true", help="no mission video")
    parser.add_argument(
        "--video-speedup",
        type=cli.number(gt=0.0),
        default=None,
        help=f"simulated seconds per video second (default {VIDEO_SPEEDUP:g})",
    )
    parser.add_argument(
        "--video-fps", type=cli.number(gt=0.0), default=None, help=f"video frames per second (default {VIDEO_FPS:g})"
    )
    return parser


def main(argv=None, prog: str | None = None) -> int:
    video_problem = cli.require_backend(renders=True)  # MUJOCO_GL=egl unless set; checked (and started) before MuJoCo is imported
    if video_problem is not None:
        # The video is skipped (below, with the reason); the mission flies without OpenGL, which dm_control would refuse at import.
        os.environ["MUJOCO_GL"] = "disable"
    parser = build_parser(prog)
    args = parser.parse_args(argv)

    import tasks
    from plumesim.atomic import staged_folder
    from plumesim.evaluation.outputs import MISSION_OUTPUTS, write_mission_outputs
    from plumesim.evaluation.plots import plume_figure
    from plumesim.mission.missions import run_mission
    from plumesim.mission.policy import PlannerPolicy
    from plumesim.render.backend import probe_backend
    from plumesim.render.config import RenderConfig, VideoConfig
    from plumesim.render.video import MissionVideo
    from plumesim.validation import ConfigError

    video_config = None
    try:
        if args.no_video:
            for option, value in (("--video-speedup", args.video_speedup), ("--video-fps", args.video_fps)):
                if value is not None:
                    raise cli.UsageError(option, value, "is not used with --no-video")
        else:
            video_config = VideoConfig(speedup=args.video_speedup or VIDEO_SPEEDUP, fps=args.video_fps or VIDEO_FPS)
        outputs = MISSION_OUTPUTS + ("plume.png",) + (() if args.no_video else ("mission.mp4",))
        cli.check_output_dir("--out", args.out, files=outputs)
    except cli.UsageError as err:
        parser.fail(err)
    except ConfigError as err:
        parser.fail(f"{_VIDEO_OPTIONS.get(err.field, '--video-*')}: {err}")

    render = video_config is not None
    if render and video_problem is not None:
        print(f"video skipped: {video_problem}", file=sys.stderr)
        render = False
    if render:
        print(probe_backend().describe(), flush=True)  # started once by the backend check (cached)

    env = tasks.load(args.task, seed=args.seed)
    policy = PlannerPolicy(args.strategy, control_timestep_s=env.control_timestep(), scenario=env.task.scenario)
    result = None
    try:
        with staged_folder(args.out) as stage:  # the log, figures and video appear together, or none
            video = None
            if render:
                video = MissionVideo(stage / "mission.mp4", render_config=RenderConfig(width_px=960, height_px=540),
                                     video_config=video_config, title=f"{args.task} / {args.strategy} / seed {args.seed}")  # fmt: skip
            with video if video is not None else contextlib.nullcontext():  # an error removes the half-written video
                summary, recorder = run_mission(
                    env, policy, task=args.task, strategy=args.strategy, seed=args.seed, on_step=video
                )
            paths = write_mission_outputs(recorder, stage, plume=env.physics.plume, area=env.task.scenario.area.vertices)
            paths.append(
                plume_figure(
                    env.physics.plume,
                    stage / "plume.png",
                    title=f"{args.task} plume at the end of the mission",
                    area=env.task.scenario.area.vertices,
                )  # fmt: skip
            )
            if video is not None:
                result = video.close()
                paths.append(result.path)
    except OSError as err:
        return cli.fail(cli.EXIT_WRITE, cli.describe_write_error(err, args.out))
    if result is not None:
        result = dataclasses.replace(result, path=args.out / result.path.name)  # moved out of the staging folder
    for path in paths:
        print(f"wrote {args.out / path.name}")
    if result is not None:
        print(f"video: {result.describe()}")
    if summary["declared"]:
        est = summary["source_estimate"]
        print(f"{args.task} / {args.strategy} / seed {args.seed}: declared ({est[0]:.1f}, {est[1]:.1f}) at "
              f"{summary['t_declared_s']:.1f} s, error {summary['error_m']:.2f} m "
              f"({'success' if summary['success'] else 'failure'}); {summary['wall_time_s']:.1f} s of wall time")  # fmt: skip
    else:
        print(f"{args.task} / {args.strategy} / seed {args.seed}: no declaration within {summary['sim_time_s']:.0f} s")
    return 0
