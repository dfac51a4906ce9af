"""Quadrature counters, motor PWM and pen servo against the model's encoder and PWM quantisation."""

from __future__ import annotations

import random
from typing import Any

from firmware_model.plant import FP_V_PER_PWM, plant_params
from firmware_model.profile import DEFAULT_PROFILE
from firmware_model.rtl.pwm import PwmGenerator
from firmware_model.rtl.quadrature import QUAD_LATENCY, QuadratureCounter, gray_phase
from firmware_model.rtl.servo import PenServo
from tests.rtl.simutil import simulate


def s32(x: int) -> int:
    return (x + 2**31) % 2**32 - 2**31


def test_quadrature_follows_random_walk_through_wrap() -> None:
    """Every cycle, ``count`` equals the walk's count QUAD_LATENCY cycles earlier; snapshots
    at each Ts strobe; the walk starts just below 2^31 so the counter wraps like COUNT."""
    rng = random.Random(12)
    start = 2**31 - 40
    walk = [start]
    for _ in range(1500):  # hold each level 1..4 cycles, step -1/0/+1 (mostly forwards)
        walk.extend([walk[-1]] * rng.randint(0, 3))
        walk.append(walk[-1] + rng.choice((-1, 1, 1, 0)))
    ts_every = 37
    dut = QuadratureCounter()
    got: list[int] = []
    snaps: list[tuple[int, int]] = []

    async def bench(ctx: Any) -> None:
        ctx.set(dut.preset_value, s32(start))
        ctx.set(dut.preset, 1)
        await ctx.tick().repeat(QUAD_LATENCY + 1)  # pins settle at the start phase
        ctx.set(dut.preset, 0)
        for t, c in enumerate(walk):
            a, b = gray_phase(c)
            ctx.set(dut.a, a)
            ctx.set(dut.b, b)
            ctx.set(dut.ts, t % ts_every == 0)
            got.append(ctx.get(dut.count))
            await ctx.tick()
            if t % ts_every == 0:
                snaps.append((t, ctx.get(dut.snapshot)))
        assert not ctx.get(dut.missed)

    simulate(dut, bench)
    lag = QUAD_LATENCY
    assert got[lag:] == [s32(c) for c in walk[: len(walk) - lag]]
    assert max(walk) > 2**31  # the walk crossed the wrap
    assert all(v == s32(walk[max(0, t - lag)]) for t, v in snaps)


def test_quadrature_missed_edge_flag() -> None:
    dut = QuadratureCounter()

    async def bench(ctx: Any) -> None:
        for a, b in ((0, 0), (0, 1), (1, 0)):  # 01 -> 10 skips a phase
            ctx.set(dut.a, a)
            ctx.set(dut.b, b)
            await ctx.tick().repeat(2)
        await ctx.tick().repeat(QUAD_LATENCY)
        assert ctx.get(dut.missed) and ctx.get(dut.count) == 1

    simulate(dut, bench)


def test_pwm_exhaustive_small_and_model_voltage() -> None:
    """Each duty of a 7-step PWM (exhaustive) and a few of the paper's 2047: high cycles per
    period equal |duty|, so the mean voltage is the plant's ``pwm · supply / pwm_max``."""
    for pwm_max, duties in ((7, range(-7, 8)), (DEFAULT_PROFILE.pwm_max, (-1000, 2047))):
        dut = PwmGenerator(pwm_max)
        highs: dict[int, tuple[int, int, int]] = {}

        async def bench(ctx: Any, dut: Any = dut, duties: Any = duties, highs: Any = highs) -> None:
            for d in duties:
                ctx.set(dut.duty, d)
                ctx.set(dut.load, 1)
                await ctx.tick()
                ctx.set(dut.load, 0)
                while ctx.get(dut.phase) != 0:
                    await ctx.tick()
                n = n1 = n2 = 0
                for _ in range(dut.pwm_max):
                    n += ctx.get(dut.out)
                    n1 += ctx.get(dut.in1)
                    n2 += ctx.get(dut.in2)
                    await ctx.tick()
                highs[d] = (n, n1, n2)

        simulate(dut, bench)
        assert highs == {d: (abs(d), max(d, 0), max(-d, 0)) for d in duties}
    fp = plant_params(DEFAULT_PROFILE)
    for d, (_, n1, n2) in highs.items():  # mean bridge voltage against the plant's
        mean_v = DEFAULT_PROFILE.supply_v * (n1 - n2) / DEFAULT_PROFILE.pwm_max
        assert abs(mean_v - d * fp[FP_V_PER_PWM]) < 1e-12


def test_pen_servo_pulses() -> None:
    """Scaled timing (period 50, pulses 5 / 10): widths follow the command latched at each
    period start; a change mid-period waits for the next period."""
    dut = PenServo(50, 5, 10)
    command = [0] * 120 + [1] * 73 + [0] * 57 + [1] * 150
    pulses: list[int] = []

    async def bench(ctx: Any) -> None:
        width = 0
        for t, down in enumerate(command):
            ctx.set(dut.pen_down, down)
            if t % 50 == 0 and t:
                pulses.append(width)
                width = 0
            width += ctx.get(dut.pulse)
            await ctx.tick()

    simulate(dut, bench)
    # the command is latched at the end of each period (t = 49, 99, ...) for the next one
    expected = [5 if command[50 * k - 1] == 0 or k == 0 else 10 for k in range(len(pulses))]
    assert pulses == expected
    assert pulses == [5, 5, 5, 10, 5, 5, 10]
