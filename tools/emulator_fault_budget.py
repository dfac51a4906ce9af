"""Which host link settings keep the ink identical on a faulty emulated link (prints a table).

Co-simulates (no pty, simulated wall clock, the real runner and hold rule at ``--speed max``)
a 20 s zigzag under ``--faults flip=0.01,drop=0.005,dup=0.001`` for several seeds and host
settings (points per batch, go-back-N window, retransmission timeout: fixed, or adaptive with
a floor and a ceiling), and reports for each whether the run finished with the clean run's ink
digest, the underruns, how often the hold's grace expired (the host's retransmissions did not
fit the hold margin), the simulated wall time and the host's retransmissions per run.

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
#: (points per batch, window, rto_us, rto_min_us, rto_max_us); rto_min_us 0: a fixed rto_us,
#: else the adaptive timeout (RFC 6298) with that floor and rto_max_us as its ceiling.  The
#: simulated host answers at once, so its round trips are ~0 and the floor is the estimate:
#: these rows compare floors, ceilings (backoff) and windows, not the estimator.
SETTINGS = [
    (16, 4, 200_000, 0, 0),  # the link core's default
    (16, 1, 50_000, 0, 0),  # host.client.drawing.FAST_EMU_LINK (a numeric --speed)
    (4, 4, 200_000, 0, 0),
    (4, 1, 50_000, 0, 0),
    (2, 4, 200_000, 0, 0),
    (16, 1, 10_000, 10_000, 10_000),  # ceiling = floor: no backoff
    (16, 1, 20_000, 5_000, 20_000),
    (16, 1, 20_000, 10_000, 20_000),
    (16, 1, 20_000, 10_000, 40_000),
    (16, 1, 50_000, 10_000, 50_000),
    (16, 4, 20_000, 10_000, 20_000),  # MAX_EMU_LINK (--speed max with faults)
    (16, 4, 50_000, 10_000, 50_000),  # MAX_CLEAN_EMU_LINK's timing, here with faults
]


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
    print(
        "batch window rto_ms min_ms max_ms | identical/seeds  underruns  grace-expired"
        "  sim-wall-s  retx  cpu-s"
    )
    for batch, window, rto, rto_min, rto_max in SETTINGS:
        config = LinkConfig(window=window, rto_us=rto)
        if rto_min:
            config = LinkConfig(window=window, rto_us=rto, rto_min_us=rto_min, rto_max_us=rto_max)
        same = underruns = expired = retx = 0
        wall = 0.0
        t0 = time.process_time()
        for seed in range(args.seeds):
            dev = EmulatedDevice(DeviceConfig(), faults=FAULTS, seed=seed)
            host = ScriptedHost(pts, batch=batch, config=config)
            res = cosimulate(dev, host, speed=None, hold=hold, max_cycles=600 * 50_000_000)
            s = dev.summary()
            same += res.finished and s["ink_sha256"] == ref
            underruns += sum(e["kind"] == "underrun" for e in s["events"])
            expired += res.runner.gate.expired
            wall += res.wall_s
            retx += host.link.stats.retransmits
        bounds = f"{rto_min / 1000:6g} {rto_max // 1000:6d}" if rto_min else f"{'fixed':>13s}"
        print(
            f"{batch:5d} {window:6d} {rto // 1000:6d} {bounds} | {same:>9d}/{args.seeds:<5d}"
            f" {underruns:9d} {expired:14d} {wall / args.seeds:11.1f} {retx / args.seeds:5.0f}"
            f" {time.process_time() - t0:6.1f}"
        )


if __name__ == "__main__":
    main()
