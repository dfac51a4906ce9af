"""Streaming under credit, sans I/O: a host Link and a device Link joined in memory.

The device side is a toy buffer of ``capacity`` points that executes a few points per step
and appends only the next index it expects, as docs/ARCHITECTURE.md requires of a device.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from host.client.robot import RobotSettings, load_robot_settings
from host.client.stream import Streamer, to_wire_points
from protocol import messages as m
from protocol.errors import ConfigError
from protocol.events import Acked, Delivered, LinkConfig
from protocol.link import Link, Role

IDENTITY = m.HelloReply(
    proto_major=1, proto_minor=0, host_nonce=0, firmware_id="toy", boot_epoch=7,
    capabilities=m.Capability(0), buffer_capacity=0, tc_us=20_000, r_um=1, l_um=1, d_um=1,
    counts_per_rev=1,
)  # fmt: skip


class ToyDevice:
    def __init__(self, capacity: int) -> None:
        import dataclasses

        self.capacity = capacity
        self.link = Link(
            Role.DEVICE, identity=dataclasses.replace(IDENTITY, buffer_capacity=capacity)
        )
        self.buffer: list[int] = []
        self.expected = 0
        self.executed: list[int] = []
        self.end: int | None = None
        self.max_level = 0

    def receive(self, data: bytes, t: int) -> None:
        for ev in self.link.receive(data, t):
            if isinstance(ev, Delivered) and isinstance(ev.message, m.TrajectoryBatch):
                b = ev.message
                for i, _ in enumerate(b.points):
                    if b.first_index + i == self.expected:
                        self.buffer.append(self.expected)
                        self.expected += 1
                if b.end_of_job and b.first_index + len(b.points) == self.expected:
                    self.end = self.expected - 1
        self.max_level = max(self.max_level, len(self.buffer))

    def run(self, n: int) -> None:
        for _ in range(min(n, len(self.buffer))):
            self.executed.append(self.buffer.pop(0))

    def output(self) -> bytes:
        idx = self.executed[-1] if self.executed else m.NO_INDEX
        self.link.set_credit(idx, self.capacity - len(self.buffer))
        return self.link.data_to_send()


def stream_all(n_points: int, capacity: int, per_step: int) -> tuple[ToyDevice, Streamer, list]:
    host = Link(Role.HOST, LinkConfig())
    dev = ToyDevice(capacity)
    pts = [m.Point(i, -i, i % 3 == 0) for i in range(n_points)]
    s = Streamer(pts)
    sizes = []
    t = 0
    host.connect(t, 1)
    for _ in range(10_000):
        t += 1000
        dev.receive(host.data_to_send(), t)
        dev.run(per_step)
        for ev in host.receive(dev.output(), t):
            if isinstance(ev, Acked):
                s.on_acked(ev.message)
                if isinstance(ev.message, m.TrajectoryBatch):
                    sizes.append(len(ev.message.points))
        host.tick(t)
        s.fill(host, t)
        if dev.end is not None and len(dev.executed) == n_points:
            break
    return dev, s, sizes


@given(st.integers(1, 300), st.integers(1, 64), st.integers(1, 5))
def test_every_point_arrives_once_in_order_within_the_buffer(
    n: int, capacity: int, per_step: int
) -> None:
    dev, s, sizes = stream_all(n, capacity, per_step)
    assert dev.executed == list(range(n))
    assert dev.end == n - 1
    assert dev.max_level <= capacity
    assert s.acked_index == n and s.all_queued
    assert all(1 <= k <= m.MAX_BATCH_POINTS for k in sizes)


def test_batches_grow_to_16_on_a_clean_link_then_follow_the_credit() -> None:
    _, _, sizes = stream_all(400, 256, 4)
    first_16 = sizes.index(16)
    assert sizes[0] == 4 and sizes[:first_16] == sorted(sizes[:first_16]) and first_16 < 16
    # once the buffer is full, batches carry what the device freed (4 points per step here)
    assert set(sizes[-10:]) == {4}


def test_aimd_halves_on_timeouts_and_grows_on_acks() -> None:
    s = Streamer([m.Point(0, 0, False)] * 10)
    assert s.size == 4
    s.on_timeout()
    s.on_timeout()
    s.on_timeout()
    assert s.size == 1
    batch = m.TrajectoryBatch(0, (m.Point(0, 0, False),))
    for _ in range(30):
        s.on_acked(batch)
    assert s.size == 16


def test_rewind_restarts_at_the_first_unacknowledged_point() -> None:
    s = Streamer([m.Point(i, 0, False) for i in range(100)])
    s.next_index = 80
    s.on_acked(m.TrajectoryBatch(32, tuple(s.points[32:48])))
    s.rewind()
    assert s.next_index == 48 and s.acked_index == 48
    s.rewind(0)
    assert s.next_index == 0 and s.acked_index == 0


def test_wire_points_round_to_micrometres() -> None:
    pts = to_wire_points(np.array([[1.0004, -2.0006], [0.0, 0.0]]), np.array([True, False]))
    assert pts == [m.Point(1000, -2001, True), m.Point(0, 0, False)]
    with pytest.raises(ValueError, match="int32"):
        to_wire_points(np.array([[3e6, 0.0]]), np.array([True]))


def test_robot_defaults_are_the_firmware_profile() -> None:
    from firmware_model.profile import DEFAULT_PROFILE as P

    r = RobotSettings()
    assert (r.d_max_mm, r.wheel_step_max_rad, r.watchdog_ms) == (
        P.d_max_mm, P.wheel_step_max_rad, P.watchdog_ms
    )  # fmt: skip
    msg = r.configure(P.counts_per_wheel_rev)
    for name in ("kp", "ki", "kd"):
        assert getattr(msg.gains, f"{name}_q16") == round(getattr(P, f"pid_{name}") * 65536)
    assert msg.limits.d_max_um == 2000


def test_robot_settings_file_is_checked(tmp_path) -> None:  # type: ignore[no-untyped-def]
    good = tmp_path / "robot.toml"
    good.write_text("[robot]\nwatchdog_ms = 500\n")
    assert load_robot_settings(good).watchdog_ms == 500
    bad = tmp_path / "bad.toml"
    bad.write_text("pid_kq = 1.0\n")
    with pytest.raises(ConfigError, match="unknown key"):
        load_robot_settings(bad)
