"""Benchmark the device model: simulated seconds per wall-clock second for a 90 s drawing.

The drawing is synthetic and deterministic: 4500 Tc points (90 s at Tc = 20 ms) in 30 strokes
of a wandering Lissajous curve at up to ~70 mm/s, with pen lifts (and their 150 ms servo
settles) between strokes, about the size and pace of the paper's building picture (section 6:
2702 points, ~90 s).  Each run is a full :func:`firmware_model.sim.simulate` (fixed-point
device, plant and recording; the trace and ink digests, computed on first use, are timed
apart).  Prints the median of 5 runs after one warm-up run
(JIT compile or cache load, timed separately), for the fixed-point device on the ideal and
the realistic plant (firmware_model/plants) and for the float reference.  Wall time depends
on machine load: on a shared 2-core machine the figures are pessimistic; the CPU-time figure
(``time.process_time``) is less so.  The digests (ink: what SIM_REPORT reports; trace:
every per-tick row and 1 ms sample) show that a speed-up moved no bit.

Usage: ``python tools/bench_firmware.py [--runs N]``.
"""

from __future__ import annotations

import argparse
import statistics
import time
from typing import Any

import numpy as np

from firmware_model.plant_profile import load_plant
from firmware_model.reference import Reference
from firmware_model.sim import simulate


def drawing(n: int = 4500, strokes: int = 30) -> Reference:
    """The benchmark drawing: ``n`` points, ``strokes`` pen-down strokes."""
    t = np.arange(n) * 0.02
    x = 60.0 * np.sin(2 * np.pi * t / 17.0) + 20.0 * np.sin(2 * np.pi * t / 3.1)
    y = 40.0 * np.sin(2 * np.pi * t / 11.0) + 10.0 * np.cos(2 * np.pi * t / 2.3)
    per = n // strokes
    pen = (np.arange(n) % per) >= 5  # five pen-up travel points at each stroke's start
    return Reference(x, y, pen)


def bench(ref: Reference, runs: int, label: str, **kw: Any) -> None:
    """Print the median realtime factor of ``runs`` simulations after a warm-up, by wall
    clock and by this process's CPU time (less sensitive to other load on the machine), and
    the time of the run's trace and ink digests (computed on demand, so not part of
    simulate)."""
    t0 = time.perf_counter()
    first = simulate(ref, **kw)
    warm = time.perf_counter() - t0
    sim_s = float(first.t_s[-1])
    walls, cpus, digests = [], [], []
    for _ in range(runs):
        t0, c0 = time.perf_counter(), time.process_time()
        res = simulate(ref, **kw)
        walls.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
        c0 = time.process_time()
        assert res.trace_digest == first.trace_digest and res.ink_digest == first.ink_digest
        digests.append(time.process_time() - c0)
    wall = statistics.median(walls)
    cpu = statistics.median(cpus)
    dig = statistics.median(digests)
    print(
        f"{label}: {len(ref)} points, {sim_s:.2f} s simulated (done={first.done}), "
        f"warm-up {warm:.2f} s, median of {runs} runs {wall:.3f} s wall / {cpu:.3f} s CPU "
        f"-> {sim_s / wall:.0f}x real time (wall), {sim_s / cpu:.0f}x (CPU); "
        f"its trace and ink digests {dig * 1e3:.0f} ms CPU ({sim_s / (cpu + dig):.0f}x CPU with "
        f"them); ink digest {first.ink_digest}, trace digest {first.trace_digest}"
    )


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5, help="timed runs (default 5)")
    args = ap.parse_args()
    ref = drawing()
    for name in ("ideal", "realistic"):
        plant = load_plant(name)
        bench(ref, args.runs, f"fixed-point device, {name} plant", plant=plant)
    bench(ref, args.runs, "float reference, ideal plant", fixed=False)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
