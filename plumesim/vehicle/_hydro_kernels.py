"""Numba kernel: Prestero's (2001) REMUS 100 hydrodynamics as forces for MuJoCo.

One call per physics step (plumesim.vehicle.remus100.PresteroHydrodynamics owns the arrays). The
kernel reads the hull's free-joint state from ``qpos``/``qvel``, the fin joint angles and the
propeller command, takes the velocity relative to the local current, evaluates Prestero's 6-DOF
model in his NED body frame (x forward, y starboard, z down, origin at the centre of buoyancy)
and writes into ``qfrc_applied`` the generalised force that makes MuJoCo's rigid body move as
the full model (rigid body plus added mass) does.

Implicit added mass: Yvdot = -35.5 kg exceeds the 30.5 kg dry mass, so a force -M_A a built from
the previous step's acceleration diverges. Instead the kernel solves (M_RB + M_A) nu_dot =
tau(state) for the acceleration the full model has *now* and applies F = tau_hydro - M_A (nu_dot
+ omega x c). MuJoCo, integrating M_RB nu_dot = F + its own forces, then reproduces nu_dot exactly.

Near the surface (z = 0) :func:`hull_submersion` cuts the hull into slices (plumesim.vehicle.hull)
and takes each slice's submerged part. The submerged fraction f gives the buoyancy f B at the
submerged centroid, and scales every hydrodynamic term, the added mass and the thrust. A hull
wholly below the surface gets f = 1 exactly: the deep model's arithmetic, bit for bit
(assets/remus100/README.md, "Hydrodynamics").

It is tested against the NumPy RK4 oracle in tests/oracle/, written independently.
"""

from __future__ import annotations

import math

import numba
import numpy as np

__all__ = ["PARAM_NAMES", "INDEX_NAMES", "pack_params", "prestero_forces", "propeller_speed", "hull_submersion", "disc_fraction"]

#: Layout of the ``params`` array (SI units; coefficient names are Prestero's symbols).
PARAM_NAMES = (
    "mass_kg", "weight_n", "buoyancy_n", "zg_m", "Ixx", "Iyy", "Izz",
    "Xuu", "Xwq", "Xqq", "Xvr", "Xrr",
    "Yvv", "Yrr", "Yuv", "Yur", "Ywp", "Ypq", "Yuudr",
    "Zww", "Zqq", "Zuw", "Zuq", "Zvp", "Zrp", "Zuuds",
    "Kpp",
    "Mww", "Mqq", "Muw", "Muq", "Mvp", "Mrp", "Muuds",
    "Nvv", "Nrr", "Nuv", "Nur", "Nwp", "Npq", "Nuudr",
    "max_thrust_n", "prop_roll_ratio_m",
    "free_surface", "hull_reach_m", "propeller_x_m", "propeller_radius_m", "thrust_per_rpm2",
)  # fmt: skip

# Named positions in ``params`` (numba compiles these module-level ints in as constants).
(
    P_mass_kg,
    P_weight_n,
    P_buoyancy_n,
    P_zg_m,
    P_Ixx,
    P_Iyy,
    P_Izz,
    P_Xuu,
    P_Xwq,
    P_Xqq,
    P_Xvr,
    P_Xrr,
    P_Yvv,
    P_Yrr,
    P_Yuv,
    P_Yur,
    P_Ywp,
    P_Ypq,
    P_Yuudr,
    P_Zww,
    P_Zqq,
    P_Zuw,
    P_Zuq,
    P_Zvp,
    P_Zrp,
    P_Zuuds,
    P_Kpp,
    P_Mww,
    P_Mqq,
    P_Muw,
    P_Muq,
    P_Mvp,
    P_Mrp,
    P_Muuds,
    P_Nvv,
    P_Nrr,
    P_Nuv,
    P_Nur,
    P_Nwp,
    P_Npq,
    P_Nuudr,
    P_max_thrust_n,
    P_prop_roll_ratio_m,
    P_free_surface,
    P_hull_reach_m,
    P_propeller_x_m,
    P_propeller_radius_m,
    P_thrust_per_rpm2,
) = range(len(PARAM_NAMES))


