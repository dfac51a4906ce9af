"""Plan a picture or vector art into a pen trajectory (one point per Tc).

Reads INPUT (PNG, JPEG or anything OpenCV decodes), finds the paper's picture curves, orders
them to shorten pen-up travel, smooths them with least-squares B-splines and samples the pen
path every Tc on a sheet of --width-mm x --height-mm (origin bottom-left, y up).  Prints the
statistics; -o writes the plan file (JSON) for `omnipen draw`, --svg a preview.

INPUT may also be:
  art.svg     vector art: paths, shapes, transforms, viewBox and units are read and its curves
              drawn as they are (no Canny, no smoothing), one vertex per --speed x Tc.  An
              SVG whose width/height state a unit (mm, cm, in, pt, px at 96/in) keeps its size,
              its page's top-left corner on the drawing area's top-left corner (SVG's y points
              down, the paper's up: y_paper = height - y_svg); otherwise, or with --fit, the art
              is fitted into the drawing area.  --layer picks groups by id or inkscape:label.
  clip.mp4    a video file (any OpenCV reads): frame --frame N (default 0) or --sharpest
  camera:N    a picture from capture device N (the paper's live-camera host)

The drawing area may be at most 10 m (10000 mm) on a side; larger sizes are refused at once.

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

from host.commands.argtypes import number, odd_or_zero, output_file

#: Planning options whose value is converted; every other planning dest is a PlanConfig field.
_CONVERTED = ("config", "start", "canny", "settle_ms", "tc_ms")
#: Options choosing what of the input is drawn (host.planner.inputs.InputOptions).
_INPUT = ("fit", "layers", "frame", "sharpest")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "input", type=Path, metavar="INPUT", help="picture, SVG, video file or camera:N"
    )
    parser.add_argument(
        "-o", "--output", type=output_file, metavar="PLAN", help="write the plan file"
    )
    parser.add_argument("--svg", type=output_file, metavar="FILE", help="write an SVG preview")
    parser.add_argument("--json", action="store_true", help="print the statistics as JSON")
    add_plan_options(parser)


def add_plan_options(
    parser: argparse.ArgumentParser, *, speed_flag: str = "--speed", titles: str = "{}"
) -> None:
    """Add the planner's options (--config and PlanConfig overrides) to ``parser``.

    ``speed_flag`` names the pen-down speed option (for a command whose --speed means
    something else); ``titles`` formats the title of every option group.  Read them
    back with :func:`plan_config` and :func:`plan_options_given`.
    """
    positive, non_negative = number(above=0), number(at_least=0)
    added = [
        parser.add_argument(
            "--config", type=Path, metavar="TOML", help="planner options ([plan] table)"
        )
    ]
    g = parser.add_argument_group(titles.format("paper"))
    added += [
        g.add_argument(
            "--width-mm",
            dest="width_mm",
            type=positive,
            metavar="MM",
            help="drawing area width (default 150)",
        ),
        g.add_argument(
            "--height-mm",
            dest="height_mm",
            type=positive,
            metavar="MM",
            help="drawing area height (default 120)",
        ),
        g.add_argument(
            "--margin-mm",
            dest="margin_mm",
            type=non_negative,
            metavar="MM",
            help="margin on every side (default 5)",
        ),
        g.add_argument(
            "--start",
            type=number(),
            nargs=2,
            metavar=("X", "Y"),
            help="pen start position in mm (default 0 0)",
        ),
    ]
    g = parser.add_argument_group(titles.format("SVG and video input"))
    added += [
        g.add_argument(
            "--fit",
            action="store_const",
            const=True,
            help="SVG: fit into the drawing area even when the SVG states its size",
        ),
        g.add_argument(
            "--layer",
            dest="layers",
            action="append",
            metavar="NAME",
            help="SVG: draw only this group (id or inkscape:label); repeatable",
        ),
        g.add_argument(
            "--frame",
            type=number(int, at_least=0),
            metavar="N",
            help="video: use frame N, counting from 0 (default 0)",
        ),
        g.add_argument(
            "--sharpest",
            action="store_const",
            const=True,
            help="video: use the sharpest frame (largest variance of the Laplacian)",
        ),
    ]
    g = parser.add_argument_group(titles.format("picture curves"))
    added += [
        g.add_argument(
            "--blur",
            dest="blur_ksize",
            type=odd_or_zero,
            metavar="K",
            help="Gaussian blur kernel, 0 = off (3)",
        ),
        g.add_argument(
            "--canny",
            type=non_negative,
            nargs=2,
            metavar=("LOW", "HIGH"),
            help="Canny thresholds (default: automatic from the median)",
        ),
        g.add_argument(
            "--min-curve",
            dest="min_curve_px",
            type=number(int, at_least=2),
            metavar="PX",
            help="drop curves with fewer pixels (default 2: keep all)",
        ),
        g.add_argument(
            "--order",
            choices=("greedy", "improved"),
            help="greedy nearest neighbour (paper) or improved (default)",
        ),
    ]
    g = parser.add_argument_group(titles.format("fewer pen lifts"))
    added += [
        g.add_argument(
            "--merge",
            choices=("auto", "on", "off"),
            help="join curves into longer pen-down strokes (auto, default: with fast sampling)",
        ),
        g.add_argument(
            "--bridge-mm",
            dest="bridge_mm",
            type=non_negative,
            metavar="MM",
            help="longest pen-down bridge along the picture's edges (default 40)",
        ),
        g.add_argument(
            "--jump-mm",
            dest="jump_mm",
            type=non_negative,
            metavar="MM",
            help="longest straight pen-down jump between strokes drawn in a row (default 3)",
        ),
        g.add_argument(
            "--min-stroke-mm",
            dest="min_stroke_mm",
            type=non_negative,
            metavar="MM",
            help="skip strokes shorter than this (default 0: draw all)",
        ),
    ]
    g = parser.add_argument_group(titles.format("smoothing"))
    added += [
        g.add_argument(
            "--epsilon",
            dest="epsilon_px",
            type=positive,
            metavar="PX",
            help="Douglas-Peucker tolerance in pixels (default 1)",
        ),
        g.add_argument("--degree", type=int, choices=(1, 3), help="B-spline degree (default 3)"),
        g.add_argument(
            "--fit-tolerance",
            dest="fit_tolerance_px",
            type=non_negative,
            metavar="PX",
            help="add knots where the fit strays more (default 1; 0 = DP knots only)",
        ),
    ]
    g = parser.add_argument_group(titles.format("trajectory"))
    added += [
        g.add_argument(
            "--sampling",
            choices=("fast", "paper", "arclength"),
            help="fast (default): time-optimal within the pen, wheel and device limits; paper: "
            "one pixel per Tc; arclength: trapezoid per curve (--speed, --accel)",
        ),
        g.add_argument(
            "--robot-profile",
            dest="robot_profile",
            metavar="TOML",
            help="robot profile whose motor, gear, wheels and limits bound the fast motion "
            "(default: the paper's robot)",
        ),
        g.add_argument(
            "--tc-ms", type=positive, metavar="MS", help="control period Tc (default 20)"
        ),
        g.add_argument(
            speed_flag,
            dest="max_speed_mm_s",
            type=positive,
            metavar="MM_S",
            help="pen-down speed limit, arclength mode (default 20)",
        ),
        g.add_argument(
            "--accel",
            dest="accel_mm_s2",
            type=positive,
            metavar="MM_S2",
            help="acceleration (default 100)",
        ),
        g.add_argument(
            "--travel-speed",
            dest="travel_speed_mm_s",
            type=positive,
            metavar="MM_S",
            help="pen-up speed limit (default 50)",
        ),
        g.add_argument(
            "--d-max",
            dest="d_max_mm",
            type=positive,
            metavar="MM",
            help="largest x or y move per Tc (default 2.0, as the robot profile)",
        ),
        g.add_argument(
            "--settle-ms",
            type=non_negative,
            metavar="MS",
            help="pen servo settle time (default 150)",
        ),
    ]
    parser.set_defaults(plan_options={a.dest: a.option_strings[0] for a in added})


def plan_options_given(args: argparse.Namespace) -> list[str]:
    """The planning options given on the command line (as typed, e.g. ``--width-mm``)."""
    options: dict[str, str] = args.plan_options
    return [flag for dest, flag in options.items() if getattr(args, dest) is not None]


def plan_config(args: argparse.Namespace) -> Any:
    """The PlanConfig from --config and the planning options given on the command line."""
    from host.planner.config import PlanConfig, load_plan_config

    config = load_plan_config(args.config) if args.config else PlanConfig()
    changes: dict[str, Any] = {
        dest: getattr(args, dest)
        for dest in args.plan_options
        if dest not in _CONVERTED + _INPUT and getattr(args, dest) is not None
    }
    if args.start is not None:
        changes["start_x_mm"], changes["start_y_mm"] = args.start
    if args.canny is not None:
        changes["canny_low"], changes["canny_high"] = args.canny
    if args.settle_ms is not None:
        changes["pen_settle_s"] = args.settle_ms / 1000.0
    elif getattr(args, "robot_profile", None):  # the servo's settle time is the robot's
        from firmware_model.profile import load_profile

        changes["pen_settle_s"] = load_profile(args.robot_profile).pen_settle_ms / 1000.0
    if args.tc_ms is not None:
        changes["tc_s"] = args.tc_ms / 1000.0
    return dataclasses.replace(config, **changes)


def input_options(args: argparse.Namespace) -> Any:
    """The InputOptions (SVG layers and fit, video frame) given on the command line."""
    from host.planner.inputs import InputOptions

    return InputOptions(
        fit=bool(args.fit),
        layers=tuple(args.layers or ()),
        frame=args.frame,
        sharpest=bool(args.sharpest),
    )


def _text(stats: dict[str, Any], args: argparse.Namespace) -> str:
    s = stats
    curves = f"{s['curves']} ({s['open_curves']} open, {s['closed_curves']} closed), "
    if s["image_width"] == 0:  # vector art (SVG, vpype): no picture figures
        rows = [
            ("curves", curves + f"{s['curve_pixels']} vertices (vector art: no Canny)"),
            ("scale", f"{s['scale_mm_per_px']:.4f} (paper mm per SVG mm)"),
        ]
    else:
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
            ("curves", curves + f"{s['curve_pixels']} pixels"),
            (
                "control points",
                f"{s['control_points']} (degree {s['degree']}; DP knots "
                f"{s['knots']}, added {s['knots_added']})",
            ),
            (
                "fit error",
                f"max {s['fit_max_error_px']:.3f} px, RMS {s['fit_rms_error_px']:.3f} px",
            ),
            ("scale", f"{s['scale_mm_per_px']:.4f} mm/px"),
        ]
    rows += [
        (
            "pen-up travel",
            f"greedy {s['travel_greedy_mm']:.1f} mm, improved "
            f"{s['travel_improved_mm']:.1f} mm (using {s['order']})",
        ),
        (
            "samples",
            f"{s['samples']} ({s['pen_lifts']} pen lifts), max step {s['max_step_mm']:.3f} mm",
        ),
        (
            "merged",
            f"{s['merge_joins']} joins, {s['bridge_length_mm']:.1f} mm of bridges, "
            f"{s['skipped_strokes']} short strokes skipped",
        ),
        ("ink / travel", f"{s['ink_length_mm']:.1f} mm / {s['travel_length_mm']:.1f} mm"),
        ("fidelity", f"coverage {s['coverage']:.4f}, excess {s['excess']:.4f}"),
        (
            "peaks",
            f"pen {s['peak_pen_speed_mm_s']:.0f} mm/s, {s['peak_pen_accel_mm_s2']:.0f} mm/s2; "
            f"wheels {s['peak_wheel_speed_rad_s']:.2f} rad/s, "
            f"{s['peak_wheel_accel_rad_s2']:.0f} rad/s2",
        ),
        ("duration", f"{s['estimated_duration_s']:.1f} s"),
    ]
    if args.output:
        rows.append(("plan", str(args.output)))
    if args.svg:
        rows.append(("svg", str(args.svg)))
    width = max(len(k) for k, _ in rows)
    return "\n".join(f"{k:<{width}}  {v}" for k, v in rows)


def run(args: argparse.Namespace) -> int:
    config = plan_config(args)  # refuses bad sizes before the heavy planner imports
    from host.planner.inputs import plan_input
    from host.planner.planfile import save_plan
    from host.planner.svg import write_svg

    plan = plan_input(args.input, config, input_options(args))
    if args.output:
        save_plan(plan, args.output)
    if args.svg:
        write_svg(plan, args.svg)
    stats = plan.stats.to_dict()
    text = json.dumps(stats, sort_keys=True) if args.json else _text(stats, args)
    print(text, flush=True)
    return 0
