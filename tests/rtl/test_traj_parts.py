"""The trajectory engine's parts against the model's integer helpers: the write-back stage
(round half up incl. ties, wrap, checked saturation and its flag, UNIT saturation), the digit
multiplier (exact signed products) and the divider (truncation toward zero)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from amaranth import Elaboratable
from amaranth.sim import Simulator
from hypothesis import given, settings
from hypothesis import strategies as st

from firmware_model.fixedpoint import div_trunc, ovf_s, rshift_round, sat_s, sat_sym, wrap_s, wrap_u
from firmware_model.qformats import ACC_BITS
from firmware_model.rtl.traj_div import Divider
from firmware_model.rtl.traj_mul import DigitMultiplier
from firmware_model.rtl.traj_post import PostUnit
from firmware_model.rtl.traj_ucode import (
    ACC_WIDTH,
    CHECKS,
    DIV_QBITS,
    MUL_DIGIT,
    MUL_DIGITS,
    RF_WIDTH,
    ROUND_SHIFTS,
    WRAPS,
)

_FEW = settings(settings.default, max_examples=max(5, settings.default.max_examples // 8))


def run(dut: Elaboratable, bench: Callable[[Any], Any]) -> None:
    sim = Simulator(dut)
    sim.add_clock(1e-6)
    sim.add_testbench(bench)
    sim.run()


def load_and_step(dut: Divider, cases: list[tuple[int, int]], steps: int) -> list[int]:
    """Per case: operands on ``n``, ``d``, one ``load`` cycle, ``steps`` ``step`` cycles, ``q``."""
    got: list[int] = []

    async def bench(ctx) -> None:  # type: ignore[no-untyped-def]
        for a, b in cases:
            ctx.set(dut.n, a)
            ctx.set(dut.d, b)
            ctx.set(dut.load, 1)
            await ctx.tick()
            ctx.set(dut.load, 0)
            ctx.set(dut.step, 1)
            await ctx.tick().repeat(steps)
            ctx.set(dut.step, 0)
            got.append(ctx.get(dut.q))

    run(dut, bench)
    return got


def post_reference(x: int, rnd: int, preacc: int, wrap: int, chk: int) -> tuple[int, int]:
    ovf = 0
    if preacc and ovf_s(x, ACC_BITS):
        x, ovf = sat_s(x, ACC_BITS), 1
    n = ROUND_SHIFTS[rnd]
    y = rshift_round(x, n) if n else x
    if WRAPS[wrap] == "s32":
        y = wrap_s(y, 32)
    elif WRAPS[wrap] == "u32":
        y = wrap_u(y, 32)
    c = CHECKS[chk]
    if c == "unit":
        y = sat_sym(y, 1 << 22)
    elif c is not None:
        bits = int(c[1:])
        ovf |= ovf_s(y, bits)
        y = sat_s(y, bits)
    return y, ovf


@st.composite
def post_case(draw: st.DrawFn) -> tuple[int, int, int, int, int]:
    rnd = draw(st.integers(0, len(ROUND_SHIFTS) - 1))
    n = ROUND_SHIFTS[rnd]
    lim = 1 << 60
    x = draw(
        st.one_of(
            st.integers(-lim, lim),
            # exact ties: k 2^n + 2^(n-1)
            st.integers(-(lim >> max(n, 1)), lim >> max(n, 1)).map(
                lambda k: (k << n) + (1 << (n - 1)) if n else k
            ),
            st.integers(-(1 << 34), 1 << 34),
        )
    )
    wrap = draw(st.integers(0, len(WRAPS) - 1))
    # As in the micro-program, a result neither wrapped nor checked fits the 42-bit register
    # file: for |x| <= 2^60 that takes a shift of 20 or more.
    needs_chk = wrap == 0 and n < 20
    chk = draw(st.integers(1 if needs_chk else 0, len(CHECKS) - 1))
    return x, rnd, draw(st.integers(0, 1)), wrap, chk


@_FEW
@given(st.lists(post_case(), min_size=50, max_size=50))
def test_post_unit_matches_fixedpoint_helpers(cases: list[tuple[int, int, int, int, int]]) -> None:
    dut = PostUnit()
    got: list[tuple[int, int]] = []

    async def bench(ctx) -> None:  # type: ignore[no-untyped-def]
        for x, rnd, preacc, wrap, chk in cases:
            for sig, v in ((dut.x, x), (dut.rnd, rnd), (dut.preacc, preacc), (dut.wrap, wrap)):
                ctx.set(sig, v)
            ctx.set(dut.chk, chk)
            # Two pipeline registers: y and ovf follow x two cycles later.
            await ctx.tick().repeat(2)
            got.append((ctx.get(dut.y), ctx.get(dut.ovf)))

    run(dut, bench)
    assert got == [post_reference(*c) for c in cases]


_B = (1 << (MUL_DIGIT * MUL_DIGITS)) - 1
_A = 1 << (RF_WIDTH - 1)


@_FEW
@given(
    st.lists(
        st.tuples(
            st.one_of(st.integers(-_A, _A - 1), st.sampled_from([-_A, _A - 1, 0, -1])),
            st.one_of(st.integers(-_B, _B), st.sampled_from([-_B, _B, 0, 1, -1])),
        ),
        min_size=40,
        max_size=40,
    )
)
def test_digit_multiplier_is_exact(pairs: list[tuple[int, int]]) -> None:
    dut = DigitMultiplier(RF_WIDTH, MUL_DIGIT, MUL_DIGITS)
    got: list[int] = []

    async def bench(ctx) -> None:  # type: ignore[no-untyped-def]
        for a, b in pairs:
            ctx.set(dut.a, a)
            ctx.set(dut.b, b)
            await ctx.tick()  # magnitudes registered
            ctx.set(dut.go, 1)
            await ctx.tick()
            ctx.set(dut.go, 0)
            # Operands changed after go reach the magnitude registers after the last digit
            # (MUL_DIGITS = 2) and change nothing: the product is held.
            ctx.set(dut.a, -1)
            ctx.set(dut.b, -1)
            await ctx.tick().repeat(MUL_DIGITS)
            got.append(-ctx.get(dut.mag) if ctx.get(dut.neg) else ctx.get(dut.mag))

    run(dut, bench)
    assert got == [a * b for a, b in pairs]


@st.composite
def div_case(draw: st.DrawFn) -> tuple[int, int]:
    """``n = v · limit`` over ``d >= |v|`` (what the d_max rule and the clamp divide)."""
    d = draw(st.integers(1, (1 << 33) - 1))
    v = draw(st.one_of(st.integers(-d, d), st.sampled_from([d, -d, 0])))
    limit = draw(st.integers(0, (1 << DIV_QBITS) - 1))
    sign = draw(st.sampled_from([1, -1]))
    return v * limit * sign, d * sign


@_FEW
@given(st.lists(div_case(), min_size=20, max_size=20))
def test_divider_truncates_toward_zero(cases: list[tuple[int, int]]) -> None:
    dut = Divider(ACC_WIDTH, RF_WIDTH, DIV_QBITS)
    got = load_and_step(dut, cases, DIV_QBITS)
    assert got == [div_trunc(n, d) for n, d in cases]
