"""The interactive viewer without a display: the exit-3 path, the argument checks, the user scene, the keys."""

import dataclasses
import os
import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest

import tasks
from plumesim.mission.policy import PlannerPolicy
from plumesim.mission.registry import get_scenario
from plumesim.render.viewer import KEY_R, KEY_RIGHT, KEY_SPACE, MissionScene, ViewerKeys, display_available

ROOT = Path(__file__).resolve().parents[3]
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
