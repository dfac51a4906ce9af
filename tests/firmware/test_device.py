"""Device semantics of the core (ARCHITECTURE.md): buffer, states, events, pen, watchdog, ESTOP."""

from __future__ import annotations

import pytest

from firmware_model.device import DeviceCore
from firmware_model.latency import L_TRAJ
from firmware_model.profile import DEFAULT_PROFILE
from protocol.errors import ConfigError, DeviceStateError
from protocol.messages import DeviceState, EventKind, FaultReason

TC = DEFAULT_PROFILE.tc_cycles
TS = DEFAULT_PROFILE.ts_cycles


def line(n: int, pen: bool = True, step_um: int = 500) -> list[tuple[int, int, bool]]:
    return [(i * step_um, 0, pen) for i in range(n)]


def ticks(core: DeviceCore, n: int) -> None:
    core.run_until(core.cycle + n * TC)


def make(**changes: object) -> DeviceCore:
    return DeviceCore(DEFAULT_PROFILE.replace(**changes))


def test_push_is_idempotent_and_in_order() -> None:
    core = make(buffer_capacity=8)
    pts = line(12)
    assert core.push_points(0, pts[:4], False) == 4
    assert core.push_points(0, pts[:4], False) == 0  # duplicate batch
    assert core.push_points(2, pts[2:6], False) == 2  # overlap: only 4, 5 are new
    assert core.push_points(7, pts[7:9], False) == 0  # gap: ignored
    assert core.push_points(6, pts[6:12], True) == 2  # only 2 free slots
    st = core.status()
    assert (st.buffer_level, st.free_slots, st.next_index) == (8, 0, 8)
    ticks(core, 1)
    assert core.push_points(8, pts[8:12], True) == 1  # end-of-job not yet: batch cut short
    assert core.status().state is DeviceState.RUNNING


def test_one_point_per_tick_then_done_with_pen_up() -> None:
    core = make(pen_settle_ms=0)
    core.push_points(0, line(5), True)
    seen = []
    for _ in range(8):
        ticks(core, 1)
        seen.append(core.status().executing_index)
    assert seen[:5] == [0, 1, 2, 3, 4]
    events = core.pop_events()
    assert [e.kind for e in events] == [EventKind.DONE]
    st = core.status()
    assert st.state is DeviceState.DONE and not st.pen_down
    assert events[0].index == 4 and events[0].tick == 6  # point 4 at tick 5, pen up at tick 6


def test_pen_settle_holds_motion() -> None:
    core = make(pen_settle_ms=150)
    core.push_points(0, line(3), True)
    ticks(core, 1)  # tick 1 takes point 0 and commands the pen down
    st = core.status()
    assert st.pen_down and not st.pen_contact and st.executing_index == 0
    sp = (st.setpoint1, st.setpoint2)
    core.run_until(TC + DEFAULT_PROFILE.cycles(150) - 1)
    assert not core.status().pen_contact
    core.run_until(TC + DEFAULT_PROFILE.cycles(150) + TS)
    assert core.status().pen_contact  # contact exactly after the settle time
    core.run_until(10 * TC - 1)  # held through ticks 2..8; tick 9 executes point 0 (no move)
    st = core.status()
    assert (st.setpoint1, st.setpoint2) == sp and st.executing_index == 0
    core.run_until(10 * TC)  # tick 10: point 1 ...
    st = core.status()
    assert st.executing_index == 1 and (st.setpoint1, st.setpoint2) == sp
    core.run_until(10 * TC + L_TRAJ)  # ... whose set-points commit L_TRAJ cycles later
    st = core.status()
    assert (st.setpoint1, st.setpoint2) != sp


def test_underrun_event_holds_and_resumes() -> None:
    core = make(pen_settle_ms=0)
    core.push_points(0, line(2), False)
    ticks(core, 4)
    assert [e.kind for e in core.pop_events()] == [EventKind.UNDERRUN]
    st = core.status()
    assert st.state is DeviceState.UNDERRUN and st.underruns == 1 and st.pen_down
    ticks(core, 3)
    assert core.pop_events() == []  # one event per episode
    core.push_points(2, line(4)[2:], True)
    ticks(core, 1)
    assert core.status().state is DeviceState.RUNNING
    ticks(core, 4)
    assert [e.kind for e in core.pop_events()] == [EventKind.DONE]


