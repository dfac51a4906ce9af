"""Stimulus for checking the trajectory unit against the model: one generator of
:class:`~firmware_model.rtl.traj_sim.TrajInputs`, driven either by hypothesis (tests, with
shrinking) or by a seeded ``random.Random`` (long runs in tools/).

The generator takes ``draw(lo, hi)``, an integer in ``[lo, hi]``, and biases its choices toward
what breaks fixed point: counters and set-points at the 2^31 wrap, yaw at the 2^32 wrap and on
the phase-rounding tie (low byte 0x80), gains of the form odd · 2^15 (every Δs and Δθ a rounding
tie), encoder deltas beyond DCOUNT, poses at the POS limits, targets far beyond d_max, small
ΔΘmax (clamp active), large 1/D (arcsine argument saturated) and large D (ΔS beyond DPOS).

Profile constants stay inside what profile validation admits (1 mm <= D <= 1000 mm, d_max <= 30 mm,
ΔΘmax < 2^22 counts, each constant inside its format, wheel 2's constants equal to wheel 1's,
a little off or anything, K_SC < 2^36 so that ΔS · K_SC + ΔΩ · K_WC
< 2^63): there the model's int64 arithmetic is exact, as the RTL's products are; the mix of
them (e.g. d_max against D) is free, so clamps and saturations a real profile never reaches
are exercised too.
"""

from __future__ import annotations

import random
from collections.abc import Callable

from firmware_model import params as P
from firmware_model.fixedpoint import wrap_s
from firmware_model.luts import cos_angle, sin_angle
from firmware_model.params import fixed_params
from firmware_model.profile import DEFAULT_PROFILE
from firmware_model.qformats import K_DS, K_DT, K_SC, K_WC, POS, PRODUCTS
from firmware_model.rtl.traj_sim import TrajInputs

#: ``draw(lo, hi)``: an integer in [lo, hi].
Draw = Callable[[int, int], int]

_PAPER = fixed_params(DEFAULT_PROFILE)
K_SC_MAX = min(K_SC.max_int, (1 << 36) - 1)
D_POS_MAX = 1000 * 1000 << POS.frac  # D <= 1000 mm
DMAX_MAX = 30 * 1000 << POS.frac  # d_max <= 30 mm
WSTEP_MAX = (1 << 22) - 1
#: 1/D at D = 1 mm, the smallest D validation admits: the bound the LAW_INV_D product's
#: declared width rests on (beyond it the model's product wraps and the RTL's does not).
INV_D_MAX = next(p.b_max for p in PRODUCTS if p.name == "LAW_INV_D")


def _edge(draw: Draw, bits: int, signed: bool) -> int:
    """Anywhere in the format, or near one of its ends or zero."""
    lo = -(1 << (bits - 1)) if signed else 0
    hi = (1 << (bits - 1)) - 1 if signed else (1 << bits) - 1
    near = draw(0, 1 << 12)
    return (
        draw(lo, hi),
        lo + near,
        hi - near,
        max(lo, min(hi, near - (1 << 11))),
    )[draw(0, 3)]


def _const(draw: Draw, paper: int, lo: int, hi: int) -> int:
    """The paper profile's constant, a nearby one, a rounding-tie one or anything in range."""
    pick = draw(0, 4)
    if pick == 0:
        return paper
    if pick == 1:
        return max(lo, min(hi, paper + draw(-(paper >> 2), paper >> 2)))
    if pick == 2:
        return max(lo, min(hi, (2 * draw(0, hi >> 16) + 1) << 15))
    return draw(lo, hi)


def _delta(draw: Draw) -> int:
    """An encoder increment: mostly a Tc's worth, sometimes beyond DCOUNT (s24)."""
    return (draw(-4096, 4096), draw(-(1 << 23), (1 << 23) - 1), draw(-(1 << 25), 1 << 25))[
        min(draw(0, 5), 2)
    ]


def _clamp32(x: int) -> int:
    return max(-(1 << 31), min((1 << 31) - 1, x))


def wheel2(draw: Draw, k: dict[str, int]) -> dict[str, int]:
    """Wheel 2's constants ``k_ds2 .. k_wc2``: wheel 1's ``k`` (equal radii), a radius a
    little off (each constant a few parts in 2^10 away) or anything in range."""
    his = {"k_ds": K_DS.max_int, "k_dt": K_DT.max_int, "k_sc": K_SC_MAX, "k_wc": K_WC.max_int}
    pick = draw(0, 3)
    out = {}
    for name, v in k.items():
        if pick == 0:
            w = draw(0, his[name])
        elif pick == 1:
            w = max(0, min(his[name], v + draw(-(v >> 8), v >> 8)))
        else:
            w = v
        out[f"{name}2"] = w
    return out


def draw_inputs(draw: Draw) -> TrajInputs:
    """One tick's inputs (see the module docstring for the biases)."""
    u32 = (1 << 32) - 1
    odo0, odo1 = _edge(draw, 32, True), _edge(draw, 32, True)
    th = (draw(0, u32), draw(0, 1 << 16), u32 - draw(0, 1 << 16), (draw(0, 1 << 24) << 8) | 0x80)[
        draw(0, 3)
    ]
    big_pose = draw(0, 5) == 0
    xb = _edge(draw, 32, True) if big_pose else draw(-(1 << 28), 1 << 28)
    yb = _edge(draw, 32, True) if big_pose else draw(-(1 << 28), 1 << 28)
    # Target around the pen estimate of eq. (3) at θ (within d_max, or far beyond).
    reach = (1 << 12, 1 << 19, 1 << 22, 1 << 26, 1 << 31)[draw(0, 4)]
    d_pos = _const(draw, int(_PAPER[P.IP_D_POS]), 1, D_POS_MAX)
    k = {
        name: _const(draw, int(_PAPER[index]), 0, hi)
        for name, index, hi in (
            ("k_ds", P.IP_K_DS, K_DS.max_int),
            ("k_dt", P.IP_K_DT, K_DT.max_int),
            ("k_sc", P.IP_K_SC, K_SC_MAX),
            ("k_wc", P.IP_K_WC, K_WC.max_int),
        )
    }
    return TrajInputs(
        enc0=wrap_s(odo0 + _delta(draw), 32),
        enc1=wrap_s(odo1 + _delta(draw), 32),
        odo0=odo0,
        odo1=odo1,
        xb=xb,
        yb=yb,
        th=th,
        sp0=_edge(draw, 32, True),
        sp1=_edge(draw, 32, True),
        tx=_clamp32(xb - (d_pos * cos_angle(th) >> 20) + draw(-reach, reach)),
        ty=_clamp32(yb - (d_pos * sin_angle(th) >> 20) + draw(-reach, reach)),
        n_dmax=_edge(draw, 32, False),
        n_clamp=_edge(draw, 32, False),
        **k,
        **wheel2(draw, k),
        inv_d=_const(draw, int(_PAPER[P.IP_INV_D]), 0, INV_D_MAX),
        d_pos=d_pos,
        dmax=_const(draw, int(_PAPER[P.IP_DMAX]), 1, DMAX_MAX),
        wstep=_const(draw, int(_PAPER[P.IP_WSTEP]), 1, WSTEP_MAX),
        control=int(draw(0, 7) != 0),
        midpoint=draw(0, 1),
        flags_in=draw(0, 31),
    )


def random_inputs(seed: int, n: int) -> list[TrajInputs]:
    """``n`` ticks of :func:`draw_inputs` from ``random.Random(seed)`` (deterministic)."""
    rng = random.Random(seed)
    return [draw_inputs(rng.randint) for _ in range(n)]
