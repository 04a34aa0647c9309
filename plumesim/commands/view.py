"""Fly one plume-tracing mission in MuJoCo's interactive (passive) viewer.

    plumesim view --task straight --strategy dual --seed 0

(in a checkout also ``python scripts/view.py``, the same options). The viewer opens on the vehicle
(MuJoCo's tracking camera behind and above it) with MuJoCo's panels hidden (Tab and Shift+Tab show
them) and shows the plume's particles, the trail coloured by behaviour and the planner's markers
(plumesim.render.viewer). Keys: C cycles the cameras (tracking, chase, topdown, overview, free;
``--camera`` picks the first), space pauses / resumes, the right arrow (or N) steps once while
paused, R restarts the mission (same seed, same plume); close the window to quit. ``--speed`` is
the simulated seconds per wall second (10 by default; 0: as fast as the steps go): the mission
keeps it and the viewer draws less often where drawing is slow (``--max-fps`` frames a second at
most, half the wall time at most). When the mission ends the viewer prints how it ended and the
speed kept, and stays open. Exit codes: 0 when the window was closed, 2 on bad arguments, 3 where
there is no display (neither DISPLAY nor WAYLAND_DISPLAY is set), checked before anything is built.
"""

import math
import os
import sys
import time

from plumesim import cli  # imports no MuJoCo: the viewer's backend (glfw) is chosen below, before MuJoCo is imported

KEYS_HELP = "C next camera   space pause   right arrow step   R restart   Tab / Shift+Tab panels"


def build_parser(prog: str | None = None) -> cli.ArgumentParser:
    from plumesim.mission.registry import SCENARIOS
    from plumesim.planner import STRATEGIES
    from plumesim.render.viewer import CAMERAS, VIEWER_STYLES

    parser = cli.ArgumentParser(prog=prog, description=__doc__)
    parser.add_argument("--task", choices=tuple(SCENARIOS), default="straight")
    parser.add_argument("--strategy", choices=STRATEGIES, default="dual")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--time-limit-s", type=float, default=None, help="default: the task's (1800 s)")
    parser.add_argument("--speed", type=float, default=10.0, help="simulated seconds per wall second (0: unpaced)")
    parser.add_argument("--camera", choices=CAMERAS, default="tracking", help="the camera it opens on (C cycles them)")
    parser.add_argument("--style", choices=VIEWER_STYLES, default=None,
                        help="how the decorations are drawn (default: the camera's own)")  # fmt: skip
    parser.add_argument("--particles", type=int, default=5000, help="most plume particles drawn")
    parser.add_argument("--max-fps", type=float, default=30.0, help="most frames drawn per wall second")
    parser.add_argument("--paused", action="store_true", help="start paused (space resumes, right arrow steps)")
    return parser


def main(argv=None, prog: str | None = None) -> int:
    parser = build_parser(prog)
    args = parser.parse_args(argv)
    from plumesim.render.viewer import NO_DISPLAY_EXIT, display_available
    from plumesim.validation import SEED_MAX

    if not 0 <= args.seed <= SEED_MAX:
        parser.error(f"--seed {args.seed}: must be in [0, {SEED_MAX}]")
    if args.time_limit_s is not None and not (math.isfinite(args.time_limit_s) and args.time_limit_s > 0):
        parser.error(f"--time-limit-s {args.time_limit_s}: must be finite and > 0")
    if not (math.isfinite(args.speed) and args.speed >= 0):
        parser.error(f"--speed {args.speed}: must be finite and >= 0")
    if not (math.isfinite(args.max_fps) and 2.0 <= args.max_fps <= 240.0):
        parser.error(f"--max-fps {args.max_fps}: must be in [2, 240]")
    if args.particles < 0:
        parser.error(f"--particles {args.particles}: must be >= 0")
    if not display_available():
        print("view: no display (neither DISPLAY nor WAYLAND_DISPLAY is set); the viewer needs a window "
              "(for a video without one: plumesim video, or scripts/render_video.py)", file=sys.stderr)  # fmt: skip
        return NO_DISPLAY_EXIT

    os.environ["MUJOCO_GL"] = "glfw"  # the viewer's window; before MuJoCo is imported
    import mujoco.viewer

    import tasks
    from plumesim.mission.policy import PlannerPolicy
    from plumesim.render import RenderConfig
    from plumesim.render.viewer import CAMERA_STYLES, HeadingFollower, MissionScene, ViewerKeys, ViewerPace, aim_camera

    env = tasks.load(args.task, seed=args.seed, time_limit=args.time_limit_s)
    policy = PlannerPolicy(args.strategy, control_timestep_s=env.control_timestep(), sensor_config=env.task.scenario.chem_sensor)
    config = RenderConfig(max_particles_overview=args.particles, max_particles_local=args.particles)
    scene = MissionScene(env, config, args.style or CAMERA_STYLES[args.camera])
    keys = ViewerKeys(paused=args.paused, camera=args.camera)
    pace = ViewerPace(args.speed, env.control_timestep(), max_fps=args.max_fps)
    time_step = env.reset()
    scene.record(time_step, policy)
    physics = env.physics

    def now_s() -> float:
        return float(time_step.observation["time"][0])

    def step():
        nonlocal time_step
        time_step = env.step(policy(time_step))
        scene.record(time_step, policy)
        if time_step.last():
            reason = env.task.end_reason or "time_limit"
            print(f"{args.task} / {args.strategy} / seed {args.seed}: ended ({reason}) at {now_s():.1f} s, "
                  f"{pace.achieved_speed(now_s()):.1f}x ({args.speed:g}x asked), {pace.frames} frames drawn; R restarts",
                  flush=True)  # fmt: skip

    def heading() -> float:
        return float(time_step.observation["heading"][0])

    follower = HeadingFollower(heading(), now_s())
    with mujoco.viewer.launch_passive(physics.model.ptr, physics.data.ptr, key_callback=keys,
                                      show_left_ui=False, show_right_ui=False) as handle:  # fmt: skip
        paused, changed, camera = keys.paused, True, args.camera
        pace.anchor(now_s())
        while handle.is_running():
            if keys.take_restart():
                env.task.reseed(args.seed)
                time_step = env.reset()
                policy.reset()
                scene.restart()
                scene.record(time_step, policy)
                pace.anchor(now_s())
                follower = HeadingFollower(heading(), now_s())
                changed = True
            if keys.paused != paused:
                paused = keys.paused
                pace.anchor(now_s())
            if paused:
                if not time_step.last() and keys.take_step():
                    step()
                    changed = True
            elif pace.advance(step, now_s, lambda: time_step.last()):
                changed = True
            switched = keys.take_camera()
            if switched is not None:
                camera = switched
                with handle.lock():
                    aim_camera(handle.cam, physics.model.ptr, camera, time_step.observation["position"], heading())
                follower = HeadingFollower(heading(), now_s())
                scene.style = args.style or CAMERA_STYLES[camera]
                handle.set_texts((None, mujoco.mjtGridPos.mjGRID_BOTTOMLEFT, f"camera: {camera}", KEYS_HELP))
                changed = True
            if changed and pace.draw_due():
                started = time.perf_counter()
                with handle.lock():
                    if camera == "tracking":
                        follower.update(handle.cam, heading(), now_s())
                    scene.fill(handle.user_scn, env, policy)
                handle.sync()
                pace.drew(started)
                changed = False
            else:
                time.sleep(max(pace.wait_s(now_s()), 0.001))
    return 0
