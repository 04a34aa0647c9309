"""The REMUS 100 vehicle: model builder, NED<->MuJoCo frames, named accessors, a standalone simulator.

- :func:`build_model` / :func:`get_model_xml_and_assets` build the MJCF of
  ``assets/remus100`` with a given sensor separation and hydrodynamics choice (the latter for
  ``dm_control.mujoco.Physics.from_xml_string(xml, assets)``).
- :func:`to_ned`, :func:`ned_euler_from_quat`, :func:`quat_from_ned_euler`: the one place where
  MuJoCo's z-up frames meet Prestero's NED frames (:mod:`plumesim.vehicle.frames`, re-exported here).
- :class:`Remus100Accessors`: positions of the sites chem_left / chem_right / imu, pose, depth,
  body velocity, fin angles and propeller spin, read from ``data.qpos``/``qvel`` so they are
  current right after ``mj_step``.
- :class:`Remus100Sim`: the vehicle alone, one 0.1 s control step of N physics steps with the
  hydrodynamics before each (scripts/maneuver.py, tests, benchmarks).

Frames. World: z up, x along the plume, heading counter-clockwise from +x. Body: x forward,
y to port, z up, origin at the centre of buoyancy. Prestero's NED frames flip y and z of both.
Roll is positive starboard side down and pitch positive nose up in both conventions; heading
(CCW) = -psi (NED yaw, clockwise).
"""

from __future__ import annotations

import dataclasses
import math
from typing import NamedTuple

import mujoco
import numpy as np

from plumesim.assets import asset_path
from plumesim.fields.protocol import as_points
from plumesim.vehicle.config import MujocoFluidConfig, PresteroConfig, SensorConfig, VehicleConfig
from plumesim.vehicle.frames import from_ned, ned_euler_from_quat, quat_from_ned_euler, to_ned
from plumesim.vehicle.hydrodynamics import MujocoFluidHydrodynamics, PresteroHydrodynamics, make_hydrodynamics
from plumesim.vehicle.state import NavState

__all__ = [
    "to_ned",
    "from_ned",
    "ned_euler_from_quat",
    "quat_from_ned_euler",
    "build_spec",
    "build_model",
    "get_model_xml_and_assets",
    "Remus100Accessors",
    "VehicleKinematics",
    "Remus100Sim",
    "PresteroHydrodynamics",
    "MujocoFluidHydrodynamics",
    "make_hydrodynamics",
    "FIN_JOINTS",
    "HULL_BODY",
]

HULL_BODY = "remus100"
FIN_JOINTS = ("rudder_upper", "rudder_lower", "stern_port", "stern_starboard")
_FLUID_FIN_GEOMS = tuple(f"{j}_fluid" for j in FIN_JOINTS)
SENSOR_X_M = SensorConfig().nose_offset_m
"""Where the MJCF's chem_left/chem_right sites sit ahead of the CB (m): the sensors' default nose offset."""
_MESH_FILE = "remus100_hull.obj"
_FIN_STIFFNESS_NM_RAD = 2.0 * 2.8648**2  # inner servo stiffness kp * gear^2 of the MJCF (rad scale)


# --------------------------------------------------------------------------------------- builder


