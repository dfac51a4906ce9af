"""Print the tracking error of the discrete law on the paper's circle and square.

For the 50 mm circle and the 100 mm square at a pen speed of 50 mm/s (issue target: ≤ 0.5 mm;
the paper measured 3.0 mm on hardware), with the fixed-point device and the default profile,
for several initial yaws θ0 and both odometry headings (the default mid-step heading and the
paper's eq. 15 as written, ``odometry_heading = "start"``).  Two measures: ``e(k)``, the
paper's |r(k-1) - x(k)| at the ticks, and ``path``, the largest distance of the inked 1 ms path
from the reference segments.

Usage: ``python tools/tracking_error.py [--speed MM_S]``.
"""

from __future__ import annotations

import argparse
import math

from firmware_model.profile import DEFAULT_PROFILE
from firmware_model.reference import circle, square
from firmware_model.sim import simulate


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--speed", type=float, default=50.0, help="pen speed, mm/s (default 50)")
    args = ap.parse_args()
    tc = DEFAULT_PROFILE.tc_ms / 1000.0
    shapes = {
        "circle R=50": circle(50.0, args.speed, tc),
        "square 100": square(100.0, args.speed, tc),
    }
    print(f"pen speed {args.speed:g} mm/s, Tc {DEFAULT_PROFILE.tc_ms} ms, fixed-point device")
    print(
        f"{'path':<12} {'odometry':<9} {'theta0':>7} {'max e(k) mm':>12} {'rms e(k) mm':>12}"
        f" {'path dev mm':>12}"
    )
    for heading in ("midpoint", "start"):
        profile = DEFAULT_PROFILE.replace(odometry_heading=heading)
        for name, ref in shapes.items():
            worst = 0.0
            for theta0 in (0.0, math.pi / 2, math.pi, 3 * math.pi / 2):
                res = simulate(ref, profile, theta0=theta0)
                dev = res.path_deviation_mm()
                worst = max(worst, res.ek_max_mm, dev)
                print(
                    f"{name:<12} {heading:<9} {theta0:7.3f} {res.ek_max_mm:12.4f}"
                    f" {res.rms_error_mm:12.4f} {dev:12.4f}"
                )
            print(f"{name:<12} {heading:<9} {'worst':>7} {worst:12.4f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
