"""The fixed-point helpers on every input of small widths, against Python-int definitions.

Hypothesis samples 40 cases over ±2^61 and rarely lands on an exact range edge; here every
x in [-2^(w+1), 2^(w+1)] for widths w = 2..7 is checked (about 500 values per width), plus
the 64-bit container's edges, so a comparison moved by one (``>`` → ``>=``, ``hi`` → ``hi +
1``) fails."""

from __future__ import annotations

import pytest

from firmware_model import fixedpoint as fx

I64_MIN, I64_MAX = -(2**63), 2**63 - 1
WIDTHS = range(2, 8)


def values(bits: int) -> range:
    return range(-(2 ** (bits + 1)), 2 ** (bits + 1) + 1)


@pytest.mark.parametrize("bits", WIDTHS)
def test_wrap_saturate_and_overflow_on_every_small_input(bits: int) -> None:
    lo, hi = -(2 ** (bits - 1)), 2 ** (bits - 1) - 1
    for x in values(bits):
        low = x % 2**bits  # Python's % is the mathematical residue
        assert fx.wrap_u(x, bits) == low
        assert fx.wrap_s(x, bits) == (low - 2**bits if low > hi else low)
        assert fx.sat_s(x, bits) == min(hi, max(lo, x))
        assert fx.ovf_s(x, bits) == (0 if lo <= x <= hi else 1)
        assert fx.sat_sym(x, hi) == min(hi, max(-hi, x))
        assert fx.mul_s(x, 3, bits) == (3 * x + 2 ** (bits - 1)) % 2**bits - 2 ** (bits - 1)


@pytest.mark.parametrize("n", range(1, 6))
def test_shifts_round_and_divide_on_every_small_input(n: int) -> None:
    for x in range(-70, 71):
        assert fx.asr(x, n) == x // 2**n  # floor
        assert fx.rshift_round(x, n) == (2 * x + 2**n) // 2 ** (n + 1)  # floor(x/2^n + 1/2)
    for a in range(-40, 41):
        for b in (-7, -2, -1, 1, 2, 7):
            q = abs(a) // abs(b)
            assert fx.div_trunc(a, b) == (q if (a < 0) == (b < 0) else -q)


def test_the_64_bit_container_edges() -> None:
    assert fx.wrap_s(I64_MIN, 64) == I64_MIN and fx.wrap_s(I64_MAX, 64) == I64_MAX
    assert fx.wrap_s(2**62, 63) == -(2**62)  # the largest width below the container
    assert fx.sat_s(I64_MAX, 63) == 2**62 - 1 and fx.sat_s(I64_MIN, 63) == -(2**62)
    assert fx.ovf_s(2**62, 63) == 1 and fx.ovf_s(2**62 - 1, 63) == 0
    assert fx.ovf_s(-(2**62), 63) == 0 and fx.ovf_s(-(2**62) - 1, 63) == 1
    assert fx.mul_s(2**31, 2**31, 64) == 2**62
    assert fx.mul_s(2**32, 2**31, 64) == I64_MIN  # 2^63 wraps to -2^63
