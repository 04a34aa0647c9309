"""The interactive viewer: the exit-3 path, the argument checks, the user scene, the cameras, the keys, the pace,
and the window itself under a virtual display (Xvfb) where one is installed."""

import dataclasses
import math
import os
import shutil
import subprocess
import sys
import threading
import time
from pathlib import Path

import mujoco
import numpy as np
import pytest

import tasks
from plumesim.mission.policy import PlannerPolicy
from plumesim.mission.registry import get_scenario
from plumesim.render.viewer import (
    CAMERAS,
    KEY_C,
    KEY_R,
    KEY_RIGHT,
    KEY_SPACE,
    HeadingFollower,
    MissionScene,
    ViewerKeys,
    ViewerPace,
    aim_camera,
    display_available,
)

ROOT = Path(__file__).resolve().parents[3]
sys.path.insert(0, str(Path(__file__).resolve().parent))  # _xvfb
SCRIPT = ROOT / "scripts" / "view.py"


def _no_display_env():
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")])
    return env


def test_no_display_says_so_and_exits_3_before_flying():
    code = (
        "import sys; sys.path.insert(0, sys.argv[1]); import view; rc = view.main(['--task', 'meander', '--seed', '3']); "
        "print('built:', 'tasks' in sys.modules, 'mujoco' in sys.modules); sys.exit(rc)"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code, str(SCRIPT.parent)], capture_output=True, text=True, env=_no_display_env(), timeout=60
    )
    assert proc.returncode == 3, proc.stderr
    assert proc.stdout.strip() == "built: False False"  # nothing was built, MuJoCo not even imported
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "no display (neither DISPLAY nor WAYLAND_DISPLAY is set)" in lines[0]
    # and the script itself, as a user runs it
    proc = subprocess.run([sys.executable, str(SCRIPT)], capture_output=True, text=True, env=_no_display_env(), timeout=60)
    assert proc.returncode == 3 and "no display" in proc.stderr


@pytest.mark.parametrize("args, message", [(["--seed", "-1"], "--seed: -1: must be an integer seed"),
                                           (["--speed", "nan"], "--speed: nan: must be a finite number >= 0"),
                                           (["--task", "nowhere"], "invalid choice"), (["--particles", "-5"], "--particles: -5"),
                                           (["--max-fps", "0.5"], "--max-fps: 0.5: must be a finite number >= 2 and <= 240"),
                                           (["--camera", "side"], "invalid choice"),
                                           (["--seed", "٣"], "--seed: '٣'"), (["--time-limit-s", "1e-320"], "is subnormal"),
                                           (["--seed", "1", "--seed", "2"], "--seed: is given twice")])  # fmt: skip
def test_bad_arguments_exit_2_before_the_display_check(args, message):
    proc = subprocess.run([sys.executable, str(SCRIPT), *args], capture_output=True, text=True, env=_no_display_env(), timeout=60)
    assert proc.returncode == 2 and message in proc.stderr


def test_display_available():
    assert not display_available({})
    assert not display_available({"DISPLAY": ""})
    assert display_available({"DISPLAY": ":0"}) and display_available({"WAYLAND_DISPLAY": "wayland-0"})


@pytest.fixture(scope="module")
def flown():
    scn = dataclasses.replace(get_scenario("straight"), spin_up_s=300.0, allow_short_spin_up=True)
    env = tasks.load("straight", seed=0, scenario=scn)
    policy = PlannerPolicy("dual")
    ts = env.reset()
    view = MissionScene(env)
    view.record(ts, policy)
    for _ in range(200):
        ts = env.step(policy(ts))
        view.record(ts, policy)
    return env, policy, view


def _geoms(scene):
    return [scene.geoms[i] for i in range(scene.ngeom)]


