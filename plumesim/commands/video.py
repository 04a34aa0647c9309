"""Render a plume-tracing mission of the REMUS 100 to an H.264 video, off-screen.

    plumesim video --task straight --strategy dual --seed 0 --out mission.mp4
        [--width 1280 --height 720 --fps 30 --speedup 10 --start 0 --duration S --camera composite]
        [--frames DIR]

(in a checkout also ``python scripts/render_video.py``, the same options). Flies the mission (as
``plumesim mission`` does) and renders the frames that the speed-up and frame rate put on the
simulated clock, with the plume, the trail by behaviour, the markers and the HUD. --camera:
composite (default: the overview beside the chase and top-down views), overview, chase or
topdown. --frames DIR also writes each rendered frame as a PNG. Rendering goes through EGL
(MUJOCO_GL=egl, set here unless you chose another backend). Prints GL_RENDERER first (llvmpipe
is software rendering on the CPU), then the frame count, the wall time and the file size. Every
argument, --out and --frames are checked before the mission flies. Exit code 0 when the video
was written, 2 on bad arguments or an output that cannot be written (or a mission that ended
before --start), 3 when the OpenGL backend cannot start (MUJOCO_GL unusable), 4 when the video
could not be written (a full disk: none was left).
"""

from plumesim import cli  # imports no MuJoCo; the rest is imported once MUJOCO_GL is checked (and started)
from plumesim.commands._options import add_flight_options

_OPTIONS = {"width_px": "--width", "height_px": "--height", "fps": "--fps", "speedup": "--speedup", "start_s": "--start",
            "duration_s": "--duration", "hold_end_s": "--hold", "crf": "--crf"}  # fmt: skip


def build_parser(prog: str | None = None) -> cli.ArgumentParser:
    from plumesim.render.config import RENDER_VIEWS, RenderConfig, VideoConfig

    parser = cli.ArgumentParser(prog=prog, description=__doc__)
    add_flight_options(parser)
    parser.add_argument(
        "--out", type=cli.output_path, default=None, help="the .mp4 to write (default: none with --frames, else mission.mp4)"
    )
    parser.add_argument("--width", type=cli.number(kind=int), default=RenderConfig.width_px, help="frame width in px (even)")
    parser.add_argument("--height", type=cli.number(kind=int), default=RenderConfig.height_px, help="frame height in px (even)")
    parser.add_argument("--fps", type=cli.number(), default=VideoConfig.fps, help="video frames per second")
    parser.add_argument("--speedup", type=cli.number(), default=VideoConfig.speedup, help="simulated seconds per video second")
    parser.add_argument(
        "--start", type=cli.number(ge=0.0, lt=cli.MAX_TIME_LIMIT_S), default=0.0, help="simulated time of the first frame (s)"
    )
    parser.add_argument("--duration", type=cli.TIME_LIMIT_S, default=None, help="simulated seconds to show (default: to the end)")
    parser.add_argument("--camera", choices=RENDER_VIEWS, default=RenderConfig.view)
    parser.add_argument(
        "--frames", type=cli.output_path, default=None, metavar="DIR", help="also write the rendered frames as PNGs here"
    )
    parser.add_argument(
        "--hold", type=cli.number(), default=VideoConfig.hold_end_s, help="seconds of video the last frame is held"
    )
    parser.add_argument(
        "--crf",
        type=cli.number(kind=int),
        default=VideoConfig.crf,
        help=f"x264 quality: 0 lossless .. 51 worst (default {VideoConfig.crf})",
    )
    parser.add_argument("--no-plume", action="store_true", help="do not draw the plume's particles")
    parser.add_argument("--no-hud", action="store_true", help="no heads-up display")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    return parser


def main(argv=None, prog: str | None = None) -> int:
    cli.exit_on_bad_backend(renders=True)  # MUJOCO_GL=egl unless set; checked (and started) before anything imports MuJoCo
    parser = build_parser(prog)
    args = parser.parse_args(argv)

    import tasks
    from plumesim.render.backend import RenderBackendError, probe_backend
    from plumesim.render.config import RenderConfig, VideoConfig
    from plumesim.validation import ConfigError

    out = args.out if args.out is not None or args.frames is not None else cli.output_path("mission.mp4")
    try:
        render_config = RenderConfig(width_px=args.width, height_px=args.height, view=args.camera,
                                     draw_plume=not args.no_plume, hud=not args.no_hud)  # fmt: skip
        video_config = VideoConfig(fps=args.fps, speedup=args.speedup, start_s=args.start, duration_s=args.duration,
                                   hold_end_s=args.hold, crf=args.crf)  # fmt: skip
    except ConfigError as exc:
        parser.fail(f"{_OPTIONS.get(exc.field.rpartition('.')[2], '--' + exc.field)}: {exc}")
    try:
        if out is not None:
            cli.check_output_file("--out", out, suffix=".mp4")
        if args.frames is not None:
            cli.check_output_dir("--frames", args.frames)
    except cli.UsageError as exc:
        parser.fail(exc)

    print(probe_backend().describe(), flush=True)  # started once by the backend check (cached)

    from plumesim.mission.missions import run_mission
    from plumesim.mission.policy import PlannerPolicy
    from plumesim.render.video import MissionVideo, NoFrameError

    time_limit = None if args.duration is None else args.start + args.duration + 0.05
    env = tasks.load(args.task, seed=args.seed, time_limit=time_limit)
    policy = PlannerPolicy(args.strategy, control_timestep_s=env.control_timestep(), scenario=env.task.scenario)
    video = MissionVideo(out, render_config=render_config, video_config=video_config, frames_dir=args.frames,
                         progress=not args.no_progress, title=f"{args.task} / {args.strategy} / seed {args.seed}",
                         sim_end_hint_s=time_limit if time_limit is not None else env.task.scenario.time_limit_s)  # fmt: skip
    try:
        with video:  # closes the video on the way out: a mission that ended before --start raises here
            summary, _ = run_mission(env, policy, task=args.task, strategy=args.strategy, seed=args.seed, on_step=video)
        result = video.close()
    except RenderBackendError as exc:
        return cli.fail(cli.EXIT_BACKEND, str(exc))
    except NoFrameError as exc:
        return cli.fail(cli.EXIT_USAGE, str(exc))
    except OSError as exc:
        return cli.fail(cli.EXIT_WRITE, cli.describe_write_error(exc, out))
    outcome = (
        f"declared ({summary['source_estimate'][0]:.1f}, {summary['source_estimate'][1]:.1f}) at {summary['t_declared_s']:.1f} s, "
        f"error {summary['error_m']:.2f} m"
        if summary["declared"]
        else f"no declaration in {summary['sim_time_s']:.0f} s"
    )
    print(f"{args.task} / {args.strategy} / seed {args.seed}: {outcome}")
    if args.frames is not None:
        print(f"wrote {result.stills} PNG stills to {args.frames}")
    print(result.describe())
    return 0
