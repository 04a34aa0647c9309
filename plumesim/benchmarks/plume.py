"""Plume benchmark: particle-steps per second (numba, 1 and all threads, against the vectorised NumPy
step in the same run), the one-thread step in a uniform current against a minimal NumPy random
walk, the two-point concentration query, peak memory, the warm-cache start, the mission
scenarios' spin-up and per-control-step cost, and what a coarser stepped spin-up costs in accuracy.

Each step figure is the median over several repeats of the mean time of five back-to-back
``LagrangianPlume.step(0.1)`` calls from the same state: a developed-looking plume of N particles spread from the source down the
operational area, in the meandering current. The NumPy backend runs the same step (same random
words, same arithmetic: ``plumesim.fields._plume_reference``) through the same code path.
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import time

import numba
import numpy as np

from plumesim.fields.config import MeanderingFlowConfig, PlumeConfig
from plumesim.fields.flow import MeanderingFlow, UniformFlow
from plumesim.fields.plume import LagrangianPlume, developed_plume

__all__ = ["run"]

DT_S = 0.1
SENSORS = np.array([[300.0, 0.1, -10.0], [300.0, -0.1, -10.0]])


def _plume_state(n: int, seed: int = 0):
    """N particles shaped like a developed plume: along x from the source, spreading as sqrt(x)."""
    rng = np.random.default_rng(seed)
    x = rng.uniform(50.0, 540.0, n)
    travel = x - 50.0
    y = rng.normal(0.0, np.sqrt(2 * 0.2 * travel / 0.5) + 0.3)
    z = np.clip(rng.normal(-10.0, np.sqrt(2 * 0.01 * travel / 0.5) + 0.3), -29.9, -0.1)
    return np.column_stack([x, y, z]), travel / 0.5


def _plume(n: int, backend: str) -> LagrangianPlume:
    flow = MeanderingFlow(MeanderingFlowConfig.meander(), seed=1)
    # parallel_min_particles=0: the thread figures time the parallel kernel at every size
    cfg = PlumeConfig(max_particles=n + 10_000, parallel_min_particles=0)
    return LagrangianPlume(cfg, flow, seed=2, backend=backend)


def _median_step_s(plume: LagrangianPlume, state, repeats: int, burst: int = 5) -> float:
    """Median over ``repeats`` of the mean time of ``burst`` back-to-back steps from ``state``."""
    times = []
    for _ in range(repeats + 1):  # the first is a warm-up
        plume.set_particles(*state)
        t0 = time.perf_counter()
        for _ in range(burst):
            plume.step(DT_S)
        times.append((time.perf_counter() - t0) / burst)
    return statistics.median(times[1:])


def _step_figures(n: int, repeats: int, all_threads: int) -> dict:
    state = _plume_state(n)
    numpy_s = _median_step_s(_plume(n, "numpy"), state, max(3, repeats // 2))
    plume = _plume(n, "numba")
    previous = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        one_s = _median_step_s(plume, state, repeats)
        numba.set_num_threads(all_threads)
        all_s = _median_step_s(plume, state, repeats)
    finally:
        numba.set_num_threads(previous)
    return {
        "particles": n,
        "numpy_particle_steps_per_s": n / numpy_s,
        "numba_1_thread_particle_steps_per_s": n / one_s,
        f"numba_{all_threads}_threads_particle_steps_per_s": n / all_s,
        "ratio_1_thread_over_numpy": numpy_s / one_s,
        f"ratio_{all_threads}_threads_over_1_thread": one_s / all_s,
        "step_ms": {"numpy": numpy_s * 1e3, "numba_1_thread": one_s * 1e3, f"numba_{all_threads}_threads": all_s * 1e3},
    }


MOVE_S = 0.5
"""The missions' plume move (``PlumeConfig.update_interval_s`` of the scenarios)."""


