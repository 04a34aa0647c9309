"""The Prestero kernel: exact against the independent oracle, implicit added mass reproduced by MuJoCo,
current coupling, and the MuJoCo-native alternative."""

import importlib.util
import math
from pathlib import Path

import mujoco
import numpy as np
import pytest

from plumesim.vehicle.config import MujocoFluidConfig, PresteroConfig, VehicleConfig
from plumesim.vehicle.fluid_fit import fit_mujoco_fluid, fluid_wrench_body
from plumesim.vehicle.hydrodynamics import MujocoFluidHydrodynamics, PresteroHydrodynamics, propeller_speed_for_thrust
from plumesim.vehicle.remus100 import Remus100Sim, build_model, from_ned, quat_from_ned_euler, to_ned

_spec = importlib.util.spec_from_file_location(
    "prestero_rk4", Path(__file__).resolve().parents[3] / "tests" / "oracle" / "prestero_rk4.py"
)
oracle = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(oracle)


def _random_state(rng):
    nu = np.concatenate([[rng.uniform(0.5, 2.5)], rng.normal(0, 0.3, 2), rng.normal(0, 0.4, 3)])
    euler = (rng.uniform(-0.5, 0.5), rng.uniform(-0.6, 0.6), rng.uniform(-math.pi, math.pi))
    fins = rng.uniform(-0.3, 0.3, 2)
    return nu, euler, fins, rng.uniform(0.0, 1.0)


def _load(sim, nu, euler, fins, ctrl_prop):
    d, v = sim.data, sim.vehicle
    d.qpos[3:7] = quat_from_ned_euler(*euler)
    r = v.rotation(d)
    d.qvel[0:3] = r @ from_ned(nu[0:3])
    d.qvel[3:6] = from_ned(nu[3:6])
    for j, angle in (("rudder_upper", fins[0]), ("rudder_lower", fins[0]), ("stern_port", fins[1]), ("stern_starboard", fins[1])):
        d.qpos[v.fin_qpos[j]] = angle
    d.ctrl[:] = [ctrl_prop, 0, 0]
    d.act[:] = fins / math.radians(sim.config.max_fin_deg)  # servo at rest on its target


def _mujoco_acc_ned(sim):
    """MuJoCo's body acceleration (udot, vdot, wdot, pdot, qdot, rdot) in NED axes after mj_forward."""
    d, v = sim.data, sim.vehicle
    lin, ang = v.body_velocity(d)
    vdot = v.rotation(d).T @ d.qacc[0:3] - np.cross(ang, lin)  # qacc is the world accel of the origin
    return np.concatenate([to_ned(vdot), to_ned(d.qacc[3:6])])


def test_kernel_matches_oracle_and_mujoco_reproduces_it(rng):
    sim = Remus100Sim()
    for _ in range(20):
        nu, euler, fins, ctrl = _random_state(rng)
        _load(sim, nu, euler, fins, ctrl)
        mujoco.mj_forward(sim.model, sim.data)
        sim.hydrodynamics.apply(sim.data, np.zeros(3))
        mujoco.mj_forward(sim.model, sim.data)
        want = oracle.body_acceleration(nu, euler[0], euler[1], fins[0], fins[1], ctrl * sim.config.max_thrust_n)
        # the kernel's full-model acceleration: an independent implementation, to rounding
        np.testing.assert_allclose(sim.hydrodynamics.last_acceleration_ned, want, rtol=1e-6, atol=1e-4)
        # MuJoCo's rigid body driven by the applied force moves as the full model (implicit added mass)
        np.testing.assert_allclose(_mujoco_acc_ned(sim), want, rtol=1e-3, atol=3e-3)


def test_added_mass_exceeds_dry_mass_and_sway_is_stable():
    cfg = PresteroConfig()
    assert -cfg.Yvdot > cfg.mass_kg  # the case an explicit -M_A a_prev scheme cannot take
    sim = Remus100Sim()
    sim.reset(speed_mps=0.0)
    d = sim.data
    d.qvel[1] = 1.0  # pure sway 1 m/s from rest, no thrust: decays through cross-flow drag
    speeds = []
    for _ in range(100):
        sim.step([0.0, 0.0, 0.0])
        speeds.append(abs(sim.vehicle.body_velocity(d)[0][1]))
    assert np.all(np.isfinite(speeds))
    assert np.all(np.diff(speeds[:15]) < 0)
    # quadratic decay with the full sway mass: dv/dt = Yvv v^2 / (m - Yvdot), v(1 s) = 1 / (1 + 131/66 * 1)
    v1 = 1.0 / (1.0 + 131.0 / (cfg.mass_kg - cfg.Yvdot))
    assert speeds[9] == pytest.approx(v1, rel=0.08)


def test_uniform_current_moves_the_vehicle_with_the_water():
    """A uniform steady current is a Galilean change of frame: the motion relative to the water is
    the still-water motion, displaced by c t (the omega x c added-mass term keeps this exact)."""
    current = np.array([0.3, -0.4, 0.0])
    runs = []
    for c in (np.zeros(3), current):
        sim = Remus100Sim(current=c)
        sim.reset(speed_mps=1.5, heading_rad=0.7)
        for k in range(200):
            sim.step([0.6, 0.4 if k < 100 else -0.3, 0.1])
        runs.append((sim.vehicle.position(sim.data), sim.vehicle.quaternion(sim.data), sim.time))
    (p0, q0, t), (p1, q1, _) = runs
    np.testing.assert_allclose(p1 - p0, current * t, atol=0.02)
    np.testing.assert_allclose(q1, q0, atol=1e-3)


