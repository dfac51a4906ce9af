"""Draw a picture with the robot: the emulator by default, or a real robot over a serial port.

INPUT is a picture (PNG, JPEG, ...), an SVG, a video file or camera:N (planned with the options
below, as `omnipen plan` does; see `omnipen plan --help`) or a plan file from `omnipen plan
-o`.  Before drawing, the plan statistics and the estimated drawing time are printed; while
drawing, a progress bar shows the points the robot has executed, the mm of ink drawn, the ETA
and the retransmitted frames.

--port emu (the default) starts the emulator on a pseudo-terminal in a child process and stops
it afterwards (--speed, --faults, --seed, --plant and --plant-seed are passed to it; the
default plant, realistic, errs like a real robot, --plant ideal is the robot exactly as the
firmware believes it).  Any other PORT is a device
path (/dev/rfcomm0, /dev/ttyUSB0, an emulator's /dev/pts/N) or a pyserial URL
(socket://host:port, spy:///dev/rfcomm0 for a hexdump): the same client drives it.

Outputs in --out DIR (default omnipen-out/<INPUT name>):
  plan.svg      the planned strokes (solid) and pen-up moves (dotted)
  drawn.png     what was drawn (emulator: its true pen path; a robot: odometry) over the plan
  error.png     tracking error and yaw angle against robot time (cf. the paper's Fig. 7b)
                (--no-figures: neither png, for a quicker run)
  report.json   duration_s (robot time), wall_s, points, ink/travel length, max/RMS error,
                frames sent/retransmitted, CRC errors, underruns, ink_trace_sha256 (emulator)
  trace.npz     (emulator only) the emulator's per-tick trace
  job.json      the job journal (for --resume)

If the link drops (port hang-up, Bluetooth out of range) the client reconnects with backoff;
if the device kept its state (same boot epoch) the drawing resumes where the device is, with
no stroke drawn twice or skipped.  If it rebooted, the client stops (or, with --restart,
starts the drawing over).  Ctrl-C sends an emergency stop (pen up) and exits.

Keys (when stdin is a terminal): space or p pauses (PAUSE on the priority lane: the robot
holds its set-points, the pen stays as it is) and the same key resumes; the progress bar
shows the state the device reports; q stops like Ctrl-C.

The client keeps a job journal, job.json in DIR (plan digest, device boot epoch, last point
the device acknowledged).  If the client itself dies mid-drawing (crash, kill, closed
terminal), run `omnipen draw PLAN --port P --out DIR --resume` before the device's watchdog
stops the job: it reconnects, checks the boot epoch and the plan, asks the device where it is
and continues with no point drawn twice or skipped.  A rebooted device or another plan is a
one-line error.

Examples:
  omnipen draw examples/house.png --speed 10
  omnipen draw photo.jpg --width-mm 200 --height-mm 150 --port /dev/rfcomm0
  omnipen draw house.plan.json --port emu --speed max --faults flip=0.01,drop=0.005
  omnipen draw art.svg --fit --layer Outline
  omnipen draw clip.mp4 --sharpest --speed max
  omnipen draw house.plan.json --port /dev/rfcomm0 --out run1 --resume
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import sys
from pathlib import Path
from typing import Any

from firmware_model.plant_profile import DEFAULT_PLANT, add_plant_arguments
from host.commands.argtypes import number
from host.commands.plan import add_plan_options, input_options, plan_config, plan_options_given
from protocol.errors import ConfigError

EMU = "emu"
PLAN_SUFFIXES = (".json",)
_POSITIVE = number(above=0)


#: The emulator's largest numeric --speed (firmware_model.emulator.cli.MAX_SPEED, repeated so
#: that parsing a command line imports no firmware model; a test checks the two agree).
EMULATOR_MAX_SPEED = 1e6


def speed_value(text: str) -> str:
    if text == "max":
        return text
    try:
        value = _POSITIVE(text)
    except argparse.ArgumentTypeError:
        raise argparse.ArgumentTypeError(f"must be a positive number or max: {text!r}") from None
    if value > EMULATOR_MAX_SPEED:
        raise argparse.ArgumentTypeError(
            f"must be at most {EMULATOR_MAX_SPEED:g} (or max): {text!r}"
        )
    return text


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "input",
        type=Path,
        metavar="INPUT",
        help="picture, SVG, video, camera:N or plan file (.json)",
    )
    parser.add_argument(
        "--port",
        default=EMU,
        metavar="PORT",
        help="'emu' (default: start the emulator), a device path or a pyserial URL",
    )
    parser.add_argument(
        "--out", type=Path, metavar="DIR", help="output folder (default omnipen-out/<INPUT name>)"
    )
    parser.add_argument(
        "--theta0",
        type=number(),
        default=0.0,
        metavar="DEG",
        help="the robot's yaw at the start point, degrees (default 0)",
    )
    parser.add_argument(
        "--restart",
        action="store_true",
        help="if the device reboots mid-drawing, start the drawing over instead of stopping",
    )
    parser.add_argument(
        "--resume",
        action="store_true",
        help="continue the job a crashed client left on --port (job.json in --out)",
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument(
        "--no-figures", action="store_true", help="write no drawn.png and error.png (faster)"
    )
    parser.add_argument(
        "--robot",
        type=Path,
        metavar="TOML",
        help="send CONFIGURE with these limits, gains and watchdog (default: the device's own)",
    )
    parser.add_argument(
        "--rto-ms",
        type=_POSITIVE,
        metavar="MS",
        help="retransmission timeout (default 200; 50 for the emulator faster than real time)",
    )
    g = parser.add_argument_group("emulator (--port emu)")
    g.add_argument(
        "--speed",
        type=speed_value,
        default="1",
        metavar="S",
        help="virtual time speed: 1 = real time (default), N = N times faster, max",
    )
    g.add_argument(
        "--faults",
        default="",
        metavar="SPEC",
        help="link faults, e.g. flip=0.01,drop=0.005,dup=0.001",
    )
    g.add_argument("--seed", type=number(int, at_least=0), default=0, help="fault seed (default 0)")
    add_plant_arguments(g)
    add_plan_options(parser, speed_flag="--pen-speed", titles="{} (planning a picture INPUT)")


def load_input(args: argparse.Namespace) -> Any:
    """The Plan: read from a plan file, or planned from a picture, SVG, video or camera."""
    from host.planner import load_plan
    from host.planner.inputs import check_wire_range, is_camera, plan_input

    path: Path = args.input
    if is_camera(path):
        return plan_input(str(path), plan_config(args), input_options(args))
    check_input(args)
    if path.suffix.lower() in PLAN_SUFFIXES:
        return check_wire_range(load_plan(path), str(path))
    config = plan_config(args)
    return plan_input(path, config, input_options(args))


def check_input(args: argparse.Namespace) -> None:
    """The one-line errors found without reading INPUT (before any emulator is started): a
    missing file, planning options given with a plan file."""
    from host.planner.inputs import is_camera

    path: Path = args.input
    if is_camera(path):
        return
    if not path.exists():
        raise ConfigError(f"{path}: no such file")
    given = plan_options_given(args) if path.suffix.lower() in PLAN_SUFFIXES else []
    if given:
        flags = ", ".join(given)
        raise ConfigError(f"{flags}: planning options apply to a picture, not a plan file")


def print_plan(plan: Any, port: str, speed: str) -> None:
    """The plan's figures and estimated drawing time, before drawing."""
    s = plan.stats
    speed = speed if port == EMU else "1"
    at = ""
    if speed == "max":
        at = " (emulator at --speed max: as fast as it can compute)"
    elif float(speed) != 1:
        at = f" (~{s.estimated_duration_s / float(speed):.1f} s at --speed {speed})"
    print(
        f"plan: {s.curves} curves, {s.control_points} control points, {s.samples} points "
        f"(Tc {plan.tc_s * 1000:g} ms), {s.pen_lifts} pen lifts\n"
        f"      ink {s.ink_length_mm:.1f} mm, pen-up travel {s.travel_length_mm:.1f} mm, "
        f"size {plan.config.width_mm:g} x {plan.config.height_mm:g} mm\n"
        f"estimated drawing time: {s.estimated_duration_s:.1f} s of robot time{at}",
        flush=True,
    )


