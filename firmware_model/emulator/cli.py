"""Command-line options of the emulator, shared by ``omnipen emulator`` and ``python -m``.

:func:`add_arguments` declares them (argparse ``type=`` validators, so a bad value exits 2),
:func:`build` turns parsed arguments into a :class:`DeviceConfig` and
:class:`FrontendOptions`, :func:`run` runs the emulator until it is stopped.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

from firmware_model.emulator.faults import FaultSpec
from firmware_model.plant_profile import add_plant_arguments
from protocol.errors import ConfigError
from protocol.outfiles import output_file

if TYPE_CHECKING:
    from firmware_model.emulator.device import DeviceConfig
    from firmware_model.emulator.frontend import FrontendOptions


#: Largest numeric ``--speed``: far beyond what the model computes (about 1000x), and small
#: enough that the pacing's cycle arithmetic stays finite (1e308 overflowed it).
MAX_SPEED = 1e6


def speed_value(text: str) -> float | None:
    """``max`` → None, else a positive factor."""
    if text.strip().lower() == "max":
        return None
    try:
        v = float(text)
    except ValueError as err:
        raise argparse.ArgumentTypeError(f"speed must be a number or 'max', got {text!r}") from err
    if not 0 < v <= MAX_SPEED:
        raise argparse.ArgumentTypeError(
            f"speed must be > 0 and at most {MAX_SPEED:g} (or max), got {text!r}"
        )
    return v


def faults_value(text: str) -> FaultSpec:
    try:
        return FaultSpec.parse(text)
    except ConfigError as err:
        raise argparse.ArgumentTypeError(str(err)) from err


def _nonneg_int(text: str) -> int:
    try:
        v = int(text, 0)
    except ValueError as err:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from err
    if v < 0:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {text!r}")
    return v


def _nonneg_float(text: str) -> float:
    try:
        v = float(text)
    except ValueError as err:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from err
    if not (v >= 0 and math.isfinite(v)):
        raise argparse.ArgumentTypeError(f"expected a number >= 0, got {text!r}")
    return v


def _pos_float(text: str) -> float:
    v = _nonneg_float(text)
    if v <= 0:
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text!r}")
    return v


def _paper_path(text: str) -> Path:
    p = Path(text)
    if p.suffix.lower() not in (".png", ".svg"):
        raise argparse.ArgumentTypeError(f"paper output must end in .png or .svg, got {text!r}")
    return output_file(text)


def _bounded(low: float, high: float, unit: str) -> Callable[[str], float]:
    """A number in ``(low, high]``."""

    def parse(text: str) -> float:
        v = _nonneg_float(text)
        if not low < v <= high:
            raise argparse.ArgumentTypeError(
                f"expected a number > {low:g} and <= {high:g} {unit}, got {text!r}"
            )
        return v

    return parse


#: Default of ``--hold-watchdog-margin-ms`` (the host's STATUS rate at --speed max is chosen
#: to answer within it: host.client.drawing.free_run_status_hz).
HOLD_WATCHDOG_MARGIN_MS = 200.0


def add_arguments(parser: argparse.ArgumentParser) -> None:
    g = parser.add_argument_group("time")
    g.add_argument(
        "--speed",
        type=speed_value,
        default=1.0,
        metavar="S",
        help="1 = real time (default), N = N times faster, max = as fast as possible",
    )
    g.add_argument(
        "--hold",
        choices=("auto", "on", "off"),
        default="auto",
        help="hold virtual time for a slow host before an underrun or watchdog "
        "(auto: on unless --speed 1)",
    )
    g.add_argument(
        "--hold-grace",
        type=_nonneg_float,
        default=5.0,
        metavar="S",
        help="wall seconds to wait for a silent host before time runs on (default 5)",
    )
    g.add_argument(
        "--hold-margin-ms",
        type=_pos_float,
        default=1000.0,
        metavar="MS",
        help="virtual ms before a possible underrun at which the hold starts (default 1000)",
    )
    g.add_argument(
        "--hold-watchdog-margin-ms",
        type=_pos_float,
        default=HOLD_WATCHDOG_MARGIN_MS,
        metavar="MS",
        help="virtual ms before a watchdog expiry at which the hold starts (default 200)",
    )
    g.add_argument(
        "--duration", type=_nonneg_float, metavar="S", help="stop after S virtual seconds"
    )
    g.add_argument("--exit-on-done", action="store_true", help="stop after the first DONE")

    g = parser.add_argument_group("port and link")
    g.add_argument(
        "--link", type=Path, metavar="PATH", help="symlink to the pty, e.g. /tmp/omnipen0"
    )
    g.add_argument(
        "--faults",
        type=faults_value,
        default=FaultSpec(),
        metavar="SPEC",
        help="per-byte faults both ways: drop=P,flip=P,dup=P,delay=MS",
    )
    g.add_argument("--seed", type=_nonneg_int, default=0, help="fault seed (default 0)")
    g.add_argument(
        "--status-hz",
        type=_nonneg_float,
        default=None,
        metavar="HZ",
        help="unsolicited STATUS rate, 0 = only on request (default 10; at --speed max 2, "
        "with a 1 s keepalive and a credit ACK per 64 freed slots)",
    )

    g = parser.add_argument_group("device")
    g.add_argument("--profile", type=Path, metavar="TOML", help="robot profile (default: paper)")
    add_plant_arguments(g)
    g.add_argument(
        "--boot-epoch",
        type=_nonneg_int,
        metavar="N",
        help="HELLO_REPLY boot epoch (default: random, new on every start)",
    )

    g = parser.add_argument_group("outputs")
    g.add_argument(
        "--paper",
        type=_paper_path,
        action="append",
        default=[],
        metavar="OUT.png|OUT.svg",
        help="virtual paper: the true pen-down path, on DONE and at exit (repeatable)",
    )
    g.add_argument(
        "--paper-res",
        type=_bounded(0.0, 100.0, "px/mm"),
        default=10.0,
        metavar="PX_PER_MM",
        help="paper resolution in pixels per mm (default 10, i.e. 254 dpi)",
    )
    g.add_argument(
        "--pen-width", type=_bounded(0.0, 10.0, "mm"), default=0.5, metavar="MM",
        help="ink width (0.5)",
    )  # fmt: skip
    g.add_argument(
        "--trace", type=output_file, metavar="OUT.npz", help="true path, reference, times"
    )
    g.add_argument("--record", type=output_file, metavar="FILE", help="log host bytes for replay")
    g.add_argument("--summary", type=output_file, metavar="FILE.json", help="JSON summary at exit")
    g.add_argument("--ready-file", type=output_file, metavar="FILE.json", help=argparse.SUPPRESS)
    g.add_argument("--quiet", action="store_true", help="print nothing")


def build(args: argparse.Namespace) -> tuple[DeviceConfig, FrontendOptions]:
    """(DeviceConfig, FrontendOptions) from parsed arguments; ConfigError on bad values."""
    from firmware_model.numba_start import import_numba

    import_numba()  # before the device's kernels import it
    from firmware_model.emulator.device import DeviceConfig
    from firmware_model.emulator.frontend import FrontendOptions
    from firmware_model.emulator.hold import HoldPolicy
    from firmware_model.emulator.paper import PaperStyle
    from firmware_model.plant_profile import load_plant
    from firmware_model.profile import DEFAULT_PROFILE, load_profile

    profile = load_profile(args.profile) if args.profile else DEFAULT_PROFILE
    epoch = args.boot_epoch
    if epoch is None:
        epoch = int.from_bytes(os.urandom(4), "little")
    if epoch > 0xFFFF_FFFF:
        raise ConfigError("--boot-epoch must fit 32 bits")
    rate = {} if args.status_hz is None else {"status_hz": args.status_hz}
    config = DeviceConfig(
        profile=profile,
        **rate,
        boot_epoch=epoch,
        plant=load_plant(args.plant),
        plant_seed=args.plant_seed,
    )
    if args.speed is None:
        config = config.free_run(status_hz=args.status_hz)
    enabled = {"on": True, "off": False, "auto": args.speed != 1.0}[args.hold]
    margin = max(1, round(args.hold_margin_ms * profile.clock_hz / 1000))
    wd_margin = max(1, round(args.hold_watchdog_margin_ms * profile.clock_hz / 1000))
    options = FrontendOptions(
        speed=args.speed,
        link=args.link,
        faults=args.faults,
        seed=args.seed,
        hold=HoldPolicy(
            enabled=enabled,
            margin_cycles=margin,
            watchdog_margin_cycles=wd_margin,
            grace_s=args.hold_grace,
        ),
        record=args.record,
        paper=tuple(args.paper),
        paper_style=PaperStyle(px_per_mm=args.paper_res, pen_width_mm=args.pen_width),
        trace=args.trace,
        summary=args.summary,
        ready_file=args.ready_file,
        exit_on_done=args.exit_on_done,
        duration_s=args.duration,
        quiet=args.quiet,
    )
    return config, options


def slow_telemetry_warning(config: DeviceConfig, options: FrontendOptions) -> str | None:
    """The one-line warning for ``--speed max --status-hz 0`` with the hold and the watchdog
    on, else None.  Without periodic STATUS nothing asks a host that has nothing to send
    for an answer, so only its own wall-clock keepalive (100 ms for omnipen's client) feeds
    the watchdog: every watchdog margin of virtual time is a hold that waits for it (a
    16 s zigzag in tests/emulator/test_emu_free_run.py: 5 holds, 0.49 s of 0.54 s of wall
    time, against 0.04 s at the default 2 Hz)."""
    if options.speed is not None or config.status_hz > 0 or not options.hold.enabled:
        return None
    if config.profile.watchdog_ms == 0:
        return None
    return (
        "warning: --status-hz 0 at --speed max: only the host's wall-clock keepalives feed "
        "the watchdog, and virtual time holds for each (leave --status-hz out for 2 Hz)"
    )


def run(args: argparse.Namespace) -> int:
    """Run the emulator until SIGTERM/SIGINT (or --duration / --exit-on-done)."""
    from firmware_model.emulator.frontend import Frontend

    config, options = build(args)
    warning = slow_telemetry_warning(config, options)
    if warning is not None and not options.quiet:
        print(f"omnipen emulator: {warning}", file=sys.stderr, flush=True)
    Frontend(config, options).run()
    return 0
