"""The tick latencies L_PID and L_TRAJ in the model: plant split, set-point commit, STATUS
reads and commands in the commit window, and the pure entry point against the device."""

from __future__ import annotations

import numpy as np

from firmware_model.ctrl_layout import CS_PWM, CS_SP, CS_XB
from firmware_model.datapath import COLUMN, initial_state, run_counts
from firmware_model.device import DeviceCore
from firmware_model.latency import L_TRAJ
from firmware_model.params import IP_D_POS, IP_KP, fixed_params
from firmware_model.plant import (
    PS_TH,
    new_plant_state,
    plant_params,
    plant_step,
    plant_step_latched,
)
from firmware_model.profile import DEFAULT_PROFILE
from firmware_model.reference import circle

P = DEFAULT_PROFILE
TC = P.tc_cycles
TS = P.ts_cycles
IP = fixed_params(P)
FP = plant_params(P)


def test_latched_step_holds_the_old_duty_for_l_pid_cycles() -> None:
    same, full, late = new_plant_state(0), new_plant_state(0), new_plant_state(0)
    plant_step_latched(same, FP, 800.0, -800.0, 800.0, -800.0)
    plant_step(full, FP, 800.0, -800.0)
    assert np.allclose(same, full, rtol=1e-12, atol=1e-15)  # two exact ZOH parts = one
    plant_step_latched(late, FP, 0.0, 0.0, 800.0, -800.0)
    lag = full[PS_TH] - late[PS_TH]
    assert 0 < lag < 1e-3 * full[PS_TH]  # 16 of 50 000 cycles later, at most 0.1 % behind


def _far_job() -> tuple[DeviceCore, int]:
    core = DeviceCore(P.replace(pen_settle_ms=0), record_registers=True)
    core.push_points(0, [(0, 0, False), (20_000, 0, False)], True)
    core.run_until(2 * TC - 1)
    return core, 2 * TC


def test_setpoints_commit_l_traj_cycles_after_the_tc_strobe() -> None:
    core, c = _far_job()
    before = core.status()
    core.run_until(c + L_TRAJ - 1)
    assert (core.status().setpoint1, core.status().x_um) == (before.setpoint1, before.x_um)
    core.run_until(c + L_TRAJ)
    assert core.status().setpoint1 != before.setpoint1


def test_estop_in_the_commit_window_cancels_the_pending_step() -> None:
    core, c = _far_job()
    before = core.status()
    core.run_until(c + 500)
    core.estop()
    core.run_until(c + L_TRAJ + 10)
    st = core.status()
    assert (st.x_um, st.y_um, st.theta_bam) == (before.x_um, before.y_um, before.theta_bam)
    assert (st.setpoint1, st.setpoint2) == (st.wheel1, st.wheel2)  # frozen, not stepped


def test_pid_at_a_tc_strobe_uses_the_previous_setpoints() -> None:
    n = 3 * 20
    enc = np.zeros((n, 2), dtype=np.int64)
    traj = np.zeros(n, dtype=np.int64)
    traj[::20] = 1
    target = np.zeros((n, 3), dtype=np.int64)
    target[traj == 1] = (20 << 8, 0, 1)  # 20 µm ahead: small errors, no PWM saturation
    ip = fixed_params(P.replace(pid_ki=0.0))  # pwm = kp e exactly (the wheels stand still)
    cs = initial_state()
    cs[CS_XB] = ip[IP_D_POS]  # base D ahead of the pen at the origin, yaw 0
    _, regs = run_counts(ip, enc, traj, target, cs)
    sp, pwm = regs[:, COLUMN["setpoint1"]], regs[:, COLUMN["pwm1"]]
    kp = int(ip[IP_KP])
    for k in (20, 40):  # Tc strobes after the first
        assert sp[k] != sp[k - 1]  # the law stepped at k ...
        assert pwm[k] == (kp * int(sp[k - 1]) + 2**15) >> 16  # ... the PID at k used k-1's
        assert pwm[k + 1] == (kp * int(sp[k]) + 2**15) >> 16  # the PID at k + Ts: the new


def test_pure_entry_point_reproduces_the_device_register_trace() -> None:
    core = DeviceCore(P.replace(pen_settle_ms=20), seed=3, record_registers=True)
    ref = circle(5.0, 50.0)
    pts = [
        (round(x * 1000), round(y * 1000), bool(p))
        for x, y, p in zip(ref.x_mm, ref.y_mm, ref.pen_down, strict=True)
    ]
    core.push_points(0, pts, True)
    core.run_until(25 * TC + 12_345)
    trace = core.register_trace()
    assert len(trace.regs) == (25 * TC + 12_345) // TS and trace.traj.sum() == 25
    enc = trace.regs[:, [COLUMN["pid_prev1"], COLUMN["pid_prev2"]]]
    _, regs = run_counts(IP, enc, trace.traj, trace.target, trace.cs0)
    assert np.array_equal(regs, trace.regs)
    assert np.abs(regs[:, COLUMN["dS"]]).max() > 0  # the law moved the robot
    cs = core._cs
    assert regs[-1, COLUMN["setpoint1"]] == cs[CS_SP] and regs[-1, COLUMN["pwm2"]] == cs[CS_PWM + 1]
