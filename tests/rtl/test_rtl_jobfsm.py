"""JobControl (state machine + trajectory buffer + watchdog) against DeviceCore, every cycle.

The model runs its whole device (plant, PID, trajectory law) on a slow-clock profile (Ts = 20,
Tc = 400 cycles); the RTL gets the same commands in the same cycles and, from the model's tick
records, the trajectory law's ``reached`` answer (what the trajectory unit would give).  Every
cycle but the strobe cycle itself (the pop is in hand one cycle later), state, fault reason,
pen command, buffer level, next index, executing index and underrun count must agree, and
every EVENT must come in the same cycle with the same kind, reason and index.
"""

from __future__ import annotations

import random
from typing import Any

from amaranth import Elaboratable, Module

from firmware_model.device import TICK_FIELDS, DeviceCore
from firmware_model.profile import RobotProfile
from firmware_model.rtl.jobfsm import SEL_LATENCY, JobControl
from firmware_model.rtl.timebase import TimeBase
from protocol.errors import DeviceStateError
from protocol.messages import DeviceState, EventKind, FaultReason
from tests.rtl.simutil import simulate

U32 = 0xFFFF_FFFF
REACHED = TICK_FIELDS.index("reached")
CONTROL = TICK_FIELDS.index("control")
REF_X = TICK_FIELDS.index("ref_x")
REF_Y = TICK_FIELDS.index("ref_y")


class Harness(Elaboratable):
    def __init__(self, p: RobotProfile) -> None:
        self.tb = TimeBase(p.ts_cycles, p.tc_cycles)
        self.job = JobControl(p.buffer_capacity)

    def elaborate(self, platform: object) -> Module:
        m = Module()
        m.submodules.tb = self.tb
        m.submodules.job = self.job
        m.d.comb += [self.job.tc.eq(self.tb.tc), self.job.ts.eq(self.tb.ts)]
        return m


