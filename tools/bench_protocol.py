"""Benchmark the per-frame cost of the protocol: framing, the payload codec and the link core.

Prints, in µs of CPU time per frame (the best of ``--repeat`` rounds, each the mean over many
frames; CPU time and the best round are the least disturbed by other load on a shared machine):

* :func:`protocol.framing.encode` and :func:`protocol.framing.decode_frame` of a full
  TRAJECTORY_BATCH (16 points), a STATUS and an ACK, and both halves alone (COBS + CRC only,
  the payload codec only);
* :class:`protocol.framing.FrameDecoder` fed a stream of the three;
* a sender lane (:class:`protocol.lanes.TxLane`) alone, with the fixed and with the adaptive
  retransmission timeout;
* a host and a device :class:`protocol.link.Link` exchanging the mix of a drawing (per
  batch: the host's batch, the device's ACK and periodic STATUS (protocol 1.2: on the
  CONTROL lane), the host's ACK answering it; every frame through
  ``send``/``receive``/``data_to_send``), with the default fixed timeout and with the
  adaptive one of an emulator at ``--speed max`` on the host side;
* a whole in-process 60 s drawing (:func:`firmware_model.emulator.cosim.cosimulate`, the
  zigzag of tools/emulator_realtime.py, ``--speed max``): its CPU and wall time, the time in
  the link core's four entry points on both sides (``Link.send``, ``receive``, ``tick``,
  ``data_to_send``), measured by wrapping them with a CPU clock (the wrapping adds about a
  microsecond per call).

Wall-clock figures depend on machine load; quote them with the load.

Usage: ``python tools/bench_protocol.py [--repeat N] [--no-drawing]``.
"""

from __future__ import annotations

import argparse
import dataclasses
import functools
import itertools
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from host.client.drawing import MAX_CLEAN_EMU_LINK
from protocol import framing
from protocol import messages as m
from protocol.events import Delivered, LinkConfig
from protocol.fastcodec import decode_payload, encode_payload
from protocol.lanes import RttEstimator, TxLane
from protocol.link import Link, Role

ROOT = Path(__file__).resolve().parents[1]

BATCH = m.TrajectoryBatch(
    123_456,
    tuple(m.Point(1000 * i - 7_000, -250 * i + 40_000, i % 5 != 0) for i in range(16)),
    False,
)
STATUS = m.Status(
    9_876,
    m.DeviceState.RUNNING,
    True,
    12_345,
    -67_890,
    0x4000_0000,
    1_234_567,
    -765_432,
    48,
    123_460,
    0,
    1,
    0,
    2,
)
ACK = m.Ack(17, 255, 123_460, 112)
STATUS_REQUEST = m.StatusRequest()
#: The host link of an emulator at --speed max: each ACK of new frames takes a round-trip sample.
ADAPTIVE = MAX_CLEAN_EMU_LINK
IDENTITY = m.HelloReply(
    1, 1, 0, "bench", 7, m.Capability.SIM, 256, 20_000, 25_000, 60_000, 40_000, 4096
)


def per_call(fn: Callable[[], object], n: int, repeat: int) -> float:
    """Best over ``repeat`` rounds of the mean CPU µs of one ``fn()`` over ``n`` calls (CPU
    time of this process: less disturbed than wall time by other load)."""
    best = float("inf")
    for _ in range(repeat):
        t0 = time.process_time()
        for _ in range(n):
            fn()
        best = min(best, (time.process_time() - t0) / n)
    return best * 1e6


HEAD = "per frame, µs (best of rounds)"


def codec_row(name: str, msg: m.Message, seq: int, lane: m.Lane, repeat: int) -> None:
    """encode, decode_frame, both; then COBS + CRC alone and the payload codec alone."""
    wire = framing.encode(msg, seq, lane=lane)
    chunk = wire[:-1]
    body = framing.cobs.decode(chunk)
    inner = body[: -framing.CRC_SIZE]
    payload = inner[framing.HEADER_SIZE :]
    code = int(msg.TYPE)
    assert framing.decode(wire).message == msg
    n = 3000
    # Two equal objects in turn: encoding one object twice in a row costs less (the link's
    # second encode of a queued message, figured apart).
    twins = itertools.cycle([msg, dataclasses.replace(msg)])
    enc = per_call(lambda: framing.encode(next(twins), seq, lane=lane), n, repeat)
    again = per_call(lambda: framing.encode(msg, seq, lane=lane), n, repeat)
    dec = per_call(lambda: framing.decode_frame(chunk), n, repeat)
    crc = framing.zlib.crc32
    cobs_crc = per_call(
        lambda: (framing.cobs.encode(body), framing.cobs.decode(chunk), crc(inner)), n, repeat
    )
    pay = per_call(lambda: (encode_payload(next(twins)), decode_payload(code, payload)), n, repeat)
    print(
        f"  {name:<20} {len(wire):>3} B  {enc:6.1f}  {dec:6.1f}  {enc + dec:6.1f} |"
        f"  {cobs_crc:6.1f}        {pay:6.1f}     | {again:6.1f}"
    )


def codec_rows(repeat: int) -> None:
    print(f"{HEAD:<31}encode  decode   e+d   | COBS+CRC  payload codec | encode again")
    traffic: tuple[tuple[m.Message, int, m.Lane], ...] = (
        (BATCH, 1, m.Lane.BULK),
        (STATUS, 2, m.Lane.BULK),
        (ACK, 0, m.Lane.CONTROL),
    )
    for name, (msg, seq, lane) in zip(
        ("TRAJECTORY_BATCH x16", "STATUS", "ACK"), traffic, strict=True
    ):
        codec_row(name, msg, seq, lane, repeat)
    stream = b"".join(framing.encode(msg, seq, lane=lane) for msg, seq, lane in traffic)
    dec = framing.FrameDecoder()
    feed = per_call(lambda: dec.feed(stream), 2000, repeat) / 3
    print(f"  FrameDecoder.feed, the three in one chunk: {feed:6.1f} µs per frame")


