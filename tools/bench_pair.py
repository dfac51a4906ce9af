"""Paired A/B of the headless model between two checkouts, for changes smaller than the noise.

On a shared machine the model's speed drifts by half between phases of a minute or so, so
two separate runs of ``tools/bench_firmware.py`` cannot resolve a 10% change.  This runs one
worker process per checkout (each imports its own ``firmware_model``), both alive at once,
and alternates single :func:`~firmware_model.sim.simulate` calls of bench_firmware's drawing
between them (A B, B A, A B, ...), timing each by the worker's CPU time.  It prints both
medians and the median of the paired ratios A/B, and each worker's digests (so a speed-up
that moved a bit shows).

Usage: ``python tools/bench_pair.py OTHER_CHECKOUT [--plant ideal|realistic|float] [--runs N]``
(A is this checkout, B the other, e.g. ``git worktree add /tmp/base main``).
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent.parent


def worker(root: str) -> int:
    """Serve ``simulate`` calls: a plant name per stdin line, its CPU seconds per stdout line."""
    sys.path[:0] = [root, os.path.join(root, "tools")]
    from bench_firmware import drawing

    from firmware_model.plant_profile import load_plant
    from firmware_model.sim import simulate

    ref = drawing()
    kw: dict[str, dict[str, Any]] = {n: {"plant": load_plant(n)} for n in ("ideal", "realistic")}
    kw["float"] = {"fixed": False}
    digests = []
    for name, k in kw.items():
        r = simulate(ref, **k)  # compiles or loads the cache
        digests.append(f"{name} {r.ink_digest[:8]}/{r.trace_digest[:8]}")
    print(" ".join(digests), flush=True)
    for line in sys.stdin:
        c0 = time.process_time()
        simulate(ref, **kw[line.strip()])
        print(time.process_time() - c0, flush=True)
    return 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("other", help="the other checkout (B)")
    ap.add_argument("--plant", choices=("ideal", "realistic", "float"), default="ideal")
    ap.add_argument("--runs", type=int, default=20, help="paired runs (default 20)")
    ap.add_argument("--worker", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.worker:
        return worker(args.worker)
    other = Path(args.other).resolve()
    if not (other / "firmware_model" / "sim.py").is_file():
        print(f"bench_pair: {other} is not a checkout of this repository", file=sys.stderr)
        return 2
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    procs = [
        subprocess.Popen(
            [sys.executable, __file__, "-", "--worker", str(root)],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
            cwd="/",
            env=env,
        )
        for root in (HERE, other)
    ]
    pipes = [(p.stdin, p.stdout) for p in procs]
    try:
        for label, root, (_, out) in zip("AB", (HERE, other), pipes, strict=True):
            assert out is not None
            print(f"{label} {root}: {out.readline().strip()}")
        times: list[list[float]] = [[], []]
        for i in range(args.runs):
            for w in (0, 1) if i % 2 == 0 else (1, 0):
                inp, out = pipes[w]
                assert inp is not None and out is not None
                inp.write(args.plant + "\n")
                inp.flush()
                times[w].append(float(out.readline()))
    finally:
        for p in procs:
            if p.stdin:
                p.stdin.close()
            p.wait()
    a, b = times
    ratio = statistics.median(x / y for x, y in zip(a, b, strict=True))
    print(
        f"{args.plant}: A median {statistics.median(a) * 1e3:.1f} ms (min {min(a) * 1e3:.1f}), "
        f"B median {statistics.median(b) * 1e3:.1f} ms (min {min(b) * 1e3:.1f}); "
        f"A/B paired median {ratio:.3f} over {args.runs} runs (CPU time)"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
