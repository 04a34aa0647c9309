"""Fly one plume-tracing mission in MuJoCo's interactive (passive) viewer.

    plumesim view --task straight --strategy dual --seed 0

(in a checkout also ``python scripts/view.py``, the same options). The viewer shows the vehicle,
the plume's particles, the trail coloured by behaviour and the planner's markers
(plumesim.render.viewer). Keys: space pauses / resumes, the right arrow (or N) steps once while
paused, R restarts the mission (same seed, same plume); close the window to quit. ``--speed``
is the simulated seconds per wall second (10 by default; 0: as fast as it draws). Exit codes: 0
when the window was closed, 2 on bad arguments, 3 where there is no display (neither DISPLAY nor
WAYLAND_DISPLAY is set, or no server answers there), checked before anything is built.
"""

import os
import sys
import time

from plumesim import cli  # imports no MuJoCo: the viewer's backend (glfw) is chosen below, before MuJoCo is imported


def build_parser(prog: str | None = None) -> cli.ArgumentParser:
    from plumesim.mission.registry import SCENARIOS
    from plumesim.planner import STRATEGIES
    from plumesim.render.viewer import VIEWER_STYLES

    parser = cli.ArgumentParser(prog=prog, description=__doc__)
    parser.add_argument("--task", choices=tuple(SCENARIOS), default="straight")
    parser.add_argument("--strategy", choices=STRATEGIES, default="dual")
    parser.add_argument("--seed", type=cli.seed, default=0, help="in [0, 2**32 - 1]")
    parser.add_argument("--time-limit-s", type=cli.TIME_LIMIT_S, default=None, help="default: the task's (1800 s); at most a day")
    parser.add_argument("--speed", type=cli.number(ge=0.0), default=10.0, help="simulated seconds per wall second (0: unpaced)")
    parser.add_argument("--style", choices=VIEWER_STYLES, default="viewer", help="how the decorations are drawn")
    parser.add_argument("--particles", type=cli.number(kind=int, ge=0), default=5000, help="most plume particles drawn")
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
    from plumesim.render.viewer import MissionScene, ViewerKeys

    env = tasks.load(args.task, seed=args.seed, time_limit=args.time_limit_s)
    policy = PlannerPolicy(args.strategy, control_timestep_s=env.control_timestep(), sensor_config=env.task.scenario.chem_sensor)
    scene = MissionScene(env, RenderConfig(max_particles_overview=args.particles, max_particles_local=args.particles), args.style)
    keys = ViewerKeys(paused=args.paused)
    time_step = env.reset()
    scene.record(time_step, policy)
    dt = env.control_timestep()
    physics = env.physics
    with mujoco.viewer.launch_passive(physics.model.ptr, physics.data.ptr, key_callback=keys) as handle:
        while handle.is_running():
            t0 = time.perf_counter()
            if keys.take_restart():
                env.task.reseed(args.seed)
                time_step = env.reset()
                policy.reset()
                scene.restart()
                scene.record(time_step, policy)
            elif not time_step.last() and keys.take_step():
                time_step = env.step(policy(time_step))
                scene.record(time_step, policy)
                if time_step.last():
                    reason = env.task.end_reason or "time_limit"
                    print(f"{args.task} / {args.strategy} / seed {args.seed}: ended ({reason}) at "
                          f"{float(time_step.observation['time'][0]):.1f} s; R restarts")  # fmt: skip
            with handle.lock():
                scene.fill(handle.user_scn, env, policy)
            handle.sync()
            pace = dt / args.speed if args.speed > 0 else 0.0
            time.sleep(max(pace - (time.perf_counter() - t0), 0.001))
    return 0
