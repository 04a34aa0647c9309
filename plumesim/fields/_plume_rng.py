"""The counter-based random streams and the cell hash of the Lagrangian plume's numba kernels.

The 64-bit word for (stream key, step, slot) is the SplitMix64 output
``mix64(step_key + (counter + 1) * GAMMA)`` with ``step_key = mix64(key + (step + 1) * GAMMA_STEP)``
(Steele, Lea and Flood 2014), so that a particle's increments do not depend on which thread moves
it. Each word gives three independent 21-bit uniforms on (0, 1). :func:`cell_hash` packs a
cell's indices (offset by :data:`CELL_OFFSET`) and mixes them. The kernels that use them are in
``_plume_kernels`` (which re-exports these names), ``_plume_hash_kernels`` and ``_spinup_kernels``.
"""

from __future__ import annotations

import numba
import numpy as np

__all__ = ["MASK64", "GAMMA", "GAMMA_STEP", "RELEASE_SALT", "CELL_OFFSET", "mix64", "step_key", "cell_hash"]

MASK64 = (1 << 64) - 1
GAMMA = np.uint64(0x9E3779B97F4A7C15)
GAMMA_STEP = 0xD1B54A32D192ED03
RELEASE_SALT = 0x243F6A8885A308D3
_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_M1_INT, _M2_INT = int(_M1), int(_M2)
_S30 = np.uint64(30)
_S27 = np.uint64(27)
_S31 = np.uint64(31)
_BITS21 = np.uint64((1 << 21) - 1)
_SH21 = np.uint64(21)
_SH42 = np.uint64(42)
_INV21 = 1.0 / (1 << 21)
_CENTRE = np.int64(1 - (1 << 21))
CELL_OFFSET = 1 << 20
"""Cell indices are packed as 21-bit fields offset by this; a domain spans fewer than 2**20 cells per axis."""


@numba.njit(cache=True, inline="always")
def mix64(z):
    """The SplitMix64 finaliser: a bijection of uint64 with good avalanche."""
    z = (z ^ (z >> _S30)) * _M1
    z = (z ^ (z >> _S27)) * _M2
    return z ^ (z >> _S31)


def step_key(key: int, step: int, salt: int = 0) -> np.uint64:
    """Stream key of one step: ``mix64(key + (step + 1) * GAMMA_STEP) ^ salt``, :func:`mix64` on Python ints wrapped to 64 bits."""
    z = (key + (step + 1) * GAMMA_STEP) & MASK64
    z = ((z ^ (z >> 30)) * _M1_INT) & MASK64
    z = ((z ^ (z >> 27)) * _M2_INT) & MASK64
    return np.uint64(z ^ (z >> 31) ^ salt)


@numba.njit(cache=True, inline="always")
def _uniforms(key, counter):
    """Three uniforms on (0, 1) from the word for ``counter`` of stream ``key``."""
    h = mix64(key + (np.uint64(counter) + np.uint64(1)) * GAMMA)
    u0 = (np.float64(h & _BITS21) + 0.5) * _INV21
    u1 = (np.float64((h >> _SH21) & _BITS21) + 0.5) * _INV21
    u2 = (np.float64((h >> _SH42) & _BITS21) + 0.5) * _INV21
    return u0, u1, u2


@numba.njit(cache=True, inline="always")
def _centred(key, counter):
    """The word for ``counter`` of stream ``key`` as three odd integers m in (-2**21, 2**21), as floats:
    ``2 u - 1 = m * 2**-21`` exactly for the uniforms u of :func:`_uniforms`, so ``amp * (2 u - 1)``
    is ``(amp * 2**-21) * m``, bit for bit (both are the exact product rounded once)."""
    h = mix64(key + (np.uint64(counter) + np.uint64(1)) * GAMMA)
    m0 = np.float64(2 * np.int64(h & _BITS21) + _CENTRE)
    m1 = np.float64(2 * np.int64((h >> _SH21) & _BITS21) + _CENTRE)
    m2 = np.float64(2 * np.int64((h >> _SH42) & _BITS21) + _CENTRE)
    return m0, m1, m2


@numba.njit(cache=True, inline="always")
def cell_hash(ix, iy, iz):
    """Hash of a cell: its three indices packed into 63 bits, then mixed (still unique per cell)."""
    packed = np.uint64(ix + CELL_OFFSET) | (np.uint64(iy + CELL_OFFSET) << _SH21) | (np.uint64(iz + CELL_OFFSET) << _SH42)
    return mix64(packed)