def build_spec(
    config: VehicleConfig | None = None,
    *,
    scene: bool = True,
    prestero: PresteroConfig | None = None,
    fluid: MujocoFluidConfig | None = None,
) -> mujoco.MjSpec:
    """The REMUS 100 MjSpec (``scene.xml`` with seabed, light and cameras, or the vehicle alone)."""
    config = config or VehicleConfig()
    prestero = prestero or PresteroConfig()
    fluid = fluid or MujocoFluidConfig()
    spec = mujoco.MjSpec.from_file(str(asset_path("remus100", "scene.xml" if scene else "remus100.xml")))
    spec.option.timestep = config.timestep_s

    # Mass properties (Prestero table A.4): the hull carries all but the small fin and propeller
    # bodies, so that the whole vehicle has mass m, its CG zg below the CB and the thesis's
    # inertia about the CB (taken as given about the origin, as Prestero's equations use it).
    _set_hull_inertial(spec, prestero)

    # Chemical sensors: chem_left to port (+y), chem_right to starboard (-y), at the nose.
    half = 0.5 * config.sensor_separation_m
    spec.site("chem_left").pos = [SENSOR_X_M, half, 0.0]
    spec.site("chem_right").pos = [SENSOR_X_M, -half, 0.0]
    spec.geom("sensor_left").pos = [SENSOR_X_M, half, 0.0]
    spec.geom("sensor_right").pos = [SENSOR_X_M, -half, 0.0]
    spec.geom("sensor_boom").fromto = [SENSOR_X_M, half, 0.0, SENSOR_X_M, -half, 0.0]

    # Actuators: ctrl in [-1, 1]; ctrl 1 = max thrust / max deflection (the gears carry the units).
    max_fin = math.radians(config.max_fin_deg)
    gear = 1.0 / max_fin
    prop = spec.actuator("propeller")
    prop.gear = [config.max_thrust_n, 0.0, 0.0, prestero.prop_roll_ratio_m * config.max_thrust_n, 0.0, 0.0]
    for name in ("rudder", "stern_planes"):
        act = spec.actuator(name)
        act.gear = [gear, 0, 0, 0, 0, 0]
        act.dynprm[0] = config.fin_time_constant_s
        kp = _FIN_STIFFNESS_NM_RAD / gear**2  # same servo stiffness whatever the limit
        act.gainprm[0] = kp
        act.biasprm[1] = -kp
    for joint in FIN_JOINTS:
        spec.joint(joint).range = [-(max_fin + 0.1), max_fin + 0.1]

    if config.hydrodynamics == "mujoco":
        spec.option.density = fluid.density_kg_m3
        for name, coefs in [("hull_fluid", fluid.hull_fluidcoef)] + [(g, fluid.fin_fluidcoef) for g in _FLUID_FIN_GEOMS]:
            geom = spec.geom(name)
            geom.fluid_ellipsoid = 1
            geom.fluid_coefs = list(coefs)
        # The propeller body must not fall back on MuJoCo's inertia-box drag: a tiny ellipsoid
        # with zero coefficients takes that role.
        geom = spec.geom("propeller_fluid")
        geom.fluid_ellipsoid = 1
        geom.fluid_coefs = [0.0] * 5
    return spec


def build_model(
    sensor_separation_m: float | None = None,
    hydrodynamics: str | None = None,
    scene: bool = True,
    **configs,
) -> mujoco.MjModel:
    """Compile the REMUS 100 model.

    ``sensor_separation_m`` and ``hydrodynamics`` override the matching fields of ``config``;
    ``configs`` are the keyword arguments ``config`` (VehicleConfig), ``prestero``
    (PresteroConfig) and ``fluid`` (MujocoFluidConfig), all optional.
    """
    return _spec_with_overrides(sensor_separation_m, hydrodynamics, scene, **configs).compile()


def get_model_xml_and_assets(
    sensor_separation_m: float | None = None,
    hydrodynamics: str | None = None,
    scene: bool = True,
    **configs,
) -> tuple[str, dict[str, bytes]]:
    """(xml, assets) for ``dm_control.mujoco.Physics.from_xml_string(xml, assets)``; arguments as build_model."""
    spec = _spec_with_overrides(sensor_separation_m, hydrodynamics, scene, **configs)
    spec.compile()  # to_xml needs a compiled spec
    assets = {_MESH_FILE: asset_path("remus100", _MESH_FILE).read_bytes()}
    return spec.to_xml(), assets


