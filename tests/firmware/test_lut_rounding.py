"""The lookup tables' rounding, exactly: ROM words, ANGLE -> PHASE rounding and the round half
up of both interpolations, against integer computations written here from docs/FIXED_POINT.md
(Python's ``math`` for the ROM words, exact integer floor division for the interpolation).

An error bound alone would let a rounding-mode change through (floor instead of round half up
in the sine interpolation still stays under 2 LSB); these compare every output word."""

from __future__ import annotations

import math

import numpy as np

from firmware_model import luts

SIN_WORDS = 1 << 12  # sine ROM words over one turn
ASIN_WORDS = (1 << 10) + 1  # arcsine ROM words over [0, 1]
INTERP = 12  # low bits that interpolate, both tables
HALF = 1 << (INTERP - 1)


def expected_sin_rom() -> list[int]:
    return [
        math.floor(math.sin(2 * math.pi * i / SIN_WORDS) * 2**20 + 0.5) for i in range(SIN_WORDS)
    ]


def expected_asin_rom() -> list[int]:
    return [
        math.floor(math.asin(i / 1024) / (2 * math.pi) * 2**32 + 0.5) for i in range(ASIN_WORDS)
    ]


def interpolate(a: np.ndarray, b: np.ndarray, f: np.ndarray) -> np.ndarray:
    """a + (b - a)·f / 2^12 rounded half up, i.e. floor(x + 1/2) by exact integer division."""
    return a + ((b - a) * f + HALF) // (1 << INTERP)


def test_rom_words_are_round_half_up_of_the_exact_function() -> None:
    assert luts.SIN_ROM.tolist() == expected_sin_rom()
    assert luts.ASIN_ROM.tolist() == expected_asin_rom()


def test_angle_is_rounded_half_up_to_phase_and_wraps() -> None:
    rng = np.random.default_rng(14)
    edges = [0, 127, 128, 255, 256, 383, 384, 2**31 - 129, 2**31 - 128, 2**32 - 129, 2**32 - 128]
    theta = np.concatenate([np.array(edges), rng.integers(0, 2**32, 1 << 14)]).astype(np.int64)
    phase = ((theta + 128) // 256) % (1 << 24)
    assert np.array_equal(luts.sin_angle_many(theta), luts.sin_phase_many(phase))
    quarter = ((theta + 2**30) % 2**32 + 128) // 256 % (1 << 24)
    assert np.array_equal(luts.cos_angle_many(theta), luts.sin_phase_many(quarter))


def test_arcsine_interpolation_rounds_half_up_and_saturates() -> None:
    rom = np.array(expected_asin_rom(), dtype=np.int64)
    m = np.arange(0, 1 << 22, dtype=np.int64)  # every magnitude below 1.0 (UNIT Q22)
    i, f = m // (1 << INTERP), m % (1 << INTERP)
    want = interpolate(rom[i], rom[i + 1], f)
    assert np.array_equal(luts.asin_unit_many(m), want)
    assert np.array_equal(luts.asin_unit_many(-m), -want)  # the sign is applied last
    over = np.array([1 << 22, (1 << 22) + 1, (1 << 23) - 1], dtype=np.int64)
    assert luts.asin_unit_many(over).tolist() == [1 << 30] * 3
    assert luts.asin_unit_many(-over - 1).tolist() == [-(1 << 30)] * 3


def test_sine_interpolation_rounds_half_up_for_every_phase() -> None:
    rom = np.array(expected_sin_rom(), dtype=np.int64)
    ties_up = ties_down = 0
    chunk = 1 << 21
    for start in range(0, 1 << 24, chunk):
        phase = np.arange(start, start + chunk, dtype=np.int64)
        i, f = phase // (1 << INTERP), phase % (1 << INTERP)
        a, b = rom[i], rom[(i + 1) % SIN_WORDS]
        want = interpolate(a, b, f)
        got = luts.sin_phase_many(phase)
        assert np.array_equal(got, want), int(np.flatnonzero(got != want)[0]) + start
        tie = (b - a) * f % (1 << INTERP) == HALF
        ties_up += int(np.count_nonzero(tie & (b > a)))
        ties_down += int(np.count_nonzero(tie & (b < a)))
    # Exact ties exist on rising and falling slopes, so "half up" (toward +inf) was tested
    # against "half away from zero" and "half down" too, not only against floor.
    assert ties_up > 1000 and ties_down > 1000


def test_arcsine_saturation_never_reads_past_the_rom() -> None:
    # Pure Python (the kernels' own source, unjitted) raises IndexError where the jitted code
    # would silently read past the ROM: |u| = 1.0 exactly must take the saturation branch.
    edges = [0, 1, (1 << 22) - 1, 1 << 22, (1 << 22) + 1, (1 << 23) - 1]
    for u in edges + [-e for e in edges] + [-(1 << 23)]:
        assert luts.asin_unit.py_func(u) == luts.asin_unit_many(np.array([u]))[0]