def check_port_options(
    port: str, speed: str, faults: str, plant: str = DEFAULT_PLANT, plant_seed: int = 0
) -> None:
    """--speed, --faults and the plant only make sense for the emulator we start."""
    emulator_only = faults or speed != "1" or plant != DEFAULT_PLANT
    if port != EMU and (emulator_only or plant_seed):
        raise ConfigError(
            "--speed, --faults, --plant and --plant-seed apply to the emulator only (--port emu)"
        )


def run(args: argparse.Namespace) -> int:
    from host.client.drawing import DrawRequest, make_out_dir, start_emulator, trace_file
    from host.client.figure_process import FigureProcess
    from host.client.robot import load_robot_settings

    check_port_options(args.port, args.speed, args.faults, args.plant, args.plant_seed)
    check_input(args)
    out = args.out or Path("omnipen-out") / args.input.stem
    if not args.resume:  # a resumed job's folder holds its journal: it must exist already
        make_out_dir(out)  # before any work
    request = DrawRequest(
        plan=None,
        port=args.port,
        out_dir=out,
        input_name=args.input.name,
        speed=args.speed,
        faults=args.faults,
        seed=args.seed,
        plant=args.plant,
        plant_seed=args.plant_seed,
        theta0_deg=args.theta0,
        restart_on_reboot=args.restart,
        progress=not args.no_progress,
        robot=load_robot_settings(args.robot) if args.robot else None,
        keyboard=True,
        resume=args.resume,
        figures=not args.no_figures,
    )
    if args.rto_ms is not None:
        from protocol.events import LinkConfig

        request = dataclasses.replace(request, link=LinkConfig(rto_us=round(args.rto_ms * 1000)))
    with contextlib.ExitStack() as stack:
        # The emulator child, and the child that renders the figures, import and compile
        # while this process plans the picture; the latter once either of those is done.
        emulator = figures = None
        if request.port == EMU and not request.resume:
            emulator = stack.enter_context(start_emulator(request, trace_file(request)))
        if request.figures and "matplotlib.figure" not in sys.modules:  # else no import to hide
            after = emulator.ready_file if emulator is not None else None
            figures = stack.enter_context(FigureProcess(after=after))
        plan = load_input(args)
        if figures is not None:
            figures.begin()
        print_plan(plan, args.port, args.speed)
        request = dataclasses.replace(request, plan=plan)
        return execute(request, emulator=emulator, figures=figures)


