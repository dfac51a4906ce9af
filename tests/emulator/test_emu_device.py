"""The emulated device with the real firmware model, sans I/O (virtual time, no pty).

Covers the "Must show" items that do not need a real tty: faulted links give the clean ink,
a 10 MB flood executes nothing, the watchdog fires on a silent host, ESTOP stops within one
trajectory tick, a cut link resumes to the same ink, record/replay is bit-identical.
"""

from __future__ import annotations

from functools import cache
from pathlib import Path

import numpy as np
import pytest

from firmware_model.emulator.bridge import CoreBridge
from firmware_model.emulator.cosim import CosimResult, cosimulate
from firmware_model.emulator.device import DeviceConfig, EmulatedDevice
from firmware_model.emulator.faults import FaultSpec
from firmware_model.emulator.hold import HoldPolicy
from firmware_model.emulator.record import Recorder, load_recording
from firmware_model.emulator.replay import replay
from firmware_model.emulator.scripted_host import ScriptedHost
from protocol import framing
from protocol import messages as m
from protocol.events import Connected
from protocol.link import Link, Role
from protocol.provenance import PROTOCOL_VERSION, omnipen_version, provenance

from .helpers import distance_to_polyline, square, zigzag

FAULTS = FaultSpec(flip=0.01, drop=0.005, dup=0.001)
SIDE = 20.0


def _run(
    points: list[m.Point],
    faults: FaultSpec | None = None,
    *,
    seed: int = 1,
    batch: int = 16,
    recorder: Recorder | None = None,
    **kw: object,
) -> CosimResult:
    dev = EmulatedDevice(DeviceConfig(boot_epoch=7), faults=faults, seed=seed, recorder=recorder)
    host = ScriptedHost(points, batch=batch)
    return cosimulate(dev, host, speed=None, **kw)  # type: ignore[arg-type]


@cache
def _clean_square() -> CosimResult:
    return _run(square(SIDE))


def _bridge(res: CosimResult) -> CoreBridge:
    core = res.device.core
    assert isinstance(core, CoreBridge)
    return core


def test_clean_square_draws_the_square() -> None:
    res = _clean_square()
    assert res.finished
    assert [e["kind"] for e in res.device.event_log] == ["done"]
    ink = np.concatenate(res.device.core.ink_strokes())
    corners = [(0, 0), (SIDE, 0), (SIDE, SIDE), (0, SIDE), (0, 0)]
    assert distance_to_polyline(ink, corners).max() < 0.5
    assert ink.min() > -0.5 and ink.max() < SIDE + 0.5 and len(ink) > 1000
    rep = res.host.report
    assert rep is not None and rep.ink_sha256.hex() == res.device.summary()["ink_sha256"]


def test_faulted_link_gives_identical_ink_and_executes_no_corrupt_point() -> None:
    clean = _clean_square()
    pts = square(SIDE)
    res = _run(pts, FAULTS, seed=11, batch=2)
    assert res.finished
    s = res.device.summary()
    assert s["ink_sha256"] == clean.device.summary()["ink_sha256"]
    assert s["link"]["crc_errors"] + s["link"]["frame_errors"] > 10
    assert res.host.link.stats.retransmits > 0
    assert s["faults"]["host_to_device"]["flipped"] > 0
    assert [e["kind"] for e in res.device.event_log] == ["done"]  # no underrun
    # Zero corrupted points executed: the device was given exactly the host's points.
    assert _bridge(res).job_points == [(p.x_um, p.y_um, p.pen_down) for p in pts]
    # The device's error counters reach the host in STATUS telemetry.
    assert max(st.crc_errors for st in res.host.log.statuses) > 0


