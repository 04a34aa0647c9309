"""The vehicle's hydrodynamics as objects a host calls once per physics step.

A host that owns ``(model, data)`` (plumesim.vehicle.remus100.Remus100Sim, the dm_control Physics)
samples the current at the vehicle and calls ``hydro.apply(data, current_world_xyz)`` before
every ``mj_step``, or ``hydro.substeps(model, data, current_world_xyz, n)`` for n of them with the
current held (the Prestero model runs these in one numba call). Two models share that interface:

- :class:`PresteroHydrodynamics` (default): Prestero's (2001) 6-DOF model in a numba kernel
  (plumesim.vehicle._hydro_kernels), written into ``data.qfrc_applied``, with the added mass entering
  implicitly (see the kernel's docstring).
- :class:`MujocoFluidHydrodynamics`: MuJoCo's own ellipsoid fluid model on the hull and fin
  geoms (fitted ``fluidcoef``, MujocoFluidConfig), the current through ``opt.wind``; the
  buoyancy, which MuJoCo's fluid model does not give, is applied as a constant world force at
  the CB.

Both also spin the propeller geom at the rpm of the commanded thrust (for the videos).
"""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np

from plumesim.vehicle._hydro_kernels import (
    PARAM_NAMES,
    disc_fraction,
    hull_submersion,
    pack_params,
    prestero_forces,
    propeller_speed,
)
from plumesim.vehicle._mujoco_native import MJ_STEP, addresses, prestero_substeps
from plumesim.vehicle.config import PresteroConfig, VehicleConfig
from plumesim.vehicle.hull import hull_stations

__all__ = [
    "FreeSurface",
    "PresteroHydrodynamics",
    "MujocoFluidHydrodynamics",
    "make_hydrodynamics",
    "full_mass_matrix",
    "added_mass_matrix",
    "rigid_body_mass_matrix",
    "propeller_speed_for_thrust",
]


def rigid_body_mass_matrix(cfg: PresteroConfig) -> np.ndarray:
    """M_RB about the CB in NED body axes, CG at (0, 0, zg) (Prestero 2001, eq. 3.? / B)."""
    m, zg = cfg.mass_kg, cfg.zg_m
    mrb = np.diag([m, m, m, cfg.Ixx, cfg.Iyy, cfg.Izz])
    mrb[0, 4] = mrb[4, 0] = m * zg
    mrb[1, 3] = mrb[3, 1] = -m * zg
    return mrb


def added_mass_matrix(cfg: PresteroConfig) -> np.ndarray:
    """M_A = -[Xudot ...] in NED body axes (table C.5), so that the full mass matrix is M_RB + M_A."""
    ma = np.zeros((6, 6))
    ma[0, 0] = -cfg.Xudot
    ma[1, 1] = -cfg.Yvdot
    ma[1, 5] = -cfg.Yrdot
    ma[2, 2] = -cfg.Zwdot
    ma[2, 4] = -cfg.Zqdot
    ma[3, 3] = -cfg.Kpdot
    ma[4, 2] = -cfg.Mwdot
    ma[4, 4] = -cfg.Mqdot
    ma[5, 1] = -cfg.Nvdot
    ma[5, 5] = -cfg.Nrdot
    return ma


def full_mass_matrix(cfg: PresteroConfig) -> np.ndarray:
    """Prestero's constant 6x6 mass matrix M = M_RB - M_A(coefficients) = M_RB + added_mass_matrix."""
    return rigid_body_mass_matrix(cfg) + added_mass_matrix(cfg)


def propeller_speed_for_thrust(thrust_n: float, thrust_per_rpm2: float) -> float:
    """Propeller speed (rad/s) of Prestero's rpm model Xprop = k n|n|, signed like the thrust
    (``_hydro_kernels.propeller_speed``, which the Prestero kernel applies itself)."""
    return propeller_speed(float(thrust_n), float(thrust_per_rpm2))


def _qpos_adr(model, joint: str) -> int:
    return int(model.jnt_qposadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, joint)])


def _dof_adr(model, joint: str) -> int:
    return int(model.jnt_dofadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, joint)])


def _actuator_id(model, name: str) -> int:
    return int(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, name))


