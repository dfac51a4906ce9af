"""Stimulus for the lock-step co-simulation of the controller core: one generator of short
segments (start registers, configuration, counters, Tc strobes and targets), driven either
by hypothesis (tests/rtl/test_core.py, with shrinking) or by a seeded ``random.Random``
(``tools/rtl.py cosim``), as :mod:`firmware_model.rtl.traj_stim` does for the trajectory unit.

``draw(lo, hi)`` gives an integer in [lo, hi]; the choices lean toward what breaks fixed
point: PID gains 0x8000 / 0x18000 (rounding ties), counters and set-points at the 2^31
wrap, set-point errors that saturate DCOUNT, integrators at their clamp, PWM saturation,
yaw at the 2^32 wrap and on the phase tie, poses at the POS limits, targets far beyond
d_max, small ΔΘmax (clamp active), saturated arcsine, event counters about to wrap.
Trajectory constants (wheel 2's equal to wheel 1's, a little off or anything) come from
:mod:`~firmware_model.rtl.traj_stim`'s ranges (inside what profile validation admits, where
the model's int64 arithmetic is exact); Tc strobes fall on every 1st to 5th Ts tick, so a
segment has several law steps; a third of the segments move the wheels a few counts a tick,
so that targets near the pen estimate are reached without the d_max rule.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from firmware_model import params as P
from firmware_model.ctrl_layout import (
    CS_DFILT,
    CS_DOMEGA,
    CS_DS,
    CS_DT,
    CS_DX,
    CS_DY,
    CS_ENC,
    CS_FLAGS,
    CS_INTEG,
    CS_N_CLAMP,
    CS_N_DMAX,
    CS_ODO_PREV,
    CS_PREV,
    CS_PWM,
    CS_PX,
    CS_PY,
    CS_SIZE,
    CS_SP,
    CS_TH,
    CS_XB,
    CS_YB,
)
from firmware_model.fixedpoint import wrap_s
from firmware_model.luts import cos_angle, sin_angle
from firmware_model.qformats import GAIN, K_DS, K_DT, K_WC, SPEED
from firmware_model.rtl.traj_stim import (
    D_POS_MAX,
    DMAX_MAX,
    INV_D_MAX,
    K_SC_MAX,
    WSTEP_MAX,
    Draw,
    _const,
    _delta,
    _edge,
    wheel2,
)

_GAIN_PICKS = (0, 1, 0x8000, 0x18000, 0x10000, GAIN.max_int)


def _gain(draw: Draw, paper: int) -> int:
    pick = draw(0, len(_GAIN_PICKS) + 1)
    if pick < len(_GAIN_PICKS):
        return _GAIN_PICKS[pick]
    return paper if pick == len(_GAIN_PICKS) else draw(0, GAIN.max_int)


def draw_params(draw: Draw, paper: NDArray[np.int64]) -> NDArray[np.int64]:
    """A configuration vector (``params.fixed_params`` layout) near or far from ``paper``."""
    ip = paper.copy()
    for i in (P.IP_KP, P.IP_KI, P.IP_KD):
        ip[i] = _gain(draw, int(paper[i]))
    ip[P.IP_DSHIFT] = draw(0, 8)
    for i, lo, hi in (
        (P.IP_K_DS, 0, K_DS.max_int),
        (P.IP_K_DT, 0, K_DT.max_int),
        (P.IP_K_SC, 0, K_SC_MAX),
        (P.IP_K_WC, 0, K_WC.max_int),
        (P.IP_INV_D, 0, INV_D_MAX),
        (P.IP_D_POS, 1, D_POS_MAX),
        (P.IP_DMAX, 1, DMAX_MAX),
        (P.IP_WSTEP, 1, WSTEP_MAX),
    ):
        ip[i] = _const(draw, int(paper[i]), lo, hi)
    k = {"k_ds": int(ip[P.IP_K_DS]), "k_dt": int(ip[P.IP_K_DT]), "k_sc": int(ip[P.IP_K_SC]),
         "k_wc": int(ip[P.IP_K_WC])}  # fmt: skip
    for name, v in wheel2(draw, k).items():
        ip[getattr(P, f"IP_{name.upper()}")] = v
    ip[P.IP_MIDPOINT] = draw(0, 1)
    return ip


def draw_segment(
    draw: Draw, ip: NDArray[np.int64], n: int
) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.int64], NDArray[np.int64]]:
    """``n`` Ts ticks for configuration ``ip``: (start state, enc (n, 2), traj (n,), target)."""
    imax, pmax = int(ip[P.IP_INTEG_MAX]), int(ip[P.IP_PWM_MAX])
    cs = np.zeros(CS_SIZE, dtype=np.int64)
    quiet = draw(0, 2) == 0  # a few counts a tick: the pen stays near the targets
    enc0 = [_edge(draw, 32, True), _edge(draw, 32, True)]
    for w in range(2):
        err = (draw(-3, 3), draw(-(1 << 23), 1 << 23), draw(-(1 << 31), (1 << 31) - 1))
        cs[CS_SP + w] = wrap_s(enc0[w] + err[draw(0, 2)], 32)
        cs[CS_PREV + w] = wrap_s(enc0[w] - _delta(draw), 32)
        odo = draw(-3, 3) if quiet else _delta(draw)
        cs[CS_ODO_PREV + w] = cs[CS_ENC + w] = wrap_s(enc0[w] - odo, 32)
        cs[CS_INTEG + w] = (imax, -imax, imax - 1, draw(-imax, imax))[draw(0, 3)]
        cs[CS_DFILT + w] = (draw(-(1 << 20), 1 << 20), draw(SPEED.min_int, SPEED.max_int))[
            draw(0, 1)
        ]
        cs[CS_PWM + w] = (pmax, -pmax, draw(-pmax, pmax))[draw(0, 2)]
        cs[CS_DT + w] = draw(-(1 << 23), (1 << 23) - 1)
    u32 = (1 << 32) - 1
    cs[CS_TH] = (draw(0, u32), u32 - draw(0, 1 << 16), (draw(0, 1 << 24) << 8) | 0x80)[draw(0, 2)]
    big = draw(0, 3) == 0
    for i in (CS_XB, CS_YB, CS_PX, CS_PY):
        cs[i] = _edge(draw, 32, True) if big else draw(-(1 << 28), 1 << 28)
    for i in (CS_DX, CS_DY, CS_DS):
        cs[i] = draw(-(1 << 25), (1 << 25) - 1)
    cs[CS_DOMEGA] = draw(-(1 << 30), 1 << 30)
    cs[CS_N_DMAX] = _edge(draw, 32, False)
    cs[CS_N_CLAMP] = _edge(draw, 32, False)
    cs[CS_FLAGS] = draw(0, 31)
    enc = np.zeros((n, 2), dtype=np.int64)
    traj = np.zeros(n, dtype=np.int64)
    target = np.zeros((n, 3), dtype=np.int64)
    # Targets around the start's pen estimate (eq. 3), within d_max or far beyond it.
    th, d_pos = int(cs[CS_TH]), int(ip[P.IP_D_POS])
    pen = (
        int(cs[CS_XB]) - (d_pos * cos_angle(th) >> 20),
        int(cs[CS_YB]) - (d_pos * sin_angle(th) >> 20),
    )
    every = draw(1, 5)
    now = list(enc0)
    for k in range(n):
        for w in range(2):
            step = draw(-3, 3) if quiet else _delta(draw) if draw(0, 3) == 0 else draw(-40, 40)
            now[w] = wrap_s(now[w] + step, 32)
        enc[k] = now
        if k % every == every - 1:
            traj[k] = 1
            reach = (1 << 12, 1 << 19, 1 << 22, 1 << 26, 1 << 31)[draw(0, 4)]
            for j, c in ((0, pen[0]), (1, pen[1])):
                target[k, j] = max(-(1 << 31), min((1 << 31) - 1, c + draw(-reach, reach)))
            target[k, 2] = int(draw(0, 7) != 0)
    return cs, enc, traj, target
