"""TrajectoryBuffer RTL against firmware_model.buffer.TrajectoryBuffer, every cycle, on random
pushes (in order, repeated, beyond a gap, into a full FIFO), end marks, pops, clears and
flushes; a pop runs before a command of the same cycle, as the model's tick does."""

from __future__ import annotations

import random
from typing import Any

from firmware_model.buffer import TrajectoryBuffer as ModelBuffer
from firmware_model.rtl.buffer import TrajectoryBuffer
from tests.rtl.simutil import simulate

U32 = 0xFFFF_FFFF


def test_buffer_random_ops_every_cycle() -> None:
    rng = random.Random(5)
    depth = 4
    dut = TrajectoryBuffer(depth)
    model: ModelBuffer[tuple[int, int, bool]] = ModelBuffer(depth)
    mismatches: list[Any] = []
    counts = {"taken": 0, "refused": 0, "popped": 0, "marks": 0, "complete": 0}

    async def bench(ctx: Any) -> None:
        for cycle in range(1500):
            pop = rng.random() < 0.3
            op = rng.random()
            push = op < 0.5
            mark = 0.5 <= op < 0.6
            clear = 0.6 <= op < 0.62
            flush = 0.62 <= op < 0.64
            index = model.next_index + rng.choice((-2, -1, 0, 0, 0, 0, 1))
            point = (
                rng.randrange(-(2**31), 2**31),
                rng.randrange(-(2**31), 2**31),
                rng.random() < 0.5,
            )
            mark_index = model.next_index + rng.choice((-2, -1, -1, 0))
            for sig, v in (
                (dut.pop, pop),
                (dut.push, push and index >= 0),
                (dut.push_index, index & U32),
                (dut.push_x, point[0]),
                (dut.push_y, point[1]),
                (dut.push_pen, point[2]),
                (dut.mark, mark),
                (dut.mark_index, mark_index & U32),
                (dut.clear, clear),
                (dut.flush, flush),
            ):
                ctx.set(sig, v)
            # the model: the pop (a tick) first, then the command
            popped = model.pop() if pop else None
            taken = ctx.get(dut.push_taken)
            if clear:
                model.clear()
            elif flush:
                model.flush()
            elif push and index >= 0:
                n = model.push(index, [point], False)
                if taken != n:
                    mismatches.append((cycle, "taken", taken, n))
                counts["taken" if n else "refused"] += 1
            elif mark:
                model.push(mark_index + 1, [], True)
                counts["marks"] += 1
            await ctx.tick()
            got = None
            if ctx.get(dut.pop_ok):  # the cycle after the pop
                point = (ctx.get(dut.pop_x), ctx.get(dut.pop_y), bool(ctx.get(dut.pop_pen)))
                got = (ctx.get(dut.pop_index), point)
            if got != popped:
                mismatches.append((cycle, "pop", got, popped))
            counts["popped"] += popped is not None
            regs = (
                ctx.get(dut.level),
                ctx.get(dut.free_slots),
                ctx.get(dut.next_index),
                bool(ctx.get(dut.job_complete)),
                ctx.get(dut.end_index) if ctx.get(dut.end_valid) else None,
            )
            want = (
                model.level,
                model.free_slots,
                model.next_index,
                model.job_complete,
                None if model.end_index is None else model.end_index & U32,
            )
            counts["complete"] += model.job_complete
            if regs != want:
                mismatches.append((cycle, "regs", regs, want))

    simulate(dut, bench)
    assert mismatches == []
    # seed 5: every case occurs often enough to matter
    assert counts == {"taken": 403, "refused": 348, "popped": 320, "marks": 141, "complete": 226}
