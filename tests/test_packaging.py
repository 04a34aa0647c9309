"""The wheel: built, installed non-editable into a fresh venv, and the MJCF found and loaded from there."""

import json
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]

_PROBE = """
import json, mujoco, plumesim, plumesim.assets as a
from plumesim.vehicle.remus100 import Remus100Sim, build_model
m = build_model(scene=True)
sim = Remus100Sim()
sim.reset(speed_mps=2.0)
for _ in range(10):
    sim.step([0.6, 0.1, 0.0])
print(json.dumps({"plumesim": plumesim.__file__, "assets": str(a.assets_dir()), "ncam": m.ncam,
                  "x": float(sim.vehicle.position(sim.data)[0])}))
"""


def _run(cmd, **kw):
    return subprocess.run(cmd, check=True, capture_output=True, text=True, timeout=300, **kw)


def test_wheel_installs_and_loads_the_model(tmp_path):
    dist = tmp_path / "dist"
    try:
        _run([sys.executable, "-m", "pip", "wheel", "--no-build-isolation", "--no-deps", "-w", str(dist), str(REPO)])
    except subprocess.CalledProcessError as exc:  # pragma: no cover - shows why
        pytest.fail(f"wheel build failed:\n{exc.stdout}\n{exc.stderr}")
    (wheel,) = dist.glob("plumesim-*.whl")
    venv = tmp_path / "venv"
    _run([sys.executable, "-m", "venv", "--without-pip", str(venv)])
    py = venv / "bin" / "python"
    _run([sys.executable, "-m", "pip", "--python", str(py), "install", "--no-deps", "--no-index", str(wheel)])
    # Dependencies (mujoco, numpy, numba) come from this project's environment; its plumesim is an
    # editable .pth hook, which PYTHONPATH does not process, so only the wheel's copy is importable.
    env = {"PYTHONPATH": sysconfig.get_paths()["purelib"], "PATH": "/usr/bin:/bin", "NUMBA_CACHE_DIR": str(tmp_path / "nb")}
    cwd = tmp_path / "elsewhere"
    cwd.mkdir()
    out = json.loads(_run([str(py), "-c", _PROBE], cwd=cwd, env=env).stdout.strip().splitlines()[-1])
    assert Path(out["plumesim"]).resolve().is_relative_to(venv.resolve())
    assert Path(out["assets"]).resolve().is_relative_to(venv.resolve())
    assert Path(out["assets"]).name == "_assets"
    assert out["ncam"] == 3
    assert out["x"] > 1.0  # it moved: the model, its mesh and the kernel all work from the wheel