def test_cut_link_resumes_to_identical_ink() -> None:
    clean = _clean_square()
    res = _run(square(SIDE), cut_at_cycle=100 * 1_000_000, cut_seconds=1.0)
    assert res.finished and res.host.link.stats.frames_sent > 0
    assert len(res.host.log.replies) == 2 and not res.host.rebooted
    assert res.device.summary()["ink_sha256"] == clean.device.summary()["ink_sha256"]
    # With the emulator's coarse steps (issue 15) the cut finds the line idle (0 bytes lost at
    # each of six cut cycles tried from 100.000 to 101.000 M); the reconnect is shown by the two
    # HELLO replies above.
    assert res.device.counters.lost_in_flight == 0
    assert [e["kind"] for e in res.device.event_log] == ["done"]


def test_watchdog_fires_when_the_host_goes_silent() -> None:
    hold = HoldPolicy(grace_s=2.0)
    res = _run(
        zigzag(20),
        cut_at_cycle=60 * 1_000_000,
        cut_seconds=1e9,
        hold=hold,
        max_cycles=10 * 50_000_000,
    )
    assert not res.finished
    log = res.device.event_log
    wd = [e for e in log if e["kind"] == "watchdog"]
    assert len(wd) == 1 and wd[0]["reason"] == m.FaultReason.WATCHDOG
    assert wd[0]["cycle"] % res.device.timing.ts_cycles == 0  # tripped at a PID tick
    core = _bridge(res).core
    st = core.status()
    assert st.state is m.DeviceState.FAULT and not st.pen_down
    assert res.runner.gate.expired >= 1  # the hold waited out its grace first
    # Stopped: the pen does not move any more, and no ink is added after the trip.
    x0 = core.true_pen()
    ink_len = core.ink_length_um()
    res.device.run_until(res.device.now + 25_000_000)
    x1 = core.true_pen()
    assert np.hypot(x1[0] - x0[0], x1[1] - x0[1]) < 0.01
    assert core.ink_length_um() == ink_len


def test_estop_stops_the_robot_within_one_trajectory_tick() -> None:
    dev = EmulatedDevice(DeviceConfig(boot_epoch=3))
    host = ScriptedHost(zigzag(4, leg_mm=60.0, speed_mm_s=50.0))
    res = cosimulate(dev, host, speed=None, max_cycles=90 * 1_000_000, until_done=False)
    core = _bridge(res).core
    assert core.status().state is m.DeviceState.RUNNING
    ts, tick = dev.timing.ts_cycles, dev.timing.tc_cycles
    p0 = core.true_pen()
    dev.run_until(dev.now + tick)
    p1 = core.true_pen()
    assert np.hypot(p1[0] - p0[0], p1[1] - p0[1]) > 0.5  # drawing at 50 mm/s
    host.send_priority(m.Estop(), 0.0)
    sent_at = dev.now
    dev.host_write(host.output())
    arrival = dev.rx.last_arrival()
    assert arrival is not None and arrival - sent_at < tick
    samples = []
    while dev.now < sent_at + 15 * tick:
        dev.run_until(dev.now + ts)
        st = core.status()
        samples.append(
            (dev.now, *core.true_pen()[:2], st.setpoint1, st.setpoint2, st.executing_index)
        )
    arr = np.array(samples)
    stop = [e for e in dev.event_log if e["kind"] == "fault"]
    assert len(stop) == 1 and stop[0]["reason"] == m.FaultReason.ESTOP
    assert stop[0]["cycle"] == arrival  # executed when the frame completes, not at a tick
    st = core.status()
    assert st.state is m.DeviceState.ESTOP and not st.pen_down and st.buffer_level == 0
    # From the frame's arrival on, the commanded robot is stopped: set-points frozen and no
    # further point taken up.  The wheels then settle onto those set-points.
    after = arr[arr[:, 0] > arrival]
    assert len(np.unique(after[:, 3])) == 1 and len(np.unique(after[:, 4])) == 1
    assert len(np.unique(after[:, 5])) == 1
    travel = np.hypot(after[-1, 1] - after[0, 1], after[-1, 2] - after[0, 2])
    assert travel < 0.5
    late = after[after[:, 0] >= arrival + 10 * tick]
    assert np.hypot(*np.diff(late[:, 1:3], axis=0).T).max() / 1e-3 < 5.0  # mm/s