def link_pair(config: LinkConfig | None = None) -> tuple[Link, Link, list[int]]:
    host = Link(Role.HOST, config)
    device = Link(Role.DEVICE, identity=IDENTITY)
    host.connect(0, 0x5EED)
    device.receive(host.data_to_send(), 0)
    host.receive(device.data_to_send(), 0)
    return host, device, [0]


def link_round(host: Link, device: Link, clock: list[int]) -> int:
    """One batch's worth of the drawing's traffic; returns the frames it moved."""
    clock[0] += 20_000
    now = clock[0]
    host.send(m.TrajectoryBatch(now, BATCH.points, False), now)
    events = device.receive(host.data_to_send(), now)
    assert any(isinstance(e, Delivered) for e in events)
    device.set_credit(now, 256)
    device.send(STATUS, now, lane=m.Lane.CONTROL)
    back = device.data_to_send()  # the STATUS and an ACK
    host.receive(back, now)
    host.tick(now + 100_000)
    device.receive(host.data_to_send(), now + 100_000)  # the host's ACK answering it
    return 4


def lane_round(lane: TxLane, clock: list[int]) -> None:
    """One frame through a sender lane: queued, sent, its deadline read, acknowledged."""
    clock[0] += 1000
    lane.push(STATUS_REQUEST)
    lane.due(clock[0])
    lane.deadline()
    lane.ack((lane.last_acked + 1) & 0xFF, clock[0] + 1000)
    lane.deadline()


def link_rows(repeat: int) -> None:
    fixed = TxLane(4, ADAPTIVE.rto_us)
    rtt = RttEstimator(ADAPTIVE.rto_us, ADAPTIVE.rto_min_us, ADAPTIVE.rto_max_us)
    adaptive = TxLane(4, ADAPTIVE.rto_us, rtt)
    lane_us = [
        per_call(functools.partial(lane_round, lane, [0]), 3000, repeat)
        for lane in (fixed, adaptive)
    ]
    print(
        "  TxLane alone, push + due + ack + 2 deadline per frame: fixed timeout"
        f" {lane_us[0]:5.2f} µs, adaptive (a round-trip sample per ACK) {lane_us[1]:5.2f} µs"
    )
    for name, config in (("", None), (" (host: adaptive timeout)", ADAPTIVE)):
        host, device, clock = link_pair(config)
        frames = link_round(host, device, clock)
        us = per_call(functools.partial(link_round, host, device, clock), 1000, repeat) / frames
        print(
            f"  Link pair{name}, the drawing's mix (batch, STATUS, ACK each way), send +"
            f" receive + data_to_send + tick: {us:6.1f} µs per frame"
        )


def drawing_row(repeat: int) -> None:
    sys.path.insert(0, str(ROOT / "tools"))
    from emulator_realtime import drawing

    from firmware_model.emulator.cosim import cosimulate
    from firmware_model.emulator.device import DeviceConfig, EmulatedDevice
    from firmware_model.emulator.scripted_host import ScriptedHost

    pts = drawing(60.0)
    spent = {"send": 0.0, "receive": 0.0, "tick": 0.0, "data_to_send": 0.0}
    originals = {name: getattr(Link, name) for name in spent}

    def timed(name: str) -> Callable[..., Any]:
        fn = originals[name]

        def wrapper(*args: Any, **kw: Any) -> Any:
            t0 = time.process_time()
            try:
                return fn(*args, **kw)
            finally:
                spent[name] += time.process_time() - t0

        return wrapper

    cosimulate(EmulatedDevice(DeviceConfig()), ScriptedHost(pts), speed=None)  # warm-up (JIT)
    walls, cpus, links, frames = [], [], [], (0, 0)
    try:
        for name in spent:
            setattr(Link, name, timed(name))
        for _ in range(repeat):
            for name in spent:
                spent[name] = 0.0
            t0, c0 = time.perf_counter(), time.process_time()
            res = cosimulate(EmulatedDevice(DeviceConfig()), ScriptedHost(pts), speed=None)
            walls.append(time.perf_counter() - t0)
            cpus.append(time.process_time() - c0)
            links.append(dict(spent))
            assert res.finished
            frames = (res.host.link.stats.frames_sent, res.host.link.stats.frames_received)
    finally:
        for name, fn in originals.items():
            setattr(Link, name, fn)
    k = cpus.index(min(cpus))
    link_s = sum(links[k].values())
    parts = ", ".join(f"{name} {s:.3f}" for name, s in links[k].items())
    print(
        f"  60 s drawing in-process (cosimulate, --speed max), best of {repeat}: CPU "
        f"{cpus[k]:.3f} s (wall {walls[k]:.3f} s); link core {link_s:.3f} s CPU "
        f"({100 * link_s / cpus[k]:.0f}%: {parts}); frames host->device {frames[0]}, "
        f"device->host {frames[1]}; {1e6 * link_s / (frames[0] + frames[1]):.1f} µs of link "
        "core per frame (both sides)"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=7, help="rounds per figure (best is printed)")
    ap.add_argument("--no-drawing", action="store_true", help="skip the 60 s drawing")
    args = ap.parse_args()
    codec_rows(args.repeat)
    link_rows(args.repeat)
    if not args.no_drawing:
        drawing_row(max(1, args.repeat // 2))


if __name__ == "__main__":
    main()
