"""Calibrate the robot's odometry with UMBmark (Borenstein & Feng 1996), adapted to the pen.

The robot drives its axle around a square of side --size-mm with turns on the spot, --runs
times clockwise and --runs times counter-clockwise, pen down, starting each run at the same
place with the same heading (the pen moves straight along the heading on the legs and on an
arc of radius D about the axle at the corners), and ends with a 5 mm lead-out along its
initial heading.  After each run, measure where the pen's line ends against where it began,
with x along the robot's initial heading and y to its left, and type "x y" in mm (a perfect
robot gives "5 0").  With --auto on an emulator the errors are read from its true ink instead.

From the clockwise and counter-clockwise centroids it computes E_d (wheel diameter ratio)
and E_b (wheel base error) with UMBmark's formulas (host/client/calibration.py) and runs
(x and, for the pen robot, y: see there) and can repeat UMBmark on the corrected geometry
(--iterations; the formulas are first order), then draws a
half turn on the spot with the corrected geometry, whose ends lie 2 D apart (type that
distance, or --auto), for the pen offset D.  It then runs UMBmark again with the corrected
geometry sent in CONFIGURE (protocol 1.1) and writes a robot TOML (--out) for
`omnipen draw --robot` and `omnipen sim --robot`.

--json prints before_mm and after_mm (UMBmark's E_max,syst before and after the correction),
the corrected r1_mm (right wheel), r2_mm, l_mm, d_mm and the run errors.

Examples:
  omnipen calibrate --port emu --plant realistic --auto --json
  omnipen calibrate --port /dev/rfcomm0 --size-mm 200 --runs 5 --out robot.toml
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from firmware_model.plant_profile import DEFAULT_PLANT, add_plant_arguments
from host.commands.argtypes import number, output_file
from host.commands.draw import speed_value
from protocol.errors import ConfigError

EMU = "emu"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--port", default=EMU, metavar="PORT", help="'emu' (default), a device path or URL"
    )
    parser.add_argument(
        "--size-mm", type=number(above=0), default=100.0, metavar="MM", help="square side (100)"
    )
    parser.add_argument(
        "--runs", type=number(int, above=0), default=5, metavar="N", help="runs per direction (5)"
    )
    parser.add_argument(
        "--speed-mm-s", type=number(above=0), default=50.0, metavar="V", help="pen speed (50)"
    )
    parser.add_argument(
        "--auto", action="store_true", help="emulator: read the errors from its true ink"
    )
    parser.add_argument(
        "--iterations",
        type=number(int, above=0),
        default=1,
        metavar="N",
        help="UMBmark passes, each correcting on top of the last (default 1)",
    )
    parser.add_argument("--no-d", action="store_true", help="skip the half turn (keep D)")
    parser.add_argument(
        "--robot", type=Path, metavar="TOML", help="settings to start from (default: paper's)"
    )
    parser.add_argument(
        "--out",
        type=output_file,
        default=Path("omnipen-calibrated.toml"),
        metavar="TOML",
        help="robot TOML to write (default omnipen-calibrated.toml)",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    g = parser.add_argument_group("emulator (--port emu)")
    g.add_argument(
        "--speed", type=speed_value, default="max", metavar="S", help="virtual time (max)"
    )
    add_plant_arguments(g)


def _ask(what: str, run: int, _result: object) -> tuple[float, float]:
    if what == "half-turn":
        prompt = "half turn: distance between the two ends of the arc, mm: "
    else:
        prompt = f"{what} run {run + 1}: end of the line against its start, 'x y' in mm: "
    while True:
        print(prompt, end="", file=sys.stderr, flush=True)
        line = sys.stdin.readline()
        if not line:
            raise ConfigError("no measurement given (end of input)")
        try:
            values = [float(v) for v in line.replace(",", " ").split()]
        except ValueError:
            values = []
        if what == "half-turn" and len(values) == 1:
            return values[0], 0.0
        if what != "half-turn" and len(values) == 2:
            return values[0], values[1]
        print("  please type the numbers asked for", file=sys.stderr)


def run(args: argparse.Namespace) -> int:
    from host.client.calibrating import (
        CalibrationPlan,
        calibrate,
        device_geometry,
        ink_measure,
        port_device,
        port_drawer,
    )
    from host.client.drawing import DrawRequest, emulator_port, link_config
    from host.client.robot import RobotSettings, load_robot_settings

    if args.port != EMU and (args.speed != "max" or args.plant_seed or args.plant != DEFAULT_PLANT):
        raise ConfigError("--speed, --plant and --plant-seed apply to the emulator only")
    plan = CalibrationPlan(
        size_mm=args.size_mm,
        runs=args.runs,
        speed_mm_s=args.speed_mm_s,
        estimate_d=not args.no_d,
        iterations=args.iterations,
    )
    base = load_robot_settings(args.robot) if args.robot else RobotSettings()
    request = DrawRequest(
        plan=None, port=args.port, speed=args.speed, plant=args.plant, plant_seed=args.plant_seed
    )
    measure = ink_measure if args.auto else _ask
    say = (lambda text: print(text, file=sys.stderr)) if args.json else print
    link = link_config(request)
    with emulator_port(request, args.out.with_suffix(".trace.npz")) as (port, _stop):
        device = port_device(port, link)
        result = calibrate(
            port_drawer(port, device, link),
            device_geometry(device, base),
            device.tc_s,
            plan,
            measure,
            base=base,
            say=say,
        )
    args.out.with_suffix(".trace.npz").unlink(missing_ok=True)
    args.out.write_text(result.settings.to_toml(), encoding="utf-8")
    out = result.to_json()
    out["robot_toml"] = str(args.out)
    if args.json:
        print(json.dumps(out, sort_keys=True))
    else:
        c = result.corrected
        print(
            f"E_max,syst before {out['before_mm']:.3f} mm, after {out['after_mm']:.3f} mm; "
            f"r1 {c.r1_mm:.4f} mm, r2 {c.r2_mm:.4f} mm, L {c.l_mm:.4f} mm, D {c.d_mm:.3f} mm; "
            f"wrote {args.out}"
        )
    return 0