def _spec_with_overrides(sensor_separation_m, hydrodynamics, scene, *, config=None, prestero=None, fluid=None):
    config = config or VehicleConfig()
    changes = {}
    if sensor_separation_m is not None:
        changes["sensor_separation_m"] = sensor_separation_m
    if hydrodynamics is not None:
        changes["hydrodynamics"] = hydrodynamics
    config = dataclasses.replace(config, **changes) if changes else config
    return build_spec(config, scene=scene, prestero=prestero, fluid=fluid)


def _point_inertia(mass: float, p: np.ndarray) -> np.ndarray:
    """Inertia about the origin of a point mass at ``p`` (parallel-axis term)."""
    return mass * (float(p @ p) * np.eye(3) - np.outer(p, p))


def _set_hull_inertial(spec: mujoco.MjSpec, prestero: PresteroConfig) -> None:
    """Give the hull the mass properties that make the whole vehicle Prestero's (table A.4).

    The fin and propeller bodies carry 1 g each (MuJoCo needs mass behind a joint); the hull
    takes the rest, its CG and full inertia chosen so that the vehicle as a whole has mass m,
    its CG at (0, 0, zg) below the CB and the diagonal inertia (Ixx, Iyy, Izz) about the CB,
    taken as given about the origin, as Prestero's equations of motion use it.
    """
    hull = spec.body(HULL_BODY)
    flu_cg = np.array([0.0, 0.0, -prestero.zg_m])
    others = []
    for body in spec.bodies:
        if body.name in FIN_JOINTS + ("propeller",):
            others.append((body.mass, np.asarray(body.pos) + np.asarray(body.ipos), np.asarray(body.inertia)))
    m_small = sum(m for m, _, _ in others)
    m_hull = prestero.mass_kg - m_small
    c_hull = (prestero.mass_kg * flu_cg - sum(m * p for m, p, _ in others)) / m_hull
    inertia_cb = np.diag([prestero.Ixx, prestero.Iyy, prestero.Izz])
    for m, p, diag in others:
        inertia_cb = inertia_cb - np.diag(diag) - _point_inertia(m, p)
    inertia_hull = inertia_cb - _point_inertia(m_hull, c_hull)  # about the hull's own CG
    hull.mass = m_hull
    hull.ipos = c_hull
    hull.iquat = [1.0, 0.0, 0.0, 0.0]
    hull.fullinertia = [
        inertia_hull[0, 0],
        inertia_hull[1, 1],
        inertia_hull[2, 2],
        inertia_hull[0, 1],
        inertia_hull[0, 2],
        inertia_hull[1, 2],
    ]


# --------------------------------------------------------------------------------------- accessors


def _angles(r) -> tuple[float, float, float]:
    """(heading CCW from +x, roll starboard down, pitch nose up) of the body-to-world rotation r, its 9 floats row by row."""
    return math.atan2(r[3], r[0]), math.atan2(r[7], r[8]), math.asin(max(-1.0, min(1.0, r[6])))


def _forward_speed(r, velocity_world: np.ndarray, current_world=None) -> float:
    """The body-x velocity relative to the current (m/s): ``r[:, 0] @ v`` in floats, summed from 0.0 as numpy's dot does."""
    vx, vy, vz = velocity_world.tolist()
    if current_world is not None:
        cx, cy, cz = np.asarray(current_world, dtype=float).tolist()
        vx, vy, vz = vx - cx, vy - cy, vz - cz
    return 0.0 + r[0] * vx + r[3] * vy + r[6] * vz


class VehicleKinematics(NamedTuple):
    """The vehicle's pose and rates at one instant (:meth:`Remus100Accessors.kinematics`): CB world
    position (m, (3,)); heading (rad, CCW from +x), roll (starboard down), pitch (nose up); depth (m);
    world velocity over ground (m/s, (3,)); body rates (rad/s, x forward, y port, z up, (3,)); forward
    speed through the water (m/s)."""

    position: np.ndarray
    heading: float
    roll: float
    pitch: float
    depth: float
    velocity_world: np.ndarray
    angular_body: np.ndarray
    water_speed: float


