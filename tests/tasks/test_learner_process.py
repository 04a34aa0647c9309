"""A process that does not render holds no OpenGL: a learner's libraries load beside a task whatever MUJOCO_GL says.

dm_control opens its EGL display when imported; Mesa's LLVM then sits in the process and triton
(which a PyTorch optimizer imports) dies in its static initialisers against it. ``tasks`` defers
dm_control's backend to the first frame (plumesim.deferred_gl.defer_dm_control_rendering).
"""

import ctypes.util
import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
TRITON = "triton==3.8.0"
"""What a CUDA build of PyTorch brings, and what the CPU build lacks: the library that crashed."""

# The libraries an OpenGL context brings: Mesa's drivers and its LLVM (MuJoCo's import loads the EGL
# vendor library, libEGL_mesa, which starts nothing).
_PROBE = """
import re, sys
def gl_loaded():
    maps = open('/proc/self/maps').read()
    return sorted(set(re.findall(r'(libLLVM[\\w.-]*|\\w+_dri|libgallium[\\w.-]*|libOSMesa)\\.so', maps)))
"""


def _run(code: str, *, extra_path: str | None = None, gl: str = "egl", timeout: float = 300):
    env = {**os.environ, "MUJOCO_GL": gl, "PYTHONPATH": os.pathsep.join(p for p in (extra_path, str(ROOT)) if p)}
    return subprocess.run(
        [sys.executable, "-c", _PROBE + code], capture_output=True, text=True, timeout=timeout, cwd=ROOT, env=env
    )


@pytest.mark.parametrize("gl", ["egl", "osmesa"])
def test_a_task_flies_without_loading_opengl_and_renders_on_demand(gl):
    if gl == "osmesa" and ctypes.util.find_library("OSMesa") is None:
        pytest.skip("libOSMesa is not installed (apt-get install libosmesa6)")
    code = """
import tasks, dm_control._render as dm_gl
env = tasks.load('straight', seed=1)
ts = env.reset()
for _ in range(5):
    ts = env.step([0.5, 0.0, 0.0, 0.0, 0.0, 0.0])
print('flown', gl_loaded(), 'pyopengl.egl_renderer' in ' '.join(sys.modules), dm_gl.BACKEND)
frame = env.physics.render(48, 64, camera_id='chase')
print('rendered', frame.shape, float(frame.std()) > 1.0, bool(gl_loaded()), dm_gl.BACKEND)
"""
    proc = _run(code, gl=gl)
    assert proc.returncode == 0, proc.stderr
    flown, rendered = proc.stdout.strip().splitlines()[-2:]
    assert flown == f"flown [] False {gl}"  # no Mesa driver, no LLVM before a frame is asked for
    assert rendered == f"rendered (48, 64, 3) True True {gl}"  # and dm_control's own rendering starts when it is


def test_deferral_is_a_no_op_once_dm_control_rendered_or_when_it_starts_nothing():
    code = """
import os
from plumesim.deferred_gl import defer_dm_control_rendering
os.environ['MUJOCO_GL'] = 'glfw'
print(defer_dm_control_rendering(), 'dm_control._render' in sys.modules)
os.environ['MUJOCO_GL'] = 'egl'
print(defer_dm_control_rendering(), defer_dm_control_rendering(), os.environ['MUJOCO_GL'])
"""
    proc = _run(code)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == ["False", "False", "True", "False", "egl"]


_LEARNER = """
import tasks, torch
env = tasks.load('straight', seed=1)
ts = env.reset()
net = torch.nn.Linear(3, 6, dtype=torch.float64)
opt = torch.optim.Adam(net.parameters(), lr=1e-2)
for _ in range(3):
    obs = torch.as_tensor(ts.observation['position'])
    action = net(obs)
    loss = (action ** 2).sum()
    opt.zero_grad(); loss.backward(); opt.step()
    ts = env.step(action.detach().clamp(-1, 1).numpy())
print('trained', 'triton' in sys.modules, gl_loaded())
"""


@pytest.mark.skipif(importlib.util.find_spec("torch") is None, reason="torch is not installed (pip install torch==2.13.0)")
def test_a_torch_optimizer_beside_a_task_under_egl():
    # With the CPU build of torch (no triton) this passes either way; the slow test below brings triton.
    proc = _run(_LEARNER)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip().splitlines()[-1].endswith("[]")


@pytest.fixture(scope="module")
def learner_site(tmp_path_factory):
    """A folder with triton (and torch, when the environment has none), installed with pip for these tests."""
    site = tmp_path_factory.mktemp("learner-site")
    wanted = [TRITON] + ([] if importlib.util.find_spec("torch") else ["torch"])
    cmd = [sys.executable, "-m", "pip", "install", "--quiet", "--target", str(site), "-c", str(ROOT / "constraints.txt")]
    proc = subprocess.run([*cmd, "--no-deps", TRITON], capture_output=True, text=True, timeout=900)
    if proc.returncode == 0 and len(wanted) > 1:
        proc = subprocess.run([*cmd, "torch"], capture_output=True, text=True, timeout=1800)
    if proc.returncode != 0:
        pytest.skip(f"could not install {' '.join(wanted)}: {proc.stderr.strip().splitlines()[-1:]}")
    return str(site)


@pytest.mark.slow
def test_triton_crash_is_reproduced_and_a_task_no_longer_triggers_it(learner_site):
    # The control: dm_control imported as it imports itself, its EGL display open, then triton.
    control = _run("import dm_control._render\nimport triton\nprint('survived')", extra_path=learner_site)
    if control.returncode == 0:
        pytest.skip("this machine's EGL loads no LLVM that triton collides with (nothing to reproduce)")
    assert control.returncode == -11, control.stderr  # a segmentation fault
    # The learner's path: a task, then a torch optimizer (which imports triton).
    proc = _run(_LEARNER, extra_path=learner_site)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip().splitlines()[-1] == "trained True []"


@pytest.mark.slow
def test_a_learner_that_renders_loads_triton_first(learner_site):
    code = """
import torch, tasks
from plumesim.gym import PlumeTracingGym
from plumesim.render import RenderConfig
env = PlumeTracingGym(tasks.load('straight', seed=1), render_mode='rgb_array',
                      render_config=RenderConfig(width_px=96, height_px=64, view='chase', hud=False))
env.reset(seed=1)
frame = env.render()
opt = torch.optim.Adam([torch.nn.Parameter(torch.zeros(3))])
print('rendered and trained', frame.shape, 'triton' in sys.modules)
"""
    proc = _run(code, extra_path=learner_site)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip().splitlines()[-1] == "rendered and trained (64, 96, 3) True"