class _PropellerSpin:
    """Spins the propeller joint at the rpm of the commanded thrust (a visual; no force)."""

    def __init__(self, model, vehicle: VehicleConfig, thrust_per_rpm2: float):
        self._dof = _dof_adr(model, "propeller")
        self._ctrl = _actuator_id(model, "propeller")
        self._max_thrust = vehicle.max_thrust_n
        self._k = thrust_per_rpm2

    def apply(self, data) -> None:
        self.apply_to(data.ctrl, data.qvel)

    def apply_to(self, ctrl_array: np.ndarray, qvel: np.ndarray) -> None:
        """:meth:`apply` on the ``data.ctrl`` and ``data.qvel`` arrays themselves (a host that holds them)."""
        ctrl = min(max(float(ctrl_array[self._ctrl]), -1.0), 1.0)
        qvel[self._dof] = propeller_speed_for_thrust(ctrl * self._max_thrust, self._k)


class FreeSurface:
    """The sea surface z = 0 as the hydrodynamics see it: how much of the hull is under water.

    The hull is Prestero's Myring body (plumesim.vehicle.hull, table 2.1) cut into
    ``PresteroConfig.hull_stations`` slices; each slice is a disc normal to the body axis, and
    the water line cuts it in a circular segment (``_hydro_kernels.disc_fraction``). Summed, they
    give the submerged volume fraction f and its centroid, so the buoyancy f B and its moment
    follow the depth and the pitch (a nose out of the water pitches it down); the roll gets no
    buoyancy moment (a round hull is neutral in roll: the segment's centroid lies on the
    vertical through the section's centre), its righting arm stays the CG below the CB. The
    propeller (the ``propeller`` body of the MJCF, tip radius ``propeller_radius_m``) is one disc.

    ``reach_m`` bounds the distance of any point of the hull or propeller from the CB: a CB more
    than that below the surface is fully submerged and nothing is computed.
    """

    def __init__(self, model, config: PresteroConfig):
        self.enabled = bool(config.free_surface)
        self.hull = hull_stations(config.hull_stations)
        body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "propeller")
        self.propeller_x_m = float(model.body_pos[body][0])
        self.propeller_radius_m = float(config.propeller_radius_m)
        # Every slice's disc and the propeller's lie within this distance of the CB.
        self.reach_m = max(
            float(np.max(np.abs(self.hull[:, 0]) + self.hull[:, 1])), abs(self.propeller_x_m) + self.propeller_radius_m
        )

    def submersion(self, z_cb: float, axis_z: float) -> tuple[float, float, float]:
        """(f, xb, f_prop) for the CB at height ``z_cb`` (m; the surface is 0) and the body x axis's
        world z component ``axis_z``: the hull's submerged volume fraction, the x (m, forward of
        the CB) of the submerged centroid relative to the whole hull's, and the propeller's fraction."""
        if not self.enabled or z_cb + self.reach_m <= 0.0:
            return 1.0, 0.0, 1.0
        f, xb = hull_submersion(z_cb, axis_z, self.hull)
        return f, xb, disc_fraction(-(z_cb + axis_z * self.propeller_x_m), self.propeller_radius_m, axis_z)


