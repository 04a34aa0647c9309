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


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """The wheel, built from this checkout and installed non-editable into a fresh venv: (venv, env, a folder outside the checkout)."""
    tmp_path = tmp_path_factory.mktemp("wheel")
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
    env = {
        "PYTHONPATH": sysconfig.get_paths()["purelib"],
        "PATH": "/usr/bin:/bin",
        "NUMBA_CACHE_DIR": str(tmp_path / "nb"),
        "MUJOCO_GL": "egl",
    }
    cwd = tmp_path / "elsewhere"
    cwd.mkdir()
    return venv, env, cwd


def test_wheel_installs_and_loads_the_model(installed):
    venv, env, cwd = installed
    out = json.loads(_run([str(venv / "bin" / "python"), "-c", _PROBE], cwd=cwd, env=env).stdout.strip().splitlines()[-1])
    assert Path(out["plumesim"]).resolve().is_relative_to(venv.resolve())
    assert Path(out["assets"]).resolve().is_relative_to(venv.resolve())
    assert Path(out["assets"]).name == "_assets"
    assert out["ncam"] == 3
    assert out["x"] > 1.0  # it moved: the model, its mesh and the kernel all work from the wheel


@pytest.mark.slow
def test_the_plumesim_command_works_from_the_wheel(installed):
    venv, env, cwd = installed
    plumesim = venv / "bin" / "plumesim"  # the console script of [project.scripts], made by the install
    assert plumesim.read_text().splitlines()[0] == f"#!{venv / 'bin' / 'python'}"
    where = _run(
        [
            str(venv / "bin" / "python"),
            "-c",
            "import plumesim.commands, tasks; print(plumesim.commands.__file__); print(tasks.__file__)",
        ],
        cwd=cwd,
        env=env,
    ).stdout.split()
    assert all(Path(p).resolve().is_relative_to(venv.resolve()) for p in where), where  # not the checkout's copy
    help_text = _run([str(plumesim), "--help"], cwd=cwd, env=env).stdout
    assert help_text.startswith("usage: plumesim ") and "  mission " in help_text and "  mc " in help_text
    assert _run([str(plumesim), "mission", "--help"], cwd=cwd, env=env).stdout.startswith("usage: plumesim mission ")
    bad = subprocess.run(
        [str(plumesim), "mission", "--seed", "-1"], capture_output=True, text=True, cwd=cwd, env=env, timeout=120
    )
    assert bad.returncode == 2 and bad.stderr.startswith("plumesim mission: error: argument --seed: -1: ")
    proc = _run(
        [str(plumesim), "mission", "--task", "straight", "--seed", "0", "--time-limit-s", "20", "--out", "m", "--json"],
        cwd=cwd,
        env=env,
    )
    summary = json.loads(proc.stdout.strip().splitlines()[-1])
    assert (summary["task"], summary["seed"], summary["sim_time_s"]) == ("straight", 0, 20.0)
    assert (cwd / "m" / "summary.json").is_file() and (cwd / "m" / "trajectory.png").is_file()
