"""Plan a picture into a pen trajectory (Canny edges, curve search, B-splines, one point per Tc).

Reads INPUT (PNG, JPEG or anything OpenCV decodes), finds the paper's picture curves, orders
them to shorten pen-up travel, smooths them with least-squares B-splines and samples the pen
path every Tc on a sheet of --width-mm x --height-mm (origin bottom-left, y up).  Prints the
statistics; -o writes the plan file (JSON) for `omnipen draw`, --svg a preview.

Options override the [plan] table of --config FILE (keys as in host.planner.PlanConfig).

Examples:
  omnipen plan examples/house.png -o house.plan.json --svg house.svg
  omnipen plan photo.jpg --width-mm 200 --height-mm 150 --sampling arclength --json
"""

from __future__ import annotations

import argparse
import dataclasses
import json
from pathlib import Path
from typing import Any

# option name -> PlanConfig field (value copied as parsed)
_FIELDS = {
    "width_mm": "width_mm",
    "height_mm": "height_mm",
    "margin_mm": "margin_mm",
    "epsilon": "epsilon_px",
    "degree": "degree",
    "order": "order",
    "sampling": "sampling",
    "speed": "max_speed_mm_s",
    "accel": "accel_mm_s2",
    "travel_speed": "travel_speed_mm_s",
    "d_max": "d_max_mm",
    "blur": "blur_ksize",
    "fit_tolerance": "fit_tolerance_px",
    "min_curve": "min_curve_px",
}


