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
there is no display (neither DISPLAY nor WAYLAND_DISPLAY is set, or no server answers there), checked
before anything is built.
"""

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
    parser.add_argument("--seed", type=cli.seed, default=0, help="in [0, 2**32 - 1]")
    parser.add_argument("--time-limit-s", type=cli.TIME_LIMIT_S, default=None, help="default: the task's (1800 s); at most a day")
    parser.add_argument("--speed", type=cli.number(ge=0.0), default=10.0, help="simulated seconds per wall second (0: unpaced)")
    parser.add_argument("--camera", choices=CAMERAS, default="tracking", help="the camera it opens on (C cycles them)")
    parser.add_argument("--style", choices=VIEWER_STYLES, default=None,
                        help="how the decorations are drawn (default: the camera's own)")  # fmt: skip
    parser.add_argument("--particles", type=cli.number(kind=int, ge=0), default=5000, help="most plume particles drawn")
    parser.add_argument("--max-fps", type=cli.number(ge=2.0, le=240.0), default=30.0, help="most frames drawn per wall second")
    parser.add_argument("--paused", action="store_true", help="start paused (space resumes, right arrow steps)")
    return parser


def _window_problem() -> str | None:
    """Why GLFW (the viewer's windows) cannot start here, or None: MuJoCo's viewer would exit 1
    with a GLFW error where ``DISPLAY`` names a display that no X server serves."""
    try:
        import glfw
    except (ImportError, OSError) as exc:  # the package, or its shared library
        return f"GLFW cannot be loaded ({exc})"
    reporting, glfw.ERROR_REPORTING = glfw.ERROR_REPORTING, "ignore"
    try:
        if glfw.init():
            glfw.terminate()
            return None
        code, description = glfw.get_error()
        where = os.environ.get("WAYLAND_DISPLAY") or os.environ.get("DISPLAY")
        return f"no window can open on the display {where!r} (GLFW: {(description or b'').decode(errors='replace') or code})"
    finally:
        glfw.ERROR_REPORTING = reporting


def main(argv=None, prog: str | None = None) -> int:
    parser = build_parser(prog)
    args = parser.parse_args(argv)
    from plumesim.render.viewer import NO_DISPLAY_EXIT, display_available

    problem = None if display_available() else "no display (neither DISPLAY nor WAYLAND_DISPLAY is set)"
    problem = problem or _window_problem()
    if problem is not None:
        print(f"view: {problem}; the viewer needs a window "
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