def _uniform_step_figures(n: int, repeats: int, burst: int = 5) -> dict:
    """The one-thread ``LagrangianPlume.step`` in the straight scenario's uniform current against the
    least a vectorised NumPy random walk of as many particles does: ``pos += U dt + sqrt(2 K dt) N(0, 1)``
    (``Generator.standard_normal`` into a preallocated buffer; no removal, no release, no hash).

    The two alternate within each repeat (so a load on the machine hits both alike); the ratio is
    the median over repeats of the walk's time over the step's.
    """
    state = _plume_state(n)
    diffusivity = np.array([0.02, 0.02, 0.01])
    cfg = PlumeConfig(max_particles=n + 10_000, diffusivity=tuple(diffusivity), sensing_kernel="gaussian", puff_sigma_m=0.5)
    plume = LagrangianPlume(cfg, UniformFlow((0.5, 0.0, 0.0)), seed=2)
    current = np.array([0.5, 0.0, 0.0])
    sd = np.sqrt(2.0 * diffusivity * MOVE_S)
    rng = np.random.default_rng(3)
    walk = state[0].copy()
    noise = np.empty_like(walk)
    previous = numba.get_num_threads()
    step_s, walk_s = [], []
    try:
        numba.set_num_threads(1)
        for _ in range(repeats + 1):  # the first is a warm-up
            plume.set_particles(*state)
            t0 = time.perf_counter()
            for _ in range(burst):
                plume.step(MOVE_S)
            step_s.append((time.perf_counter() - t0) / burst)
            t0 = time.perf_counter()
            for _ in range(burst):
                rng.standard_normal(out=noise)
                noise *= sd
                noise += current * MOVE_S
                walk += noise
            walk_s.append((time.perf_counter() - t0) / burst)
    finally:
        numba.set_num_threads(previous)
    ratios = [w / s for w, s in zip(walk_s[1:], step_s[1:])]
    return {
        "particles": n,
        "step_ms": statistics.median(step_s[1:]) * 1e3,
        "minimal_numpy_walk_ms": statistics.median(walk_s[1:]) * 1e3,
        "numba_1_thread_particle_steps_per_s": n / statistics.median(step_s[1:]),
        "ratio_1_thread_over_minimal_numpy": statistics.median(ratios),
        "ratio_range": [min(ratios), max(ratios)],
        "what": "one-thread plume step (0.5 s, uniform 0.5 m/s current, removal and release included) "
        "against pos += U dt + sqrt(2 K dt) N(0, 1) in NumPy, alternating, median of repeats",
    }


def _query_figures(n: int, repeats: int) -> dict:
    plume = _plume(n, "numba")
    plume.set_particles(*_plume_state(n))
    rebuild = []
    for _ in range(repeats):
        plume._hash_valid = False
        t0 = time.perf_counter()
        plume._ensure_hash()
        rebuild.append(time.perf_counter() - t0)
    plume.concentration(SENSORS)
    calls = 2000
    per_call = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(calls):
            plume.concentration(SENSORS)
        per_call.append((time.perf_counter() - t0) / calls)
    return {
        "particles": n,
        "two_point_query_us": statistics.median(per_call) * 1e6,
        "hash_rebuild_ms": statistics.median(rebuild) * 1e3,
        "particles_in_each_sensing_sphere": plume.count_within(SENSORS).tolist(),
    }


def _mission_step_figures(repeats: int, all_threads: int) -> dict:
    """A 0.1 s control step of the developed dynamic-scenario plume: step, then the two sensors' query.

    With the default ``parallel_min_particles`` such a plume steps on one thread; the
    ``forced_parallel`` figure runs the parallel kernel on all threads instead.
    """
    out = {}
    previous = numba.get_num_threads()
    try:
        for label, min_particles in (("default", PlumeConfig().parallel_min_particles), ("forced_parallel", 0)):
            plume = developed_plume(
                flow_config=MeanderingFlowConfig.dynamic(),
                seed=0,
                spin_up_s=1200.0,
                dt=1.0,
                config=PlumeConfig(parallel_min_particles=min_particles),
            )
            numba.set_num_threads(all_threads)
            samples = []
            for _ in range(repeats):
                t0 = time.perf_counter()
                for _ in range(100):
                    plume.step(DT_S)
                    plume.concentration(SENSORS)
                samples.append((time.perf_counter() - t0) / 100)
            per_step = statistics.median(samples)
            out[label] = {
                "particles": plume.n_particles,
                "step_and_query_us": per_step * 1e6,
                "real_time_factor": DT_S / per_step,
            }
    finally:
        numba.set_num_threads(previous)
    return out


