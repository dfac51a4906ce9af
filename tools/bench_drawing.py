"""Drawing time and fidelity per sampling mode, on pictures at the paper's two sizes.

For every picture and sampling mode this plans the picture (``omnipen plan`` defaults plus the
mode) and draws the plan through the emulator at ``--speed max`` (``omnipen draw``), then
prints one row: ms of robot time per Canny edge pixel (the paper: 15.2 ms, Fig. 12), the robot
time and the planner's estimate, pen lifts, coverage and excess of the true ink
(host/planner/fidelity.py), the max tracking error and underruns.  Pictures are the seeded
synthetic ones of host/planner/samples.py and the bundled house, at 280 x 210 px on 80 x 50 mm
(the paper's portrait) and 315 x 213 px on 150 x 120 mm (the paper's building).

Usage: ``python tools/bench_drawing.py [--modes fast,paper,arclength] [--pictures a,b]
[--plant ideal|realistic] [--set KEY=VALUE] [--json]``.  Robot times are virtual (the
emulator's clock), so they do not depend on the machine's load; only the wall time column does.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray

from host.client.drawing import DrawRequest, draw
from host.planner import PlanConfig, plan_image
from host.planner.samples import natural_scene, portrait

PAPER_MS_PER_EDGE_PIXEL = 15.2
SIZES = {"small": ((280, 210), (80.0, 50.0)), "large": ((315, 213), (150.0, 120.0))}
HOUSE = Path(__file__).resolve().parent.parent / "examples" / "house.png"


def _house(width: int, height: int) -> NDArray[np.uint8]:
    img = np.asarray(cv2.imread(str(HOUSE), cv2.IMREAD_GRAYSCALE), np.uint8)
    small = cv2.resize(img, (width, height), interpolation=cv2.INTER_NEAREST)
    return np.asarray(small, np.uint8)


PICTURES = {
    "portrait": lambda w, h: portrait(w, h),
    "natural_scene": lambda w, h: natural_scene(w, h),
    "house": _house,
}


def bench_one(
    name: str, size: str, mode: str, plant: str, out: Path, changes: dict[str, Any]
) -> dict[str, Any]:
    """Plan and draw one picture in one mode; the row's figures."""
    (w, h), (wmm, hmm) = SIZES[size]
    img = PICTURES[name](w, h)
    config = PlanConfig(width_mm=wmm, height_mm=hmm, sampling=mode, **changes)
    plan = plan_image(img, config)
    t0 = time.perf_counter()
    outcome = draw(
        DrawRequest(
            plan,
            out_dir=out / f"{name}-{size}-{mode}",
            input_name=name,
            speed="max",
            progress=False,
            plant=plant,
        ),
        say=lambda _text: None,
    )
    rep = outcome.report
    st = plan.stats
    return {
        "picture": f"{name} {w}x{h} @ {wmm:.0f}x{hmm:.0f} mm",
        "mode": mode,
        "edge_pixels": st.edge_pixels,
        "ms_per_edge_px": 1000.0 * rep.duration_s / st.edge_pixels,
        "robot_s": rep.duration_s,
        "estimate_s": st.estimated_duration_s,
        "estimate_off_pct": 100.0 * (st.estimated_duration_s / rep.duration_s - 1.0),
        "pen_lifts": st.pen_lifts,
        "plan_coverage": st.coverage,
        "plan_excess": st.excess,
        "coverage": rep.coverage,
        "excess": rep.excess,
        "max_error_mm": rep.max_error_mm,
        "underruns": rep.underruns,
        "completed": rep.completed,
        "wall_s": time.perf_counter() - t0,
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--modes", default="fast,paper,arclength", help="sampling modes")
    ap.add_argument("--pictures", default=",".join(PICTURES), help="picture names")
    ap.add_argument("--sizes", default="small,large", help="small (80x50 mm), large (150x120)")
    ap.add_argument(
        "--plant", default="ideal", help="emulator plant: ideal (default), realistic or FILE.toml"
    )
    ap.add_argument(
        "--set", action="append", default=[], metavar="KEY=VALUE", help="a PlanConfig field"
    )
    ap.add_argument("--json", action="store_true", help="print the rows as JSON")
    args = ap.parse_args(argv)
    changes = {k: json.loads(v) for k, v in (item.split("=", 1) for item in args.set)}
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for size in args.sizes.split(","):
            for name in args.pictures.split(","):
                for mode in args.modes.split(","):
                    rows.append(bench_one(name, size, mode, args.plant, Path(tmp), changes))
                    if not args.json:
                        _print_row(rows[-1], header=len(rows) == 1)
    if args.json:
        print(json.dumps(rows, indent=1))
        return 0
    print()
    for mode in args.modes.split(","):
        ms = [r["ms_per_edge_px"] for r in rows if r["mode"] == mode]
        print(
            f"{mode:>9}: ms per edge pixel median {statistics.median(ms):.2f}, max {max(ms):.2f} "
            f"(paper {PAPER_MS_PER_EDGE_PIXEL}, twice as fast {PAPER_MS_PER_EDGE_PIXEL / 2})"
        )
    return 0


def _print_row(r: dict[str, Any], *, header: bool) -> None:
    if header:
        print(
            f"{'picture':34} {'mode':9} {'edge px':>7} {'ms/px':>6} {'robot s':>8} {'est s':>7} "
            f"{'est %':>6} {'lifts':>5} {'cover':>6} {'excess':>6} {'max err':>7} {'under':>5} "
            f"{'wall s':>6}"
        )
    err = r["max_error_mm"]
    print(
        f"{r['picture']:34} {r['mode']:9} {r['edge_pixels']:7d} {r['ms_per_edge_px']:6.2f} "
        f"{r['robot_s']:8.2f} {r['estimate_s']:7.2f} {r['estimate_off_pct']:+6.2f} "
        f"{r['pen_lifts']:5d} {r['coverage'] or 0:6.4f} {r['excess'] or 0:6.4f} "
        f"{err if err is not None else float('nan'):7.3f} {r['underruns']:5d} {r['wall_s']:6.1f}",
        flush=True,
    )


if __name__ == "__main__":
    sys.exit(main())
