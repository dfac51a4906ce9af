"""Sine/cosine and arcsine tables: exhaustive error bounds over each table's input domain.

The documented bounds (docs/FIXED_POINT.md) are sine and cosine within 2 LSB of TRIG (2^-20)
and arcsine within 1e-4 rad for |x| <= 0.99, saturating at a quarter turn, without overflow, as
x -> ±1.  The assertions below are regression margins just above the measured worst cases
(deterministic figures), so a change of rounding or table size shows; each test prints the worst
error it found (``pytest -s -k luts``).  tests/firmware/test_lut_rounding.py checks every word.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from firmware_model import luts
from firmware_model.qformats import ANGLE, DANGLE, PHASE, TRIG, UNIT

ROOT = Path(__file__).resolve().parents[2]
TWO_PI = 2.0 * math.pi
ONE = 1 << TRIG.frac
#: Worst sine/cosine error over all 2^24 phases: measured 1.274 LSB.
PHASE_MARGIN = 1.3
#: Any 32-bit angle: the phase bound plus the ANGLE -> PHASE rounding, at most half a PHASE LSB
#: times the steepest slope, 2^20 · 2π / 2^25 = 0.196 LSB (measured 1.300 over 2^20 angles).
ANGLE_MARGIN = 1.274 + 0.197
#: Worst arcsine error for |x| <= 0.99 over all 2^24 inputs: measured 4.052e-5 rad.
ASIN_MARGIN = 4.2e-5


def test_sine_exhaustive_over_phase() -> None:
    worst_sin = worst_cos = 0.0
    chunk = 1 << 21
    for start in range(0, 1 << PHASE.bits, chunk):
        phase = np.arange(start, start + chunk, dtype=np.int64)
        exact = TWO_PI * phase / 2.0**PHASE.bits
        s = luts.sin_phase_many(phase)
        c = luts.cos_angle_many(phase << (ANGLE.bits - PHASE.bits))
        worst_sin = max(worst_sin, float(np.abs(s - np.sin(exact) * ONE).max()))
        worst_cos = max(worst_cos, float(np.abs(c - np.cos(exact) * ONE).max()))
        assert np.abs(s).max() <= ONE and np.abs(c).max() <= ONE
    print(f"\nsine max error {worst_sin:.3f} LSB, cosine {worst_cos:.3f} LSB (all 2^24 phases)")
    assert worst_sin <= PHASE_MARGIN
    assert worst_cos <= PHASE_MARGIN


@given(st.lists(st.integers(0, 2**32 - 1), min_size=1, max_size=64))
def test_sine_and_cosine_of_any_angle(thetas: list[int]) -> None:
    t = np.array(thetas, dtype=np.int64)
    exact = TWO_PI * t / 2.0**32
    assert np.abs(luts.sin_angle_many(t) - np.sin(exact) * ONE).max() <= ANGLE_MARGIN
    assert np.abs(luts.cos_angle_many(t) - np.cos(exact) * ONE).max() <= ANGLE_MARGIN


def test_sine_many_random_angles() -> None:
    t = np.random.default_rng(7).integers(0, 2**32, 1 << 20, dtype=np.int64)
    err = np.abs(luts.sin_angle_many(t) - np.sin(TWO_PI * t / 2.0**32) * ONE).max()
    print(f"\nsine max error {err:.3f} LSB over 2^20 random 32-bit angles")
    assert err <= ANGLE_MARGIN


def test_arcsine_exhaustive_over_unit() -> None:
    u = np.arange(UNIT.min_int, UNIT.max_int + 1, dtype=np.int64)
    out = luts.asin_unit_many(u)
    x = u / 2.0**UNIT.frac
    inside = np.abs(x) <= 0.99
    rad = out * (TWO_PI / 2.0**32)
    err = float(np.abs(rad[inside] - np.arcsin(x[inside])).max())
    print(f"\narcsine max error {err:.3e} rad for |x| <= 0.99 (all 2^24 inputs)")
    assert err <= ASIN_MARGIN
    quarter = 1 << 30
    assert np.all(out[x >= 1.0] == quarter) and np.all(out[x <= -1.0] == -quarter)
    assert np.all(np.diff(out) >= 0)  # monotone, so it approaches ±1 without overshoot
    assert np.abs(out).max() == quarter and DANGLE.fits(int(np.abs(out).max()))
    pos = u >= 0
    neg_of_pos = luts.asin_unit_many(-u[pos])
    assert np.array_equal(neg_of_pos, -out[pos])


def test_tables_are_deterministic_and_exported(tmp_path: Path) -> None:
    assert np.array_equal(luts.sin_table(), luts.SIN_ROM)
    assert np.array_equal(luts.asin_table(), luts.ASIN_ROM)
    sys.path.insert(0, str(ROOT / "tools"))
    try:
        import export_luts
    finally:
        sys.path.pop(0)
    first = export_luts.export(tmp_path / "a")
    second = export_luts.export(tmp_path / "b")
    assert first == second
    for name, table, bits in (
        ("sin_rom.hex", luts.SIN_ROM, TRIG.bits),
        ("asin_rom.hex", luts.ASIN_ROM, DANGLE.bits),
    ):
        lines = (tmp_path / "a" / name).read_text().splitlines()
        words = [int(w, 16) for w in lines if not w.startswith("//")]
        signed = [w - (1 << bits) if w >= 1 << (bits - 1) else w for w in words]
        assert signed == table.tolist()