def test_pause_holds_setpoints_and_resume_continues() -> None:
    core = make(pen_settle_ms=0)
    core.push_points(0, line(20), True)
    ticks(core, 3)
    core.pause()  # the step of the strobe at 3 Tc is in flight: it still commits
    core.run_until(core.cycle + L_TRAJ)
    st = core.status()
    ticks(core, 5)
    st2 = core.status()
    assert st2.state is DeviceState.PAUSED and st2.executing_index == st.executing_index
    assert (st2.setpoint1, st2.setpoint2) == (st.setpoint1, st.setpoint2)
    assert st2.pen_down == st.pen_down
    core.resume()
    ticks(core, 2)
    assert core.status().executing_index == st.executing_index + 2
    with pytest.raises(DeviceStateError):
        core.resume()


def test_estop_lifts_pen_freezes_and_flushes() -> None:
    core = make(pen_settle_ms=0)
    core.push_points(0, line(20), True)
    ticks(core, 3)
    core.run_until(core.cycle + 123_457)  # between ticks: ESTOP acts at once
    core.estop()
    st = core.status()
    assert st.state is DeviceState.ESTOP and not st.pen_down and st.buffer_level == 0
    assert (st.setpoint1, st.setpoint2) == (st.wheel1, st.wheel2)
    [ev] = core.pop_events()
    assert (ev.kind, ev.reason, ev.cycle) == (EventKind.FAULT, FaultReason.ESTOP, core.cycle)
    with pytest.raises(DeviceStateError):
        core.push_points(0, line(2), True)
    core.clear_fault()
    assert core.status().state is DeviceState.IDLE
    assert core.push_points(0, line(2), True) == 2


def test_watchdog_fires_at_the_first_pid_tick_after_timeout() -> None:
    core = make(watchdog_ms=100, pen_settle_ms=0)
    core.push_points(0, line(50), True)
    core.run_until(30 * TS + 7)
    core.kick_watchdog()
    kick = core.cycle
    core.run_until(kick + DEFAULT_PROFILE.cycles(100) + 3 * TS)
    [ev] = core.pop_events()
    assert ev.kind is EventKind.WATCHDOG and ev.reason is FaultReason.WATCHDOG
    deadline = kick + DEFAULT_PROFILE.cycles(100)
    assert ev.cycle == -(-deadline // TS) * TS
    st = core.status()
    assert st.state is DeviceState.FAULT and not st.pen_down and st.buffer_level == 0


def test_watchdog_off_and_only_while_running() -> None:
    core = make(watchdog_ms=0, pen_settle_ms=0)
    core.push_points(0, line(40), False)
    ticks(core, 60)
    assert all(e.kind is not EventKind.WATCHDOG for e in core.pop_events())
    paused = make(watchdog_ms=50, pen_settle_ms=0)
    paused.push_points(0, line(40), False)
    paused.pause()
    ticks(paused, 20)
    assert paused.pop_events() == []


def test_configure_and_set_pose_need_a_stopped_device() -> None:
    core = make()
    core.set_pose(1000, -2000, 1 << 30)
    st = core.status()
    assert (st.x_um, st.y_um, st.theta_bam) == (1000, -2000, 1 << 30)
    assert core.configure(watchdog_ms=250).watchdog_ms == 250
    with pytest.raises(ConfigError):
        core.configure(d_max_mm=-1.0)
    core.push_points(0, line(5), True)
    with pytest.raises(DeviceStateError):
        core.configure(watchdog_ms=10)
    with pytest.raises(DeviceStateError):
        core.set_pose(0, 0, 0)


def test_new_job_after_done_restarts_indices() -> None:
    core = make(pen_settle_ms=0)
    core.push_points(0, line(2), True)
    ticks(core, 5)
    assert core.status().state is DeviceState.DONE
    assert core.push_points(1, line(2)[1:], True) == 0  # stale batch of the old job
    assert core.push_points(0, line(3), True) == 3
    st = core.status()
    assert st.state is DeviceState.RUNNING and st.executing_index == -1


def test_configure_in_wire_units_sets_the_registers_exactly() -> None:
    from firmware_model.params import IP_DMAX, IP_KD, IP_KI, IP_KP, IP_WSTEP

    core = make()
    core.configure_wire(
        d_max_um=1500,
        wheel_step_max=12_345,
        kp_q16=70_000,
        ki_q16=33,
        kd_q16=400_000,
        watchdog_ms=300,
    )
    ip = core._params
    assert (ip[IP_KP], ip[IP_KI], ip[IP_KD]) == (70_000, 33, 400_000)
    assert ip[IP_WSTEP] == 12_345 and ip[IP_DMAX] == 1500 << 8
    assert core.profile.watchdog_ms == 300
