"""Python-level access to the trajectory unit: its register sets, the model it must match, and
a simulator driver.

* :class:`TrajInputs` / :class:`TrajOutputs`: one tick's inputs and results as plain integers,
  named as ``traj_ucode.INPUTS`` and ``traj.RESULTS``.
* :func:`model_traj_tick`: the same tick by ``ctrl_fixed.traj_tick`` (the oracle), called
  directly on these integers (the encoder counters enter through a plant state whose counters
  read exactly the given counts).
* :func:`run_traj_tick`: one tick of a :class:`~firmware_model.rtl.traj.TrajUnit` inside an
  Amaranth testbench (``async``), checking that ``done`` rises exactly at ``TOTAL_CYCLES``;
  :func:`simulate` runs a list of ticks in a fresh simulator.

Counters: the RTL keeps n_dmax and n_clamp as u32 (wrapping); the model's int64 counters agree
modulo 2^32, so :func:`model_traj_tick` reports them modulo 2^32.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import asdict, dataclass, fields
from typing import Any

import numpy as np
from amaranth.sim import Simulator

from firmware_model import ctrl_layout as L
from firmware_model import params as P
from firmware_model.ctrl_fixed import traj_tick
from firmware_model.plant import FP_SIZE, PS_PHASE1, PS_PHASE2, PS_SIZE
from firmware_model.rtl.traj import TrajUnit
from firmware_model.rtl.traj_ucode import TOTAL_CYCLES

#: Registers that hold results only when the law ran (``law`` = control = 1).
LAW_REGS = ("dx", "dy", "domega", "ds_law", "dt0", "dt1")


@dataclass(frozen=True)
class TrajInputs:
    """One tick's inputs: encoder snapshot, current registers, target, profile constants."""

    enc0: int
    enc1: int
    odo0: int
    odo1: int
    xb: int
    yb: int
    th: int
    sp0: int
    sp1: int
    tx: int
    ty: int
    n_dmax: int
    n_clamp: int
    k_ds: int
    k_dt: int
    k_sc: int
    k_wc: int
    inv_d: int
    d_pos: int
    dmax: int
    wstep: int
    k_ds2: int
    k_dt2: int
    k_sc2: int
    k_wc2: int
    control: int
    midpoint: int
    flags_in: int


@dataclass(frozen=True)
class TrajOutputs:
    """One tick's results (law registers meaningful only when ``law``)."""

    odo0: int
    odo1: int
    xb: int
    yb: int
    th: int
    px: int
    py: int
    dx: int
    dy: int
    domega: int
    ds_law: int
    dt0: int
    dt1: int
    sp0: int
    sp1: int
    n_dmax: int
    n_clamp: int
    flags: int
    reached: int
    law: int

    def registers(self) -> dict[str, int]:
        """The architectural registers this tick defines (the law ones only if ``law``)."""
        regs = asdict(self)
        if not self.law:
            for name in LAW_REGS:
                del regs[name]
        return regs


UNIT_INPUTS = tuple(f.name for f in fields(TrajInputs))[:-3]