def test_random_flood_executes_nothing_and_hello_still_works() -> None:
    """10 MiB at 115200 baud: about 910 s of virtual line time."""
    dev = EmulatedDevice(DeviceConfig(boot_epoch=5, status_hz=0))
    rng = np.random.default_rng(2024)
    total = 10 << 20
    chunk = 1 << 16
    for _ in range(total // chunk):
        dev.host_write(rng.integers(0, 256, chunk, dtype=np.uint8).tobytes())
        end = dev.rx.last_arrival()
        assert end is not None
        dev.run_until(end)
    s = dev.summary()
    assert s["device"]["bytes_received"] == total
    assert s["device"]["frames_executed"] == 0 and s["points_executed"] == 0
    assert s["state"] == "idle" and s["ink_length_mm"] == 0
    assert s["link"]["crc_errors"] + s["link"]["frame_errors"] > total // 512
    host = Link(Role.HOST)
    host.connect(dev.timing.us(dev.now), 42)
    dev.host_write(host.data_to_send())
    dev.run_until(dev.now + 5_000_000)
    events = host.receive(dev.host_read(), dev.timing.us(dev.now))
    replies = [e for e in events if isinstance(e, Connected)]
    assert len(replies) == 1 and replies[0].reply.boot_epoch == 5


def test_priority_frames_pass_a_full_buffer_and_bad_commands_are_nakked() -> None:
    dev = EmulatedDevice(DeviceConfig(boot_epoch=9))
    host = Link(Role.HOST)
    host.connect(0, 1)
    dev.host_write(host.data_to_send())
    dev.run_until(5_000_000)
    host.receive(dev.host_read(), dev.timing.us(dev.now))
    host.send(m.Resume(), dev.timing.us(dev.now))  # not paused: BAD_STATE
    dev.host_write(host.data_to_send())
    dev.run_until(dev.now + 5_000_000)
    events = host.receive(dev.host_read(), dev.timing.us(dev.now))
    naks = [e.message for e in events if isinstance(getattr(e, "message", None), m.Nak)]
    assert naks and naks[0].reason is m.NakReason.BAD_STATE and naks[0].msg_type == m.MsgType.RESUME


def test_replay_is_bit_identical(tmp_path: Path) -> None:
    rec = Recorder()
    res = _run(square(SIDE), FAULTS, seed=5, batch=2, recorder=rec)
    assert res.finished
    s = res.device.summary()
    path = rec.save(
        tmp_path / "run.npz",
        {"device": res.device.config.to_json()},
        {"end_cycle": res.device.now, "run_digest": s["run_digest"], "ink_sha256": s["ink_sha256"]},
    )
    again = replay(path)
    assert again.identical and again.run_digest == s["run_digest"]
    # A replay whose bytes arrive one cycle later from the middle on is detected.
    r = load_recording(path)
    cycles = r.cycles.copy()
    cycles[len(cycles) // 2 :] += 1
    bad = Recorder()
    bad.add(cycles, r.data)
    bad_path = bad.save(tmp_path / "bad.npz", r.meta, r.result)
    late = replay(bad_path)
    assert not late.identical and late.run_digest != s["run_digest"]
    # The record names the omnipen that wrote it; a difference names both when they differ.
    assert again.recorded_by == again.replayed_by == provenance()
    assert late.difference() == (
        f"replay differs from the recording: run digest {late.run_digest[:16]} vs "
        f"{s['run_digest'][:16]}, ink {late.ink_sha256[:16]} vs {s['ink_sha256'][:16]}"
    )  # and no "recorded by": the same omnipen
    older = {"omnipen": "0.0.9", "protocol": "1.1"}
    bad.save(bad_path, {**r.meta, "written_by": older}, r.result)
    assert (
        replay(bad_path)
        .difference()
        .endswith(
            f"(recorded by omnipen 0.0.9, protocol 1.1, replayed by omnipen {omnipen_version()}, "
            f"protocol {PROTOCOL_VERSION})"
        )
    )
    del r.meta["written_by"]  # a record from before omnipen named itself
    bad.save(bad_path, r.meta, r.result)
    assert load_recording(bad_path).written_by == provenance()  # save names the writer


@pytest.mark.parametrize("rate", [5.0, 50.0])
def test_status_telemetry_rate(rate: float) -> None:
    dev = EmulatedDevice(DeviceConfig(status_hz=rate))
    host = ScriptedHost(zigzag(2), ask_report=False)
    res = cosimulate(dev, host, speed=None, max_cycles=2 * 50_000_000, until_done=False)
    n = len(res.host.log.statuses)
    assert n == 2 * rate  # one per period (unsequenced: none waits for a window slot)
    assert all(isinstance(st, m.Status) for st in res.host.log.statuses)


@pytest.mark.parametrize(("minor", "lane"), [(1, m.Lane.BULK), (2, m.Lane.CONTROL)])
def test_periodic_status_goes_unsequenced_only_to_a_1_2_host(minor: int, lane: m.Lane) -> None:
    dev = EmulatedDevice(DeviceConfig(status_hz=10.0))
    host = Link(Role.HOST, version=(1, minor))
    host.connect(0, 1)
    dev.host_write(host.data_to_send())
    dev.run_until(50_000_000)  # 1 s; the host never acknowledges anything
    frames = framing.FrameDecoder().feed(dev.host_read(early=True))
    status = [f for f in frames if isinstance(f, framing.Frame) and isinstance(f.message, m.Status)]
    assert {f.lane for f in status} == {lane}
    new = [f for f in status if not f.flags & m.Flag.RETX]
    if lane is m.Lane.CONTROL:  # one per 100 ms, none waits for an ACK
        assert (len(new), len(status)) == (10, 10)
    else:  # 3 fill the window (one slot stays free), the rest are skipped; retransmitted
        # at 300 ms (the 2 sent by then), 500, 700 and 900 ms (all 3)
        assert (len(new), len(status)) == (3, 3 + 2 + 3 * 3)


def test_wire_bytes_of_a_frame_take_their_line_time() -> None:
    """A HELLO written at cycle c is answered no earlier than its own line time after c."""
    dev = EmulatedDevice(DeviceConfig())
    hello = framing.encode(m.Hello(1))
    dev.host_write(hello, 1000)
    dev.run_until(10_000_000)
    first = dev.tx.next_arrival()
    b, r = dev.timing.byte_cycles, dev.timing.ready_cycles
    # The HELLO's last byte is complete at 1000 + (n-1) B + R; the reply's first byte leaves
    # at that cycle and is complete R later.
    assert first == 1000 + (len(hello) - 1) * b + 2 * r


def _session(dev: EmulatedDevice) -> Link:
    host = Link(Role.HOST)
    host.connect(dev.timing.us(dev.now), 1)
    dev.host_write(host.data_to_send())
    dev.run_until(dev.now + 5_000_000)
    host.receive(dev.host_read(), dev.timing.us(dev.now))
    return host


def _exchange(dev: EmulatedDevice, host: Link, msg: m.Message) -> list[m.Nak]:
    host.send(msg, dev.timing.us(dev.now))
    dev.host_write(host.data_to_send())
    dev.run_until(dev.now + 5_000_000)
    events = host.receive(dev.host_read(), dev.timing.us(dev.now))
    return [e.message for e in events if isinstance(getattr(e, "message", None), m.Nak)]


def test_configure_reaches_the_firmware_and_bad_values_are_nakked() -> None:
    dev = EmulatedDevice(DeviceConfig())
    host = _session(dev)
    core = _bridge_of(dev).core
    p = core.profile
    wheel_counts = round(p.wheel_step_max_rad * p.counts_per_wheel_rev / (2 * np.pi))
    gains = m.Gains(0, 0, round(p.pid_kp * 65536), round(p.pid_ki * 65536), round(p.pid_kd * 65536))
    ok = m.Configure(m.Limits(1500, wheel_counts), gains, watchdog_ms=300)
    assert _exchange(dev, host, ok) == []
    assert core.profile.watchdog_ms == 300 and core.profile.d_max_mm == 1.5
    bad = m.Configure(m.Limits(100_000, wheel_counts), gains, watchdog_ms=300)
    naks = _exchange(dev, host, bad)
    assert [n.reason for n in naks] == [m.NakReason.BAD_VALUE]
    assert core.profile.d_max_mm == 1.5


def _bridge_of(dev: EmulatedDevice) -> CoreBridge:
    assert isinstance(dev.core, CoreBridge)
    return dev.core


def test_underrun_at_speed_1_without_hold_is_reported_and_recovers() -> None:
    from firmware_model.profile import DEFAULT_PROFILE

    profile = DEFAULT_PROFILE.replace(buffer_capacity=16)  # 0.32 s of points
    dev = EmulatedDevice(DeviceConfig(profile=profile))
    host = ScriptedHost(square(SIDE))
    res = cosimulate(
        dev,
        host,
        speed=1.0,
        hold=HoldPolicy(enabled=False),
        cut_at_cycle=50 * 1_000_000,
        cut_seconds=0.6,  # longer than the buffer, shorter than the 1 s watchdog
    )
    assert res.finished
    kinds = [e["kind"] for e in dev.event_log]
    assert kinds[0] == "underrun" and kinds[-1] == "done" and "watchdog" not in kinds
    assert 4.0 < res.wall_s < 8.0  # paced at 1x on the (simulated) wall clock
    assert dev.summary()["ink_sha256"] != _clean_square().device.summary()["ink_sha256"]


@pytest.mark.parametrize(
    ("capacity", "step", "keepalive_us", "points", "heard_at"),
    [
        (24, 16, 1_000_000, 24, "tick"),  # the 16th tick from now frees the 16th slot
        (24, 16, 100_000, 24, "keepalive"),  # the keepalive ACK comes first
        (16, 16, 1_000_000, 16, "tick"),  # due when the buffer runs empty
        (15, 16, 1_000_000, 15, "keepalive"),  # a credit ACK could never fall due
        (24, 16, 1_000_000, 23, None),  # the last ACK left it a slot: it can send now
    ],
)
def test_host_credit_at_is_when_the_host_can_first_hear_of_a_free_slot(
    capacity: int, step: int, keepalive_us: int, points: int, heard_at: str | None
) -> None:
    from firmware_model.profile import DEFAULT_PROFILE
    from protocol.events import LinkConfig

    from .fakecore import FakeCore

    config = DeviceConfig(  # Tc 40 ms: two batches arrive within one tick
        profile=DEFAULT_PROFILE.replace(buffer_capacity=capacity, tc_ms=40),
        link=LinkConfig(credit_step=step, ack_interval_us=keepalive_us),
    )
    tc = config.profile.tc_cycles
    dev = EmulatedDevice(config, core=FakeCore(capacity=capacity, tc_cycles=tc))
    host = _session(dev)
    assert dev.host_credit_at() is None  # HELLO's ACK gave it the whole buffer
    dev.run_until((dev.now // tc + 1) * tc)
    pts = [m.Point(1000 * i, 0, True) for i in range(points)]
    for first in range(0, points, 16):
        host.send(m.TrajectoryBatch(first, tuple(pts[first : first + 16]), False), 0)
    dev.host_write(host.data_to_send())
    arrival = dev.rx.last_arrival()
    assert arrival is not None
    dev.run_until(arrival)  # within the first tick: nothing executed yet, all acknowledged
    assert dev.core.free_slots == capacity - points
    deadline = dev.link.next_deadline()
    assert deadline is not None
    expected = {
        "tick": (dev.now // tc + step) * tc,
        "keepalive": dev.timing.cycle_of_us(deadline),
        None: None,
    }[heard_at]
    assert dev.host_credit_at() == expected
    if heard_at == "tick":
        assert expected is not None
        dev.run_until(expected - 3 * tc)  # slots free, none advertised: the same tick
        assert dev.core.free_slots > 0 and dev.host_credit_at() == expected
        dev.run_until(expected)  # the credit ACK goes out at that tick
        assert dev.host_credit_at() is None
