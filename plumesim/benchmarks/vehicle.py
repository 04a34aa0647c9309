"""Benchmark of the vehicle: physics steps per second with the Prestero kernel beside the bare model.

Figures (medians of several repeats, one thread):
- ``bare_steps_per_s``: ``mj_step`` of the REMUS 100 model alone (no hydrodynamics);
- ``prestero_steps_per_s``: the same with ``PresteroHydrodynamics.apply`` before every step;
- ``kernel_us`` / ``mj_step_us``: the cost of one kernel call (Python call included) and of one
  physics step; the target is kernel_us <= mj_step_us;
- ``control_step_us``: one 0.1 s ``Remus100Sim.step`` (all substeps and kernel calls), and
  ``realtime_factor`` = 0.1 s / that;
- ``mujoco_fluid_steps_per_s``: the MuJoCo-native alternative (ellipsoid fluid model).
"""

from __future__ import annotations

import mujoco
import numpy as np

from plumesim.benchmarks import median_time
from plumesim.vehicle.config import VehicleConfig
from plumesim.vehicle.remus100 import Remus100Sim, build_model

CHUNK = 100
"""The bare loops restart from the cruising state every CHUNK steps: without its hydrodynamics
(buoyancy, drag) the bare model would otherwise sink and tumble out of the regime measured."""


def cruising_sim(hydrodynamics: str = "prestero") -> Remus100Sim:
    """The vehicle alone (no scene) at 2 m/s, propeller at 0.6 and the fins slightly over."""
    sim = Remus100Sim(config=VehicleConfig(hydrodynamics=hydrodynamics))
    sim.reset(speed_mps=2.0)
    sim.data.ctrl[:] = [0.6, 0.05, -0.05]
    return sim


def bare_steps(sim: Remus100Sim, n: int):
    """A function that makes ``n`` bare ``mj_step`` calls on ``sim``'s model (no hydrodynamics, no
    plume), from ``sim``'s present state restored every :data:`CHUNK` steps (restores not timed apart)."""
    m, d = sim.model, sim.data
    state = np.empty(mujoco.mj_stateSize(m, mujoco.mjtState.mjSTATE_PHYSICS))
    mujoco.mj_getState(m, d, state, mujoco.mjtState.mjSTATE_PHYSICS)
    chunks = [CHUNK] * (n // CHUNK) + ([n % CHUNK] if n % CHUNK else [])

    def bare():
        for k in chunks:
            mujoco.mj_setState(m, d, state, mujoco.mjtState.mjSTATE_PHYSICS)
            for _ in range(k):
                mujoco.mj_step(m, d)

    return bare


def run(quick: bool = False) -> dict:
    n = 2000 if quick else 20000
    repeats = 3 if quick else 7
    current = np.array([0.1, 0.2, 0.0])

    sim = cruising_sim()
    m, d = sim.model, sim.data
    state = np.empty(mujoco.mj_stateSize(m, mujoco.mjtState.mjSTATE_PHYSICS))
    mujoco.mj_getState(m, d, state, mujoco.mjtState.mjSTATE_PHYSICS)
    bare = bare_steps(sim, n)
    chunk = CHUNK
    apply = sim.hydrodynamics.apply

    def with_kernel():
        for _ in range(n // chunk):
            mujoco.mj_setState(m, d, state, mujoco.mjtState.mjSTATE_PHYSICS)
            for _ in range(chunk):
                apply(d, current)
                mujoco.mj_step(m, d)

    def kernel_only():
        for _ in range(n):
            apply(d, current)

    t_bare = median_time(bare, repeats)
    t_kernel_loop = median_time(with_kernel, repeats)
    t_kernel = median_time(kernel_only, repeats)

    n_ctrl = max(1, n // sim.substeps)

    def control_steps():
        sim.reset(speed_mps=2.0)
        for _ in range(n_ctrl):
            sim.step((0.6, 0.05, -0.05))

    t_ctrl = median_time(control_steps, repeats)

    fluid = cruising_sim("mujoco")

    def mujoco_fluid():
        fluid.reset(speed_mps=2.0)
        fd, fm, fapply = fluid.data, fluid.model, fluid.hydrodynamics.apply
        fd.ctrl[:] = [0.6, 0.05, -0.05]
        for _ in range(n):
            fapply(fd, current)
            mujoco.mj_step(fm, fd)

    t_fluid = median_time(mujoco_fluid, repeats)
    control_us = t_ctrl / n_ctrl * 1e6
    return {
        "timestep_s": float(m.opt.timestep),
        "substeps_per_control_step": sim.substeps,
        "bare_steps_per_s": n / t_bare,
        "prestero_steps_per_s": n / t_kernel_loop,
        "mj_step_us": t_bare / n * 1e6,
        "kernel_us": t_kernel / n * 1e6,
        "kernel_over_step": t_kernel / t_bare,
        "control_step_us": control_us,
        "realtime_factor": 0.1 / (control_us * 1e-6),
        "mujoco_fluid_steps_per_s": n / t_fluid,
        "scene_model_nbody": int(build_model(scene=True).nbody),
    }
