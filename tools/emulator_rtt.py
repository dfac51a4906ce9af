"""Round trips the host measures to an emulator at ``--speed max`` (prints a table).

Draws ``examples/house.png`` on a real emulator child (pty, ``--speed max``) through the real
client, with the adaptive retransmission timeout of host.client.drawing (MAX_EMU_LINK with
faults, MAX_CLEAN_EMU_LINK without, or ``--window/--floor-ms/--ceiling-ms``), and prints per
run the wall time, frames sent and retransmitted, and the percentiles of the round-trip
samples the link core took (RFC 6298; Karn's rule skips retransmitted frames) and of the
timeout it derived.  On a clean line every retransmission is spurious: that is how a floor
is judged.  Wall-clock figures: run it on a quiet machine, or say that it was not.

Usage: ``python tools/emulator_rtt.py [--runs 3] [--faults flip=0.01,drop=0.005,dup=0.001]
[--seed 7] [--window N --floor-ms F --ceiling-ms C]``.
"""

from __future__ import annotations

import argparse
import dataclasses
import tempfile
from pathlib import Path
from typing import ClassVar

import numpy as np

from host.client import drawing
from host.planner.pipeline import plan_image
from protocol import link as link_module
from protocol.lanes import RttEstimator

HOUSE = Path(__file__).resolve().parents[1] / "examples" / "house.png"


class RecordingEstimator(RttEstimator):
    """The link core's estimator, keeping every sample and the timeout it gave."""

    samples: ClassVar[list[tuple[int, int]]] = []

    def sample(self, rtt_us: int) -> None:
        super().sample(rtt_us)
        self.samples.append((rtt_us, self.rto))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--faults", default="", help="the emulator's --faults (default: none)")
    ap.add_argument("--seed", type=int, default=7, help="the fault seed")
    ap.add_argument("--window", type=int)
    ap.add_argument("--floor-ms", type=float)
    ap.add_argument("--ceiling-ms", type=float)
    args = ap.parse_args()
    base = drawing.MAX_EMU_LINK if args.faults else drawing.MAX_CLEAN_EMU_LINK
    changes = {"window": args.window}
    if args.floor_ms is not None:
        changes["rto_min_us"] = round(args.floor_ms * 1000)
    if args.ceiling_ms is not None:
        changes["rto_max_us"] = round(args.ceiling_ms * 1000)
        changes["rto_us"] = min(base.rto_us, changes["rto_max_us"])
    config = dataclasses.replace(base, **{k: v for k, v in changes.items() if v is not None})
    link_module.RttEstimator = RecordingEstimator  # type: ignore[misc]
    plan = plan_image(HOUSE)
    print(f"house at --speed max, faults {args.faults or 'none'}, seed {args.seed}, {config}")
    print(
        "run  wall-s  frames  retx | RTT ms: n    p50   p90   p99   max | RTO ms: p50   max"
        " | underruns  ink sha256"
    )
    for run in range(args.runs):
        RecordingEstimator.samples.clear()
        with tempfile.TemporaryDirectory() as out:
            request = drawing.DrawRequest(
                plan=plan, out_dir=Path(out), speed="max", faults=args.faults, seed=args.seed,
                progress=False, figures=False, link=config,
            )  # fmt: skip
            report = drawing.draw(request, say=lambda _: None).report
        pairs = np.array(RecordingEstimator.samples, dtype=float) / 1000
        rtt, rto = pairs[:, 0], pairs[:, 1]
        p50, p90, p99 = np.percentile(rtt, [50, 90, 99])
        ink = (report.ink_trace_sha256 or "-")[:8]
        print(
            f"{run:3d} {report.wall_s:7.2f} {report.frames_sent:7d}"
            f" {report.frames_retransmitted:5d} | {len(rtt):9d} {p50:6.2f} {p90:5.2f}"
            f" {p99:5.2f} {rtt.max():5.2f}"
            f" | {np.median(rto):10.2f} {rto.max():5.2f} | {report.underruns:9d}  {ink}"
        )


if __name__ == "__main__":
    main()
