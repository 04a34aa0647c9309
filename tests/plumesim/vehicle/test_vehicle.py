"""The REMUS 100 model: MJCF conventions, builder options, frames, sensor sites, quality, determinism."""

import math

import mujoco
import numpy as np
import pytest

from plumesim.validation import ConfigError
from plumesim.vehicle.config import PresteroConfig, VehicleConfig
from plumesim.vehicle.remus100 import (
    FIN_JOINTS,
    Remus100Accessors,
    Remus100Sim,
    build_model,
    from_ned,
    get_model_xml_and_assets,
    ned_euler_from_quat,
    quat_from_ned_euler,
    to_ned,
)


def _names(model, objtype, count):
    return [mujoco.mj_id2name(model, objtype, i) for i in range(count)]


def test_model_conventions():
    m = build_model(scene=True)
    obj = mujoco.mjtObj
    for objtype, count in [
        (obj.mjOBJ_BODY, m.nbody),
        (obj.mjOBJ_JOINT, m.njnt),
        (obj.mjOBJ_GEOM, m.ngeom),
        (obj.mjOBJ_SITE, m.nsite),
        (obj.mjOBJ_ACTUATOR, m.nu),
        (obj.mjOBJ_SENSOR, m.nsensor),
        (obj.mjOBJ_CAMERA, m.ncam),
    ]:
        names = _names(m, objtype, count)
        assert all(names[1 if objtype == obj.mjOBJ_BODY else 0 :]), f"unnamed {objtype}"
    assert set(_names(m, obj.mjOBJ_CAMERA, m.ncam)) == {"chase", "topdown", "overview"}
    assert _names(m, obj.mjOBJ_ACTUATOR, m.nu) == ["propeller", "rudder", "stern_planes"]
    np.testing.assert_array_equal(m.actuator_ctrlrange, [[-1, 1]] * 3)
    assert mujoco.mj_name2id(m, obj.mjOBJ_KEY, "neutral") == 0
    # visual geoms in group 2 without contact, collision in group 3
    for g in range(m.ngeom):
        name = mujoco.mj_id2name(m, obj.mjOBJ_GEOM, g)
        if name == "hull_collision":
            assert m.geom_group[g] == 3 and m.geom_contype[g] == 1
        elif m.geom_group[g] == 2:
            assert m.geom_contype[g] == 0 and m.geom_conaffinity[g] == 0
    seabed = mujoco.mj_name2id(m, obj.mjOBJ_GEOM, "seabed")
    assert m.geom_pos[seabed][2] == pytest.approx(-30.0)
    assert m.opt.density == 0.0  # Prestero hydrodynamics: MuJoCo adds no fluid force


def test_mass_properties_are_prestero():
    cfg = PresteroConfig()
    m = build_model(scene=False)
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    mujoco.mj_forward(m, d)
    hull = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "remus100")
    assert m.body_subtreemass[hull] == pytest.approx(cfg.mass_kg, rel=1e-9)
    np.testing.assert_allclose(d.subtree_com[hull] - d.qpos[0:3], [0, 0, -cfg.zg_m], atol=1e-9)
    # composite inertia about the CB from MuJoCo's joint-space mass matrix (rotational block)
    mass = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, mass)
    np.testing.assert_allclose(np.diag(mass[3:6, 3:6]), [cfg.Ixx, cfg.Iyy, cfg.Izz], rtol=1e-6)
    assert mass[0, 4] == pytest.approx(-cfg.mass_kg * cfg.zg_m, rel=1e-6)  # CG below the CB


def test_ned_conversion_round_trips_and_signs():
    v = np.array([1.0, 2.0, 3.0])
    np.testing.assert_allclose(to_ned(v), [1.0, -2.0, -3.0])
    np.testing.assert_allclose(from_ned(to_ned(v)), v)
    rng = np.random.default_rng(3)
    for _ in range(20):
        phi, theta, psi = rng.uniform(-1, 1), rng.uniform(-1.2, 1.2), rng.uniform(-3, 3)
        np.testing.assert_allclose(ned_euler_from_quat(quat_from_ned_euler(phi, theta, psi)), (phi, theta, psi), atol=1e-12)
    acc = Remus100Accessors(build_model(scene=False))
    d = mujoco.MjData(acc.model)
    # NED yaw 30 deg (clockwise) is a heading of -30 deg (CCW); nose-up pitch raises the nose
    d.qpos[3:7] = quat_from_ned_euler(0.0, math.radians(10), math.radians(30))
    assert acc.heading(d) == pytest.approx(math.radians(-30))
    assert acc.pitch(d) == pytest.approx(math.radians(10))
    assert acc.rotation(d)[:, 0][2] > 0  # body x points up
    d.qpos[3:7] = quat_from_ned_euler(math.radians(5), 0.0, 0.0)
    assert acc.roll(d) == pytest.approx(math.radians(5))
    assert acc.rotation(d)[:, 1][2] > 0  # positive roll lifts the port side (starboard down)


