"""Benchmark the emulator's time base through a real pty (prints figures; not a test).

1. ``--speed max``: a drawing of about 60 s of robot time is streamed over the pty by the
   scripted link-core host; prints virtual seconds, wall seconds and their ratio (the
   realtime factor), measured by the host from HELLO to DONE, and the emulator's own
   figures (holds, hold wall time).
2. ``--speed 1``: the device's tick count (from STATUS) against the host's wall clock over
   ``--wall`` seconds (default 10), idle and while drawing.

Usage: ``python tools/emulator_realtime.py [--drawing-s 60] [--wall 10] [--skip-speed1]``.
The machine's other load (2 shared cores) makes these figures pessimistic.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import serial

from firmware_model.emulator import spawn
from firmware_model.emulator.scripted_host import ScriptedHost
from protocol import messages as m
from protocol.events import Connected
from protocol.link import Link, Role

TC_S = 0.02


def drawing(seconds: float, speed_mm_s: float = 20.0) -> list[m.Point]:
    """A zigzag of 40 mm legs, 5 mm apart, with one point per Tc, ``seconds`` long."""
    n = round(seconds / TC_S)
    step = speed_mm_s * TC_S
    legs_len = 40.0 + 5.0
    pts = [m.Point(0, 0, False)]
    s = np.arange(1, n) * step
    leg = (s // legs_len).astype(int)
    u = s - leg * legs_len
    along = np.minimum(u, 40.0)
    x = np.where(leg % 2 == 0, along, 40.0 - along)
    y = leg * 5.0 + np.maximum(u - 40.0, 0.0)
    pts += [m.Point(round(a * 1000), round(b * 1000), True) for a, b in zip(x, y, strict=True)]
    pts.append(m.Point(pts[-1].x_um, pts[-1].y_um, False))
    return pts


def speed_max(seconds: float) -> None:
    pts = drawing(seconds)
    with spawn(speed="max") as emu:
        port = serial.Serial(emu.port, timeout=0.005)
        host = ScriptedHost(pts)
        t0 = time.monotonic()
        ok = host.run_over(port, timeout_s=600)
        wall = time.monotonic() - t0
        port.close()
        s = emu.stop()
    done = [e for e in host.log.events if e.kind is m.EventKind.DONE]
    virtual = done[0].tick * TC_S if done else float("nan")
    print(f"speed max: {len(pts)} points ({len(pts) * TC_S:.1f} s of drawing), done={ok}")
    print(f"  host: HELLO..DONE {virtual:.2f} s virtual in {wall:.2f} s wall")
    print(f"  realtime factor {virtual / wall:.1f}x")
    print(
        f"  emulator: {s['virtual_s']:.2f} s virtual in {s['wall_s']:.2f} s wall "
        f"({s['realtime_factor']:.1f}x incl. idle pacing), holds {s['hold']['holds']}, "
        f"held {s['hold']['hold_wall_s']:.2f} s wall, underrun/watchdog events "
        f"{sum(e['kind'] in ('underrun', 'watchdog') for e in s['events'])}"
    )


def _status(link: Link, port: serial.Serial) -> tuple[int, float]:
    link.send(m.StatusRequest(), round(time.monotonic() * 1e6))
    port.write(link.data_to_send())
    end = time.monotonic() + 2.0
    while time.monotonic() < end:
        data = port.read(max(1, port.in_waiting))
        now = time.monotonic()
        for ev in link.receive(data, round(now * 1e6)):
            msg = getattr(ev, "message", None)
            if isinstance(msg, m.Status):
                return msg.tick, now
        port.write(link.data_to_send())
    raise RuntimeError("no STATUS answer")


def speed_one(wall_s: float) -> None:
    with spawn(speed=1, status_hz=0) as emu:
        port = serial.Serial(emu.port, timeout=0.005)
        link = Link(Role.HOST)
        link.connect(round(time.monotonic() * 1e6), 99)
        port.write(link.data_to_send())
        while not any(
            isinstance(e, Connected)
            for e in link.receive(port.read(64), round(time.monotonic() * 1e6))
        ):
            pass
        k0, t0 = _status(link, port)
        time.sleep(wall_s)
        k1, t1 = _status(link, port)
        port.close()
        emu.stop()
    ticks = k1 - k0
    dt = t1 - t0
    print(f"speed 1 (idle): {ticks} ticks = {ticks * TC_S:.3f} s virtual over {dt:.3f} s wall")
    print(f"  deviation {(ticks * TC_S - dt) / dt * 100:+.3f} %")
    pts = drawing(wall_s + 2.0)
    with spawn(speed=1, status_hz=50) as emu:
        port = serial.Serial(emu.port, timeout=0.005)
        host = ScriptedHost(pts, ask_report=False)
        samples: list[tuple[int, float]] = []
        t_start = time.monotonic()

        def sample(h: ScriptedHost) -> bool:
            if h.log.statuses and (not samples or samples[-1][0] != h.log.statuses[-1].tick):
                samples.append((h.log.statuses[-1].tick, time.monotonic()))
            return time.monotonic() - t_start > wall_s + 1.0

        host.run_over(port, timeout_s=wall_s + 5, until=sample)
        port.close()
        emu.stop()
    (ka, ta), (kb, tb) = samples[2], samples[-1]
    print(
        f"speed 1 (drawing): {kb - ka} ticks = {(kb - ka) * TC_S:.3f} s virtual over "
        f"{tb - ta:.3f} s wall, deviation {((kb - ka) * TC_S - (tb - ta)) / (tb - ta) * 100:+.3f} %"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--drawing-s", type=float, default=60.0)
    ap.add_argument("--wall", type=float, default=10.0)
    ap.add_argument("--skip-speed1", action="store_true")
    args = ap.parse_args()
    speed_max(args.drawing_s)
    if not args.skip_speed1:
        speed_one(args.wall)


if __name__ == "__main__":
    main()
