"""Fit MuJoCo's ellipsoid fluid coefficients of the REMUS 100 to Prestero's coefficients.

For the ``hydrodynamics="mujoco"`` alternative (VehicleConfig). MuJoCo's ellipsoid model
(documentation, "Fluid forces / Ellipsoid model") is linear in each of its five coefficients at
a fixed velocity, so each is fitted by evaluating the fluid force of the compiled model with a
unit coefficient (``mj_forward``, ``data.qfrc_fluid``) and scaling:

- hull blunt drag: the axial force at u = 2 m/s equals Xuu u^2. The cross-flow drag Yvv cannot be
  matched as well: MuJoCo's blunt drag scales with the projected (silhouette) area, 7 times larger
  across the hull than along it, and its slender-drag term only adds axial drag, so an exact
  cross-flow fit (blunt 0.64) would give 12 times Prestero's axial drag and a negative slender
  coefficient. Axial drag sets the cruise speed for a thrust, so it wins; the cross-flow drag is
  then Yvv_mujoco = blunt * rho * pi a b (assets/remus100/README.md lists it), slender drag 0;
- hull Kutta lift: the lateral force at 2 m/s and 2 deg drift equals Yvv v|v| + Yuv u v;
- hull angular drag: the yaw moment at r = 0.5 rad/s equals Nrr r|r|;
- fin Kutta lift (each fin, no drag, since Xuu already holds the fins' drag): the rudder pair's
  side force at 2 m/s and 5 deg deflection equals Yuudr u^2 delta_r.
Magnus lift stays 0 (the hull's roll rates are small and Prestero has no such term).
"""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np

from plumesim.vehicle.config import MujocoFluidConfig, PresteroConfig

__all__ = ["fluid_wrench_body", "fit_mujoco_fluid"]


def fluid_wrench_body(
    fluid: MujocoFluidConfig, velocity_body, angular_body=(0.0, 0.0, 0.0), rudder_rad: float = 0.0
) -> np.ndarray:
    """MuJoCo's fluid force and moment on the vehicle (body axes x fwd, y left, z up; about the CB)."""
    from plumesim.vehicle.remus100 import Remus100Accessors, build_model

    model = build_model(hydrodynamics="mujoco", scene=False, fluid=fluid)
    model.opt.gravity[:] = 0.0
    data = mujoco.MjData(model)
    acc = Remus100Accessors(model)
    for joint in ("rudder_upper", "rudder_lower"):
        data.qpos[acc.fin_qpos[joint]] = rudder_rad
    dof = acc.root_dof
    data.qvel[dof : dof + 3] = velocity_body  # the pose is the identity: world = body axes
    data.qvel[dof + 3 : dof + 6] = angular_body
    mujoco.mj_forward(model, data)
    return np.array(data.qfrc_fluid[dof : dof + 6])


def fit_mujoco_fluid(prestero: PresteroConfig | None = None, density_kg_m3: float = 1025.0) -> MujocoFluidConfig:
    """The MujocoFluidConfig whose forces match Prestero's at the fit points (module docstring)."""
    c = prestero or PresteroConfig()

    def hull(coefs, *args, **kw):
        cfg = MujocoFluidConfig(density_kg_m3=density_kg_m3, hull_fluidcoef=tuple(coefs), fin_fluidcoef=(0,) * 5)
        return fluid_wrench_body(cfg, *args, **kw)

    u = 2.0
    blunt = c.Xuu * u * u / hull((1, 0, 0, 0, 0), (u, 0, 0))[0]
    slender = 0.0

    alpha = math.radians(2.0)
    vel = (u * math.cos(alpha), u * math.sin(alpha), 0.0)
    drag_only = hull((blunt, slender, 0, 0, 0), vel)[1]
    kutta_unit = hull((blunt, slender, 0, 1, 0), vel)[1] - drag_only
    v_ned = -vel[1]  # Prestero's sway is to starboard
    y_target = -(c.Yvv * v_ned * abs(v_ned) + c.Yuv * vel[0] * v_ned)  # back to FLU
    kutta = (y_target - drag_only) / kutta_unit

    r = 0.5
    n_unit = hull((0, 0, 1, 0, 0), (0, 0, 0), (0, 0, r))[5]
    angular = c.Nrr * r * abs(r) / n_unit  # N_ned = Nrr r_ned abs(r_ned) with r_ned = -r, and N_flu = -N_ned

    hull_coefs = (float(blunt), float(slender), float(angular), float(kutta), 0.0)
    delta = math.radians(5.0)
    base = MujocoFluidConfig(density_kg_m3=density_kg_m3, hull_fluidcoef=hull_coefs, fin_fluidcoef=(0,) * 5)
    no_fin = fluid_wrench_body(base, (u, 0, 0), rudder_rad=delta)[1]
    unit = fluid_wrench_body(dataclasses.replace(base, fin_fluidcoef=(0, 0, 0, 1, 0)), (u, 0, 0), rudder_rad=delta)[1]
    fin_target = -(c.Yuudr * u * u * delta)  # positive delta_r pushes the tail to starboard (-y)
    fin_kutta = fin_target / (unit - no_fin)
    return MujocoFluidConfig(
        density_kg_m3=density_kg_m3, hull_fluidcoef=hull_coefs, fin_fluidcoef=(0.0, 0.0, 0.0, float(fin_kutta), 0.0)
    )


if __name__ == "__main__":  # pragma: no cover - a developer's tool: prints the fitted values
    print(fit_mujoco_fluid())
