"""The sea surface at z = 0: buoyancy and hydrodynamics of the submerged part of the hull only.

Without the surface, a positively buoyant REMUS (B - W = 7 N) at full climb flies out of the water
(430 m above the sea in 300 s). With it, it floats; at depth the forces are Prestero's, bit for bit.
"""

import math

import mujoco
import numpy as np
import pytest

from plumesim.validation import ConfigError
from plumesim.vehicle import hull
from plumesim.vehicle._hydro_kernels import disc_fraction, hull_submersion
from plumesim.vehicle.config import PresteroConfig, VehicleConfig
from plumesim.vehicle.hydrodynamics import added_mass_matrix, rigid_body_mass_matrix
from plumesim.vehicle.remus100 import Remus100Sim, quat_from_ned_euler, to_ned

FULL_CLIMB = [1.0, 0.0, -1.0]  # full thrust, stern planes full rise (negative delta_s: nose up)


def _climb(kind: str, seconds: float, **prestero):
    sim = Remus100Sim(config=VehicleConfig(hydrodynamics=kind), prestero=PresteroConfig(**prestero))
    sim.reset(position=(0.0, 0.0, -10.0), speed_mps=2.0)
    z = []
    for _ in range(int(round(seconds / 0.1))):
        sim.step(FULL_CLIMB)
        z.append(sim.vehicle.position(sim.data)[2])
    return sim, np.array(z)


@pytest.mark.parametrize("kind", ["prestero", "mujoco"])
def test_full_climb_floats_at_the_surface(kind):
    sim, z = _climb(kind, 300.0)
    assert z.max() < 0.5  # the CB never more than half a metre above the sea
    late = z[1000:]  # from 100 s on: at the surface, within half a metre of it
    assert late.min() > -0.5 and late.max() < 0.5
    f, _, fprop = sim.hydrodynamics.last_surface
    assert 0.85 < f < 1.0  # part of the hull out of the water, most of it in
    assert fprop == 1.0  # nose up: the propeller stays under water


def test_without_the_surface_it_flies_out_of_the_sea():
    _, z = _climb("prestero", 60.0, free_surface=False)
    assert z.max() > 20.0  # the test above can fail: the old model leaves the sea


def test_stopped_vehicle_floats_with_w_over_b_submerged():
    cfg = PresteroConfig()
    sim = Remus100Sim()
    sim.reset(position=(0.0, 0.0, -0.3), speed_mps=0.0)
    f, z, pitch, speed = [], [], [], []
    for k in range(3000):
        sim.step([0.0, 0.0, 0.0])
        if k >= 1500:
            f.append(sim.hydrodynamics.last_surface[0])
            z.append(sim.vehicle.position(sim.data)[2])
            pitch.append(sim.nav().pitch_rad)
            speed.append(np.linalg.norm(sim.vehicle.velocity_world(sim.data)))
    weight = cfg.mass_kg * 9.81
    # floats, f B = W on average (the heave oscillation decays slowly: quadratic damping only)
    assert np.mean(f) == pytest.approx(weight / cfg.buoyancy_n, abs=1e-3)
    assert np.ptp(z) < 0.01 and max(speed) < 0.02
    # 2.3 % of the volume out: the CB a little below the water line (a 0.191 m hull), about level
    assert -0.09 < np.mean(z) < -0.07
    assert np.abs(pitch).max() < math.radians(1.0)


def _grid_submersion(z_cb, pitch, n=140):
    """The submerged volume fraction and centroid x of the Myring body, counted on a 3-D grid of
    points in the body frame rotated to the world: independent of the kernel's slices."""
    x = hull.CB_FROM_NOSE - (np.arange(4 * n) + 0.5) * hull.LENGTH / (4 * n)
    r_max = 0.5 * hull.DIAMETER
    yz = (np.arange(n) + 0.5) / n * 2 * r_max - r_max
    X, Y, Z = np.meshgrid(x, yz, yz, indexing="ij")
    r = np.array([hull.myring_radius(hull.CB_FROM_NOSE - v) for v in x])[:, None, None]
    inside = Y**2 + Z**2 <= r**2
    z_world = z_cb + math.sin(pitch) * X + math.cos(pitch) * Z
    wet = inside & (z_world < 0)
    xfull = X[inside].mean()
    return wet.sum() / inside.sum(), X[wet].mean() - xfull


@pytest.mark.parametrize("z_cb, pitch_deg", [(0.02, 15.0), (-0.05, -25.0), (0.2, 40.0)])
def test_submerged_fraction_matches_a_volume_count(z_cb, pitch_deg):
    stations = hull.hull_stations(PresteroConfig().hull_stations)
    pitch = math.radians(pitch_deg)
    f, xb = hull_submersion(z_cb, math.sin(pitch), stations)
    f_grid, xb_grid = _grid_submersion(z_cb, pitch)
    assert 0.05 < f_grid < 0.95
    assert f == pytest.approx(f_grid, abs=0.01)
    assert xb == pytest.approx(xb_grid, abs=0.01)


def test_submersion_limits():
    stations = hull.hull_stations(40)
    assert hull_submersion(-0.82, 0.0, stations) == (1.0, 0.0)  # deep: exactly the deep model
    assert hull_submersion(-0.4, 0.3, stations) == (1.0, 0.0)
    assert hull_submersion(1.0, 0.0, stations) == (0.0, 0.0)  # in the air
    f, xb = hull_submersion(0.0, 0.0, stations)  # level, CB on the water line: half
    assert f == pytest.approx(0.5, abs=1e-12) and xb == pytest.approx(0.0, abs=1e-12)
    assert disc_fraction(0.0, 0.1, 0.0) == pytest.approx(0.5, abs=1e-15)
    assert disc_fraction(0.05, 0.1, 0.0) == pytest.approx((2 * math.pi / 3 + math.sqrt(3) / 4) / math.pi)
    assert disc_fraction(0.06, 0.1, 0.8) == 1.0  # a disc tilted by 53 deg reaches 0.06 m up
    with pytest.raises(ValueError, match="n = 0"):
        hull.hull_stations(0)


