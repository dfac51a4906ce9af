"""Link soak: a host and a device :class:`~protocol.link.Link` over two lossy channels.

:func:`run_soak` drives both endpoints in virtual time (integer µs, event-driven).  The host
sends ``n_host`` messages (trajectory batches within its credit, SET_POSE, CONFIGURE and
priority-lane PAUSE/RESUME/STATUS_REQUEST); the device sends ``n_device`` (STATUS, EVENT).
A minimal device model buffers the trajectory points, executes one per ``tc_us`` and reports
its buffer with ``set_credit``; it counts any batch that would overflow the buffer.
Used by ``tools/link_soak.py`` (prints figures) and by the tests (asserts them).
"""

from __future__ import annotations

import random
from dataclasses import dataclass, field

from protocol import messages as m
from protocol.events import Delivered, LinkConfig, LinkEvent
from protocol.link import Link, LinkState, Role
from protocol.simchannel import FaultCounts, Faults, LossyChannel

#: The issue's soak channel: 2 % byte flips, 1 % byte drops, 0.5 % duplicated frames.
ISSUE_FAULTS = Faults(flip=0.02, drop=0.01, dup=0.005)

DEVICE_IDENTITY = m.HelloReply(
    proto_major=m.PROTO_MAJOR,
    proto_minor=m.PROTO_MINOR,
    host_nonce=0,
    firmware_id="soak-device",
    boot_epoch=1,
    capabilities=m.Capability.SIM,
    buffer_capacity=256,
    tc_us=20_000,  # the paper's Tc = 20 ms
    r_um=56_250,
    l_um=12_250,
    d_um=50_000,
    counts_per_rev=450_000,
)


def host_workload(n: int, rng: random.Random, max_points: int = m.MAX_BATCH_POINTS) -> list:
    """``n`` host messages: ~70 % batches, 10 % poses/configs, 20 % priority lane."""
    out: list[m.Message] = []
    index = 0
    paused = False
    for _ in range(n):
        r = rng.random()
        if r < 0.7:
            k = rng.randint(1, max_points)
            pts = tuple(
                m.Point(
                    rng.randint(-(10**6), 10**6), rng.randint(-(10**6), 10**6), rng.random() < 0.5
                )
                for _ in range(k)
            )
            out.append(m.TrajectoryBatch(index, pts, rng.random() < 0.01))
            index += k
        elif r < 0.75:
            out.append(m.SetPose(rng.randint(-1000, 1000), rng.randint(-1000, 1000), index))
        elif r < 0.8:
            lim = m.Limits(rng.randint(1, 5000), rng.randint(1, 9000))
            gains = m.Gains(20 << 16, 20 << 16, rng.randint(0, 1 << 20), 0, 0)
            out.append(m.Configure(lim, gains, rng.randint(0, 5000)))
        elif r < 0.9:
            out.append(m.Resume() if paused else m.Pause())
            paused = not paused
        else:
            out.append(m.StatusRequest())
    return out


def device_workload(n: int, rng: random.Random) -> list:
    """``n`` device messages: STATUS and EVENT with varied fields."""
    out: list[m.Message] = []
    for i in range(n):
        if rng.random() < 0.8:
            out.append(
                m.Status(
                    tick=i,
                    state=rng.choice(list(m.DeviceState)),
                    pen_down=rng.random() < 0.5,
                    x_um=rng.randint(-(2**31), 2**31 - 1),
                    y_um=rng.randint(-(2**31), 2**31 - 1),
                    theta_bam=rng.randint(0, 2**32 - 1),
                    wheel1=rng.randint(-(2**31), 2**31 - 1),
                    wheel2=rng.randint(-(2**31), 2**31 - 1),
                    buffer_level=rng.randint(0, 256),
                    executing_index=rng.randint(-1, 10**6),
                    crc_errors=i,
                    frame_errors=i // 2,
                    duplicates=i // 3,
                    retransmits=i // 4,
                )
            )
        else:
            out.append(m.Event(rng.choice(list(m.EventKind)), rng.randint(0, 6), i, i * 7))
    return out


@dataclass
class _DeviceModel:
    capacity: int
    tc_us: int
    next_index: int = 0
    level: int = 0
    executing: int = m.NO_INDEX
    next_tick: int = 0
    overflows: int = 0

    def apply(self, message: m.Message) -> None:
        if not isinstance(message, m.TrajectoryBatch):
            return
        for offset, _point in enumerate(message.points):
            if message.first_index + offset != self.next_index:
                continue
            if self.level == self.capacity:
                self.overflows += 1
                return
            self.level += 1
            self.next_index += 1

    def run_until(self, now_us: int) -> None:
        while self.next_tick <= now_us:
            if self.level:
                self.level -= 1
                self.executing += 1
            self.next_tick += self.tc_us