def _positive(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not value > 0 or value == float("inf"):
        raise argparse.ArgumentTypeError(f"must be a positive number: {text!r}")
    return value


def _non_negative(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not value >= 0 or value == float("inf"):
        raise argparse.ArgumentTypeError(f"must be a number >= 0: {text!r}")
    return value


def _blur(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if value < 0 or (value and value % 2 == 0):
        raise argparse.ArgumentTypeError(f"must be 0 or an odd kernel size: {text!r}")
    return value


def _min_curve(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if value < 2:
        raise argparse.ArgumentTypeError(f"must be >= 2: {text!r}")
    return value


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("input", type=Path, metavar="INPUT", help="picture file")
    parser.add_argument("-o", "--output", type=Path, metavar="PLAN", help="write the plan file")
    parser.add_argument("--svg", type=Path, metavar="FILE", help="write an SVG preview")
    parser.add_argument("--json", action="store_true", help="print the statistics as JSON")
    parser.add_argument("--config", type=Path, metavar="TOML", help="planner options ([plan])")
    g = parser.add_argument_group("paper")
    g.add_argument("--width-mm", type=_positive, help="drawing area width (default 150)")
    g.add_argument("--height-mm", type=_positive, help="drawing area height (default 120)")
    g.add_argument("--margin-mm", type=_non_negative, help="margin on every side (default 5)")
    g.add_argument(
        "--start",
        type=float,
        nargs=2,
        metavar=("X", "Y"),
        help="pen start position in mm (default 0 0)",
    )
    g = parser.add_argument_group("picture curves")
    g.add_argument("--blur", type=_blur, metavar="K", help="Gaussian blur kernel, 0 = off (3)")
    g.add_argument(
        "--canny",
        type=_non_negative,
        nargs=2,
        metavar=("LOW", "HIGH"),
        help="Canny thresholds (default: automatic from the median)",
    )
    g.add_argument(
        "--min-curve",
        type=_min_curve,
        metavar="PX",
        help="drop curves with fewer pixels (default 2: keep all)",
    )
    g.add_argument(
        "--order",
        choices=("greedy", "improved"),
        help="greedy nearest neighbour (paper) or improved (default)",
    )
    g = parser.add_argument_group("smoothing")
    g.add_argument(
        "--epsilon",
        type=_positive,
        metavar="PX",
        help="Douglas-Peucker tolerance in pixels (default 1)",
    )
    g.add_argument("--degree", type=int, choices=(1, 3), help="B-spline degree (default 3)")
    g.add_argument(
        "--fit-tolerance",
        type=_non_negative,
        metavar="PX",
        help="add knots where the fit strays more (default 1; 0 = DP knots only)",
    )
    g = parser.add_argument_group("trajectory")
    g.add_argument(
        "--sampling",
        choices=("paper", "arclength"),
        help="one pixel per Tc (paper, default) or speed/accel limited",
    )
    g.add_argument(
        "--speed",
        type=_positive,
        metavar="MM_S",
        help="pen-down speed limit, arclength mode (default 20)",
    )
    g.add_argument("--accel", type=_positive, metavar="MM_S2", help="acceleration (default 100)")
    g.add_argument(
        "--travel-speed", type=_positive, metavar="MM_S", help="pen-up speed limit (default 50)"
    )
    g.add_argument(
        "--d-max",
        type=_positive,
        metavar="MM",
        help="largest x or y move per Tc (default 2.0, as the robot profile)",
    )
    g.add_argument(
        "--settle-ms", type=_non_negative, metavar="MS", help="pen servo settle time (default 150)"
    )


def build_config(args: argparse.Namespace) -> Any:
    """The PlanConfig from --config and the options given on the command line."""
    from host.planner.config import PlanConfig, load_plan_config

    config = load_plan_config(args.config) if args.config else PlanConfig()
    changes: dict[str, Any] = {
        field: getattr(args, opt)
        for opt, field in _FIELDS.items()
        if getattr(args, opt) is not None
    }
    if args.start is not None:
        changes["start_x_mm"], changes["start_y_mm"] = args.start
    if args.canny is not None:
        changes["canny_low"], changes["canny_high"] = args.canny
    if args.settle_ms is not None:
        changes["pen_settle_s"] = args.settle_ms / 1000.0
    return dataclasses.replace(config, **changes)


def _text(stats: dict[str, Any], args: argparse.Namespace) -> str:
    s = stats
    rows = [
        (
            "picture",
            f"{s['image_width']} x {s['image_height']} px, "
            f"Canny {s['canny_low']:.1f}/{s['canny_high']:.1f}",
        ),
        ("edge pixels", f"{s['edge_pixels']}"),
        (
            "removed",
            f"salt {s['salt_removed_phase1']} + branch {s['branch_removed_phase1']} "
            f"(phase 1), salt {s['salt_removed_phase3']} (phase 3), "
            f"short curves {s['short_curve_pixels_dropped']}",
        ),
        (
            "curves",
            f"{s['curves']} ({s['open_curves']} open, {s['closed_curves']} closed), "
            f"{s['curve_pixels']} pixels",
        ),
        (
            "control points",
            f"{s['control_points']} (degree {s['degree']}; DP knots "
            f"{s['knots']}, added {s['knots_added']})",
        ),
        ("fit error", f"max {s['fit_max_error_px']:.3f} px, RMS {s['fit_rms_error_px']:.3f} px"),
        (
            "pen-up travel",
            f"greedy {s['travel_greedy_mm']:.1f} mm, improved "
            f"{s['travel_improved_mm']:.1f} mm (using {s['order']})",
        ),
        ("scale", f"{s['scale_mm_per_px']:.4f} mm/px"),
        (
            "samples",
            f"{s['samples']} ({s['pen_lifts']} pen lifts), max step {s['max_step_mm']:.3f} mm",
        ),
        ("ink / travel", f"{s['ink_length_mm']:.1f} mm / {s['travel_length_mm']:.1f} mm"),
        ("duration", f"{s['estimated_duration_s']:.1f} s"),
    ]
    if args.output:
        rows.append(("plan", str(args.output)))
    if args.svg:
        rows.append(("svg", str(args.svg)))
    width = max(len(k) for k, _ in rows)
    return "\n".join(f"{k:<{width}}  {v}" for k, v in rows)


def run(args: argparse.Namespace) -> int:
    from host.planner.pipeline import plan_image
    from host.planner.planfile import save_plan
    from host.planner.svg import write_svg

    plan = plan_image(args.input, build_config(args))
    if args.output:
        save_plan(plan, args.output)
    if args.svg:
        write_svg(plan, args.svg)
    stats = plan.stats.to_dict()
    text = json.dumps(stats, sort_keys=True) if args.json else _text(stats, args)
    print(text, flush=True)
    return 0
