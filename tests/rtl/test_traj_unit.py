"""The trajectory unit against ``ctrl_fixed.traj_tick``, register for register, tick by tick.

Hypothesis stimulus (firmware_model.rtl.traj_stim: rounding ties, the 2^31 and 2^32 wraps,
d_max rule and ΔΘmax clamp active, saturations) and a deterministic list of edge cases whose
coverage the test asserts on the model's own results.  Each tick also checks that ``done``
rises exactly TOTAL_CYCLES cycles after the strobe (run_traj_tick).
"""

from __future__ import annotations

import itertools
from dataclasses import replace
from pathlib import Path

from hypothesis import given, settings
from hypothesis import strategies as st

from firmware_model.ctrl_layout import FLAG_LAW, FLAG_ODOMETRY, FLAG_POSE
from firmware_model.luts import QUARTER_TURN
from firmware_model.rtl.traj_sim import TrajInputs, model_traj_tick, simulate
from firmware_model.rtl.traj_stim import (
    D_POS_MAX,
    DMAX_MAX,
    INV_D_MAX,
    K_SC_MAX,
    WSTEP_MAX,
    draw_inputs,
    random_inputs,
)
from firmware_model.rtl.traj_ucode import PROGRAM, TOTAL_CYCLES, op_cycles, schedule, schedule_table

#: OWNERS.md: trajectory results commit at the Tc strobe + L_TRAJ.
L_TRAJ = 1024


def mismatches(ticks: list[TrajInputs]) -> list[tuple[int, dict[str, tuple[int, int]]]]:
    """(tick, {register: (rtl, model)}) for every tick where the RTL and the model differ."""
    bad = []
    for k, (inp, out) in enumerate(zip(ticks, simulate(ticks), strict=True)):
        got, want = out.registers(), model_traj_tick(inp).registers()
        assert got.keys() == want.keys()
        diff = {name: (got[name], want[name]) for name in got if got[name] != want[name]}
        if diff:
            bad.append((k, diff))
    return bad


def test_schedule_is_static_and_inside_l_traj() -> None:
    slots = schedule()
    assert [s.last - s.first + 1 for s in slots] == [op_cycles(u.op) for u in PROGRAM]
    assert all(b.first == a.last + 1 for a, b in itertools.pairwise(slots))
    assert TOTAL_CYCLES == slots[-1].first + 1 <= L_TRAJ


@st.composite
def traj_inputs(draw: st.DrawFn) -> TrajInputs:
    return draw_inputs(lambda lo, hi: draw(st.integers(lo, hi)))


# ~0.3-0.6 s of simulation per tick under load: 2 examples of 6 ticks under the ci profile
# (long runs: tools/rtl_traj.py check --backend verilator).
@settings(settings.default, max_examples=max(2, settings.default.max_examples // 20))
@given(st.lists(traj_inputs(), min_size=6, max_size=6))
def test_random_ticks_match_model(ticks: list[TrajInputs]) -> None:
    assert mismatches(ticks) == []


def edge_cases() -> list[TrajInputs]:
    base = random_inputs(seed=12, n=1)[0]
    paper = replace(
        base,
        enc0=1000, enc1=900, odo0=0, odo1=0, xb=12_800_000, yb=0, th=0, sp0=0, sp1=0,
        tx=256 * 1000, ty=-256 * 300, n_dmax=7, n_clamp=3, k_ds=6588397, k_dt=1436096820,
        k_sc=5468522205, k_wc=25088000, inv_d=5497558, d_pos=12_800_000, dmax=512_000,
        wstep=17905, control=1, midpoint=1, flags_in=0,
        k_ds2=6588397, k_dt2=1436096820, k_sc2=5468522205, k_wc2=25088000,
    )  # fmt: skip
    near = replace(paper, tx=paper.xb - paper.d_pos + 3000, ty=-2000)  # within d_max
    return [
        paper,
        near,
        replace(paper, control=0),
        replace(paper, midpoint=0),
        # counters across the 2^31 wrap, yaw across 2^32, set-points wrapping
        replace(paper, enc0=-(1 << 31) + 5, odo0=(1 << 31) - 5, enc1=(1 << 31) - 3,
                odo1=-(1 << 31) + 4),
        replace(near, th=(1 << 32) - 50, enc0=5000, enc1=-5000, sp0=(1 << 31) - 10, sp1=-(1 << 31)),
        # rounding ties: gains odd · 2^15, yaw on the phase tie, counters wrapping u32
        replace(near, k_ds=3 << 15, k_dt=5 << 15, enc0=1001, enc1=900, th=0x12345680,
                n_dmax=(1 << 32) - 1, n_clamp=(1 << 32) - 1),
        # encoder delta beyond DCOUNT, pose at the POS limit
        replace(paper, enc0=1 << 24, xb=(1 << 31) - 100, yb=-(1 << 31) + 100),
        # clamp active: tiny ΔΘmax
        replace(near, wstep=3),
        # arcsine saturated (|u| >= 1), ΔS beyond DPOS, ΔΘ beyond DCOUNT
        replace(paper, inv_d=INV_D_MAX, dmax=DMAX_MAX, d_pos=D_POS_MAX, k_sc=K_SC_MAX,
                tx=1 << 30, ty=-(1 << 30), xb=1 << 30, yb=0, wstep=WSTEP_MAX),
        replace(paper, inv_d=INV_D_MAX, dmax=DMAX_MAX, tx=-(1 << 28), ty=1 << 29,
                th=3 << 29, flags_in=0b10001),
        # per-wheel radii: wheel 2's radius 0.5 % larger (K_DS, K_DT up; K_SC, K_WC down)
        replace(near, k_ds2=6621339, k_dt2=1443281302, k_sc2=5441316618, k_wc2=24963184,
                enc0=1001, enc1=-899),
    ]  # fmt: skip


def test_edge_cases_match_model_and_cover_what_they_claim() -> None:
    ticks = edge_cases()
    model = [model_traj_tick(t) for t in ticks]
    new_flags = [m.flags & ~t.flags_in for t, m in zip(ticks, model, strict=True)]
    assert any(f & FLAG_ODOMETRY for f in new_flags)
    assert any(f & FLAG_POSE for f in new_flags)
    assert any(f & FLAG_LAW for f in new_flags)
    assert any(m.law and m.reached for m in model)
    assert any(m.n_dmax != t.n_dmax for t, m in zip(ticks, model, strict=True))
    assert any(m.n_clamp != t.n_clamp for t, m in zip(ticks, model, strict=True))
    assert any(m.law and abs(m.domega) == QUARTER_TURN for m in model)
    assert any(m.n_dmax == 0 and t.n_dmax for t, m in zip(ticks, model, strict=True))
    assert any(
        t.k_ds2 != t.k_ds and t.k_sc2 != t.k_sc and m.law for t, m in zip(ticks, model, strict=True)
    )
    assert mismatches(ticks) == []


def test_docs_schedule_is_the_programs() -> None:
    doc = (Path(__file__).resolve().parents[2] / "docs" / "RTL.md").read_text()
    assert schedule_table() in doc
    assert f"cycle **{TOTAL_CYCLES}**" in doc