#: Layout of the ``index`` array: addresses in qpos/qvel/ctrl.
INDEX_NAMES = ("root_qpos", "root_dof", "rudder_a", "rudder_b", "stern_a", "stern_b", "propeller_ctrl", "propeller_dof")
I_ROOT_QPOS, I_ROOT_DOF, I_RUDDER_A, I_RUDDER_B, I_STERN_A, I_STERN_B, I_PROPELLER_CTRL, I_PROPELLER_DOF = range(len(INDEX_NAMES))


@numba.njit(cache=True)
def propeller_speed(thrust_n, thrust_per_rpm2):
    """Propeller speed (rad/s) of Prestero's rpm model Xprop = k n|n|, signed like the thrust."""
    return math.copysign(math.sqrt(abs(thrust_n) / thrust_per_rpm2), thrust_n)


def pack_params(values) -> np.ndarray:
    """The ``params`` array from ``{name: value}``: every name of PARAM_NAMES exactly once.

    A missing or an unknown name (a misspelled coefficient) raises ValueError naming it, and a
    value that is not a finite number raises too: the kernel never reads a silent NaN.
    """
    missing = [n for n in PARAM_NAMES if n not in values]
    unknown = sorted(set(values) - set(PARAM_NAMES))
    if missing or unknown:
        raise ValueError(f"hydrodynamics params: missing {missing}, unknown {unknown}; the names are PARAM_NAMES")
    out = np.empty(len(PARAM_NAMES), dtype=np.float64)
    for i, name in enumerate(PARAM_NAMES):
        value = values[name]
        if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)) or not math.isfinite(value):
            raise ValueError(f"hydrodynamics params: {name} = {value!r}: must be a finite number")
        out[i] = value
    return out


@numba.njit(cache=True, inline="always")
def _row(a, i, x0, x1, x2, x3, x4, x5):
    """Row ``i`` of the 6x6 matrix ``a`` times the vector (x0..x5)."""
    return a[i, 0] * x0 + a[i, 1] * x1 + a[i, 2] * x2 + a[i, 3] * x3 + a[i, 4] * x4 + a[i, 5] * x5


@numba.njit(cache=True)
def disc_fraction(h, radius, axis_z):
    """Submerged fraction of a disc of ``radius`` (m) whose centre lies ``h`` metres below z = 0,
    the disc normal to an axis whose world z component is ``axis_z`` (a hull slice, the propeller).

    The water line cuts the tilted disc at h / (radius cos(pitch)) radii from its centre; the part
    below is a circular segment, (acos(-s) + s sqrt(1 - s^2)) / pi of the disc.
    """
    c = math.sqrt(max(1.0 - axis_z * axis_z, 0.0)) * radius
    if h >= c:
        return 1.0
    if h <= -c:
        return 0.0
    s = h / c
    return (math.acos(-s) + s * math.sqrt(1.0 - s * s)) / math.pi


@numba.njit(cache=True)
def hull_submersion(z_cb, axis_z, hull):
    """(f, xb): the submerged fraction of the hull's volume and the x (m, forward of the CB) of
    its centroid relative to the whole hull's, for the CB at world height ``z_cb`` (the surface
    is z = 0) and the body x axis's world z component ``axis_z`` (sin(pitch)).

    ``hull``: rows (x, r, w) of plumesim.vehicle.hull.hull_stations. Fully submerged gives (1.0, 0.0)
    exactly; the centroid offset makes the buoyancy act at the CB then, as Prestero's does.
    """
    f = 0.0
    fx = 0.0
    xfull = 0.0
    whole = True
    for i in range(hull.shape[0]):
        x, r, w = hull[i, 0], hull[i, 1], hull[i, 2]
        k = disc_fraction(-(z_cb + axis_z * x), r, axis_z)
        if k < 1.0:
            whole = False
        f += w * k
        fx += w * k * x
        xfull += w * x
    if whole:
        return 1.0, 0.0
    if f <= 0.0:
        return 0.0, 0.0
    return f, fx / f - xfull


