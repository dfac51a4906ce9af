"""Stepping several Tc ticks at once sends the same bytes at the same cycles as tick by tick.

:meth:`EmulatedDevice.run_until` ends a step only where the device could send something
(a possible event, a credit ACK, a frame arrival, a timer, a STATUS); ``per_tick=True`` ends
one at every Tc tick as well, the schedule the emulator had before.  Recorded sessions (with
a noisy line, a cut link, an underrun and a watchdog trip) replayed both ways must give the
same run digest (every transmitted byte with its cycle, plus the ink digest) as the live
run, which itself ran the default schedule inside the real runner loop.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import pytest

from firmware_model.emulator.cosim import cosimulate
from firmware_model.emulator.device import DeviceConfig, EmulatedDevice
from firmware_model.emulator.faults import FaultSpec
from firmware_model.emulator.hold import HoldPolicy
from firmware_model.emulator.record import Recorder
from firmware_model.emulator.scripted_host import ScriptedHost
from firmware_model.profile import DEFAULT_PROFILE
from host.client.robot import RobotSettings
from protocol import messages as m
from protocol.events import LinkConfig

from .helpers import square, zigzag

TICK = 1_000_000


@dataclass(frozen=True)
class Session:
    points: list[m.Point]
    step_ratio: float  # the default schedule's steps / the per-tick one's, at most
    events: tuple[str, ...] = ("done",)
    faults: FaultSpec | None = None
    batch: int = 16
    status_hz: float = 10.0
    link: LinkConfig = field(default_factory=LinkConfig)
    configure: m.Configure | None = None
    run: dict[str, Any] = field(default_factory=dict)
    host_version: tuple[int, int] = (m.PROTO_MAJOR, m.PROTO_MINOR)


_SILENT: dict[str, Any] = dict(
    points=zigzag(12),
    events=("underrun", "watchdog"),
    configure=RobotSettings(watchdog_ms=8000).configure(DEFAULT_PROFILE.counts_per_wheel_rev),
    run=dict(
        hold=HoldPolicy(enabled=False),
        cut_at_cycle=40 * TICK,
        cut_seconds=1e9,
        max_cycles=600 * TICK,
        until_done=False,
    ),
)

_FREE_RUN = DeviceConfig().free_run()

SESSIONS = {
    # No telemetry and a 2 s keepalive: the credit ACKs (every 16 freed slots) pace the
    # stream, so the steps must end exactly where one falls due.
    "credit": Session(
        zigzag(8),
        step_ratio=0.15,  # measured 88 / 691 steps
        status_hz=0.0,
        link=LinkConfig(ack_interval_us=2_000_000),
    ),
    # The periodic traffic of --speed max: STATUS at 2 Hz, taken inside stretches that a
    # 1 s keepalive never ends.
    "free_run": Session(
        zigzag(8),
        step_ratio=0.17,  # measured 104 / 729 steps
        status_hz=_FREE_RUN.status_hz,
        link=_FREE_RUN.link,
    ),
    # No telemetry, a 300 ms keepalive between credit ACKs 64 slots apart: the keepalive
    # alone ends steps taken inside a stretch.
    "keepalive": Session(
        zigzag(8),
        step_ratio=0.16,  # measured 97 / 725 steps
        status_hz=0.0,
        link=LinkConfig(ack_interval_us=300_000, credit_step=64),
    ),
    # A noisy line: CRC errors, retransmissions both ways, small batches.
    "faulted": Session(
        square(20.0),
        step_ratio=0.65,  # measured 339 / 579 steps
        faults=FaultSpec(flip=0.01, drop=0.005, dup=0.001),
        batch=2,
    ),
    # The host vanishes mid-drawing with no hold: the buffer runs dry (UNDERRUN), then the
    # watchdog, set to 8 s by CONFIGURE, trips.  Periodic STATUS goes on unsequenced.
    "silent": Session(step_ratio=0.65, **_SILENT),  # measured 436 / 731 steps
    # The same with a 1.1 host: periodic STATUS is sequenced, fills the send window, is
    # retransmitted and then skipped.
    "silent_1_1": Session(
        step_ratio=0.45,
        host_version=(1, 1),
        **_SILENT,  # measured 300 / 746 steps
    ),
}


@pytest.mark.parametrize("name", sorted(SESSIONS))
def test_coarse_steps_match_tick_by_tick(name: str) -> None:
    spec = SESSIONS[name]
    rec = Recorder()
    config = DeviceConfig(boot_epoch=9, status_hz=spec.status_hz, link=spec.link)
    live = EmulatedDevice(config, faults=spec.faults, seed=4, recorder=rec)
    host = ScriptedHost(
        spec.points,
        batch=spec.batch,
        config=spec.link,
        configure=spec.configure,
        version=spec.host_version,
    )
    cosimulate(live, host, speed=None, **spec.run)
    assert tuple(e["kind"] for e in live.event_log) == spec.events
    cycles, data = rec.arrays()
    replays = {}
    for per_tick in (False, True):
        dev = EmulatedDevice(config, per_tick=per_tick)
        dev.inject_arrivals(cycles, data)
        dev.run_until(live.now)
        replays[per_tick] = dev
    for dev in replays.values():
        assert dev.digest() == live.digest()
        assert dev.event_log == live.event_log
        assert dev.counters == live.counters
    # The default schedule really is coarser.
    steps = (replays[False].steps, replays[True].steps)
    assert steps[0] < spec.step_ratio * steps[1], steps
