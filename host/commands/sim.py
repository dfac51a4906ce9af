"""Simulate tracking a path in-process: the paper's circle, square, or a plan file.

PATH is ``circle`` (R = 50 mm, from (R, 0), counter-clockwise), ``square`` (side 100 mm, from
the origin corner, counter-clockwise) or a plan file written by the planner.

--law discrete (default) runs the device's trajectory law of eqs. 10-13 on the firmware model
(fixed point; --float for the float reference controller) with the float64 plant.
--law continuous integrates the float law of eq. 8 (fixed-step RK4, --dt-ms, default 1 ms);
it is an analysis model outside the firmware datapath, used for the paper's Figs. 5 and 6.

The pen starts on the path's first point with yaw --theta0.  Errors are ‖reference − true pen
position‖ over the whole run (pen up and down); joint displacement is Θ = ∫ ‖(θ̇1, θ̇2)‖ dt.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
from typing import Any

from protocol.errors import ConfigError

PATH_NAMES = ("circle", "square")
LAWS = ("discrete", "continuous")
#: The paper's experiments: D = 50 mm at 50 mm/s (section 6).
DEFAULT_D_MM = 50.0
DEFAULT_SPEED_MM_S = 50.0


def _number(kind: str) -> Any:
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
        if not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"must be finite, got {text!r}")
        if kind == "positive" and not value > 0.0:
            raise argparse.ArgumentTypeError(f"must be > 0, got {text!r}")
        return value

    return parse


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("path", metavar="PATH", help="circle, square, or a plan file")
    parser.add_argument("--law", choices=LAWS, default="discrete", help="default: discrete")
    parser.add_argument(
        "--D", dest="D_mm", type=_number("positive"), metavar="MM", help="pen offset D (mm)"
    )
    parser.add_argument(
        "--theta0",
        dest="theta0_deg",
        type=_number("finite"),
        default=0.0,
        metavar="DEG",
        help="initial yaw θ0 (degrees, default 0)",
    )
    parser.add_argument(
        "--k",
        type=_number("positive"),
        metavar="GAIN",
        help="continuous law: gains k1 = k2 (1/s, default 20)",
    )
    parser.add_argument(
        "--speed-mm-s",
        dest="speed_mm_s",
        type=_number("positive"),
        metavar="V",
        help="circle/square: pen speed (mm/s, default 50)",
    )
    parser.add_argument(
        "--delta-deg",
        type=_number("finite"),
        metavar="DEG",
        help="continuous law: orientation estimate error δ = θ̂ − θ (degrees, default 0)",
    )
    parser.add_argument(
        "--dt-ms",
        type=_number("positive"),
        metavar="MS",
        help="continuous law: RK4 step (ms, default 1)",
    )
    parser.add_argument(
        "--float", dest="use_float", action="store_true", help="discrete law: float reference"
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def run(args: argparse.Namespace) -> int:
    summary = simulate_path(
        args.path,
        law=args.law,
        D_mm=args.D_mm,
        theta0_deg=args.theta0_deg,
        k=args.k,
        speed_mm_s=args.speed_mm_s,
        delta_deg=args.delta_deg,
        dt_ms=args.dt_ms,
        use_float=args.use_float,
    )
    if args.json:
        print(json.dumps(summary, sort_keys=True))
    else:
        width = max(map(len, summary))
        for key, value in summary.items():
            print(f"{key:<{width}}  {value}")
    return 0


def simulate_path(
    path: str,
    *,
    law: str = "discrete",
    D_mm: float | None = None,
    theta0_deg: float = 0.0,
    k: float | None = None,
    speed_mm_s: float | None = None,
    delta_deg: float | None = None,
    dt_ms: float | None = None,
    use_float: bool = False,
) -> dict[str, Any]:
    """Run one simulation and return the figures ``--json`` prints (ConfigError on bad input)."""

    from firmware_model import continuous

    if law not in LAWS:
        raise ConfigError(f"law must be one of {', '.join(LAWS)}, got {law!r}")
    if law == "discrete":
        for name, value in (("--k", k), ("--delta-deg", delta_deg), ("--dt-ms", dt_ms)):
            if value is not None:
                raise ConfigError(f"{name} applies to --law continuous only")
    elif use_float:
        raise ConfigError("--float applies to --law discrete only (the continuous law is float)")
    ref = _reference(path, speed_mm_s)
    D = DEFAULT_D_MM if D_mm is None else D_mm
    summary: dict[str, Any] = {
        "path": path,
        "law": law,
        "D_mm": D,
        "theta0_deg": theta0_deg,
        "path_length_mm": ref.length,
        "duration_s": ref.duration,
    }
    if law == "continuous":
        gain = continuous.PAPER_K if k is None else k
        res = continuous.simulate_continuous(
            ref,
            D_mm=D,
            theta0_rad=math.radians(theta0_deg),
            k=gain,
            delta=math.radians(delta_deg or 0.0),
            dt=(dt_ms or 1.0) / 1000.0,
        )
        summary.update(
            k=gain,
            delta_deg=delta_deg or 0.0,
            dt_ms=dt_ms or 1.0,
            integrator="rk4-fixed-step",
            joint_displacement_rad=float(res.joint_displacement_rad),
            isotropic_displacement_rad=continuous.isotropic_displacement_rad(
                ref.length, continuous.PAPER_R_MM
            ),
            max_error_mm=float(res.max_error_mm),
            rms_error_mm=float(res.rms_error_mm),
            max_abs_e1_mm=float(res.max_abs_error_xy_mm[0]),
            max_abs_e2_mm=float(res.max_abs_error_xy_mm[1]),
            final_yaw_deg=math.degrees(float(res.final_yaw_rad)),
        )
        if delta_deg:
            m = continuous.max_axis_speed_mm_s(ref)
            summary["iss_bound_mm"] = continuous.iss_error_bound_mm(
                math.radians(delta_deg), m, gain
            )
        return summary
    raise ConfigError("the discrete law needs firmware_model.sim, which is not available yet")


def _reference(path: str, speed_mm_s: float | None) -> Any:
    import numpy as np

    from firmware_model import continuous

    if speed_mm_s is not None and not (math.isfinite(speed_mm_s) and speed_mm_s > 0):
        raise ConfigError(f"--speed-mm-s must be > 0, got {speed_mm_s}")
    if path == "circle":
        return continuous.circle(50.0, speed_mm_s or DEFAULT_SPEED_MM_S)
    if path == "square":
        return continuous.square(100.0, speed_mm_s or DEFAULT_SPEED_MM_S)
    if speed_mm_s is not None:
        raise ConfigError("--speed-mm-s applies to circle and square only (a plan has its timing)")
    from host.planner import load_plan

    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"PATH must be circle, square or a plan file; no such file: {path}")
    plan = load_plan(p)
    if len(plan.points_mm) < 2:
        raise ConfigError(f"{path}: the plan has fewer than two points")
    times = np.arange(len(plan.points_mm)) * plan.tc_s
    return continuous.timed_polyline(plan.points_mm, times)
