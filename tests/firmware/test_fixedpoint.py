"""Verilog-like helpers against exact integer arithmetic, and the Q-format declarations."""

from __future__ import annotations

from fractions import Fraction
from pathlib import Path

from hypothesis import given
from hypothesis import strategies as st

from firmware_model import fixedpoint as fx
from firmware_model.qformats import FORMATS, markdown_table

ROOT = Path(__file__).resolve().parents[2]
I62 = st.integers(-(2**61), 2**61)
WIDTH = st.integers(2, 60)


@given(I62, WIDTH)
def test_wrap_keeps_low_bits(x: int, bits: int) -> None:
    u = fx.wrap_u(x, bits)
    s = fx.wrap_s(x, bits)
    assert 0 <= u < 2**bits and u % 2**bits == x % 2**bits
    assert -(2 ** (bits - 1)) <= s < 2 ** (bits - 1) and (s - x) % 2**bits == 0


@given(I62, WIDTH)
def test_saturate_clamps(x: int, bits: int) -> None:
    hi, lo = 2 ** (bits - 1) - 1, -(2 ** (bits - 1))
    assert fx.sat_s(x, bits) == min(hi, max(lo, x))
    assert fx.ovf_s(x, bits) == (0 if lo <= x <= hi else 1)
    assert fx.sat_sym(x, hi) == min(hi, max(-hi, x))


@given(I62, st.integers(1, 40))
def test_shifts_and_rounding(x: int, n: int) -> None:
    exact = Fraction(x, 2**n)
    assert fx.asr(x, n) == exact.__floor__()
    assert fx.rshift_round(x, n) == (exact + Fraction(1, 2)).__floor__()  # round half up


@given(I62, st.integers(-(2**30), 2**30).filter(lambda b: b != 0))
def test_div_truncates_toward_zero(a: int, b: int) -> None:
    q = fx.div_trunc(a, b)
    assert q == int(Fraction(a, b))  # int() of a Fraction truncates toward zero
    assert abs(q * b) <= abs(a)


def test_rounding_ties_go_up() -> None:
    assert [fx.rshift_round(v, 1) for v in (-3, -1, 1, 3)] == [-1, 0, 1, 2]


def test_formats_declared_once_and_documented() -> None:
    names = [f.name for f in FORMATS]
    assert len(names) == len(set(names))
    doc = (ROOT / "docs" / "FIXED_POINT.md").read_text()
    table = doc.split("<!-- qformats table begin -->\n")[1].split("\n<!-- qformats table end -->")[
        0
    ]
    assert table == markdown_table()


def test_format_ranges() -> None:
    for f in FORMATS:
        assert f.fits(f.min_int) and f.fits(f.max_int)
        assert not f.fits(f.max_int + 1) and not f.fits(f.min_int - 1)
        assert f.max_int - f.min_int == 2**f.bits - 1
