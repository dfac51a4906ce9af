"""How much the tick latencies move the tracking error, and why (issue 12).

With L_TRAJ the set-points of the step commanded at a Tc strobe are used from the next PID
tick on, one Ts later than before; so when e(k) is measured at tick k the wheels have had
Tc - Ts to follow that step instead of Tc.  This tool prints the paper's e(k) (max, RMS, µm)
on the 50 mm circle and the 100 mm square at 50 mm/s, and the same error measured
``--shift-ts`` PID ticks from tick k.  Run on the model *without* latencies (commit 41c81a8)
with ``--shift-ts -1`` it gives the error after Tc - Ts of following, which is what the
latency model's e(k) is if the latency explains the change.  ``--no-pwm-latency`` builds
the plant with L_PID = 0 (the duties change at the strobe), which isolates the set-point
latency's share; ``--seed`` changes the encoders' initial phase (the noise floor).

Usage: ``python tools/latency_effect.py [--shift-ts N] [--no-pwm-latency] [--json]``
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from firmware_model.profile import DEFAULT_PROFILE  # noqa: E402
from firmware_model.reference import circle, square  # noqa: E402
from firmware_model.sim import simulate  # noqa: E402


def figures(shape: str, shift_ts: int, seed: int = 0) -> dict[str, float]:
    """e(k) and e measured ``shift_ts`` Ts from tick k, in µm (max and RMS)."""
    ref = circle(50.0, 50.0) if shape == "circle" else square(100.0, 50.0)
    res = simulate(ref, DEFAULT_PROFILE.replace(d_mm=50.0), seed=seed)
    ts = DEFAULT_PROFILE.ts_ms / 1000.0
    ok = np.flatnonzero(np.isfinite(res.error_mm))
    # error_mm[k] compares true_xy[k] with ref_xy[k - 1]; take the path one Ts later instead.
    later = np.searchsorted(res.path_t_s, res.t_s[ok] + shift_ts * ts - 1e-9)
    keep = (later < len(res.path_t_s)) & (later >= 0)
    ok, later = ok[keep], later[keep]
    shifted = np.hypot(*(res.path_xy[later] - res.ref_xy[ok - 1]).T)
    e = res.error_mm[ok]
    return {
        "max_error_um": round(float(e.max()) * 1000, 2),
        "rms_error_um": round(float(np.sqrt(np.mean(e * e))) * 1000, 2),
        "max_error_shifted_um": round(float(shifted.max()) * 1000, 2),
        "rms_error_shifted_um": round(float(np.sqrt(np.mean(shifted**2))) * 1000, 2),
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--shift-ts", type=int, default=-1, help="PID ticks from tick k (default -1)")
    ap.add_argument("--seed", type=int, default=0, help="encoder-phase seed (default 0)")
    ap.add_argument("--no-pwm-latency", action="store_true", help="plant with L_PID = 0")
    ap.add_argument("--json", action="store_true", help="print JSON")
    args = ap.parse_args(argv)
    if args.no_pwm_latency:
        import firmware_model.plant as plant

        plant.L_PID = 0  # type: ignore[misc]  # plant_params reads it when a core is built
    out = {shape: figures(shape, args.shift_ts, args.seed) for shape in ("circle", "square")}
    if args.json:
        print(json.dumps(out))
    else:
        for shape, f in out.items():
            print(shape, ", ".join(f"{k} {v}" for k, v in f.items()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
