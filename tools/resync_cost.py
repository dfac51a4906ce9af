"""Print the resync cost: frames lost per single-byte fault (drop or flip) in a frame stream.

Usage: python tools/resync_cost.py [--frames N] [--faults K] [--seed S]
Target (issue 2): <= 1.1 frames lost per fault over >= 2000 frames and >= 100 faults.
"""

from __future__ import annotations

import argparse

from protocol.resync import measure_resync


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=5000)
    parser.add_argument("--faults", type=int, default=500)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    r = measure_resync(args.frames, args.faults, args.seed)
    print(f"frames sent            {r.frames} (mean {r.mean_frame_len:.1f} bytes on the wire)")
    print(
        f"single-byte faults     {r.faults} ({r.drops} drops, {r.flips} flips, "
        f"{r.delimiter_hits} on a delimiter)"
    )
    print(f"decoder errors         {', '.join(f'{k} {v}' for k, v in r.errors.items())}")
    print(f"frames lost            {r.lost}")
    print(f"frames never sent but decoded  {r.unsent}")
    print(f"frames lost per fault  {r.lost_per_fault:.3f}  (target <= 1.1)")
    return 0 if r.unsent == 0 and r.lost_per_fault <= 1.1 else 1


if __name__ == "__main__":
    raise SystemExit(main())
