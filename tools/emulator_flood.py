"""Flood the emulator's pty with random bytes, then check it still answers HELLO (prints figures).

A child emulator runs at ``--speed max``; this tool writes ``--mb`` MiB (default 10) of
seeded random bytes into its pty as fast as the port takes them (the emulator reads only
while its virtual 115200-baud line keeps up, so the writes block like on a real port),
then a HELLO, and waits for HELLO_REPLY.  It prints the wall time, the virtual line time,
the device's error counters and what it executed (nothing).

The test suite floods the sans-I/O device with the same 10 MiB
(tests/emulator/test_emu_device.py); this tool adds the pty in between.
"""

from __future__ import annotations

import argparse
import os
import select
import threading
import time

import numpy as np

from firmware_model.emulator import spawn
from protocol.events import Connected
from protocol.link import Link, Role


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mb", type=float, default=10.0, help="MiB of random bytes (default 10)")
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    total = int(args.mb * (1 << 20))
    data = np.random.default_rng(args.seed).integers(0, 256, total, dtype=np.uint8).tobytes()
    with spawn(speed="max", status_hz=0) as emu:
        fd = os.open(emu.port, os.O_RDWR | os.O_NOCTTY)
        received = bytearray()
        stop = threading.Event()

        def drain() -> None:
            while not stop.is_set():
                r, _, _ = select.select([fd], [], [], 0.05)
                if r:
                    received.extend(os.read(fd, 65536))

        reader = threading.Thread(target=drain, daemon=True)
        reader.start()
        t0 = time.monotonic()
        view = memoryview(data)
        while view:
            n = os.write(fd, view[: 1 << 16])
            view = view[n:]
        t_write = time.monotonic() - t0
        link = Link(Role.HOST)
        link.connect(round(time.monotonic() * 1e6), 1234)
        os.write(fd, link.data_to_send())
        answered = False
        deadline = time.monotonic() + 300
        seen = 0
        while not answered and time.monotonic() < deadline:
            time.sleep(0.01)
            chunk = bytes(received[seen:])
            seen += len(chunk)
            events = link.receive(chunk, round(time.monotonic() * 1e6))
            answered = any(isinstance(e, Connected) for e in events)
            out = link.data_to_send()
            if out:
                os.write(fd, out)
        t_all = time.monotonic() - t0
        stop.set()
        reader.join(1)
        os.close(fd)
        s = emu.stop()
    lk, dv = s["link"], s["device"]
    print(f"flood: {total} random bytes ({args.mb:g} MiB) into {emu.pty} at --speed max")
    print(f"  written in {t_write:.1f} s wall; HELLO answered: {answered} after {t_all:.1f} s wall")
    print(f"  virtual time {s['virtual_s']:.1f} s (line time of the flood at 115200 8N1)")
    print(
        f"  device: bytes received {dv['bytes_received']}, CRC errors {lk['crc_errors']}, "
        f"other frame errors {lk['frame_errors']}, frames executed {dv['frames_executed']}, "
        f"points executed {s['points_executed']}, state {s['state']}, "
        f"ink length {s['ink_length_mm']} mm"
    )


if __name__ == "__main__":
    main()
