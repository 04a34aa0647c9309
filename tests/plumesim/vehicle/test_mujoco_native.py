"""The Prestero substeps in one numba call (``_mujoco_native``) against the Python loop they replace, bit for bit."""

from pathlib import Path

import mujoco
import numpy as np
import pytest

from plumesim.vehicle import _mujoco_native, hydrodynamics
from plumesim.vehicle.remus100 import Remus100Sim

FULL = mujoco.mjtState.mjSTATE_INTEGRATION  # time, qpos, qvel, act, warm start, ctrl, applied forces, ...


def _state(sim) -> bytes:
    m, d = sim.model, sim.data
    out = np.empty(mujoco.mj_stateSize(m, FULL))
    mujoco.mj_getState(m, d, out, FULL)
    h = sim.hydrodynamics
    return b"".join(a.tobytes() for a in (out, d.qacc, d.qfrc_applied, h.last_acceleration_ned, h.last_surface))


def _python_loop(sim, current, nstep):
    for _ in range(nstep):
        sim.hydrodynamics.apply(sim.data, current)
        mujoco.mj_step(sim.model, sim.data)


@pytest.mark.parametrize("depth", [10.0, 0.2])  # submerged; at the surface (the free-surface terms)
def test_substeps_in_numba_equal_the_python_loop_bit_for_bit(depth):
    assert _mujoco_native.MJ_STEP is not None, "libmujoco not found next to the mujoco package"
    rng = np.random.default_rng(3)
    native, loop = Remus100Sim(), Remus100Sim()
    for sim in (native, loop):
        sim.reset(position=(5.0, -2.0, -depth), heading_rad=0.4, speed_mps=1.5, pitch_rad=0.1)
    assert _state(native) == _state(loop)
    start = native.data.qpos.copy()
    for k in range(60):
        ctrl = rng.uniform(-1.0, 1.0, 3)
        current = rng.normal(0.0, 0.3, 3)
        for sim in (native, loop):
            sim.data.ctrl[:] = ctrl
        native.hydrodynamics.substeps(native.model, native.data, current, 10)
        _python_loop(loop, current, 10)
        assert _state(native) == _state(loop), f"control step {k}"
    assert native.data.time == pytest.approx(6.0)
    assert np.linalg.norm(native.data.qpos[:3] - start[:3]) > 1.0  # it moved


def test_substeps_rebind_to_new_data_and_fall_back_without_the_library(monkeypatch):
    a, b = Remus100Sim(), Remus100Sim()
    current = np.array([0.3, -0.1, 0.0])
    h = a.hydrodynamics
    for sim in (a, b):
        sim.data.ctrl[:] = (0.6, 0.1, -0.05)
    h.substeps(a.model, a.data, current, 10)
    other = mujoco.MjData(a.model)  # the same object on another data: its arrays, its address
    mujoco.mj_copyData(other, b.model, b.data)
    h.substeps(a.model, other, current, 10)
    _python_loop(b, current, 10)
    assert other.qpos.tobytes() == b.data.qpos.tobytes() and other.qvel.tobytes() == b.data.qvel.tobytes()
    monkeypatch.setattr(hydrodynamics, "MJ_STEP", None)  # the loop, the same numbers
    h.substeps(a.model, other, current, 10)
    _python_loop(b, current, 10)
    assert other.qpos.tobytes() == b.data.qpos.tobytes() and other.qvel.tobytes() == b.data.qvel.tobytes()


@pytest.mark.skipif(not Path("/proc/self/maps").exists(), reason="reads the process's memory map (Linux)")
def test_mj_step_is_the_one_of_the_library_the_bindings_loaded():
    """Opening libmujoco again by its path maps no second copy (a second copy would have globals of its own):
    one libmujoco file is mapped, and the address called lies in it."""
    spans = {}
    for line in Path("/proc/self/maps").read_text().splitlines():
        fields = line.split()
        if len(fields) >= 6 and "libmujoco" in fields[5]:
            lo, hi = (int(x, 16) for x in fields[0].split("-"))
            spans.setdefault(fields[5], []).append((lo, hi))
    assert len(spans) == 1, spans
    assert any(lo <= _mujoco_native.MJ_STEP < hi for lo, hi in next(iter(spans.values())))
