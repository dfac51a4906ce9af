"""Print framing overhead per message type and the trajectory batch budget.

Usage: python tools/frame_budget.py
"""

from __future__ import annotations

from protocol import framing, schema
from protocol import messages as m
from protocol.spec import SAMPLES

BAUD_BYTES_PER_S = 115_200 / 10  # 8N1: 10 bits per byte


def main() -> int:
    print(
        f"max frame on the wire: {framing.MAX_WIRE_FRAME} bytes "
        f"(body <= {framing.MAX_BODY}, payload <= {framing.MAX_PAYLOAD})"
    )
    print(f"{'message':<20} {'payload':>7} {'frame':>6} {'overhead':>8}")
    for mtype, msg in sorted(SAMPLES.items()):
        payload = len(schema.PAYLOADS[mtype].build(msg))
        wire = len(framing.encode(msg, 0 if m.default_lane(msg) is m.Lane.CONTROL else 1))
        print(f"{mtype.name:<20} {payload:>7} {wire:>6} {wire - payload:>8}")
    for n in (1, 4, 8, m.MAX_BATCH_POINTS):
        batch = m.TrajectoryBatch(0, tuple(m.Point(-(2**31), 2**31 - 1, True) for _ in range(n)))
        wire = len(framing.encode(batch, 1))
        print(
            f"TRAJECTORY_BATCH of {n:>2} points: {wire:>3} bytes = {wire / n:5.2f} bytes/point, "
            f"{BAUD_BYTES_PER_S * n / wire:6.0f} points/s at 115200 baud"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
