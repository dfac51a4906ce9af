"""The realistic plant's integration step: its speed against its ink, sub-steps per Ts.

A non-ideal plant integrates each Ts = 1 ms in ``substeps`` sub-steps
(:mod:`firmware_model.plant`; the realistic profile's 10 gives 0.1 ms).  Each sub-step is a
serial chain of dependent divisions and a square root, so the headless model's speed on that
plant is about inversely proportional to ``substeps``.  This tool draws
``tools/bench_firmware.py``'s drawing (4500 points, ~100 s) on the realistic plant at each
count and prints, per count:

* the realtime factor (median of ``--runs`` after a warm-up, CPU time) and the ink digest;
* the integrator's own error, open loop: the motor's speed 10 ms after a step of the duty from
  rest, through the sub-steps but with no imperfection, against the exact zero-order hold of
  the ideal plant (relative);
* the accuracy figures a user sees: the paper's e(k) (RMS and max) and the Hausdorff distance
  of the ink to the plan;
* how far the robot's path moved against the finest count (the reference): the pen tip at the
  same 1 ms sample (max and RMS over the drawing), and the two-sided distance between the two
  inks (the larger of the two directed maxima, both densified to 0.01 mm).

Prints figures; not a test.  Usage: ``python tools/plant_substeps.py [--substeps 40,10,2]``.
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_firmware import drawing

from firmware_model.metrics import densify, directed_max
from firmware_model.plant import PS_W, new_plant_state, plant_params, plant_step
from firmware_model.plant_profile import IDEAL_PLANT, PlantProfile, load_plant
from firmware_model.profile import DEFAULT_PROFILE
from firmware_model.sim import SimResult, simulate

#: Spacing both inks are densified to for their two-sided distance, mm.
SPACING_MM = 0.01


def _counts(text: str) -> list[int]:
    try:
        counts = sorted({int(v) for v in text.split(",")}, reverse=True)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a comma list of integers: {text!r}") from None
    if not counts or counts[-1] < 1 or counts[0] > 100:
        raise argparse.ArgumentTypeError("sub-step counts must be 1 .. 100")
    return counts


def _step_speed(plant: PlantProfile) -> float:
    """Motor 1's speed 10 ms after a duty step from rest (rad/s)."""
    ps, fp = new_plant_state(0), plant_params(DEFAULT_PROFILE, plant, 0)
    for _ in range(10):
        plant_step(ps, fp, 1000.0, 1000.0)
    return float(ps[PS_W])


def _ink_distance(a: SimResult, b: SimResult) -> float:
    """The larger directed maximum between the two inks, mm."""
    da, db = densify(list(a.ink), SPACING_MM), densify(list(b.ink), SPACING_MM)
    return max(directed_max(da, db), directed_max(db, da))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--substeps",
        type=_counts,
        default=_counts("40,20,10,5,3,2"),
        metavar="N,N,...",
        help="sub-step counts to run; the largest is the reference (default 40,20,10,5,3,2)",
    )
    ap.add_argument("--runs", type=int, default=5, help="timed runs per count (default 5)")
    args = ap.parse_args()
    ref = drawing()
    realistic = load_plant("realistic")
    results: dict[int, SimResult] = {}
    print(
        f"bench_firmware's drawing ({len(ref)} points) on the realistic plant "
        f"(profile default: {realistic.substeps} sub-steps); CPU time, median of {args.runs}"
    )
    exact = _step_speed(IDEAL_PLANT)
    print(
        "  substeps  step ms  realtime   ink digest  motor step error  e(k) RMS/max mm"
        "  Hausdorff mm  vs reference: same-sample max/RMS mm  ink two-sided mm"
    )
    for n in args.substeps:
        plant = dataclasses.replace(realistic, substeps=n)
        first = simulate(ref, plant=plant)  # the warm-up (compile or cache load)
        cpus = []
        for _ in range(args.runs):
            c0 = time.process_time()
            simulate(ref, plant=plant)
            cpus.append(time.process_time() - c0)
        results[n] = first
        base = results[args.substeps[0]]
        gap = np.hypot(*(first.path_xy - base.path_xy).T)
        sim_s = float(first.t_s[-1])
        motor = dataclasses.replace(IDEAL_PLANT, supply_v=DEFAULT_PROFILE.supply_v, substeps=n)
        step_error = abs(_step_speed(motor) / exact - 1.0)
        print(
            f"  {n:8d}  {1.0 / n:7.3f}  {sim_s / statistics.median(cpus):7.0f}x  "
            f"{first.ink_digest[:8]}…  {step_error:15.2%}  "
            f"{first.rms_error_mm:6.3f} / {first.ek_max_mm:6.3f}  "
            f"{first.max_error_mm:12.3f}  {gap.max():27.3f} / {np.sqrt(np.mean(gap**2)):.3f}  "
            f"{_ink_distance(first, base):16.3f}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
