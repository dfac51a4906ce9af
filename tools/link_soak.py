"""Soak the link core: N messages each way through seeded lossy channels; print the figures.

Usage: python tools/link_soak.py [--messages N] [--seed S] [--per frame|byte] [--max-points K]
Default channel (issue 2): 2 % byte flips, 1 % byte drops, 0.5 % duplicated frames, both
directions, 115200 baud.  ``--per frame`` (default) applies flip/drop as per-frame
probabilities of one byte fault; ``--per byte`` applies them to every byte (far harsher:
a 160-byte batch then survives with probability 0.97^160 < 1 %, so use small --max-points).
Exit status 0 iff every message arrived exactly once and in order in both directions.
"""

from __future__ import annotations

import argparse
import time

from protocol.simchannel import Faults
from protocol.soak import run_soak


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--messages", type=int, default=10_000)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--per", choices=("frame", "byte"), default="frame")
    parser.add_argument("--max-points", type=int, default=16)
    parser.add_argument("--flip", type=float, default=0.02)
    parser.add_argument("--drop", type=float, default=0.01)
    parser.add_argument("--dup", type=float, default=0.005)
    args = parser.parse_args()
    faults = Faults(args.flip, args.drop, args.dup, per=args.per)
    t0 = time.perf_counter()
    r = run_soak(
        args.messages, args.messages, faults=faults, seed=args.seed, max_points=args.max_points
    )
    wall = time.perf_counter() - t0
    for name, sent, got in (
        ("host -> device", r.host_sent, r.device_received),
        ("device -> host", r.device_sent, r.host_received),
    ):
        counts = ", ".join(f"{lane.value} {len(msgs)}" for lane, msgs in sent.items() if msgs)
        same = all(got.get(lane, []) == msgs for lane, msgs in sent.items())
        print(
            f"{name}: sent {sum(map(len, sent.values()))} ({counts}); exactly once in order: {same}"
        )
    for name, c in (("host -> device", r.faults_h2d), ("device -> host", r.faults_d2h)):
        print(
            f"channel {name}: {c.frames} frames, {c.flips} flips, {c.drops} drops, "
            f"{c.dups} duplicated frames"
        )
    print(
        f"retransmitted frames: host {r.host_retransmits}, device {r.device_retransmits} "
        f"(of {r.host_frames} / {r.device_frames} frames sent)"
    )
    print("link counters: " + ", ".join(f"{k} {v}" for k, v in r.extra.items()))
    print(f"trajectory points buffered {r.points}, buffer overflows {r.overflows}")
    print(f"virtual time {r.virtual_us / 1e6:.1f} s, wall time {wall:.1f} s")
    print(f"RESULT: {'OK' if r.ok else 'FAILED'}")
    return 0 if r.ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