def test_fill_writes_particles_trail_and_markers_into_a_user_scene(flown):
    env, policy, view = flown
    scene = mujoco.MjvScene(env.physics.model.ptr, maxgeom=8000)
    n = view.fill(scene, env, policy)
    geoms = _geoms(scene)
    assert n == len(geoms) == scene.ngeom
    spheres = np.array([g.pos for g in geoms if g.type == mujoco.mjtGeom.mjGEOM_SPHERE])
    lines = [g for g in geoms if g.type == mujoco.mjtGeom.mjGEOM_LINE]
    plume = env.physics.plume
    n_particles = min(plume.n_particles, view.config.max_particles_overview)
    assert len(spheres) >= n_particles + 1  # the plume's subsample, the true source
    # every particle sphere is at a live particle (float32 positions in the scene)
    particles = spheres[:n_particles]
    nearest = np.array([np.min(np.linalg.norm(plume.positions - p, axis=1)) for p in particles[:: max(1, n_particles // 200)]])
    assert np.all(nearest < 1e-3)
    # the true source, at the mission depth layer of the chase style (markers where they are)
    src = np.array(view.decorator.source_xyz)
    assert np.min(np.linalg.norm(spheres - src, axis=1)) < 1e-3
    # the trail: one line per trail segment at least (200 steps of ~0.2 m, a point every few metres)
    assert len(view.trace.trail_xyz) >= 2 and len(lines) >= len(view.trace.trail_xyz) - 1
    assert all(g.category == mujoco.mjtCatBit.mjCAT_DECOR for g in geoms)
    # filling again replaces the decorations instead of appending them
    assert view.fill(scene, env, policy) == n
    view.restart()
    assert view.fill(scene, env, policy) < n  # no trail any more


def test_fill_without_particles_and_a_bad_style(flown):
    env, policy, _ = flown
    with pytest.raises(ValueError, match="style = 'sideways'"):
        MissionScene(env, style="sideways")
    from plumesim.render import RenderConfig

    bare = MissionScene(env, RenderConfig(draw_plume=False))
    scene = mujoco.MjvScene(env.physics.model.ptr, maxgeom=2000)
    n = bare.fill(scene, env, policy)
    assert 0 < n < 50  # markers only


def test_keys_pause_step_and_restart():
    keys = ViewerKeys()
    assert keys.take_step() and keys.take_step()  # running: every loop flies a step
    keys(KEY_SPACE)
    assert keys.paused and not keys.take_step()
    keys(KEY_RIGHT)
    keys(KEY_RIGHT)
    assert keys.take_step() and keys.take_step() and not keys.take_step()
    assert not keys.take_restart()
    keys(KEY_R)
    assert keys.take_restart() and not keys.take_restart()
    keys(KEY_SPACE)
    assert not keys.paused and keys.take_step()


def test_c_cycles_the_cameras_from_the_one_asked():
    keys = ViewerKeys(camera="topdown")
    assert keys.take_camera() == "topdown" and keys.take_camera() is None  # the first one, once
    seen = []
    for _ in range(len(CAMERAS)):
        keys(KEY_C)
        seen.append(keys.take_camera())
    assert seen == ["overview", "free", "tracking", "chase", "topdown"]
    with pytest.raises(ValueError, match="camera = 'side'"):
        ViewerKeys(camera="side")


def test_aim_camera_opens_on_the_vehicle(flown):
    env, _, _ = flown
    model = env.physics.model.ptr
    cam = mujoco.MjvCamera()
    position = env.physics.vehicle_position()
    aim_camera(cam, model, "tracking", position, math.radians(30.0))
    assert cam.type == mujoco.mjtCamera.mjCAMERA_TRACKING
    assert cam.trackbodyid == mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "remus100")
    assert cam.azimuth == pytest.approx(30.0) and cam.elevation < -30.0 and 10.0 < cam.distance < 60.0
    # MuJoCo places it behind the vehicle along the heading, above it, looking at it
    scene = mujoco.MjvScene(model, maxgeom=100)
    mujoco.mjv_updateScene(model, env.physics.data.ptr, mujoco.MjvOption(), None, cam, mujoco.mjtCatBit.mjCAT_ALL, scene)
    eye = np.array(scene.camera[0].pos)
    back = position - eye
    assert np.linalg.norm(back) == pytest.approx(cam.distance, rel=0.02)
    assert back[2] < 0 and np.dot(back[:2], [math.cos(math.radians(30)), math.sin(math.radians(30))]) > 0.9 * np.linalg.norm(
        back[:2]
    )
    for name in ("chase", "topdown", "overview"):
        aim_camera(cam, model, name, position, 0.0)
        assert cam.type == mujoco.mjtCamera.mjCAMERA_FIXED
        assert cam.fixedcamid == mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, name)
    aim_camera(cam, model, "free", position, 0.0)
    assert cam.type == mujoco.mjtCamera.mjCAMERA_FREE and np.allclose(cam.lookat, position)
    with pytest.raises(ValueError, match="camera = 'side'"):
        aim_camera(cam, model, "side", position, 0.0)


def test_the_tracking_camera_turns_with_the_heading_keeping_the_users_offset():
    cam = mujoco.MjvCamera()
    cam.azimuth = 10.0 + 25.0  # heading 10 deg, and the user's 25 deg drag
    follower = HeadingFollower(math.radians(10.0), 0.0, time_constant_s=4.0)
    follower.update(cam, math.radians(10.0), 5.0)
    assert cam.azimuth == pytest.approx(35.0)  # no turn: the camera stays
    # a turn across +-180 deg goes the short way, and lags: 1 - exp(-1) of it after one time constant
    follower = HeadingFollower(math.radians(170.0), 0.0, time_constant_s=4.0)
    cam.azimuth = 170.0
    follower.update(cam, math.radians(-170.0), 4.0)
    assert cam.azimuth == pytest.approx(170.0 + 20.0 * (1 - math.exp(-1.0)))
    for t in range(5, 60):
        follower.update(cam, math.radians(-170.0), float(t))
    assert cam.azimuth == pytest.approx(190.0, abs=1e-3)


class _Clock:
    def __init__(self):
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


def _fly(speed, wall_s, step_cost_s, draw_cost_s, dt=0.1, **kwargs):
    """The viewer's loop (plumesim.commands.view) on a fake clock: the simulated time reached and the frames drawn."""
    clock = _Clock()
    pace = ViewerPace(speed, dt, clock=clock, **kwargs)
    sim = [0.0]

    def step():
        clock.t += step_cost_s
        sim[0] += dt

    pace.anchor(0.0)
    while clock.t < wall_s:
        pace.advance(step, lambda: sim[0], lambda: False)
        if pace.draw_due():
            started = clock.t
            clock.t += draw_cost_s
            pace.drew(started)
        else:
            clock.t += max(pace.wait_s(sim[0]), 0.001)
    return sim[0], pace.frames, pace


def test_slow_drawing_draws_less_often_and_keeps_the_pace():
    # 0.25 s a frame (a software renderer with thousands of particles), 0.6 ms a control step, 20x asked
    sim, frames, pace = _fly(20.0, 10.0, 0.0006, 0.25)
    assert sim == pytest.approx(200.0, abs=20.0 * 0.25 + 0.1)  # behind by one frame's drawing at most
    assert 15 <= frames <= 21  # drawing takes at most half of the wall time
    assert pace.draw_s <= 0.5 * 10.0 + 0.25
    # drawing a frame per step (as if each frame had to be drawn) would have reached 10 / 0.25 * 0.1 = 4 s
    sim, frames, _ = _fly(20.0, 10.0, 0.0006, 0.002)  # fast drawing: every frame max_fps allows
    assert sim == pytest.approx(200.0, abs=0.2) and 295 <= frames <= 301


def test_a_mission_that_cannot_keep_the_pace_still_draws_and_unpaced_runs_flat_out():
    # 10 ms a step at 20x asks for 2 s of stepping per wall second: the window still gets min_fps frames
    sim, frames, pace = _fly(20.0, 10.0, 0.01, 0.05)
    assert 15 <= frames <= 21
    assert sim == pytest.approx((10.0 - frames * 0.05) / 0.01 * 0.1, rel=0.03)
    assert pace.achieved_speed(sim) == pytest.approx(sim / 10.0, rel=0.01)
    sim, frames, _ = _fly(0.0, 2.0, 0.001, 0.01, max_fps=10.0)  # unpaced: steps between 10 frames a second
    assert 19 <= frames <= 21 and sim == pytest.approx((2.0 - frames * 0.01) / 0.001 * 0.1, rel=0.02)
    with pytest.raises(ValueError, match="draw_share = 0"):
        ViewerPace(1.0, 0.1, draw_share=0.0)


def _components(mask):
    from scipy import ndimage

    labels, n = ndimage.label(mask)
    return np.bincount(labels.ravel())[1:] if n else np.zeros(0, dtype=int), labels


def _hull_and_particles(frame):
    """The window's frame: (area of the hull-yellow blob at the centre, px; count of particle dots)."""
    window = frame[np.ix_(np.any(frame.max(axis=2) > 0, axis=1), np.any(frame.max(axis=2) > 0, axis=0))]
    rgb = window.astype(int)
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    # the hull's yellow (0.96, 0.78, 0.12) lit or shaded: green 0.65-0.92 of red, little blue
    hull = (r > 90) & (g > 0.65 * r) & (g < 0.92 * r) & (b < 0.4 * r)
    # the particles' plasma colours, purple to orange: red well over green (the hull's is not)
    dots = (r > 110) & (r - g > 70)
    h, w = hull.shape
    sizes, labels = _components(hull)
    centre = labels[int(0.4 * h) : int(0.6 * h), int(0.4 * w) : int(0.6 * w)]
    at_centre = [int(sizes[k - 1]) for k in np.unique(centre) if k]
    dot_sizes, _ = _components(dots)
    return max(at_centre, default=0), int(np.count_nonzero((dot_sizes >= 2) & (dot_sizes <= 150)))


def _until(measure, done, timeout_s: float = 30.0):
    """``measure()`` again every 0.3 s until ``done`` of it or the timeout; the last value."""
    start = time.monotonic()
    while not done(value := measure()) and time.monotonic() - start < timeout_s:
        time.sleep(0.3)
    return value


@pytest.mark.skipif(shutil.which("Xvfb") is None, reason="Xvfb is not installed (apt-get install xvfb)")
def test_the_viewer_opens_on_the_vehicle_flies_the_mission_and_exits_0_when_closed():
    from _xvfb import VirtualDisplay

    display = VirtualDisplay()
    lines, proc = [], None
    try:
        env = {
            **os.environ,
            "DISPLAY": display.name,
            "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]),
        }
        # straight seed 5 first detects at 128 s: at 135 s the vehicle is in the plume
        args = ["--task", "straight", "--seed", "5", "--speed", "30", "--time-limit-s", "135", "--particles", "3000"]
        proc = subprocess.Popen([sys.executable, "-u", str(SCRIPT), *args], env=env, stdout=subprocess.PIPE,
                                stderr=subprocess.STDOUT, text=True)  # fmt: skip
        reader = threading.Thread(target=lambda: lines.extend(proc.stdout), daemon=True)
        reader.start()
        deadline = time.monotonic() + 180.0
        while not any("ended" in line for line in lines) and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.2)
        assert any("ended (time_limit) at 135.0 s" in line for line in lines), "".join(lines)
        windows = [w for w, name in display.windows().items() if name.startswith("MuJoCo")]
        assert len(windows) == 1, display.windows()
        # the last frame drawn (a software renderer under load takes seconds a frame): the vehicle, the particles
        hull, dots = _until(lambda: _hull_and_particles(display.grab()), lambda v: v[0] >= 40 and v[1] >= 40)
        assert hull >= 40, "no vehicle at the centre of the view"
        assert dots >= 40, f"{dots} particle dots in the view"
        display.press("c")  # the chase camera, rigid 3 m behind the hull: the hull fills the centre
        chase_hull, _ = _until(lambda: _hull_and_particles(display.grab()), lambda v: v[0] > 5 * hull)
        assert chase_hull > 5 * hull, (chase_hull, hull)
        assert proc.poll() is None  # the window stays open after the mission's end
        display.close_window(windows[0])
        assert proc.wait(timeout=30) == 0, "".join(lines)
    finally:
        if proc is not None and proc.poll() is None:
            proc.kill()
        display.close()