@numba.njit(cache=True)
def _solve6(a, b, out):
    """Solve the 6x6 system a out = b by Gaussian elimination with partial pivoting (a, b destroyed)."""
    for col in range(6):
        piv = col
        for i in range(col + 1, 6):
            if abs(a[i, col]) > abs(a[piv, col]):
                piv = i
        if piv != col:
            for j in range(6):
                a[col, j], a[piv, j] = a[piv, j], a[col, j]
            b[col], b[piv] = b[piv], b[col]
        for i in range(col + 1, 6):
            g = a[i, col] / a[col, col]
            for j in range(col, 6):
                a[i, j] -= g * a[col, j]
            b[i] -= g * b[col]
    for i in range(5, -1, -1):
        acc = b[i]
        for j in range(i + 1, 6):
            acc -= a[i, j] * out[j]
        out[i] = acc / a[i, i]


@numba.njit(cache=True)
def prestero_forces(qpos, qvel, ctrl, current_world, params, index, minv, madd, mrb, hull, work, qfrc_applied, acc_ned, surface):
    """Write Prestero's hydrodynamic generalised force on the hull into ``qfrc_applied``, and spin the
    propeller joint at the rpm of the commanded thrust (a visual, no force:
    :func:`propeller_speed`, written into ``qvel`` after the forces are found).

    Args:
        qpos, qvel, ctrl: MuJoCo's state and controls (read only, but the propeller joint's speed).
        current_world: (3,) water velocity at the vehicle, world frame (m/s).
        params: ``PARAM_NAMES`` values.  index: ``INDEX_NAMES`` addresses.
        minv: (6, 6) inverse of the full mass matrix M_RB + M_A (NED body, constant).
        madd: (6, 6) added-mass matrix M_A = -[Xudot ...] (NED body, constant).
        mrb: (6, 6) rigid-body mass matrix M_RB (NED body), for M_RB + f M_A at the surface.
        hull: (n, 3) hull slices (plumesim.vehicle.hull.hull_stations).  work: (7, 6) scratch.
        qfrc_applied: MuJoCo's applied generalised force; the hull's six entries are overwritten.
        acc_ned: (6,) out: the full model's (udot, vdot, wdot, pdot, qdot, rdot) at this state.
        surface: (3,) out: the submerged hull fraction f, its centroid offset xb (m) and the
            propeller disc's submerged fraction.
    """
    q0 = index[I_ROOT_QPOS]
    d0 = index[I_ROOT_DOF]
    qw, qx, qy, qz = qpos[q0 + 3], qpos[q0 + 4], qpos[q0 + 5], qpos[q0 + 6]
    # Rotation body (x fwd, y left, z up) -> world (z up).
    r00 = 1.0 - 2.0 * (qy * qy + qz * qz)
    r01 = 2.0 * (qx * qy - qw * qz)
    r02 = 2.0 * (qx * qz + qw * qy)
    r10 = 2.0 * (qx * qy + qw * qz)
    r11 = 1.0 - 2.0 * (qx * qx + qz * qz)
    r12 = 2.0 * (qy * qz - qw * qx)
    r20 = 2.0 * (qx * qz - qw * qy)
    r21 = 2.0 * (qy * qz + qw * qx)
    r22 = 1.0 - 2.0 * (qx * qx + qy * qy)

    # Free joint: linear velocity in the world frame, angular velocity in the body frame.
    vwx, vwy, vwz = qvel[d0], qvel[d0 + 1], qvel[d0 + 2]
    bx = r00 * vwx + r10 * vwy + r20 * vwz
    by = r01 * vwx + r11 * vwy + r21 * vwz
    bz = r02 * vwx + r12 * vwy + r22 * vwz
    cwx, cwy, cwz = current_world[0], current_world[1], current_world[2]
    cbx = r00 * cwx + r10 * cwy + r20 * cwz
    cby = r01 * cwx + r11 * cwy + r21 * cwz
    cbz = r02 * cwx + r12 * cwy + r22 * cwz

    # MuJoCo body (x, y left, z up) -> Prestero NED body (x, y starboard, z down): flip y and z
    # (the same conversion as plumesim.vehicle.remus100.to_ned).
    ua, va, wa = bx, -by, -bz  # absolute, for the rigid-body terms
    cx, cy, cz = cbx, -cby, -cbz  # current
    u, v, w = ua - cx, va - cy, wa - cz  # relative to the water, for the hydrodynamic terms
    p, q, r = qvel[d0 + 3], -qvel[d0 + 4], -qvel[d0 + 5]
    # Gravity direction in NED body axes: (-sin theta, cos theta sin phi, cos theta cos phi).
    gx, gy, gz = -r20, r21, r22

    dr = 0.5 * (qpos[index[I_RUDDER_A]] + qpos[index[I_RUDDER_B]])
    ds = 0.5 * (qpos[index[I_STERN_A]] + qpos[index[I_STERN_B]])
    c = ctrl[index[I_PROPELLER_CTRL]]
    c = min(max(c, -1.0), 1.0)  # MuJoCo clamps a ctrllimited actuator the same way

    m, W, B, zg = params[P_mass_kg], params[P_weight_n], params[P_buoyancy_n], params[P_zg_m]
    Ixx, Iyy, Izz = params[P_Ixx], params[P_Iyy], params[P_Izz]
    thrust = c * params[P_max_thrust_n]
    commanded = thrust
    kprop = params[P_prop_roll_ratio_m] * thrust

    # The free surface: nothing changes while the hull's highest point is under water.
    fsub, xb, fprop = 1.0, 0.0, 1.0
    zcb = qpos[q0 + 2]
    if params[P_free_surface] > 0.0 and zcb + params[P_hull_reach_m] > 0.0:
        fsub, xb = hull_submersion(zcb, r20, hull)
        fprop = disc_fraction(-(zcb + r20 * params[P_propeller_x_m]), params[P_propeller_radius_m], r20)
    surface[0], surface[1], surface[2] = fsub, xb, fprop
    partial = fsub < 1.0
    thrust_lost = 0.0
    kprop_lost = 0.0
    if fprop < 1.0:  # the propeller breaks the surface: MuJoCo's motor still pushes, the kernel takes it back
        thrust_lost = thrust * (1.0 - fprop)
        kprop_lost = kprop * (1.0 - fprop)
        thrust -= thrust_lost
        kprop -= kprop_lost

    # Prestero (2001) eq. 3.? / appendix B: hydrostatics (buoyancy part; the weight is MuJoCo's
    # gravity), quadratic drag, body lift, added-mass cross terms, fin lift u^2 delta.
    uu = u * u
    # Near the surface the velocity terms scale with the submerged fraction and the buoyancy
    # f B acts at the submerged volume's centroid (xb, 0, 0): a moment (0, -xb Fz, xb Fy).
    Xh = (
        params[P_Xuu] * u * abs(u) + params[P_Xwq] * w * q + params[P_Xqq] * q * q + params[P_Xvr] * v * r + params[P_Xrr] * r * r
    )
    Yh = (
        params[P_Yvv] * v * abs(v)
        + params[P_Yrr] * r * abs(r)
        + params[P_Yuv] * u * v
        + params[P_Yur] * u * r
        + params[P_Ywp] * w * p
        + params[P_Ypq] * p * q
        + params[P_Yuudr] * uu * dr
    )
    Zh = (
        params[P_Zww] * w * abs(w)
        + params[P_Zqq] * q * abs(q)
        + params[P_Zuw] * u * w
        + params[P_Zuq] * u * q
        + params[P_Zvp] * v * p
        + params[P_Zrp] * r * p
        + params[P_Zuuds] * uu * ds
    )
    Kh = params[P_Kpp] * p * abs(p)
    Mh = (
        params[P_Mww] * w * abs(w)
        + params[P_Mqq] * q * abs(q)
        + params[P_Muw] * u * w
        + params[P_Muq] * u * q
        + params[P_Mvp] * v * p
        + params[P_Mrp] * r * p
        + params[P_Muuds] * uu * ds
    )
    Nh = (
        params[P_Nvv] * v * abs(v)
        + params[P_Nrr] * r * abs(r)
        + params[P_Nuv] * u * v
        + params[P_Nur] * u * r
        + params[P_Nwp] * w * p
        + params[P_Npq] * p * q
        + params[P_Nuudr] * uu * dr
    )
    if partial:
        Xh *= fsub
        Yh *= fsub
        Zh *= fsub
        Kh *= fsub
        Mh *= fsub
        Nh *= fsub
        B = B * fsub
    Xh -= B * gx
    Yh -= B * gy
    Zh -= B * gz
    if partial:
        Mh += xb * B * gz
        Nh -= xb * B * gy
    ma = madd
    if partial:  # the added mass of the submerged part only
        ma = work[0]
        for i in range(6):
            for j in range(6):
                ma[i, j] = fsub * madd[i, j]

    # Forces MuJoCo applies itself: weight at the CG (0, 0, zg) and the propeller's thrust and
    # roll torque (motor actuator, 6-D gear on the centreline).
    Xo = W * gx + thrust
    Yo = W * gy
    Zo = W * gz
    Ko = -zg * W * gy + kprop
    Mo = zg * W * gx
    # Rigid-body velocity terms (Prestero eq. 3.? with xg = yg = 0), absolute velocities.
    cX = m * (-va * r + wa * q + zg * p * r)
    cY = m * (-wa * p + ua * r + zg * q * r)
    cZ = m * (-ua * q + va * p - zg * (p * p + q * q))
    cK = (Izz - Iyy) * q * r - m * zg * (-wa * p + ua * r)
    cM = (Ixx - Izz) * r * p + m * zg * (-va * r + wa * q)
    cN = (Iyy - Ixx) * p * q
    # In a current the added mass reacts to the acceleration relative to the water:
    # d(nu - c_body)/dt = nu_dot + omega x c_body.
    e0 = q * cz - r * cy
    e1 = r * cx - p * cz
    e2 = p * cy - q * cx

    f0 = Xh + Xo - cX - _row(ma, 0, e0, e1, e2, 0.0, 0.0, 0.0)
    f1 = Yh + Yo - cY - _row(ma, 1, e0, e1, e2, 0.0, 0.0, 0.0)
    f2 = Zh + Zo - cZ - _row(ma, 2, e0, e1, e2, 0.0, 0.0, 0.0)
    f3 = Kh + Ko - cK - _row(ma, 3, e0, e1, e2, 0.0, 0.0, 0.0)
    f4 = Mh + Mo - cM - _row(ma, 4, e0, e1, e2, 0.0, 0.0, 0.0)
    f5 = Nh - cN - _row(ma, 5, e0, e1, e2, 0.0, 0.0, 0.0)
    if partial:  # (M_RB + f M_A) nu_dot = tau, solved for this state
        a = work[1]
        rhs = work[2, 0]
        for i in range(6):
            for j in range(6):
                a[i, j] = mrb[i, j] + ma[i, j]
        rhs[0], rhs[1], rhs[2], rhs[3], rhs[4], rhs[5] = f0, f1, f2, f3, f4, f5
        _solve6(a, rhs, acc_ned)
    else:
        for i in range(6):
            acc_ned[i] = _row(minv, i, f0, f1, f2, f3, f4, f5)

    # Hydrodynamic force including the added-mass reaction at that acceleration.
    a0, a1, a2 = acc_ned[0] + e0, acc_ned[1] + e1, acc_ned[2] + e2
    a3, a4, a5 = acc_ned[3], acc_ned[4], acc_ned[5]
    fx = Xh - _row(ma, 0, a0, a1, a2, a3, a4, a5)
    fy = Yh - _row(ma, 1, a0, a1, a2, a3, a4, a5)
    fz = Zh - _row(ma, 2, a0, a1, a2, a3, a4, a5)
    mx = Kh - _row(ma, 3, a0, a1, a2, a3, a4, a5)
    my = Mh - _row(ma, 4, a0, a1, a2, a3, a4, a5)
    mz = Nh - _row(ma, 5, a0, a1, a2, a3, a4, a5)
    if fprop < 1.0:  # take back the thrust and roll torque of the propeller's part in the air
        fx -= thrust_lost
        mx -= kprop_lost

    # Back to MuJoCo's body axes; the free joint's generalised force is the world-frame force at
    # the body origin (the CB) followed by the body-frame moment about it.
    fy, fz, my, mz = -fy, -fz, -my, -mz
    qfrc_applied[d0] = r00 * fx + r01 * fy + r02 * fz
    qfrc_applied[d0 + 1] = r10 * fx + r11 * fy + r12 * fz
    qfrc_applied[d0 + 2] = r20 * fx + r21 * fy + r22 * fz
    qfrc_applied[d0 + 3] = mx
    qfrc_applied[d0 + 4] = my
    qfrc_applied[d0 + 5] = mz
    qvel[index[I_PROPELLER_DOF]] = propeller_speed(commanded, params[P_thrust_per_rpm2])
