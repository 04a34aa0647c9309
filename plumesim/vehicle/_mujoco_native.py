"""MuJoCo's ``mj_step`` called from numba: a control step's substeps in one compiled loop.

A control step is ten substeps of (the Prestero kernel, ``mj_step``); called from Python each
substep pays two calls through the interpreter (the kernel's wrapper and numba's dispatch, then
the MuJoCo bindings'). :func:`prestero_substeps` runs the same kernel and the same ``mj_step`` of
the same ``libmujoco`` (the library the ``mujoco`` package loaded, opened again by its path) in
one numba call, so the state after it is bit for bit the state after the Python loop
(``tests/plumesim/vehicle/test_mujoco_native.py``).

``mj_step``'s address comes in as an argument (an integer) and is called through
:func:`_call_void2`, so the compiled kernel holds no process-specific address and numba can cache
it. :data:`MJ_STEP` is None where the library cannot be found (then the hosts keep the loop).
A MuJoCo *error* inside such an ``mj_step`` (not a warning: MuJoCo reports an unstable state as a
warning in ``data.warning``, which the hosts check as before) is not turned into a Python
exception as the bindings would: it stops the process, as MuJoCo's own error handler does.
"""

from __future__ import annotations

import ctypes
import glob
import os

import mujoco
import numba
from llvmlite import ir
from numba import types
from numba.extending import intrinsic

from plumesim.vehicle._hydro_kernels import prestero_forces

__all__ = ["MJ_STEP", "addresses", "prestero_substeps"]


def _mj_step_address() -> int | None:
    here = os.path.dirname(mujoco.__file__)
    found = sorted(glob.glob(os.path.join(here, "libmujoco.so*")))
    if not found:
        return None
    try:
        lib = ctypes.CDLL(found[0])  # already loaded by the bindings: the same handle, the same globals
        return ctypes.cast(lib.mj_step, ctypes.c_void_p).value
    except (OSError, AttributeError):
        return None


MJ_STEP: int | None = _mj_step_address()
"""The address of ``mj_step(const mjModel*, mjData*)`` in the loaded ``libmujoco``; None if not found."""


def addresses(model, data) -> tuple[int, int]:
    """The C addresses of a ``mujoco.MjModel`` and a ``mujoco.MjData`` (what ``mj_step`` takes)."""
    return int(model._address), int(data._address)


@intrinsic
def _call_void2(typingctx, fn, a, b):
    """``((void (*)(void *, void *)) fn)(a, b)`` for three integer addresses."""
    if not all(isinstance(t, types.Integer) for t in (fn, a, b)):
        return None

    def codegen(context, builder, signature, args):
        ptr = ir.IntType(8).as_pointer()
        fnty = ir.FunctionType(ir.VoidType(), [ptr, ptr])
        target = builder.inttoptr(args[0], fnty.as_pointer())
        builder.call(target, [builder.inttoptr(args[1], ptr), builder.inttoptr(args[2], ptr)])
        return context.get_dummy_value()

    return types.void(fn, a, b), codegen


@numba.njit(cache=True)
def prestero_substeps(
    mj_step,
    model,
    data,
    nstep,
    qpos,
    qvel,
    ctrl,
    current_world,
    params,
    index,
    minv,
    madd,
    mrb,
    hull,
    work,
    qfrc_applied,
    acc_ned,
    surface,
):
    """``nstep`` times: :func:`prestero_forces` (its arguments, the arrays of ``data``), then
    ``mj_step(model, data)`` through the address ``mj_step`` (``model`` and ``data``: :func:`addresses`)."""
    for _ in range(nstep):
        prestero_forces(
            qpos, qvel, ctrl, current_world, params, index, minv, madd, mrb, hull, work, qfrc_applied, acc_ned, surface
        )
        _call_void2(mj_step, model, data)