def run_lockstep(p: RobotProfile, seed: int, ticks: int, rate: float) -> dict[str, int]:
    """Lock-step run; commands arrive at random cycles (``rate`` per cycle).  Only cycles
    where something can happen are visited one by one (Ts strobes and the one after, the
    selection cycles after a Tc strobe, commands, batch pushes, ``reached``); the simulator
    runs the cycles between in one go."""
    rng = random.Random(seed)
    core = DeviceCore(p, record=True)
    dut = Harness(p)
    job = dut.job
    tc, ts = p.tc_cycles, p.ts_cycles
    stats = {"compared": 0, "law_steps": 0, "cmd_errors": 0}
    stats.update({k.name: 0 for k in EventKind})
    mismatches: list[Any] = []
    commands = (
        job.batch,
        job.pause,
        job.resume,
        job.estop,
        job.clear_fault,
        job.kick,
        job.buffer.push,
        job.buffer.mark,
    )

    def rtl_events(ctx: Any, t: int) -> list[tuple[int, int, int, int]]:
        out = []
        index = ctx.get(job.event_index) if ctx.get(job.event_index_valid) else -1
        if ctx.get(job.tick_event):
            out.append((ctx.get(job.tick_kind), FaultReason.NONE, index, t))
        if ctx.get(job.fault_event):
            out.append((ctx.get(job.fault_kind), ctx.get(job.fault_reason), index, t))
        return out

    def next_command(t: int) -> int:
        c = t + 1 + int(rng.expovariate(rate))
        while c % tc < 2 or c % tc > tc - 8:  # not busy, and a batch fits before the tick
            c += 1
        return c

    async def bench(ctx: Any) -> None:
        ctx.set(job.settle, p.cycles(p.pen_settle_ms))
        ctx.set(job.wd_timeout, p.cycles(p.watchdog_ms))
        script: list[tuple[str, Any]] = []  # batch pushes still to issue, one per cycle
        reached_at = -1
        rows = 0
        law: tuple[int, int, int] | None = None  # the model's last tick: control, x, y
        cmd_at = next_command(0)
        t = 0
        end = ticks * tc
        while t < end:
            core.run_until(t)
            recs = core.tick_records()
            if len(recs) > rows:
                rows = len(recs)
                row = recs[-1]
                if int(row[REACHED]):
                    reached_at = t + SEL_LATENCY + 1
                law = (0, 0, 0)
                if int(row[CONTROL]):
                    law = (1, round(row[REF_X] * 1000), round(row[REF_Y] * 1000))
            elif t % tc == 0 and t:
                law = (0, 0, 0)  # IDLE: odometry only, no row
            ctx.set(job.reached, t == reached_at)
            error_expected = None
            if script:
                kind, arg = script.pop(0)
                if kind == "push":
                    idx, x, y, pen = arg
                    for sig, v in (
                        (job.buffer.push, 1),
                        (job.buffer.push_index, idx & U32),
                        (job.buffer.push_x, x << 8),
                        (job.buffer.push_y, y << 8),
                        (job.buffer.push_pen, pen),
                    ):
                        ctx.set(sig, v)
                else:
                    ctx.set(job.buffer.mark, 1)
                    ctx.set(job.buffer.mark_index, arg & U32)
            elif t >= cmd_at:
                cmd_at = next_command(t)
                state = core.state
                r = rng.random()
                if rng.random() < 0.1:  # any command in any state (errors included)
                    name = rng.choice(("batch", "kick", "pause", "resume", "estop", "clear_fault"))
                elif state in (DeviceState.ESTOP, DeviceState.FAULT):
                    name = "clear_fault"
                elif state is DeviceState.PAUSED:
                    name = "resume" if r < 0.5 else "kick"
                elif state is DeviceState.RUNNING:
                    name = (
                        "batch"
                        if r < 0.6
                        else "kick"
                        if r < 0.9
                        else "pause"
                        if r < 0.97
                        else "estop"
                    )
                else:
                    name = "batch"
                if name == "batch":  # TRAJECTORY_BATCH: mostly the next points
                    nxt = core.status().next_index
                    if core.state in (DeviceState.IDLE, DeviceState.DONE) and rng.random() < 0.8:
                        first = 0
                    else:
                        first = max(0, nxt + rng.choice((-1, 0, 0, 0, 1)))
                    pts = [
                        (rng.randrange(-3000, 3000), rng.randrange(-3000, 3000), rng.random() < 0.9)
                        for _ in range(rng.randint(0, 2))
                    ]
                    eoj = rng.random() < 0.25
                    ctx.set(job.batch, 1)
                    ctx.set(job.batch_first, first & U32)
                    try:
                        core.push_points(first, pts, eoj)
                        error_expected = False
                    except DeviceStateError:
                        error_expected = True
                    if ctx.get(job.batch_ok):
                        script += [("push", (first + i, *pt)) for i, pt in enumerate(pts)]
                        if eoj:
                            script.append(("mark", first + len(pts) - 1))
                elif name == "kick":
                    ctx.set(job.kick, 1)
                    core.kick_watchdog()
                else:
                    ctx.set(getattr(job, name), 1)
                    try:
                        getattr(core, name)()
                        error_expected = False
                    except DeviceStateError:
                        error_expected = True
            if error_expected is not None:
                stats["cmd_errors"] += error_expected
                if bool(ctx.get(job.cmd_error)) != error_expected:
                    mismatches.append((t, "cmd_error", error_expected))
            await ctx.tick()
            for sig in commands:
                ctx.set(sig, 0)
            ctx.set(job.reached, 0)
            model_events = [
                (int(e.kind), int(e.reason), e.index, e.cycle) for e in core.pop_events()
            ]
            for e in model_events:
                stats[EventKind(e[0]).name] += 1
            got = rtl_events(ctx, t)
            if got != model_events:
                mismatches.append((t, "events", got, model_events))
            if t % tc == SEL_LATENCY - 1 and law is not None:  # law_valid is up after this edge
                control = ctx.get(job.law_control)
                rtl_law = (control, ctx.get(job.law_x) >> 8, ctx.get(job.law_y) >> 8)
                stats["law_steps"] += law[0]
                if not ctx.get(job.law_valid) or (rtl_law if control else (0, 0, 0)) != (
                    law if law[0] else (0, 0, 0)
                ):
                    mismatches.append((t, "law", rtl_law, law))
            if t % tc != 0 and not script:  # the pop, or a batch's pushes, still in flight
                st = core.status()
                state = ctx.get(job.state)
                if state == DeviceState.RUNNING and ctx.get(job.underrun):
                    state = DeviceState.UNDERRUN
                regs = (
                    state,
                    ctx.get(job.fault),
                    bool(ctx.get(job.pen_cmd)),
                    ctx.get(job.buffer.level),
                    ctx.get(job.buffer.next_index),
                    ctx.get(job.executing) if ctx.get(job.exec_valid) else -1,
                    ctx.get(job.underruns),
                )
                want = (
                    int(st.state),
                    int(st.fault_reason),
                    st.pen_down,
                    st.buffer_level,
                    st.next_index & U32,
                    st.executing_index,
                    st.underruns,
                )
                stats["compared"] += 1
                if regs != want:
                    mismatches.append((t, "regs", regs, want))
            if len(mismatches) > 5:
                return
            # jump to the next cycle where something can happen
            t += 1
            nxt = min(cmd_at, (t + ts - 1) // ts * ts, end)
            if script or reached_at >= t or t % tc <= SEL_LATENCY:
                nxt = t
            if nxt > t:
                await ctx.tick().repeat(nxt - t)
                t = nxt

    simulate(dut, bench)
    assert mismatches == []
    return stats


# Ts = 10, Tc = 200 cycles; a 4-point buffer fills; settle exactly 1 Tc (the boundary of
# "c < settle_until"); watchdog 5 Tc.
SMALL = RobotProfile(
    clock_hz=10_000, baud=600, buffer_capacity=4, watchdog_ms=100, pen_settle_ms=20
)


def test_lockstep_with_device_core() -> None:
    stats = run_lockstep(SMALL, seed=3, ticks=40, rate=1 / 300)
    # seed 3: every event kind, a refused command, law steps through pen-settle holds
    # (871 compared / 12 law steps since the model's latencies: a trip on a Tc strobe comes first)
    assert stats == {"compared": 871, "law_steps": 12, "cmd_errors": 1,
                     "DONE": 2, "UNDERRUN": 4, "WATCHDOG": 2, "FAULT": 3}  # fmt: skip


def test_lockstep_without_settle() -> None:
    stats = run_lockstep(SMALL.replace(pen_settle_ms=0), seed=3, ticks=25, rate=1 / 100)
    assert stats == {"compared": 577, "law_steps": 13, "cmd_errors": 0,
                     "DONE": 1, "UNDERRUN": 3, "WATCHDOG": 0, "FAULT": 5}  # fmt: skip
