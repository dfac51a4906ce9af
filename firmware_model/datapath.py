"""The controller datapath as a pure function: integer encoder counts in, registers out.

No plant, no clock: :func:`run_counts` runs the fixed-point PIDs at every Ts strobe and the
trajectory law and odometry at the Tc strobes, on encoder snapshots the caller supplies, and
returns every architectural register (:data:`firmware_model.ctrl_layout.ARCH_REGISTERS`)
after every strobe's commits (firmware_model.latency: the PID's at strobe + L_PID, the law's
at strobe + L_TRAJ, both before the next strobe).  It is the oracle the RTL co-simulation
(``firmware_model/rtl/cosim.py``) checks against, and it reproduces the device core's
:meth:`~firmware_model.device.DeviceCore.register_trace` from that trace's stimulus.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from firmware_model import ctrl_fixed
from firmware_model.ctrl_layout import ARCH_REGISTERS, CS_SIZE, N_ARCH

#: Export column of each register name.
COLUMN = {r.name: j for j, r in enumerate(ARCH_REGISTERS)}


def initial_state() -> NDArray[np.int64]:
    """An all-zero controller state (encoders, odometry and set-points at 0)."""
    return np.zeros(CS_SIZE, dtype=np.int64)


def run_counts(
    ip: NDArray[np.int64],
    enc: NDArray[np.int64],
    traj: NDArray[np.int64],
    target: NDArray[np.int64],
    cs: NDArray[np.int64] | None = None,
) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Strobes k = 0 .. n-1 on counters ``enc[k] = (wheel1, wheel2)`` (COUNT, s32).

    ``traj[k]`` marks Tc strobes; there the law runs toward ``target[k] = (tx, ty, control)``
    (POS, POS, 0/1).  ``ip`` is :func:`firmware_model.params.fixed_params` of a profile, ``cs``
    the state before strobe 0 (default :func:`initial_state`; it is not modified).  Returns
    the state after strobe n-1 and the (n, N_ARCH) register rows.
    """
    state = initial_state() if cs is None else cs.astype(np.int64).copy()
    enc = np.ascontiguousarray(enc, dtype=np.int64).reshape(-1, 2)
    n = len(enc)
    traj = np.ascontiguousarray(traj, dtype=np.int64).reshape(n)
    target = np.ascontiguousarray(target, dtype=np.int64).reshape(n, 3)
    regs = np.zeros((n, N_ARCH), dtype=np.int64)
    ctrl_fixed.pure_run(state, np.ascontiguousarray(ip, dtype=np.int64), enc, traj, target, regs)
    return state, regs