def _scenario_figures(repeats: int, mission_s: float) -> dict:
    """The mission scenarios' plumes (``plumesim.mission.scenarios``): spin-up time, and the plume's cost per control step.

    Per control step: the fields' step of 0.1 s (``FieldSet.step``, as the missions call it: the
    particles move every ``update_interval_s``) plus the two sensors' 10 Hz reading, the sensors
    crossing the plume back and forth near x = 440 m (where a mission meets it), averaged over
    ``mission_s`` of mission time; medians over ``repeats`` seeds.
    """
    from plumesim.fields.protocol import FieldSet
    from plumesim.mission.registry import SCENARIOS
    from plumesim.vehicle.sensors import ChemicalSensorPair

    out = {}
    steps = int(round(mission_s / DT_S))
    for name, scn in SCENARIOS.items():
        spin, per_step, particles = [], [], []
        for seed in range(repeats):
            t0 = time.perf_counter()
            plume = scn.build_plume(seed)
            spin.append(time.perf_counter() - t0)
            fields = FieldSet(plume.flow, plume)
            sensors = ChemicalSensorPair(scn.chem_sensor, plume, seed=seed)
            points = np.array([[440.0, 0.1, -10.0], [440.0, -0.1, -10.0]])
            t0 = time.perf_counter()
            for k in range(steps):
                # a 40 m cross-plume sweep every 20 s, 0.2 m apart across the track
                points[:, 1] = 2.0 * abs((k % 400) - 200) * DT_S - 20.0 + np.array([0.1, -0.1])
                sensors.update(k * DT_S, points)
                fields.step(t=k * DT_S, dt=DT_S)
            per_step.append((time.perf_counter() - t0) / steps)
            particles.append(plume.n_particles)
        out[name] = {
            "particles": int(statistics.median(particles)),
            "spin_up_s": statistics.median(spin),
            "spin_up_s_range": [min(spin), max(spin)],
            "plume_ms_per_control_step": statistics.median(per_step) * 1e3,
            "plume_ms_per_control_step_range": [min(per_step) * 1e3, max(per_step) * 1e3],
        }
    return out


SPIN_UP_STEPS_S = (1.0, 2.0, 5.0, 10.0, 30.0)
"""The stepped spin-up's steps whose accuracy :func:`_spin_up_step_figures` measures (the default is 1 s)."""


def _spin_up_step_figures(seeds) -> dict:
    """What a coarser stepped spin-up costs in accuracy, in the meandering scenarios (no closed form there).

    For each seed, the plume at t = 0 (its 1200 s spin-up) stepped every 0.5 s is the reference; the
    noise floor is a second particle realisation at 0.5 s in the same current (another plume stream,
    the same flow stream); every step of :data:`SPIN_UP_STEPS_S` is compared with the reference: the
    relative L1 difference of the puff field over x 100-500 m, y -120-120 m (2 m x 1 m) at the mission
    depth, the points on the other side of the sensors' threshold (as a share of the points above it in
    the reference), the relative difference of the live particle count, and the spin-up's time; and
    the same two differences near the source, where the missions declare it (``_near_source``: from
    5 m up-flow to 60 m down-flow of it, 30 m either side, every 0.5 m).
    """
    from plumesim.fields.flow import current_from_config
    from plumesim.mission.registry import SCENARIOS

    out = {}
    for name in ("meander", "dynamic"):
        scn = SCENARIOS[name]
        x, y = np.meshgrid(np.arange(100.0, 501.0, 2.0), np.arange(-120.0, 121.0, 1.0), indexing="ij")
        sx, sy = scn.source_xy
        xs, ys = np.meshgrid(np.arange(sx - 5.0, sx + 60.1, 0.5), np.arange(sy - 30.0, sy + 30.1, 0.5), indexing="ij")
        far = x.size
        points = np.column_stack(
            [np.r_[x.ravel(), xs.ravel()], np.r_[y.ravel(), ys.ravel()], np.full(far + xs.size, -scn.depth_m)]
        )
        threshold = scn.chem_sensor.threshold_gpm3
        rows = {}
        for seed in seeds:
            flow_seq, plume_seq = np.random.SeedSequence(seed).spawn(2)

            def field(dt, stream):
                flow = current_from_config(scn.flow_config, seed=flow_seq, velocity_xy=scn.mean_current_xy)
                plume = LagrangianPlume(scn.plume_config, flow, seed=stream)
                t0 = time.perf_counter()
                plume.spin_up(scn.spin_up_time_s, dt=dt, method="stepped")
                return plume.puff_concentration(points), plume.n_particles, time.perf_counter() - t0

            ref, n_ref, _ = field(0.5, plume_seq)
            other = np.random.SeedSequence([seed, 1]).spawn(2)[1]
            for label, dt, stream in [("floor", 0.5, other)] + [(f"{dt:g} s", dt, plume_seq) for dt in SPIN_UP_STEPS_S]:
                c, n, spin_s = field(dt, stream)
                rows.setdefault(label, []).append(
                    {
                        **_differences(c[:far], ref[:far], threshold),
                        **_differences(c[far:], ref[far:], threshold, "_near_source"),
                        "particles_relative": n / n_ref - 1.0,
                        "spin_up_s": spin_s,
                    }
                )
        out[name] = {label: {k: [r[k] for r in runs] for k in runs[0]} for label, runs in rows.items()}
    return {"seeds": list(seeds), "reference_step_s": 0.5, **out}