def execute(
    request: Any, command: str = "omnipen draw", emulator: Any = None, figures: Any = None
) -> int:
    """Draw ``request`` (a DrawRequest), print the outcome; the exit code (130: stopped).

    ``emulator``, ``figures``: child processes already started for it (``drawing.draw``)."""
    from host.client.drawing import draw

    outcome = draw(request, emulator=emulator, figures=figures)
    rep = outcome.report
    err = "n/a" if rep.max_error_mm is None else f"{rep.max_error_mm:.3f}"
    rms = "n/a" if rep.rms_error_mm is None else f"{rep.rms_error_mm:.3f}"
    print(
        f"drew {rep.points_executed}/{rep.points} points in {rep.duration_s:.2f} s robot time "
        f"({rep.wall_s:.2f} s wall): ink {rep.ink_length_mm:.1f} mm, error max {err} mm "
        f"RMS {rms} mm ({rep.error_source}), frames {rep.frames_sent} sent / "
        f"{rep.frames_retransmitted} retransmitted, CRC errors {rep.crc_errors}, "
        f"underruns {rep.underruns}, reconnects {rep.reconnects}"
    )
    if rep.ink_trace_sha256:
        print(f"ink trace sha256 {rep.ink_trace_sha256}")
    print("wrote " + ", ".join(str(p) for p in outcome.paths.values()))
    if not rep.completed:
        print(f"{command}: stopped: {rep.stopped_by}", file=sys.stderr)
        return 130
    return 0
