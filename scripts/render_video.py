"""Render a plume-tracing mission of the REMUS 100 to an H.264 video, off-screen.

    python scripts/render_video.py --task straight --strategy dual --seed 0 --out mission.mp4
        [--width 1280 --height 720 --fps 30 --speedup 10 --start 0 --duration S --camera composite]
        [--frames DIR]

Flies the mission (as scripts/run_mission.py does) and renders the frames that the speed-up and
frame rate put on the simulated clock, with the plume, the trail by behaviour, the markers and
the HUD. --camera: composite (default: the overview beside the chase and top-down views),
overview, chase or topdown. --frames DIR also writes each rendered frame as a PNG. Rendering
goes through EGL (MUJOCO_GL=egl, set here unless you chose another backend). Prints
GL_RENDERER first (llvmpipe is software rendering on the CPU), then the frame count, the wall
time and the file size. Exit code 0 when the video was written, 2 on bad arguments (or a
mission that ended before --start), 3 when the OpenGL backend cannot start.
"""

import argparse
import sys
from pathlib import Path

from plumesim.render_backend import RenderBackendError, probe_backend, select_backend

select_backend()  # MUJOCO_GL=egl unless set; before anything imports MuJoCo

from plumesim.config import RENDER_VIEWS, ConfigError, RenderConfig, VideoConfig  # noqa: E402


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--task", default="straight", help="straight, meander or dynamic")
    parser.add_argument("--strategy", default="dual", help="dual: two chemical sensors; flow: the flow-sensor baseline")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=None, help="the .mp4 to write (default: none with --frames, else mission.mp4)")
    parser.add_argument("--width", type=int, default=RenderConfig.width_px, help="frame width in px (even)")
    parser.add_argument("--height", type=int, default=RenderConfig.height_px, help="frame height in px (even)")
    parser.add_argument("--fps", type=float, default=VideoConfig.fps, help="video frames per second")
    parser.add_argument("--speedup", type=float, default=VideoConfig.speedup, help="simulated seconds per video second")
    parser.add_argument("--start", type=float, default=0.0, help="simulated time of the first frame (s)")
    parser.add_argument("--duration", type=float, default=None, help="simulated seconds to show (default: to the end)")
    parser.add_argument("--camera", choices=RENDER_VIEWS, default=RenderConfig.view)
    parser.add_argument("--frames", type=Path, default=None, metavar="DIR", help="also write the rendered frames as PNGs here")
    parser.add_argument("--hold", type=float, default=VideoConfig.hold_end_s, help="seconds of video the last frame is held")
    parser.add_argument("--crf", type=int, default=VideoConfig.crf, help=f"x264 quality: 0 lossless .. 51 worst (default {VideoConfig.crf})")
    parser.add_argument("--no-plume", action="store_true", help="do not draw the plume's particles")
    parser.add_argument("--no-hud", action="store_true", help="no heads-up display")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    args = parser.parse_args(argv)
    if args.seed < 0:
        parser.error(f"--seed {args.seed}: must be >= 0")
    out = args.out if args.out is not None or args.frames is not None else Path("mission.mp4")
    try:
        render_config = RenderConfig(width_px=args.width, height_px=args.height, view=args.camera,
                                     draw_plume=not args.no_plume, hud=not args.no_hud)  # fmt: skip
        video_config = VideoConfig(fps=args.fps, speedup=args.speedup, start_s=args.start, duration_s=args.duration,
                                   hold_end_s=args.hold, crf=args.crf)  # fmt: skip
    except ConfigError as exc:
        parser.error(str(exc))
    if out is not None and out.suffix.lower() != ".mp4":
        parser.error(f"--out {out}: must end in .mp4")

    try:
        gl = probe_backend()
    except RenderBackendError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 3
    print(gl.describe(), flush=True)

    import tasks
    from plumesim.missions import run_mission
    from plumesim.planner import STRATEGIES
    from plumesim.policy import PlannerPolicy
    from plumesim.video import MissionVideo, NoFrameError

    if args.task not in tasks.ALL_TASKS:
        parser.error(f"--task {args.task!r}: must be one of {', '.join(tasks.ALL_TASKS)}")
    if args.strategy not in STRATEGIES:
        parser.error(f"--strategy {args.strategy!r}: must be one of {', '.join(STRATEGIES)}")
    time_limit = None if args.duration is None else args.start + args.duration + 0.05
    env = tasks.load(args.task, seed=args.seed, time_limit=time_limit)
    policy = PlannerPolicy(args.strategy, control_timestep_s=env.control_timestep())
    video = MissionVideo(out, render_config=render_config, video_config=video_config, frames_dir=args.frames,
                         progress=not args.no_progress, title=f"{args.task} / {args.strategy} / seed {args.seed}",
                         sim_end_hint_s=time_limit if time_limit is not None else env.task.scenario.time_limit_s)  # fmt: skip
    try:
        with video:  # closes the video on the way out: a mission that ended before --start raises here
            summary, _ = run_mission(env, policy, task=args.task, strategy=args.strategy, seed=args.seed, on_step=video)
        result = video.close()
    except RenderBackendError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 3
    except NoFrameError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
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


if __name__ == "__main__":
    sys.exit(main())