def _differences(c: np.ndarray, ref: np.ndarray, threshold: float, suffix: str = "") -> dict:
    """A puff field ``c`` against the reference ``ref`` at the same points: the relative L1 difference and
    the points on the other side of ``threshold``, as a share of those above it in ``ref``."""
    above = ref > threshold
    return {
        "relative_l1" + suffix: float(np.abs(c - ref).sum() / ref.sum()),
        "threshold_flips" + suffix: float(((c > threshold) != above).sum() / above.sum()),
    }


_CHILD = r"""
import json, resource, sys, time
t0 = time.perf_counter()
import numpy as np
from plumesim.fields.config import MeanderingFlowConfig, PlumeConfig
from plumesim.fields.flow import MeanderingFlow
from plumesim.fields.plume import LagrangianPlume
t_import = time.perf_counter() - t0
n = int(sys.argv[1])
flow = MeanderingFlow(MeanderingFlowConfig.meander(), seed=1)
plume = LagrangianPlume(PlumeConfig(max_particles=max(n, 1) + 10_000), flow, seed=2)
if n:
    rng = np.random.default_rng(0)
    plume.set_particles(np.column_stack([rng.uniform(50, 540, n), rng.normal(0, 20, n), rng.normal(-10, 3, n).clip(-29, -1)]))
plume.step(0.1)
plume.concentration([[300.0, 0.1, -10.0], [300.0, -0.1, -10.0]])
t_ready = time.perf_counter() - t0
arrays = sum(a.nbytes for obj in (plume, plume._near) for a in vars(obj).values() if isinstance(a, np.ndarray))
# VmHWM: peak RSS of this process image since exec (ru_maxrss would include the forking parent's)
try:
    with open("/proc/self/status") as f:
        peak_mib = next(int(line.split()[1]) for line in f if line.startswith("VmHWM")) / 1024
except (OSError, StopIteration):
    peak_mib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
print(json.dumps({"import_s": t_import, "ready_s": t_ready, "peak_rss_mib": peak_mib, "plume_arrays_mib": arrays / 2**20}))
"""


def _child(n: int) -> dict:
    env = dict(os.environ)
    out = subprocess.run([sys.executable, "-c", _CHILD, str(n)], capture_output=True, text=True, env=env, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def _start_figures(repeats: int) -> dict:
    _child(0)  # fills the numba cache if it is cold
    runs = [_child(0) for _ in range(repeats)]
    return {
        "warm_cache_start_s": statistics.median(r["ready_s"] for r in runs),
        "of_which_import_s": statistics.median(r["import_s"] for r in runs),
        "what": "fresh process: import, build flow and plume, first step and first query, numba cache warm",
    }


def _memory_figures(n: int) -> dict:
    base, full = _child(0), _child(n)
    return {
        "particles": n,
        "peak_rss_mib": full["peak_rss_mib"],
        "peak_rss_mib_without_particles": base["peak_rss_mib"],
        "plume_arrays_mib": full["plume_arrays_mib"],
    }


def run(quick: bool = False) -> dict:
    """All plume figures as a JSON-serialisable dict (``quick``: smaller sizes, fewer repeats)."""
    repeats = 3 if quick else 9
    sizes = (20_000, 100_000) if quick else (100_000, 1_000_000)
    all_threads = numba.config.NUMBA_NUM_THREADS
    figures = {
        "step": [_step_figures(n, repeats, all_threads) for n in sizes],
        "uniform_step_vs_minimal_numpy": [_uniform_step_figures(n, 3 * repeats) for n in sizes],
        "query": _query_figures(100_000, repeats),
        "mission_step": _mission_step_figures(repeats, all_threads),
        "scenarios": _scenario_figures(3 if quick else 5, 120.0 if quick else 600.0),
        "spin_up_step_accuracy": _spin_up_step_figures((0,) if quick else (0, 1)),
        "start": _start_figures(3 if quick else 5),
        "memory": _memory_figures(sizes[-1]),
    }
    machine = {"cpus": os.cpu_count(), "numba_threads": all_threads, "threading_layer": _threading_layer()}
    return {"machine": machine, **figures}


def _threading_layer() -> str:
    try:
        return numba.threading_layer()
    except ValueError:  # no parallel kernel has run yet
        return "unknown"
