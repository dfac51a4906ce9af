"""Sine/cosine and arcsine lookup tables with linear interpolation, as the FPGA would hold them.

**Sine** (:func:`sin_angle`, :func:`cos_angle`): the ANGLE input (uint32 binary angle) is
rounded to a 24-bit PHASE; its top :data:`SIN_INDEX_BITS` bits address a full-wave ROM of
``2^12`` TRIG words ``round(sin(2π i / 2^12) · 2^20)`` and the low 12 bits interpolate linearly
to the next word (the ROM's second read port reads ``i + 1`` modulo 2^12).  Cosine is the sine of
the angle plus a quarter turn.

**Arcsine** (:func:`asin_unit`): the UNIT input (Q22) is split into sign and magnitude; the
magnitude's top bits address a ROM of ``2^10 + 1`` DANGLE words ``round(asin(i / 2^10) · 2^32
/ 2π)`` over ``[0, 1]`` and the low 12 bits interpolate.  Magnitudes ≥ 1.0 saturate to a quarter
turn (``2^30``); the sign is applied last (arcsine is odd), so the output never overflows.

Tables are generated deterministically by :func:`sin_table` and :func:`asin_table` (float64
at build time, round half up) and exported for ``$readmemh`` by tools/export_luts.py.  Error
bounds, checked exhaustively by tests/firmware/test_luts.py, are stated in docs/FIXED_POINT.md.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from firmware_model.fixedpoint import mul_s, rshift_round
from firmware_model.qformats import (
    ANGLE_BITS,
    P_LUT_ASIN,
    P_LUT_SIN,
    PHASE_BITS,
    TRIG_FRAC,
    UNIT_FRAC,
)

#: Sine ROM address bits (4096 words) and interpolation bits.
SIN_INDEX_BITS = 12
SIN_INTERP_BITS = PHASE_BITS - SIN_INDEX_BITS
#: Arcsine ROM address bits over [0, 1] (1025 words) and interpolation bits.
ASIN_INDEX_BITS = 10
ASIN_INTERP_BITS = UNIT_FRAC - ASIN_INDEX_BITS
#: Arcsine output at |x| >= 1: a quarter turn in DANGLE.
QUARTER_TURN = 1 << (ANGLE_BITS - 2)

_PHASE_SHIFT = ANGLE_BITS - PHASE_BITS
_SIN_MASK = (1 << SIN_INDEX_BITS) - 1
_UNIT_ONE = 1 << UNIT_FRAC


def _round_half_up(values: NDArray[np.float64]) -> NDArray[np.int64]:
    return np.floor(values + 0.5).astype(np.int64)


def sin_table() -> NDArray[np.int64]:
    """The sine ROM: ``2^12`` TRIG words of one full turn."""
    i = np.arange(1 << SIN_INDEX_BITS, dtype=np.float64)
    return _round_half_up(np.sin(2.0 * math.pi * i / (1 << SIN_INDEX_BITS)) * (1 << TRIG_FRAC))


def asin_table() -> NDArray[np.int64]:
    """The arcsine ROM: ``2^10 + 1`` DANGLE words for x = 0, 1/1024, …, 1."""
    x = np.arange((1 << ASIN_INDEX_BITS) + 1, dtype=np.float64) / (1 << ASIN_INDEX_BITS)
    return _round_half_up(np.arcsin(x) / (2.0 * math.pi) * 2.0**ANGLE_BITS)


SIN_ROM = sin_table()
ASIN_ROM = asin_table()


@njit(cache=True)
def sin_phase(phase: int) -> int:
    """Sine of a 24-bit PHASE, in TRIG (interpolated table)."""
    i = phase >> SIN_INTERP_BITS
    f = phase & ((1 << SIN_INTERP_BITS) - 1)
    a = SIN_ROM[i]
    b = SIN_ROM[(i + 1) & _SIN_MASK]
    return a + rshift_round(mul_s(b - a, f, P_LUT_SIN), SIN_INTERP_BITS)


@njit(cache=True)
def angle_to_phase(theta: int) -> int:
    """ANGLE (uint32) rounded to PHASE (uint24), wrapping at one turn."""
    return rshift_round(theta, _PHASE_SHIFT) & ((1 << PHASE_BITS) - 1)


@njit(cache=True)
def sin_angle(theta: int) -> int:
    """sin θ in TRIG for an ANGLE θ."""
    return sin_phase(angle_to_phase(theta))


@njit(cache=True)
def cos_angle(theta: int) -> int:
    """cos θ in TRIG for an ANGLE θ (sine a quarter turn later)."""
    return sin_phase(angle_to_phase((theta + QUARTER_TURN) & ((1 << ANGLE_BITS) - 1)))


@njit(cache=True)
def asin_unit(u: int) -> int:
    """arcsin u in DANGLE for a UNIT u; |u| >= 1 saturates to ± a quarter turn."""
    m = abs(u)
    if m >= _UNIT_ONE:
        y = QUARTER_TURN
    else:
        i = m >> ASIN_INTERP_BITS
        f = m & ((1 << ASIN_INTERP_BITS) - 1)
        a = ASIN_ROM[i]
        y = a + rshift_round(mul_s(ASIN_ROM[i + 1] - a, f, P_LUT_ASIN), ASIN_INTERP_BITS)
    return -y if u < 0 else y


@njit(cache=True)
def sin_phase_many(phases: NDArray[np.int64]) -> NDArray[np.int64]:
    """:func:`sin_phase` over an array (for exhaustive tests and tools)."""
    out = np.empty_like(phases)
    for k in range(phases.size):
        out[k] = sin_phase(phases[k])
    return out


@njit(cache=True)
def sin_angle_many(thetas: NDArray[np.int64]) -> NDArray[np.int64]:
    """:func:`sin_angle` over an array."""
    out = np.empty_like(thetas)
    for k in range(thetas.size):
        out[k] = sin_angle(thetas[k])
    return out


@njit(cache=True)
def cos_angle_many(thetas: NDArray[np.int64]) -> NDArray[np.int64]:
    """:func:`cos_angle` over an array."""
    out = np.empty_like(thetas)
    for k in range(thetas.size):
        out[k] = cos_angle(thetas[k])
    return out


@njit(cache=True)
def asin_unit_many(us: NDArray[np.int64]) -> NDArray[np.int64]:
    """:func:`asin_unit` over an array."""
    out = np.empty_like(us)
    for k in range(us.size):
        out[k] = asin_unit(us[k])
    return out
