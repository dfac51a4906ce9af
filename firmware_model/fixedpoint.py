"""Verilog-like integer helpers for the fixed-point datapath: wrap, saturate, shift, round, divide.

Every helper takes and returns plain integers (``int64`` inside jitted code).  Every product of
the datapath goes through :func:`mul_s` with its declared width (``qformats.PRODUCTS``, tabulated
in docs/FIXED_POINT.md); the declared operand bounds keep each product inside its width, so the
wrap never acts on a validated profile, and no width exceeds the 64-bit container.  Semantics:

* :func:`wrap_s`/:func:`wrap_u`: keep the low ``bits`` bits, as assigning to a ``reg signed
  [bits-1:0]`` / ``reg [bits-1:0]`` does.
* :func:`sat_s`, :func:`sat_sym`: clamp to a signed width / to ``±limit``.
* :func:`asr`: arithmetic shift right (``>>>`` on a signed value): rounds toward −∞.
* :func:`rshift_round`: the datapath's one rounding mode, *round half up*: add half an output
  LSB, then shift arithmetically (ties go toward +∞).
* :func:`div_trunc`: signed division that truncates toward zero, as Verilog ``/`` does.
* :func:`mul_s`: ``a * b`` into a signed ``bits``-bit product register (Verilog
  ``wire signed [bits-1:0] p = a * b``): the low ``bits`` bits of the exact product.
* :func:`ovf_s`: 1 if a value does not fit a signed width (feeds the sticky overflow flags).

The functions are ``numba.njit`` so jitted kernels inline them; with ``NUMBA_DISABLE_JIT=1``
they run as ordinary Python with identical results.
"""

from __future__ import annotations

from numba import njit


@njit(cache=True)
def wrap_u(x: int, bits: int) -> int:
    """Low ``bits`` bits of ``x``, unsigned."""
    return x & ((1 << bits) - 1)


@njit(cache=True)
def wrap_s(x: int, bits: int) -> int:
    """Low ``bits`` bits of ``x``, read as two's complement (``bits <= 64``)."""
    if bits >= 64:
        return x  # the 64-bit container itself
    half = 1 << (bits - 1)
    return ((x + half) & ((1 << bits) - 1)) - half


@njit(cache=True)
def sat_s(x: int, bits: int) -> int:
    """``x`` clamped to the range of a signed ``bits``-bit register."""
    hi = (1 << (bits - 1)) - 1
    lo = -(1 << (bits - 1))
    if x > hi:
        return hi
    if x < lo:
        return lo
    return x


@njit(cache=True)
def sat_sym(x: int, limit: int) -> int:
    """``x`` clamped to ``[-limit, limit]``."""
    if x > limit:
        return limit
    if x < -limit:
        return -limit
    return x


@njit(cache=True)
def ovf_s(x: int, bits: int) -> int:
    """1 if ``x`` does not fit a signed ``bits``-bit register, else 0."""
    if x > (1 << (bits - 1)) - 1 or x < -(1 << (bits - 1)):
        return 1
    return 0


@njit(cache=True)
def asr(x: int, n: int) -> int:
    """Arithmetic shift right by ``n`` (floor division by 2^n)."""
    return x >> n


@njit(cache=True)
def rshift_round(x: int, n: int) -> int:
    """Shift right by ``n >= 1`` with round-half-up."""
    return (x + (1 << (n - 1))) >> n


@njit(cache=True)
def div_trunc(a: int, b: int) -> int:
    """``a / b`` truncated toward zero (``b != 0``), as Verilog signed division."""
    q = abs(a) // abs(b)
    if (a < 0) != (b < 0):
        return -q
    return q


@njit(cache=True)
def mul_s(a: int, b: int, bits: int) -> int:
    """``a * b`` wrapped to a signed ``bits``-bit product (``bits <= 64``)."""
    return wrap_s(a * b, bits)