class Remus100Accessors:
    """Named views of a REMUS 100 in a MuJoCo (model, data); ids are resolved once.

    Everything is computed from ``qpos``/``qvel``, so values are current right after ``mj_step``
    (when MuJoCo's own ``xpos``/``site_xpos`` still describe the previous step).
    """

    def __init__(self, model):
        obj = mujoco.mjtObj
        self.model = model
        root = mujoco.mj_name2id(model, obj.mjOBJ_JOINT, "root")
        if root < 0:
            raise ValueError("model has no joint 'root': not a REMUS 100 from plumesim.vehicle.remus100.build_model")
        self.root_qpos = int(model.jnt_qposadr[root])
        self.root_dof = int(model.jnt_dofadr[root])
        self.fin_qpos = {j: int(model.jnt_qposadr[mujoco.mj_name2id(model, obj.mjOBJ_JOINT, j)]) for j in FIN_JOINTS}
        prop = mujoco.mj_name2id(model, obj.mjOBJ_JOINT, "propeller")
        self.propeller_qpos = int(model.jnt_qposadr[prop])
        self.propeller_dof = int(model.jnt_dofadr[prop])
        hull = mujoco.mj_name2id(model, obj.mjOBJ_BODY, HULL_BODY)
        self.site_local = {}
        for name in ("chem_left", "chem_right", "imu"):
            sid = mujoco.mj_name2id(model, obj.mjOBJ_SITE, name)
            if model.site_bodyid[sid] != hull:
                raise ValueError(f"site {name!r} is not on the hull body")
            self.site_local[name] = model.site_pos[sid].copy()
        self.actuator = {n: mujoco.mj_name2id(model, obj.mjOBJ_ACTUATOR, n) for n in ("propeller", "rudder", "stern_planes")}
        self._mat = np.empty(9)  # _rotation_floats' scratch

    def rotation(self, data) -> np.ndarray:
        """Body-to-world rotation matrix (3, 3)."""
        mat = np.empty(9)
        mujoco.mju_quat2Mat(mat, data.qpos[self.root_qpos + 3 : self.root_qpos + 7])
        return mat.reshape(3, 3)

    def _rotation_floats(self, data) -> list[float]:
        """:meth:`rotation`'s 9 numbers row by row as plain floats (computed in a scratch array)."""
        mujoco.mju_quat2Mat(self._mat, data.qpos[self.root_qpos + 3 : self.root_qpos + 7])
        return self._mat.tolist()

    def position(self, data) -> np.ndarray:
        """World position of the CB (m)."""
        return data.qpos[self.root_qpos : self.root_qpos + 3].copy()

    def position_xy(self, data) -> tuple[float, float]:
        """The horizontal part of :meth:`position` as plain floats (m)."""
        return tuple(data.qpos[self.root_qpos : self.root_qpos + 2].tolist())

    def quaternion(self, data) -> np.ndarray:
        return data.qpos[self.root_qpos + 3 : self.root_qpos + 7].copy()

    def depth(self, data) -> float:
        """Depth of the CB below the surface z = 0 (m)."""
        return -float(data.qpos[self.root_qpos + 2])

    def heading(self, data) -> float:
        """Heading (rad), counter-clockwise from world +x."""
        return _angles(self._rotation_floats(data))[0]

    def pitch(self, data) -> float:
        """Pitch (rad), positive nose up (Prestero's theta)."""
        return _angles(self._rotation_floats(data))[2]

    def roll(self, data) -> float:
        """Roll (rad), positive starboard side down (Prestero's phi)."""
        return _angles(self._rotation_floats(data))[1]

    def velocity_world(self, data) -> np.ndarray:
        """World velocity of the CB (m/s)."""
        return data.qvel[self.root_dof : self.root_dof + 3].copy()

    def body_velocity(self, data) -> tuple[np.ndarray, np.ndarray]:
        """(linear, angular) velocity in the body axes (x fwd, y left, z up), m/s and rad/s."""
        linear = self.rotation(data).T @ data.qvel[self.root_dof : self.root_dof + 3]
        return linear, data.qvel[self.root_dof + 3 : self.root_dof + 6].copy()

    def fin_angles(self, data) -> tuple[float, float]:
        """(rudder, stern-plane) deflections (rad), Prestero's delta_r and delta_s (pair means)."""
        q = data.qpos
        f = self.fin_qpos
        rudder = 0.5 * (q[f["rudder_upper"]] + q[f["rudder_lower"]])
        stern = 0.5 * (q[f["stern_port"]] + q[f["stern_starboard"]])
        return float(rudder), float(stern)

    def propeller_speed(self, data) -> float:
        """Propeller spin (rad/s), positive for forward thrust."""
        return float(data.qvel[self.propeller_dof])

    def site_position(self, data, name: str) -> np.ndarray:
        """World position of the hull site ``name`` ('chem_left', 'chem_right' or 'imu')."""
        return self.position(data) + self.rotation(data) @ self.site_local[name]

    def chem_positions(self, data) -> np.ndarray:
        """(2, 3) world positions of chem_left (port) and chem_right (starboard)."""
        r, p = self.rotation(data), data.qpos[self.root_qpos : self.root_qpos + 3]
        out = np.empty((2, 3))
        np.add(p, r @ self.site_local["chem_left"], out=out[0])  # p + r @ local, written in place
        np.add(p, r @ self.site_local["chem_right"], out=out[1])
        return out

    def kinematics(self, data, current_world=None) -> VehicleKinematics:
        """:class:`VehicleKinematics`: what :meth:`position`, :meth:`heading`, :meth:`roll`, :meth:`pitch`,
        :meth:`depth`, :meth:`velocity_world`, :meth:`body_velocity` (angular) and :meth:`water_speed`
        give, the same numbers, from one rotation matrix (a host reading them all each step)."""
        r, velocity = self._rotation_floats(data), self.velocity_world(data)
        heading, roll, pitch = _angles(r)
        return VehicleKinematics(
            position=self.position(data),
            heading=heading,
            roll=roll,
            pitch=pitch,
            depth=self.depth(data),
            velocity_world=velocity,
            angular_body=data.qvel[self.root_dof + 3 : self.root_dof + 6].copy(),
            water_speed=_forward_speed(r, velocity, current_world),
        )

    def water_speed(self, data, current_world=None) -> float:
        """Forward speed through the water (m/s): the body-x component of the velocity relative to the current."""
        return _forward_speed(self._rotation_floats(data), self.velocity_world(data), current_world)

    def nav_state(self, data, current_world=None) -> NavState:
        """The navigation state the autopilots and guidance see (speed through the water)."""
        _, ang_body = self.body_velocity(data)
        world_v = self.velocity_world(data)
        return NavState(
            position_xyz=self.position(data),
            heading_rad=self.heading(data),
            pitch_rad=self.pitch(data),
            roll_rad=self.roll(data),
            depth_m=self.depth(data),
            speed_mps=self.water_speed(data, current_world),
            yaw_rate_rad_s=float(ang_body[2]),
            pitch_rate_rad_s=float(-ang_body[1]),
            course_rad=float(math.atan2(world_v[1], world_v[0])),
            ground_speed_mps=float(math.hypot(world_v[0], world_v[1])),
        )

    def set_pose(self, data, position, heading_rad: float, *, pitch_rad: float = 0.0, roll_rad: float = 0.0) -> None:
        """Place the hull at ``position`` (world m) with a heading (CCW from +x), pitch and roll (rad)."""
        a = self.root_qpos
        data.qpos[a : a + 3] = position
        data.qpos[a + 3 : a + 7] = quat_from_ned_euler(roll_rad, pitch_rad, -heading_rad)

    def set_water_speed(self, data, speed_mps: float, current_world=None) -> None:
        """Give the hull ``speed_mps`` forward through the water (plus the current), no rotation."""
        dof = self.root_dof
        current = np.zeros(3) if current_world is None else np.asarray(current_world, dtype=float)
        data.qvel[dof : dof + 3] = self.rotation(data) @ np.array([speed_mps, 0.0, 0.0]) + current
        data.qvel[dof + 3 : dof + 6] = 0.0

    def ned_state(self, data, current_world=None) -> np.ndarray:
        """Prestero's state (x, y, z, phi, theta, psi, u, v, w, p, q, r) in NED; velocities
        relative to the water when ``current_world`` is given."""
        x, y, z = to_ned(self.position(data))
        phi, theta, psi = ned_euler_from_quat(self.quaternion(data))
        world_v = self.velocity_world(data)
        if current_world is not None:
            world_v = world_v - np.asarray(current_world, dtype=float)
        lin = to_ned(self.rotation(data).T @ world_v)
        ang = to_ned(data.qvel[self.root_dof + 3 : self.root_dof + 6])
        return np.array([x, y, z, phi, theta, psi, *lin, *ang])