@dataclass
class SoakResult:
    """What happened; ``ok`` is the exactly-once-in-order verdict for both directions."""

    host_sent: dict[m.Lane, list[m.Message]]
    host_received: dict[m.Lane, list[m.Message]]
    device_sent: dict[m.Lane, list[m.Message]]
    device_received: dict[m.Lane, list[m.Message]]
    host_retransmits: int
    device_retransmits: int
    host_frames: int
    device_frames: int
    faults_h2d: FaultCounts
    faults_d2h: FaultCounts
    overflows: int
    virtual_us: int
    points: int
    completed: bool
    extra: dict[str, int] = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return (
            self.completed
            and self.overflows == 0
            and self.device_received == self.host_sent
            and self.host_received == self.device_sent
        )


def _by_lane(messages: list[m.Message]) -> dict[m.Lane, list[m.Message]]:
    out: dict[m.Lane, list[m.Message]] = {m.Lane.BULK: [], m.Lane.PRIO: []}
    for msg in messages:
        out[m.default_lane(msg)].append(msg)
    return out


def _delivered(events: list[LinkEvent], sink: dict[m.Lane, list[m.Message]]) -> list[m.Message]:
    got = []
    for ev in events:
        if isinstance(ev, Delivered):
            sink.setdefault(ev.lane, []).append(ev.message)
            got.append(ev.message)
    return got


def run_soak(
    n_host: int = 10_000,
    n_device: int = 10_000,
    *,
    faults: Faults = ISSUE_FAULTS,
    seed: int = 1,
    config: LinkConfig | None = None,
    max_points: int = m.MAX_BATCH_POINTS,
    bytes_per_s: int = 11_520,
    max_virtual_us: int = 10**10,
) -> SoakResult:
    """Carry the two workloads across; deterministic for a given seed."""
    rng = random.Random(seed)
    to_send_h = host_workload(n_host, rng, max_points)
    to_send_d = device_workload(n_device, rng)
    h2d = LossyChannel(faults, random.Random(rng.random()), bytes_per_s=bytes_per_s)
    d2h = LossyChannel(faults, random.Random(rng.random()), bytes_per_s=bytes_per_s)
    host = Link(Role.HOST, config)
    device = Link(Role.DEVICE, config, identity=DEVICE_IDENTITY)
    model = _DeviceModel(DEVICE_IDENTITY.buffer_capacity, DEVICE_IDENTITY.tc_us)
    recv_h: dict[m.Lane, list[m.Message]] = {m.Lane.BULK: [], m.Lane.PRIO: []}
    recv_d: dict[m.Lane, list[m.Message]] = {m.Lane.BULK: [], m.Lane.PRIO: []}
    ih = id_ = 0
    now = 0
    host.connect(now, nonce=rng.getrandbits(32))
    window = host.config.window
    while now <= max_virtual_us:
        _delivered(host.receive(d2h.receive(now), now), recv_h)
        for msg in _delivered(device.receive(h2d.receive(now), now), recv_d):
            model.apply(msg)
        model.run_until(now)
        device.set_credit(model.executing, model.capacity - model.level)
        host.tick(now)
        device.tick(now)
        if host.state is LinkState.OPEN:
            while ih < len(to_send_h):
                msg = to_send_h[ih]
                lane = m.default_lane(msg)
                npts = len(msg.points) if isinstance(msg, m.TrajectoryBatch) else 0
                if host.unacked(lane) >= window or npts > host.credit:
                    break
                host.send(msg, now)
                ih += 1
        if device.state is LinkState.OPEN:
            while id_ < len(to_send_d) and device.unacked(m.Lane.BULK) < window:
                device.send(to_send_d[id_], now)
                id_ += 1
        h2d.send(host.data_to_send(), now)
        d2h.send(device.data_to_send(), now)
        if ih == len(to_send_h) and id_ == len(to_send_d) and host.idle and device.idle:
            break
        times = [
            t
            for t in (
                h2d.next_arrival(),
                d2h.next_arrival(),
                host.next_deadline(),
                device.next_deadline(),
                model.next_tick if model.level else None,
            )
            if t is not None
        ]
        now = max(now + 1, min(times))
    return SoakResult(
        host_sent=_by_lane(to_send_h),
        host_received=recv_h,
        device_sent=_by_lane(to_send_d),
        device_received=recv_d,
        host_retransmits=host.stats.retransmits,
        device_retransmits=device.stats.retransmits,
        host_frames=host.stats.frames_sent,
        device_frames=device.stats.frames_sent,
        faults_h2d=h2d.counts,
        faults_d2h=d2h.counts,
        overflows=model.overflows,
        virtual_us=now,
        points=model.next_index,
        completed=now <= max_virtual_us,
        extra={
            "host_duplicates": host.stats.duplicates,
            "device_duplicates": device.stats.duplicates,
            "host_crc_errors": host.stats.crc_errors,
            "device_crc_errors": device.stats.crc_errors,
            "host_frame_errors": host.stats.frame_errors,
            "device_frame_errors": device.stats.frame_errors,
            "device_out_of_order": device.stats.out_of_order,
            "host_out_of_order": host.stats.out_of_order,
        },
    )
