"""Print what fixed point costs: the fixed-point device against the float64 reference.

On the paper's 100 mm square and 50 mm circle at 50 mm/s, for several initial yaws, prints the
largest pen-position difference between the two controllers driving the same plant (target
≤ 5 µm): closed loop at the Tc ticks and along the 1 ms path, the encoder-phase noise floor of
that measure (two fixed-point runs whose encoders start at a different fraction of a count),
and the lockstep differences on identical inputs (odometry estimate; pen position aimed at by
the command), which isolate the arithmetic.  See firmware_model/compare.py.

Usage: ``python tools/fixed_vs_float.py [--speed MM_S]``.
"""

from __future__ import annotations

import argparse
import math

from firmware_model.compare import compare
from firmware_model.profile import DEFAULT_PROFILE
from firmware_model.reference import circle, square


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--speed", type=float, default=50.0, help="pen speed, mm/s (default 50)")
    args = ap.parse_args()
    tc = DEFAULT_PROFILE.tc_ms / 1000.0
    shapes = {
        "square 100": square(100.0, args.speed, tc),
        "circle R=50": circle(50.0, args.speed, tc),
    }
    print("max pen-position difference, fixed-point device vs float64 reference, µm")
    print(f"{'path':<12} {'theta0':>6} {'tick':>7} {'1 ms':>7} {'floor':>7} {'odom':>7} {'cmd':>7}")
    for name, ref in shapes.items():
        worst = [0.0] * 5
        for theta0 in (0.0, math.pi / 2, math.pi, 3 * math.pi / 2):
            c = compare(ref, theta0=theta0)
            row = (
                c.closed_loop_tick_um,
                c.closed_loop_path_um,
                c.noise_floor_um,
                c.odometry_um,
                c.command_um,
            )
            worst = [max(a, b) for a, b in zip(worst, row, strict=True)]
            print(f"{name:<12} {theta0:6.3f} " + " ".join(f"{v:7.3f}" for v in row))
        print(f"{name:<12} {'max':>6} " + " ".join(f"{v:7.3f}" for v in worst))
    print("tick, 1 ms: closed loop; floor: fixed vs fixed with other encoder phases;")
    print("odom, cmd: lockstep on identical encoder counts (arithmetic only)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
