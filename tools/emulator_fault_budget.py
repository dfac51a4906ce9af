"""Which host link settings keep the ink identical on a faulty emulated link (prints a table).

Co-simulates (no pty, simulated wall clock, the real runner and hold rule at ``--speed max``)
a 20 s zigzag under ``--faults flip=0.01,drop=0.005,dup=0.001`` for several seeds and host
settings (points per batch, go-back-N window, retransmission timeout), and reports for each
whether the run finished with the clean run's ink digest, the underruns, and how often the
hold's grace expired (the host's retransmissions did not fit the hold margin).

Usage: ``python tools/emulator_fault_budget.py [--seeds 3] [--margin-ms 1000]``.
"""

from __future__ import annotations

import argparse
import time

from firmware_model.emulator.cosim import cosimulate
from firmware_model.emulator.device import DeviceConfig, EmulatedDevice
from firmware_model.emulator.faults import FaultSpec
from firmware_model.emulator.hold import HoldPolicy
from firmware_model.emulator.scripted_host import ScriptedHost
from protocol import messages as m
from protocol.events import LinkConfig

FAULTS = FaultSpec(flip=0.01, drop=0.005, dup=0.001)
SETTINGS = [(16, 4, 200_000), (16, 1, 50_000), (4, 4, 200_000), (4, 1, 50_000), (2, 4, 200_000)]


def zigzag(legs: int = 6, leg_mm: float = 30.0) -> list[m.Point]:
    pts = [m.Point(0, 0, False), m.Point(0, 0, True)]
    x, y = 0.0, 0.0
    for i in range(legs):
        x1, y1 = (leg_mm if i % 2 == 0 else 0.0), 5.0 * (i + 1)
        n = round(((x1 - x) ** 2 + (y1 - y) ** 2) ** 0.5 / 0.4)
        for k in range(1, n + 1):
            t = k / n
            pts.append(
                m.Point(round((x + (x1 - x) * t) * 1000), round((y + (y1 - y) * t) * 1000), True)
            )
        x, y = x1, y1
    pts.append(m.Point(pts[-1].x_um, pts[-1].y_um, False))
    return pts


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--margin-ms", type=float, default=1000.0)
    args = ap.parse_args()
    pts = zigzag()
    hold = HoldPolicy(margin_cycles=round(args.margin_ms * 50_000))
    clean = cosimulate(EmulatedDevice(DeviceConfig()), ScriptedHost(pts), speed=None, hold=hold)
    ref = clean.device.summary()["ink_sha256"]
    print(f"{len(pts)} points, faults {FAULTS}, hold margin {args.margin_ms:g} ms")
    print("batch window rto_ms | identical/seeds  underruns  grace-expired  sim-wall-s  cpu-s")
    for batch, window, rto in SETTINGS:
        same = underruns = expired = 0
        wall = 0.0
        t0 = time.process_time()
        for seed in range(args.seeds):
            dev = EmulatedDevice(DeviceConfig(), faults=FAULTS, seed=seed)
            host = ScriptedHost(pts, batch=batch, config=LinkConfig(window=window, rto_us=rto))
            res = cosimulate(dev, host, speed=None, hold=hold, max_cycles=600 * 50_000_000)
            s = dev.summary()
            same += res.finished and s["ink_sha256"] == ref
            underruns += sum(e["kind"] == "underrun" for e in s["events"])
            expired += res.runner.gate.expired
            wall += res.wall_s
        print(
            f"{batch:5d} {window:6d} {rto // 1000:6d} | {same:>9d}/{args.seeds:<5d} {underruns:9d}"
            f" {expired:14d} {wall / args.seeds:11.1f} {time.process_time() - t0:6.1f}"
        )


if __name__ == "__main__":
    main()