def test_propeller_spin_follows_thrust():
    sim = Remus100Sim()
    sim.reset(speed_mps=2.0)
    sim.step([0.6, 0.0, 0.0])
    want = propeller_speed_for_thrust(0.6 * sim.config.max_thrust_n, PresteroConfig().thrust_per_rpm2)
    assert sim.vehicle.propeller_speed(sim.data) == pytest.approx(want, rel=1e-3)
    assert propeller_speed_for_thrust(3.87, 1.5698e-4) == pytest.approx(1500 * 2 * math.pi / 60, rel=0.01)  # table C.9


def test_the_prestero_kernel_spins_the_propeller_as_the_python_formula_did():
    """The kernel sets the propeller joint's speed itself: bit for bit the formula applied after it
    before (copysign(sqrt(|c T_max| / k), c), c the control clamped to [-1, 1]), for thrust forward,
    astern, none and beyond the limits, deep and with the propeller out of the water (the thrust
    lost there does not slow the spin); the hull's force is the same as without the spin."""
    sim = Remus100Sim()
    sim.reset(speed_mps=1.5)
    hydro = PresteroHydrodynamics(sim.model)
    dof = int(sim.model.jnt_dofadr[mujoco.mj_name2id(sim.model, mujoco.mjtObj.mjOBJ_JOINT, "propeller")])
    act = int(mujoco.mj_name2id(sim.model, mujoco.mjtObj.mjOBJ_ACTUATOR, "propeller"))
    k, t_max = PresteroConfig().thrust_per_rpm2, VehicleConfig().max_thrust_n
    for depth in (10.0, 0.0):
        sim.data.qpos[2] = -depth
        for ctrl in (0.6, -0.35, 0.0, -0.0, 1.7, -3.0, 1e-12):
            sim.data.ctrl[act] = ctrl
            sim.data.qvel[dof] = 123.0
            hydro.apply(sim.data, np.array([0.2, -0.1, 0.0]))
            c = min(max(float(ctrl), -1.0), 1.0)
            want = math.copysign(math.sqrt(abs(c * t_max) / k), c * t_max)
            assert np.float64(sim.data.qvel[dof]).view(np.uint64) == np.float64(want).view(np.uint64)
            force = sim.data.qfrc_applied[:6].copy()
            hydro.apply(sim.data, np.array([0.2, -0.1, 0.0]))  # the spin it wrote changes nothing of the force
            np.testing.assert_array_equal(sim.data.qfrc_applied[:6], force)
        assert (hydro.last_surface[2] < 1.0) == (depth == 0.0)


def test_fluid_fit_defaults_are_current_and_reproduce_prestero():
    fitted = fit_mujoco_fluid()
    default = MujocoFluidConfig()
    np.testing.assert_allclose(default.hull_fluidcoef, fitted.hull_fluidcoef, rtol=1e-5)
    np.testing.assert_allclose(default.fin_fluidcoef, fitted.fin_fluidcoef, rtol=1e-5)
    cfg = PresteroConfig()
    assert fluid_wrench_body(default, (2.0, 0, 0))[0] == pytest.approx(cfg.Xuu * 4.0, rel=1e-4)
    yaw = fluid_wrench_body(default, (0, 0, 0), (0, 0, 0.5))[5]
    assert yaw == pytest.approx(cfg.Nrr * 0.25, rel=1e-4)  # FLU moment of a CCW yaw: Nrr r|r| in NED, flipped


def test_mujoco_alternative_uses_the_fluid_model_and_the_wind():
    model = build_model(hydrodynamics="mujoco", scene=False)
    assert model.opt.density == pytest.approx(1025.0)
    sim = Remus100Sim(model=model, current=np.array([0.2, 0.0, 0.0]), config=VehicleConfig(hydrodynamics="mujoco"))
    assert isinstance(sim.hydrodynamics, MujocoFluidHydrodynamics)
    sim.reset(speed_mps=1.0)
    sim.step([0.3, 0.0, 0.0])
    assert np.allclose(model.opt.wind, [0.2, 0.0, 0.0])
    assert sim.data.qfrc_fluid[0] < 0  # drag against the motion through the water
    with pytest.raises(ValueError, match="opt.density > 0"):
        MujocoFluidHydrodynamics(build_model(scene=False))
    assert isinstance(Remus100Sim().hydrodynamics, PresteroHydrodynamics)


def test_params_are_packed_by_name_and_a_misspelled_name_is_an_error():
    from plumesim.vehicle import _hydro_kernels as HK

    for i, name in enumerate(HK.PARAM_NAMES):
        assert getattr(HK, f"P_{name}") == i
    values = {name: float(i) for i, name in enumerate(HK.PARAM_NAMES)}
    np.testing.assert_array_equal(HK.pack_params(values), np.arange(len(HK.PARAM_NAMES), dtype=float))
    typo = dict(values)
    typo["Xuuu"] = typo.pop("Xuu")
    with pytest.raises(ValueError, match=r"missing \['Xuu'\], unknown \['Xuuu'\]"):
        HK.pack_params(typo)
    with pytest.raises(ValueError, match=r"Mqq = None: must be a finite number"):
        HK.pack_params({**values, "Mqq": None})
    with pytest.raises(ValueError, match=r"Zww = nan: must be a finite number"):
        HK.pack_params({**values, "Zww": float("nan")})