class PresteroHydrodynamics:
    """Prestero's REMUS 100 hydrodynamics for a MuJoCo model built by plumesim.vehicle.remus100.build_model.

    ``apply(data, current_world_xyz)`` overwrites the hull's six entries of ``data.qfrc_applied``
    (other entries are left to the host) and sets the propeller spin; call it before every
    ``mj_step``. ``last_acceleration_ned`` holds the full model's body acceleration
    (udot, vdot, wdot, pdot, qdot, rdot) at the state of the last call. The kernel's arrays are
    gathered once per ``data`` (its own and this object's: update them in place, not by assignment).
    """

    def __init__(self, model, config: PresteroConfig | None = None, vehicle: VehicleConfig | None = None):
        self.config = config or PresteroConfig()
        self.vehicle = vehicle or VehicleConfig()
        cfg = self.config
        gravity = float(np.linalg.norm(model.opt.gravity))
        self.surface = FreeSurface(model, cfg)
        derived = dict(
            weight_n=cfg.mass_kg * gravity,
            max_thrust_n=self.vehicle.max_thrust_n,
            free_surface=1.0 if cfg.free_surface else 0.0,
            hull_reach_m=self.surface.reach_m,
            propeller_x_m=self.surface.propeller_x_m,
        )
        # Every other name is a PresteroConfig field: one the config lacks is a KeyError here, never a NaN.
        fields = {f.name: getattr(cfg, f.name) for f in dataclasses.fields(cfg)}
        self.params = pack_params({name: derived[name] if name in derived else fields[name] for name in PARAM_NAMES})
        self.madd = np.ascontiguousarray(added_mass_matrix(cfg))
        self.mrb = np.ascontiguousarray(rigid_body_mass_matrix(cfg))
        self.minv = np.ascontiguousarray(np.linalg.inv(full_mass_matrix(cfg)))
        self._work = np.zeros((3, 6, 6))
        self.last_surface = np.array([1.0, 0.0, 1.0])
        """(f, xb, f_prop) at the last call: the submerged hull fraction, its centroid offset (m) and the propeller's fraction."""
        self.index = np.array(
            [
                _qpos_adr(model, "root"),
                _dof_adr(model, "root"),
                _qpos_adr(model, "rudder_upper"),
                _qpos_adr(model, "rudder_lower"),
                _qpos_adr(model, "stern_port"),
                _qpos_adr(model, "stern_starboard"),
                _actuator_id(model, "propeller"),
                _dof_adr(model, "propeller"),
            ],
            dtype=np.int64,
        )
        self.last_acceleration_ned = np.zeros(6)
        self._current = np.zeros(3)
        self._data = None
        self._native = None
        self._args: tuple = ()

    def _bind(self, data) -> None:
        """The kernel's arguments for ``data``, gathered once (MjData's arrays keep their memory)."""
        self._data = data
        self._native = None  # (model, its address, data's address), taken by substeps
        self._args = (
            data.qpos,
            data.qvel,
            data.ctrl,
            self._current,
            self.params,
            self.index,
            self.minv,
            self.madd,
            self.mrb,
            self.surface.hull,
            self._work,
            data.qfrc_applied,
            self.last_acceleration_ned,
            self.last_surface,
        )

    def apply(self, data, current_world_xyz=None) -> None:
        """Write the hydrodynamic force for the current state of ``data`` (current in world m/s)."""
        if data is not self._data:
            self._bind(data)
        if current_world_xyz is None:
            self._current[:] = 0.0
        else:
            self._current[:] = current_world_xyz
        prestero_forces(*self._args)  # and the propeller's spin

    def substeps(self, model, data, current_world_xyz, nstep: int) -> None:
        """``nstep`` times :meth:`apply` then ``mj_step(model, data)``, the current held: in one numba
        call (``_mujoco_native.prestero_substeps``, the same numbers) where MuJoCo's library was found."""
        if MJ_STEP is None:
            for _ in range(nstep):
                self.apply(data, current_world_xyz)
                mujoco.mj_step(model, data)
            return
        if data is not self._data:
            self._bind(data)
        if self._native is None or self._native[0] is not model:
            self._native = (model, *addresses(model, data))
        self._current[:] = current_world_xyz
        prestero_substeps(MJ_STEP, self._native[1], self._native[2], nstep, *self._args)