@pytest.mark.parametrize("separation_m", [0.05, 0.2, 1.0])
@pytest.mark.parametrize("heading_deg", [0.0, 90.0, -135.0])
def test_chem_sites_port_and_starboard(separation_m, heading_deg):
    sim = Remus100Sim(config=VehicleConfig(sensor_separation_m=separation_m))
    sim.reset(position=(100.0, -50.0, -10.0), heading_rad=math.radians(heading_deg))
    left, right = sim.vehicle.chem_positions(sim.data)
    h = math.radians(heading_deg)
    forward, port = np.array([math.cos(h), math.sin(h), 0.0]), np.array([-math.sin(h), math.cos(h), 0.0])
    centre = np.array([100.0, -50.0, -10.0]) + 0.58 * forward
    np.testing.assert_allclose(left, centre + 0.5 * separation_m * port, atol=1e-9)
    np.testing.assert_allclose(right, centre - 0.5 * separation_m * port, atol=1e-9)
    # MuJoCo's own site positions agree (after mj_forward the kinematics are fresh)
    mujoco.mj_forward(sim.model, sim.data)
    sid = mujoco.mj_name2id(sim.model, mujoco.mjtObj.mjOBJ_SITE, "chem_left")
    np.testing.assert_allclose(sim.data.site_xpos[sid], left, atol=1e-9)
    np.testing.assert_allclose(sim.vehicle.site_position(sim.data, "imu"), [100.0, -50.0, -10.0], atol=1e-12)
    # The kinematic harness's sensor model puts its sensors exactly where the MJCF sites are.
    from plumesim.vehicle.config import SensorConfig
    from plumesim.vehicle.sensors import sensor_points

    kinematic = sensor_points((100.0, -50.0, -10.0), h, SensorConfig(separation_m=separation_m))
    np.testing.assert_allclose(kinematic, np.stack([left, right]), atol=1e-9)


def test_fin_commands_deflect_the_fins_with_the_servo_lag():
    sim = Remus100Sim()
    sim.reset(speed_mps=2.0)
    max_fin = math.radians(sim.config.max_fin_deg)
    angles = []
    for _ in range(10):
        sim.step([0.6, 0.5, -0.25])
        angles.append(sim.vehicle.fin_angles(sim.data))
    a = np.array(angles)
    # first-order lag of 0.1 s (plus a ~0.03 s inner loop): about 50 % after 0.1 s, settled by 1 s
    assert 0.25 < a[0, 0] / (0.5 * max_fin) < 0.7
    np.testing.assert_allclose(a[-1], [0.5 * max_fin, -0.25 * max_fin], rtol=0.01)
    d, f = sim.data, sim.vehicle.fin_qpos
    assert d.qpos[f["rudder_upper"]] == pytest.approx(d.qpos[f["rudder_lower"]], abs=1e-3)
    assert d.qpos[f["stern_port"]] == pytest.approx(d.qpos[f["stern_starboard"]], abs=1e-3)


def test_positive_rudder_turns_to_port_and_thrust_drives_forward():
    sim = Remus100Sim()
    sim.reset(speed_mps=1.5)
    for _ in range(50):
        sim.step([0.4, 0.5, 0.0])
    assert sim.vehicle.heading(sim.data) > math.radians(20)  # CCW = to port
    assert sim.vehicle.body_velocity(sim.data)[0][0] > 0.5


def test_random_commands_60_s_no_warning_no_nan_bounded_roll(rng):
    sim = Remus100Sim()
    sim.reset(speed_mps=2.0)
    rolls = []
    for k in range(600):
        if k % 10 == 0:
            ctrl = np.array([rng.uniform(0.0, 1.0), rng.uniform(-1, 1), rng.uniform(-1, 1)])
        sim.step(ctrl)
        assert np.all(np.isfinite(sim.data.qpos)) and np.all(np.isfinite(sim.data.qvel))
        rolls.append(abs(sim.vehicle.roll(sim.data)))
    assert all(w.number == 0 for w in sim.data.warning)
    # Stated bound: roll stays within 45 deg under any bounded fin/thrust sequence (righting arm zg).
    assert max(rolls) < math.radians(45)


def test_deterministic():
    def run():
        sim = Remus100Sim(current=np.array([0.1, 0.2, 0.0]))
        sim.reset(speed_mps=1.8, heading_rad=0.3)
        r = np.random.default_rng(7)
        for _ in range(200):
            sim.step(r.uniform(-1, 1, 3))
        return sim.data.qpos.copy(), sim.data.qvel.copy()

    (q1, v1), (q2, v2) = run(), run()
    np.testing.assert_array_equal(q1, q2)
    np.testing.assert_array_equal(v1, v2)