# --------------------------------------------------------------------------------------- simulator


class Remus100Sim:
    """The REMUS 100 alone in a current: ``reset(...)``, then ``step(ctrl)`` per control period.

    ``current`` is None (still water), a constant world velocity (3,), or a field with
    ``sample(points)`` (plumesim.fields.protocol), sampled at the CB once per control step: a current
    field varies over metres, the vehicle moves 0.2 m in a step. The field itself is stepped by
    its host, not here.
    """

    def __init__(
        self,
        model=None,
        current=None,
        *,
        config: VehicleConfig | None = None,
        prestero: PresteroConfig | None = None,
        fluid: MujocoFluidConfig | None = None,
    ):
        self.config = config or VehicleConfig()
        self.model = model if model is not None else build_model(scene=False, config=self.config, prestero=prestero, fluid=fluid)
        self.data = mujoco.MjData(self.model)
        self.vehicle = Remus100Accessors(self.model)
        self.hydrodynamics = make_hydrodynamics(self.model, self.config.hydrodynamics, prestero, self.config)
        dt_model = float(self.model.opt.timestep)
        self.substeps = max(1, int(round(self.config.control_period_s / dt_model)))
        self.current = current
        self._current_now = np.zeros(3)
        self.reset()

    def _sample_current(self) -> np.ndarray:
        c = self.current
        if c is None:
            self._current_now[:] = 0.0
        elif hasattr(c, "sample"):
            self._current_now[:] = c.sample(as_points(self.vehicle.position(self.data)))[0]
        else:
            self._current_now[:] = c
        return self._current_now

    def reset(
        self,
        position=(0.0, 0.0, -10.0),
        heading_rad: float = 0.0,
        speed_mps: float = 0.0,
        pitch_rad: float = 0.0,
        roll_rad: float = 0.0,
    ) -> None:
        """Put the vehicle at ``position`` (world m), heading CCW from +x, moving ``speed_mps``
        forward through the water; fins centred, time 0."""
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        self.vehicle.set_pose(d, position, heading_rad, pitch_rad=pitch_rad, roll_rad=roll_rad)
        self.vehicle.set_water_speed(d, speed_mps, self._sample_current())
        mujoco.mj_forward(m, d)

    def step(self, ctrl) -> None:
        """One control period: hold ``ctrl`` (propeller, rudder, stern_planes in [-1, 1])."""
        m, d = self.model, self.data
        d.ctrl[:] = ctrl
        self.hydrodynamics.substeps(m, d, self._sample_current(), self.substeps)

    @property
    def time(self) -> float:
        return float(self.data.time)

    def nav(self) -> NavState:
        """The navigation state the autopilot and guidance see (speed through the water)."""
        return self.vehicle.nav_state(self.data, self._current_now)

    def ned_state(self) -> np.ndarray:
        """Prestero's NED state, velocities relative to the water (see Remus100Accessors.ned_state)."""
        return self.vehicle.ned_state(self.data, self._current_now)
