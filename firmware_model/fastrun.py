"""The device core's strobe loop in one jitted kernel, for stretches where no event can happen.

:meth:`firmware_model.device.DeviceCore.run_until` steps the fixed-point device through
its Ts strobes here, many Tc ticks at a time, from any strobe (a tick may begin in one call
and end in the next, as the emulator's steps end wherever a host byte arrives), instead of
one Python-level pass per tick.  The kernel does exactly what the Python loop does at each of
those strobes (the same :func:`~firmware_model.ctrl_fixed.tick_run` strobes on the same
state, in the same order), so every register, plant state, pen sample and per-tick row is
bit-identical; it only runs strobes at which the Python loop would take the plain path:

* pen commands, pen-settle holds and contact changes are followed;
* a RUNNING device's Tc strobes outside a hold execute a point: the latched target, or else
  the next buffered one (an empty buffer, that is DONE or UNDERRUN, is left to the Python
  loop, which the kernel returns to); a stopped device's (PAUSED, IDLE, DONE, ESTOP, FAULT)
  only hold the set-points;
* the caller bounds the stretch so that the watchdog cannot expire within it.

Outputs go into preallocated arrays: the pen samples (one per Ts, as ``tick_run``'s path),
the per-tick rows of :data:`firmware_model.device.TICK_FIELDS` (when recording) and, for the
tracking error, the offset of the true pen from each reached point at the next tick.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numba import njit
from numpy.typing import NDArray

from firmware_model.ctrl_fixed import tick_run
from firmware_model.ctrl_layout import (
    CS_DT,
    CS_DX,
    CS_DY,
    CS_ENC,
    CS_FLAGS,
    CS_N_CLAMP,
    CS_N_DMAX,
    CS_PX,
    CS_PY,
    CS_SP,
    CS_TH,
)
from firmware_model.plant import PS_CONTACT, PS_YAW, encoder, pen_position, wheel_angle

#: numba's private ``_nrt`` option off: no reference counting in the kernel, whose inlined
#: per-Ts helpers would otherwise incref and decref their array arguments at every Ts (atomic
#: calls that cost as much as the plant); it allocates nothing, the caller passes ``none``.
_NO_NRT: dict[str, Any] = {"_nrt": False}
#: Columns of a row (the order of firmware_model.device.TICK_FIELDS).
N_FIELDS = 25
#: Slots of the kernel's state vector ``ks`` (-1 stands for None / no point).
KS_TARGET = 0  # the latched point
KS_PEN = 1  # servo command, 0/1
KS_CONTACT = 2  # pen on paper, 0/1
KS_CONTACT_AT = 3  # cycle of a pending contact change
KS_CONTACT_SINCE = 4  # cycle the present contact state began
KS_SETTLE = 5  # end of a pen-settle hold
KS_ERR_REF = 6  # the point reached at the last tick
KS_STATE = 7  # the state rows report (DeviceCore.status_state)
KS_EXEC = 8  # the executing index (the last point taken from the buffer)
KS_POPPED = 9  # out: points taken from the buffer
KS_N_ERR = 10  # out: error samples written
KS_N_CUTS = 11  # out: contact changes written
KS_TICKS = 12  # out: Tc strobes run
KS_ROWS = 13  # out: rows written
KS_SIZE = 14


@njit(cache=True, **_NO_NRT)
def run_ticks(
    n_max: int,
    c_start: int,
    tc: int,
    ts: int,
    settle: int,
    running: int,
    job_on: int,
    idle: int,
    ks: NDArray[np.int64],
    cs: NDArray[np.int64],
    ip: NDArray[np.int64],
    ps: NDArray[np.float64],
    fp: NDArray[np.float64],
    pre: NDArray[np.int64],
    job: NDArray[np.int64],
    job_mm: NDArray[np.float64],
    head: int,
    level: int,
    pos_per_mm: float,
    bam_per_rad: float,
    path: NDArray[np.float64],
    rows: NDArray[np.float64],
    errs: NDArray[np.float64],
    cuts: NDArray[np.int64],
    none: NDArray[np.int64],
) -> int:
    """Up to ``n_max`` Ts strobes from the strobe ``c_start`` (a Tc strobe or any strobe
    within a tick); returns how many ran.  ``job_on``: the device is RUNNING (``running`` is
    that state's number) and its Tc strobes execute points; else (PAUSED, IDLE, DONE, ESTOP,
    FAULT) they only hold the set-points, and they write rows unless the state ``ks[KS_STATE]``
    is ``idle``.

    ``job[i] = (x, y, pen)`` (POS, POS, 0/1) and ``job_mm[i]`` (mm) are point ``i`` of the
    job; the buffer holds points ``head .. head + level - 1``; ``ks`` (``KS_*``) carries the
    job-control state in and out; ``settle`` is the pen-settle time in cycles.  The kernel
    stops before a Tc strobe that needs a point when the buffer is empty (UNDERRUN or DONE).
    ``path`` gets the pen samples (x, y, contact) of every Ts strobe, ``rows`` (if it has
    any) one row per Tc strobe run, ``errs`` the true pen minus the reached point at the tick
    after, ``cuts`` the indices in ``path`` of the samples whose contact differs from the
    one before (at most one per tick touched); ``none`` is an empty (0, N_ARCH) int64 array
    (no register rows: the kernel allocates nothing).  A tick split over several calls runs
    exactly as in one: its Ts strobes are the same ``tick_run`` strobes, in order.
    """
    n_ts = tc // ts
    target = ks[KS_TARGET]
    pen_cmd = ks[KS_PEN]
    contact = ks[KS_CONTACT]
    contact_at = ks[KS_CONTACT_AT]
    settle_until = ks[KS_SETTLE]
    err_ref = ks[KS_ERR_REF]
    popped = 0
    n_err = 0
    n_cuts = 0
    record = rows.shape[0] > 0
    j = (c_start % tc) // ts  # the first strobe's place in its tick
    c = c_start - j * ts  # that tick's Tc strobe
    s = 0  # strobes run
    k = 0  # Tc strobes run
    n_rows = 0
    rowing = record and (job_on != 0 or ks[KS_STATE] != idle)
    while s < n_max:
        tick = j == 0
        point = -1
        x = y = yaw = w1 = w2 = 0.0
        if tick and job_on:
            # DeviceCore._select_point
            hold = settle_until >= 0 and c < settle_until
            if not hold:
                if target < 0 and popped == level:
                    break  # underrun or DONE: the Python loop's business
                settle_until = -1
                if target < 0:
                    target = head + popped
                    popped += 1
                    ks[KS_EXEC] = target
                    ks[KS_STATE] = running
                if job[target, 2] != pen_cmd:  # DeviceCore._command_pen
                    pen_cmd = job[target, 2]
                    contact_at = c + settle
                    if settle:
                        settle_until = c + settle
                        hold = True
                if not hold:
                    point = target
        if tick:
            # DeviceCore._traj_tick
            x, y = pen_position(ps, fp)
            if err_ref >= 0:
                errs[n_err, 0] = x - job_mm[err_ref, 0]
                errs[n_err, 1] = y - job_mm[err_ref, 1]
                n_err += 1
                err_ref = -1
            yaw = ps[PS_YAW]
            w1 = wheel_angle(ps, fp, 0)
            w2 = wheel_angle(ps, fp, 1)
            for i in range(cs.size):  # pre[:] = cs, which would need the NRT
                pre[i] = cs[i]
        tx = job[point, 0] if point >= 0 else 0
        ty = job[point, 1] if point >= 0 else 0
        control = 1 if point >= 0 else 0
        stop = min(n_ts, j + n_max - s)  # this call's last strobe in the tick, + 1
        # Ts strobes before a contact change run on the old contact (DeviceCore.run_until).
        split = n_ts
        if contact_at >= 0:
            split = min(n_ts, max(j, -(-(contact_at - c) // ts)))
        reached = 0
        row_contact = contact
        while j < stop:
            if j == split:
                if pen_cmd != contact and s > 0:
                    cuts[n_cuts] = s
                    n_cuts += 1
                contact = pen_cmd
                ks[KS_CONTACT_SINCE] = contact_at
                contact_at = -1
            end = min(stop, split if j < split else n_ts)
            cflag = 1.0 if contact else 0.0
            ps[PS_CONTACT] = cflag
            first = 1 if j == 0 else 0
            r = tick_run(end - j, cs, ip, ps, fp, path[s:], cflag, first, tx, ty, control, none)
            if first:
                reached = r
                row_contact = contact  # the row is the first run's (DeviceCore._traj_tick)
            s += end - j
            j = end
        if tick:
            if rowing:
                row = rows[n_rows]
                n_rows += 1
                row[0] = c
                row[1] = ks[KS_STATE]
                row[2] = ks[KS_EXEC]
                row[3] = control
                row[4] = reached
                row[5] = job_mm[point, 0] if point >= 0 else np.nan
                row[6] = job_mm[point, 1] if point >= 0 else np.nan
                row[7] = x
                row[8] = y
                row[9] = yaw
                row[10] = cs[CS_PX] / pos_per_mm
                row[11] = cs[CS_PY] / pos_per_mm
                row[12] = cs[CS_TH] / bam_per_rad
                row[13] = cs[CS_DX] / pos_per_mm if point >= 0 else 0.0
                row[14] = cs[CS_DY] / pos_per_mm if point >= 0 else 0.0
                row[15] = cs[CS_ENC]
                row[16] = cs[CS_ENC + 1]
                row[17] = cs[CS_SP]
                row[18] = cs[CS_SP + 1]
                row[19] = cs[CS_DT] if point >= 0 else 0.0
                row[20] = cs[CS_DT + 1] if point >= 0 else 0.0
                row[21] = w1
                row[22] = w2
                row[23] = pen_cmd
                row[24] = row_contact
            if point >= 0 and reached:
                err_ref = target
                target = -1
            k += 1
        if j == n_ts:
            j = 0
            c += tc
    ks[KS_TARGET] = target
    ks[KS_PEN] = pen_cmd
    ks[KS_CONTACT] = contact
    ks[KS_CONTACT_AT] = contact_at
    ks[KS_SETTLE] = settle_until
    ks[KS_ERR_REF] = err_ref
    ks[KS_POPPED] = popped
    ks[KS_N_ERR] = n_err
    ks[KS_N_CUTS] = n_cuts
    ks[KS_TICKS] = k
    ks[KS_ROWS] = n_rows
    return s


@njit(cache=True)
def status_regs(
    cs: NDArray[np.int64], seen: NDArray[np.int64], ps: NDArray[np.float64], fp: NDArray[np.float64]
) -> tuple[int, int, int, int, int, int, int, int, int, int]:
    """What a STATUS read sees, in one call: pen x, y (POS), theta (ANGLE), set-points 1 and 2,
    flags, d_max and clamp counts, encoder counters 1 and 2.  ``seen`` holds the trajectory
    unit's registers as the read sees them (``cs``, or their copy before a Tc strobe whose
    results are not committed yet); the flags and counters are read from ``cs`` and the plant."""
    return (
        seen[CS_PX],
        seen[CS_PY],
        seen[CS_TH],
        seen[CS_SP],
        seen[CS_SP + 1],
        cs[CS_FLAGS],
        seen[CS_N_DMAX],
        seen[CS_N_CLAMP],
        encoder(ps, fp, 0),
        encoder(ps, fp, 1),
    )