def test_xml_and_assets_load_in_dm_control():
    from dm_control import mujoco as dm_mujoco

    xml, assets = get_model_xml_and_assets(sensor_separation_m=0.5)
    physics = dm_mujoco.Physics.from_xml_string(xml, assets)
    assert physics.model.ncam == 3
    left = physics.named.model.site_pos["chem_left"]
    np.testing.assert_allclose(left[1], 0.25)
    assert physics.model.nu == 3


def test_builder_options_and_bad_input():
    m = build_model(sensor_separation_m=0.6, scene=False, config=VehicleConfig(max_fin_deg=15.0, timestep_s=0.005))
    assert m.opt.timestep == 0.005
    sid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "chem_right")
    assert m.site_pos[sid][1] == pytest.approx(-0.3)
    assert m.actuator_gear[1, 0] == pytest.approx(1.0 / math.radians(15.0))
    for j in FIN_JOINTS:
        jid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, j)
        assert m.jnt_range[jid][1] > math.radians(15.0)
    with pytest.raises(ConfigError, match=r"VehicleConfig.sensor_separation_m = 5.0: must be in \[0.01, 2\]"):
        build_model(sensor_separation_m=5.0)
    with pytest.raises(ConfigError, match="VehicleConfig.hydrodynamics = 'cfd': must be one of 'prestero', 'mujoco'"):
        build_model(hydrodynamics="cfd")
    with pytest.raises(ConfigError, match="control_period_s = 0.1: must be a whole multiple of timestep_s = 0.015"):
        VehicleConfig(timestep_s=0.015)
    with pytest.raises(ConfigError, match="PresteroConfig.Yvdot = 1.0: must be in"):
        PresteroConfig(Yvdot=1.0)


def test_kinematics_is_every_accessor_at_once(rng):
    # One rotation matrix for all: the same numbers as the accessors one by one, in a current and without.
    sim = Remus100Sim()
    sim.reset(position=(100.0, -50.0, -10.0), heading_rad=2.5, speed_mps=1.8, pitch_rad=0.1, roll_rad=-0.05)
    for _ in range(20):
        sim.step(rng.uniform(-1, 1, 3))
    acc, d = sim.vehicle, sim.data
    for current in (None, np.array([0.3, -0.2, 0.01])):
        k = acc.kinematics(d, current)
        assert k.position.tobytes() == acc.position(d).tobytes() and k.velocity_world.tobytes() == acc.velocity_world(d).tobytes()
        assert k.angular_body.tobytes() == acc.body_velocity(d)[1].tobytes()
        assert (k.heading, k.roll, k.pitch, k.depth) == (acc.heading(d), acc.roll(d), acc.pitch(d), acc.depth(d))
        assert k.water_speed == acc.water_speed(d, current)
    assert acc.kinematics(d).water_speed != acc.kinematics(d, np.array([0.3, -0.2, 0.01])).water_speed
    k.position[0] = 1e9  # copies, not views of the state
    assert acc.position(d)[0] != 1e9


def test_accessors_in_floats_are_the_numpy_forms_bit_for_bit(rng):
    # The angles and the water speed from the rotation's 9 plain floats, and the sensor sites added in
    # place: the numbers of the forms they replace (r[1, 0], ..., float(r[:, 0] @ (v - current)),
    # p + r @ local), on random states.
    sim = Remus100Sim()
    acc, d = sim.vehicle, sim.data
    a, dof = acc.root_qpos, acc.root_dof
    for i in range(3000):
        q = rng.normal(size=4)
        d.qpos[a + 3 : a + 7] = q / np.linalg.norm(q)
        d.qvel[dof : dof + 6] = rng.normal(size=6) * rng.choice([1e-6, 1.0, 1e3])
        current = [None, rng.normal(size=3), list(rng.normal(size=3))][i % 3]
        r = acc.rotation(d)
        v = d.qvel[dof : dof + 3].copy()
        w = v if current is None else v - np.asarray(current, dtype=float)
        old = (
            math.atan2(r[1, 0], r[0, 0]),
            math.atan2(r[2, 1], r[2, 2]),
            math.asin(max(-1.0, min(1.0, r[2, 0]))),
            float(r[:, 0] @ w),
        )
        k = acc.kinematics(d, current)
        new = (k.heading, k.roll, k.pitch, k.water_speed)
        assert np.array(new).tobytes() == np.array(old).tobytes()
        assert (acc.heading(d), acc.roll(d), acc.pitch(d), acc.water_speed(d, current)) == new
        p = acc.position(d)
        old_chem = np.array([p + r @ acc.site_local["chem_left"], p + r @ acc.site_local["chem_right"]])
        assert acc.chem_positions(d).tobytes() == old_chem.tobytes()
    # A zero velocity: +0.0 as numpy's dot gives, not -0.0.
    d.qvel[dof : dof + 3] = [-0.0, -0.0, -0.0]
    assert math.copysign(1.0, acc.water_speed(d)) == math.copysign(1.0, float(acc.rotation(d)[:, 0] @ d.qvel[dof : dof + 3]))
    with pytest.raises(ValueError):
        acc.water_speed(d, [0.1, 0.2])
