"""Verilog-like helpers against exact integer arithmetic, and the Q-format declarations."""

from __future__ import annotations

from fractions import Fraction
from pathlib import Path

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from firmware_model import ctrl_layout, latency, luts
from firmware_model import fixedpoint as fx
from firmware_model.params import IP_D_POS, IP_DMAX, IP_INV_D, IP_KD, fixed_params
from firmware_model.profile import RobotProfile
from firmware_model.qformats import (
    FORMATS,
    GAIN,
    PRODUCTS,
    markdown_products_table,
    markdown_table,
)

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


def _doc_section(name: str) -> str:
    doc = (ROOT / "docs" / "FIXED_POINT.md").read_text()
    return doc.split(f"<!-- {name} table begin -->\n")[1].split(f"\n<!-- {name} table end -->")[0]


def test_products_latencies_and_registers_are_documented() -> None:
    assert _doc_section("products") == markdown_products_table()
    assert _doc_section("latency") == latency.markdown_table()
    assert _doc_section("registers") == ctrl_layout.markdown_table()
    assert (latency.L_PID, latency.L_TRAJ) == (16, 1024)  # fixed decision of issue 12


def test_every_product_fits_its_declared_width() -> None:
    for p in PRODUCTS:
        assert p.max_abs <= 2 ** (p.bits - 1) - 1, p.name
        assert p.bits <= 64
    # Operand bounds that come from ROM contents.
    sin_rom, asin_rom = luts.SIN_ROM, luts.ASIN_ROM
    sin_diff = np.abs(np.diff(np.append(sin_rom, sin_rom[0]))).max()
    by_name = {p.name: p for p in PRODUCTS}
    assert sin_diff <= by_name["LUT_SIN"].a_max and np.abs(sin_rom).max() <= 2**20
    assert np.abs(np.diff(asin_rom)).max() <= by_name["LUT_ASIN"].a_max
    # Parameter-bounded operands: the largest configuration constants of validated profiles.
    edge = RobotProfile(d_mm=1000.0, d_max_mm=30.0, pid_kd=255.99998)
    ip = fixed_params(edge)
    assert ip[IP_DMAX] <= by_name["DMAX_SCALE"].b_max and ip[IP_D_POS] <= by_name["VERS_D"].a_max
    assert (
        fixed_params(RobotProfile(d_mm=1.0, d_max_mm=0.3))[IP_INV_D] == by_name["LAW_INV_D"].b_max
    )
    assert ip[IP_KD] == GAIN.max_int


@given(st.integers(-(2**40), 2**40), st.integers(-(2**22), 2**22), st.integers(2, 64))
def test_mul_s_keeps_the_low_bits_of_the_exact_product(a: int, b: int, bits: int) -> None:
    p = fx.mul_s(a, b, bits)
    assert (p - a * b) % 2**bits == 0 and -(2 ** (bits - 1)) <= p < 2 ** (bits - 1)