def _set_rest_state(sim, z_cb, pitch):
    d = sim.data
    mujoco.mj_resetData(sim.model, d)
    d.qpos[0:3] = (0.0, 0.0, z_cb)
    d.qpos[3:7] = quat_from_ned_euler(0.0, pitch, 0.0)
    mujoco.mj_forward(sim.model, d)


@pytest.mark.parametrize("z_cb, pitch_deg", [(-0.05, 10.0), (0.03, -20.0)])
def test_partly_submerged_acceleration_at_rest(z_cb, pitch_deg):
    """At rest only the hydrostatics act: (M_RB + f M_A) nu_dot = weight at the CG + f B at the
    submerged centroid, computed here in NED; the kernel and MuJoCo's rigid body both give it."""
    cfg = PresteroConfig()
    sim = Remus100Sim()
    pitch = math.radians(pitch_deg)
    _set_rest_state(sim, z_cb, pitch)
    sim.hydrodynamics.apply(sim.data, np.zeros(3))
    f, xb, _ = sim.hydrodynamics.last_surface
    assert 0.1 < f < 0.99
    g = np.array([-math.sin(pitch), 0.0, math.cos(pitch)])  # gravity direction, NED body
    weight = cfg.mass_kg * float(np.linalg.norm(sim.model.opt.gravity))
    force = weight * g - f * cfg.buoyancy_n * g
    moment = np.cross([0.0, 0.0, cfg.zg_m], weight * g) + np.cross([xb, 0.0, 0.0], -f * cfg.buoyancy_n * g)
    want = np.linalg.solve(rigid_body_mass_matrix(cfg) + f * added_mass_matrix(cfg), np.concatenate([force, moment]))
    np.testing.assert_allclose(sim.hydrodynamics.last_acceleration_ned, want, rtol=1e-9, atol=1e-9)
    mujoco.mj_forward(sim.model, sim.data)
    v = sim.vehicle
    acc = np.concatenate([to_ned(v.rotation(sim.data).T @ sim.data.qacc[0:3]), to_ned(sim.data.qacc[3:6])])
    np.testing.assert_allclose(acc, want, rtol=1e-3, atol=3e-3)


def test_deep_forces_are_bit_identical_to_the_model_without_surface(rng):
    """Fully submerged (CB 0.81 m or more below the surface), the free surface changes no bit of the force."""
    sims = [Remus100Sim(prestero=PresteroConfig(free_surface=s)) for s in (True, False)]
    for _ in range(30):
        z = -rng.uniform(0.82, 30.0)
        quat = quat_from_ned_euler(*rng.uniform(-0.6, 0.6, 2), rng.uniform(-3, 3))
        qvel = np.concatenate([rng.normal(0, 1, 3), rng.normal(0, 0.4, 3)])
        out = []
        for sim in sims:
            d = sim.data
            d.qpos[0:3] = (0.0, 0.0, z)
            d.qpos[3:7] = quat
            d.qvel[0:6] = qvel
            d.ctrl[:] = (0.7, 0.2, -0.3)
            sim.hydrodynamics.apply(d, np.array([0.3, -0.2, 0.01]))
            out.append(d.qfrc_applied.copy())
        assert np.array_equal(out[0], out[1])
    # and near the surface they differ (the check above compares two different models)
    for sim in sims:
        _set_rest_state(sim, -0.02, 0.0)
        sim.hydrodynamics.apply(sim.data, np.zeros(3))
    assert abs(sims[0].data.qfrc_applied[2] - sims[1].data.qfrc_applied[2]) > 50.0


def test_propeller_in_the_air_gives_no_thrust():
    sim = Remus100Sim()
    _set_rest_state(sim, 0.5, math.radians(-60.0))  # nose down, tail high: the propeller 1.1 m up
    qacc = []
    for ctrl in (0.0, 1.0):
        sim.data.ctrl[:] = (ctrl, 0.0, 0.0)
        sim.hydrodynamics.apply(sim.data, np.zeros(3))
        mujoco.mj_forward(sim.model, sim.data)
        qacc.append(sim.data.qacc[0:6].copy())
    assert sim.hydrodynamics.last_surface[2] == 0.0
    np.testing.assert_allclose(qacc[1], qacc[0], atol=1e-9)  # the motor's 10.7 N taken back
    _set_rest_state(sim, -0.3, 0.0)  # and in the water it pushes: 10.7 N on the dry + added mass
    sim.data.ctrl[:] = (1.0, 0.0, 0.0)
    sim.hydrodynamics.apply(sim.data, np.zeros(3))
    cfg = PresteroConfig()
    f = sim.hydrodynamics.last_surface[0]
    assert sim.hydrodynamics.last_surface[2] == 1.0
    assert sim.hydrodynamics.last_acceleration_ned[0] == pytest.approx(10.7 / (cfg.mass_kg - f * cfg.Xudot), rel=0.02)


def test_surface_config_is_validated():
    with pytest.raises(ConfigError, match="PresteroConfig.free_surface = 1"):
        PresteroConfig(free_surface=1)
    with pytest.raises(ConfigError, match="PresteroConfig.hull_stations = 4"):
        PresteroConfig(hull_stations=4)
    with pytest.raises(ConfigError, match="PresteroConfig.propeller_radius_m"):
        PresteroConfig(propeller_radius_m=0.0)