class MujocoFluidHydrodynamics:
    """MuJoCo's ellipsoid fluid model (enabled by build_model(hydrodynamics="mujoco")), plus buoyancy.

    MuJoCo's fluid forces have no buoyancy and no added-mass acceleration term
    (assets/remus100/README.md, "Hydrodynamics"), so this alternative carries
    the dry mass only; the buoyancy B acts upwards at the CB (the body origin) as a world-frame
    force in ``qfrc_applied``. The current is MuJoCo's ``opt.wind`` (uniform over the model: the
    host passes the current sampled at the vehicle).

    The free surface (PresteroConfig.free_surface): MuJoCo's medium fills all space, so near the
    surface this object scales every fluid geom's coefficients (``model.geom_fluid``: drag, lift
    and the virtual mass, all linear in them) by the hull's submerged fraction f of
    :class:`FreeSurface`, applies the buoyancy f B at the submerged centroid and takes back the
    thrust of the propeller's part in the air, as the Prestero kernel does. One f for all the
    geoms (the fins sit at the tail, the deepest part in a climb: an approximation). Fully
    submerged, the coefficients are the fitted ones, unchanged. The object takes the model's
    coefficients at its creation as the fitted ones: create it (as the hosts do) on a model no
    other instance has left scaled, i.e. not while a vehicle sharing that model is at the surface.
    """

    def __init__(self, model, config: PresteroConfig | None = None, vehicle: VehicleConfig | None = None):
        if not model.opt.density > 0:
            raise ValueError(
                f"MujocoFluidHydrodynamics needs a model with opt.density > 0 (got {model.opt.density}): "
                "build it with build_model(hydrodynamics='mujoco')"
            )
        self.config = config or PresteroConfig()
        self.vehicle = vehicle or VehicleConfig()
        self.model = model
        self._dof = _dof_adr(model, "root")
        self._qpos = _qpos_adr(model, "root")
        self._ctrl = _actuator_id(model, "propeller")
        self._spin = _PropellerSpin(model, self.vehicle, self.config.thrust_per_rpm2)
        self.surface = FreeSurface(model, self.config)
        self._fluid_geoms = np.flatnonzero(model.geom_fluid[:, 0] > 0)
        self._fluid_coefs = model.geom_fluid[self._fluid_geoms, 1:].copy()
        self._scale = 1.0
        self.last_surface = np.array([1.0, 0.0, 1.0])
        """(f, xb, f_prop) at the last call, as PresteroHydrodynamics.last_surface."""

    def apply(self, data, current_world_xyz=None) -> None:
        """Set the current (opt.wind), the submerged part of the fluid model and the buoyancy for the next step."""
        model = self.model
        model.opt.wind[:] = 0.0 if current_world_xyz is None else current_world_xyz
        a, d = self._qpos, self._dof
        qw, qx, qy, qz = data.qpos[a + 3 : a + 7]
        axis_z = 2.0 * (qx * qz - qw * qy)  # world z of the body x axis: sin(pitch)
        f, xb, fprop = self.surface.submersion(float(data.qpos[a + 2]), float(axis_z))
        self.last_surface[:] = (f, xb, fprop)
        if f != self._scale:
            model.geom_fluid[self._fluid_geoms, 1:] = self._fluid_coefs * f
            self._scale = f
        data.qfrc_applied[d : d + 6] = 0.0
        buoyancy = self.config.buoyancy_n * f
        data.qfrc_applied[d + 2] = buoyancy
        if f < 1.0 or fprop < 1.0:
            rot = np.empty(9)
            mujoco.mju_quat2Mat(rot, data.qpos[a + 3 : a + 7])
            rot = rot.reshape(3, 3)
            up_body = buoyancy * rot[2]  # the buoyancy in body axes, acting at (xb, 0, 0)
            data.qfrc_applied[d + 4] += -xb * up_body[2]
            data.qfrc_applied[d + 5] += xb * up_body[1]
            if fprop < 1.0:
                thrust = min(max(float(data.ctrl[self._ctrl]), -1.0), 1.0) * self.vehicle.max_thrust_n
                lost = thrust * (1.0 - fprop)
                data.qfrc_applied[d : d + 3] -= lost * rot[:, 0]
                data.qfrc_applied[d + 3] -= self.config.prop_roll_ratio_m * lost
        self._spin.apply(data)

    def substeps(self, model, data, current_world_xyz, nstep: int) -> None:
        """``nstep`` times :meth:`apply` then ``mj_step(model, data)``, the current held."""
        for _ in range(nstep):
            self.apply(data, current_world_xyz)
            mujoco.mj_step(model, data)


def make_hydrodynamics(model, kind: str = "prestero", config: PresteroConfig | None = None, vehicle: VehicleConfig | None = None):
    """The hydrodynamics object for ``kind`` ('prestero' or 'mujoco') on ``model``."""
    if kind == "prestero":
        return PresteroHydrodynamics(model, config, vehicle)
    if kind == "mujoco":
        return MujocoFluidHydrodynamics(model, config, vehicle)
    raise ValueError(f"hydrodynamics = {kind!r}: must be 'prestero' or 'mujoco'")