def model_traj_tick(inp: TrajInputs) -> TrajOutputs:
    """``ctrl_fixed.traj_tick`` on ``inp`` (the RTL's oracle)."""
    cs = np.zeros(L.CS_SIZE, dtype=np.int64)
    ip = np.zeros(P.IP_SIZE, dtype=np.int64)
    ps = np.zeros(PS_SIZE, dtype=np.float64)
    fp = np.zeros(FP_SIZE, dtype=np.float64)
    # encoder() = floor(θm · counts_per_rad + phase) = phase with a zero plant state.
    ps[PS_PHASE1], ps[PS_PHASE2] = float(inp.enc0), float(inp.enc1)
    cs[L.CS_ODO_PREV], cs[L.CS_ODO_PREV + 1] = inp.odo0, inp.odo1
    cs[L.CS_XB], cs[L.CS_YB], cs[L.CS_TH] = inp.xb, inp.yb, inp.th
    cs[L.CS_SP], cs[L.CS_SP + 1] = inp.sp0, inp.sp1
    cs[L.CS_N_DMAX], cs[L.CS_N_CLAMP], cs[L.CS_FLAGS] = inp.n_dmax, inp.n_clamp, inp.flags_in
    for index, value in (
        (P.IP_K_DS, inp.k_ds),
        (P.IP_K_DT, inp.k_dt),
        (P.IP_K_SC, inp.k_sc),
        (P.IP_K_WC, inp.k_wc),
        (P.IP_INV_D, inp.inv_d),
        (P.IP_D_POS, inp.d_pos),
        (P.IP_DMAX, inp.dmax),
        (P.IP_WSTEP, inp.wstep),
        (P.IP_MIDPOINT, inp.midpoint),
        (P.IP_K_DS2, inp.k_ds2),
        (P.IP_K_DT2, inp.k_dt2),
        (P.IP_K_SC2, inp.k_sc2),
        (P.IP_K_WC2, inp.k_wc2),
    ):
        ip[index] = value
    reached = traj_tick(cs, ip, ps, fp, inp.tx, inp.ty, inp.control)
    c = [int(v) for v in cs]
    return TrajOutputs(
        odo0=c[L.CS_ODO_PREV],
        odo1=c[L.CS_ODO_PREV + 1],
        xb=c[L.CS_XB],
        yb=c[L.CS_YB],
        th=c[L.CS_TH],
        px=c[L.CS_PX],
        py=c[L.CS_PY],
        dx=c[L.CS_DX],
        dy=c[L.CS_DY],
        domega=c[L.CS_DOMEGA],
        ds_law=c[L.CS_DS],
        dt0=c[L.CS_DT],
        dt1=c[L.CS_DT + 1],
        sp0=c[L.CS_SP],
        sp1=c[L.CS_SP + 1],
        n_dmax=c[L.CS_N_DMAX] & 0xFFFFFFFF,
        n_clamp=c[L.CS_N_CLAMP] & 0xFFFFFFFF,
        flags=c[L.CS_FLAGS],
        reached=int(reached),
        law=int(inp.control),
    )


async def run_traj_tick(ctx: Any, unit: TrajUnit, inp: TrajInputs) -> TrajOutputs:
    """Drive one tick of ``unit`` from an Amaranth testbench context ``ctx``.

    Sets the inputs, strobes ``start`` for one cycle, waits exactly ``TOTAL_CYCLES`` clock
    edges (asserting that ``done`` rises at the last one and not before) and reads the results.
    """
    for name in UNIT_INPUTS:
        ctx.set(unit.inputs[name], getattr(inp, name))
    ctx.set(unit.control, inp.control)
    ctx.set(unit.midpoint, inp.midpoint)
    ctx.set(unit.flags_in, inp.flags_in)
    ctx.set(unit.start, 1)
    await ctx.tick()
    ctx.set(unit.start, 0)
    await ctx.tick().repeat(TOTAL_CYCLES - 2)
    if ctx.get(unit.done):
        raise AssertionError(f"done rose before cycle {TOTAL_CYCLES}")
    await ctx.tick()
    if not ctx.get(unit.done):
        raise AssertionError(f"done did not rise at cycle {TOTAL_CYCLES}")
    values = {name: ctx.get(sig) for name, sig in unit.outputs.items()}
    return TrajOutputs(
        **values,
        flags=ctx.get(unit.flags),
        reached=ctx.get(unit.reached),
        law=ctx.get(unit.law),
    )


def simulate(ticks: Iterable[TrajInputs]) -> list[TrajOutputs]:
    """Run ``ticks`` back to back on a fresh :class:`TrajUnit` in Amaranth's simulator."""
    unit = TrajUnit()
    todo = list(ticks)
    results: list[TrajOutputs] = []

    async def bench(ctx: Any) -> None:
        for inp in todo:
            results.append(await run_traj_tick(ctx, unit, inp))

    sim = Simulator(unit)
    sim.add_clock(1 / 50e6)
    sim.add_testbench(bench)
    sim.run()
    return results
