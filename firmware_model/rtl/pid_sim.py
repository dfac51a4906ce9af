"""Drive :class:`~firmware_model.rtl.pid.PidUnit` in Amaranth's simulator, update by update.

:class:`PidBench` keeps one simulator running and feeds it updates (an optional register load,
then a Ts strobe with both encoder counts and set-points); each update returns the unit's
registers as committed, after checking they change exactly L_PID cycles after the strobe and
not before.  :func:`model_registers` is the same update on the model (``ctrl_fixed.pid_step``).
"""

from __future__ import annotations

from collections.abc import Callable, Coroutine
from typing import Any, NamedTuple

import numpy as np
from amaranth.sim import Simulator
from numpy.typing import NDArray

from firmware_model import ctrl_fixed
from firmware_model.ctrl_layout import (
    CS_DFILT,
    CS_FLAGS,
    CS_INTEG,
    CS_PREV,
    CS_PWM,
    CS_SIZE,
    CS_SP,
    FLAG_PID,
)
from firmware_model.latency import L_PID
from firmware_model.params import (
    IP_DSHIFT,
    IP_INTEG_MAX,
    IP_KD,
    IP_KI,
    IP_KP,
    IP_PWM_MAX,
)
from firmware_model.rtl.pid import PidUnit

#: Register names, in the order of :class:`PidRegs`.
PID_REGISTERS = ("prev", "speed", "integ", "pwm")


class PidRegs(NamedTuple):
    """The PID's architectural registers: per wheel (w1, w2), and the sticky flag."""

    prev: tuple[int, int]
    speed: tuple[int, int]
    integ: tuple[int, int]
    pwm: tuple[int, int]
    flag: int


class PidUpdate(NamedTuple):
    """One Ts strobe: counters and set-points, optionally after loading ``load``."""

    enc: tuple[int, int]
    sp: tuple[int, int]
    load: PidRegs | None = None


def model_registers(cs: NDArray[np.int64]) -> PidRegs:
    """The PID registers of a model state ``cs``."""
    return PidRegs(
        prev=(int(cs[CS_PREV]), int(cs[CS_PREV + 1])),
        speed=(int(cs[CS_DFILT]), int(cs[CS_DFILT + 1])),
        integ=(int(cs[CS_INTEG]), int(cs[CS_INTEG + 1])),
        pwm=(int(cs[CS_PWM]), int(cs[CS_PWM + 1])),
        flag=1 if int(cs[CS_FLAGS]) & FLAG_PID else 0,
    )


def model_update(cs: NDArray[np.int64], ip: NDArray[np.int64], up: PidUpdate) -> PidRegs:
    """Apply ``up`` to the model state ``cs`` (in place) and return its PID registers."""
    if up.load is not None:
        for w in range(2):
            cs[CS_PREV + w] = up.load.prev[w]
            cs[CS_DFILT + w] = up.load.speed[w]
            cs[CS_INTEG + w] = up.load.integ[w]
            cs[CS_PWM + w] = up.load.pwm[w]
        cs[CS_FLAGS] = FLAG_PID if up.load.flag else 0
    cs[CS_SP] = up.sp[0]
    cs[CS_SP + 1] = up.sp[1]
    ctrl_fixed.pid_step(cs, ip, up.enc[0], up.enc[1])
    return model_registers(cs)


def configure(ctx: Any, unit: PidUnit, ip: NDArray[np.int64]) -> None:
    """Drive the configuration inputs from a ``params.fixed_params`` vector."""
    ctx.set(unit.kp, int(ip[IP_KP]))
    ctx.set(unit.ki, int(ip[IP_KI]))
    ctx.set(unit.kd, int(ip[IP_KD]))
    ctx.set(unit.pwm_max, int(ip[IP_PWM_MAX]))
    ctx.set(unit.integ_max, int(ip[IP_INTEG_MAX]))
    ctx.set(unit.dshift, int(ip[IP_DSHIFT]))


def read_registers(ctx: Any, unit: PidUnit) -> PidRegs:
    """The unit's architectural registers now."""

    def pair(sigs: list[Any]) -> tuple[int, int]:
        return int(ctx.get(sigs[0])), int(ctx.get(sigs[1]))

    return PidRegs(
        pair(unit.prev), pair(unit.speed), pair(unit.integ), pair(unit.pwm), ctx.get(unit.flag)
    )


async def load_registers(ctx: Any, unit: PidUnit, regs: PidRegs) -> None:
    """Write ``regs`` through the verification load port (one cycle)."""
    for w in range(2):
        ctx.set(unit.load_prev[w], regs.prev[w])
        ctx.set(unit.load_speed[w], regs.speed[w])
        ctx.set(unit.load_integ[w], regs.integ[w])
        ctx.set(unit.load_pwm[w], regs.pwm[w])
    ctx.set(unit.load_flag, regs.flag)
    ctx.set(unit.load, 1)
    await ctx.tick()
    ctx.set(unit.load, 0)


async def strobe(ctx: Any, unit: PidUnit, enc: tuple[int, int], sp: tuple[int, int]) -> PidRegs:
    """One Ts strobe; returns the registers at strobe + L_PID, after checking that they still
    held their old values in cycle strobe + L_PID - 1 (they change at one edge only)."""
    before = read_registers(ctx, unit)
    for w in range(2):
        ctx.set(unit.enc[w], enc[w])
        ctx.set(unit.sp[w], sp[w])
    ctx.set(unit.strobe, 1)
    await ctx.tick()  # the strobe's edge: now in cycle c + 1
    ctx.set(unit.strobe, 0)
    await ctx.tick().repeat(L_PID - 2)
    if read_registers(ctx, unit) != before:
        raise AssertionError("PID registers changed before strobe + L_PID")
    await ctx.tick()
    return read_registers(ctx, unit)


class PidBench:
    """A running simulation of one :class:`PidUnit` configured by ``ip``."""

    def __init__(self, ip: NDArray[np.int64]) -> None:
        self.unit = PidUnit()
        self.ip = ip
        self._todo: list[PidUpdate] = []
        self._out: list[PidRegs] = []
        self._sim = Simulator(self.unit)
        self._sim.add_clock(1 / 50e6)
        self._sim.add_testbench(self._bench())
        self.cycles = 0

    def _bench(self) -> Callable[[Any], Coroutine[Any, Any, None]]:
        async def bench(ctx: Any) -> None:
            while True:
                configure(ctx, self.unit, self.ip)
                if not self._todo:
                    await ctx.tick()
                    continue
                up = self._todo.pop(0)
                if up.load is not None:
                    await load_registers(ctx, self.unit, up.load)
                self._out.append(await strobe(ctx, self.unit, up.enc, up.sp))

        return bench

    def run(self, updates: list[PidUpdate], ip: NDArray[np.int64] | None = None) -> list[PidRegs]:
        """Apply ``updates`` in order (configured by ``ip``, default: as before); the
        registers after each."""
        if ip is not None:
            self.ip = ip
        self._todo = list(updates)
        self._out = []
        n = len(updates)
        while len(self._out) < n:
            self._sim.advance()
        self.cycles += sum(L_PID + (up.load is not None) for up in updates)
        return self._out


def fresh_state() -> NDArray[np.int64]:
    """A zero model state for PID comparisons."""
    return np.zeros(CS_SIZE, dtype=np.int64)
