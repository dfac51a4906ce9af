"""The ``omnipen`` command line: a thin argparse layer over omnipen's typed core functions.

Each sub-command lives in ``host/commands/<name>.py`` and provides ``add_arguments(parser)``
and ``run(args) -> int``; its module docstring becomes its ``--help`` text.  Command modules
import heavy libraries inside ``run`` so that ``omnipen --help`` stays fast.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import io
import os
import sys
from collections.abc import Sequence
from types import ModuleType
from typing import Any

from protocol.errors import OmnipenError

#: Sub-commands in the order ``--help`` lists them.
COMMANDS: tuple[str, ...] = ("plan", "draw", "ports", "sim", "calibrate", "emulator", "replay")


def _load(name: str) -> ModuleType:
    return importlib.import_module(f"host.commands.{name}")


class _Version(argparse.Action):
    """``--version``, looked up only when asked for (the metadata scan costs every command)."""

    def __call__(self, parser: argparse.ArgumentParser, *args: Any) -> None:
        from protocol.provenance import omnipen_version

        print(f"omnipen {omnipen_version()}")
        parser.exit()


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    """The top-level parser with one sub-parser per entry of :data:`COMMANDS` (``only``: just
    that command's, which is all that parsing its command line needs)."""
    parser = argparse.ArgumentParser(
        prog="omnipen",
        description=(
            "Plan a picture into a pen trajectory and draw it with the Shih & Lin (2017) "
            "differential-drive robot, real (over a serial port) or emulated."
        ),
    )
    parser.add_argument("--version", action=_Version, nargs=0, help="show the version and exit")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMANDS if only is None else (only,):
        mod = _load(name)
        doc = (mod.__doc__ or "").strip()
        summary = doc.splitlines()[0] if doc else name
        p = sub.add_parser(
            name,
            help=summary,
            description=doc,
            formatter_class=argparse.RawDescriptionHelpFormatter,
        )
        mod.add_arguments(p)
        p.set_defaults(_run=mod.run)
    return parser


def exit_now(code: int) -> None:
    """End the process with ``code`` once stdout and stderr are flushed, without the
    interpreter's teardown: with numba and LLVM loaded it took about 1 s after the last line
    (every file a command writes is closed when it returns; nothing registers atexit work)."""
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(OSError, ValueError):
            stream.flush()
    os._exit(code)


def console() -> None:
    """The ``omnipen`` console script: :func:`main`, then :func:`exit_now`."""
    exit_now(main())


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the process exit code."""
    # Lines reach a pipe (tee, a log, a test waiting for "connected to") as they are printed.
    if isinstance(sys.stdout, io.TextIOWrapper):
        sys.stdout.reconfigure(line_buffering=True)
    words = list(sys.argv[1:] if argv is None else argv)
    # A command's own parser imports only its module: `omnipen draw` starts its emulator child
    # sooner.  Anything else (--help, a bad command) gets every command's.
    parser = build_parser(words[0] if words and words[0] in COMMANDS else None)
    args = parser.parse_args(words)
    run = getattr(args, "_run", None)
    if run is None:
        parser.print_help()
        return 0
    try:
        return int(run(args) or 0)
    except OmnipenError as err:
        print(f"omnipen {args.command}: error: {err}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"omnipen {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # e.g. piped into head: the reader has gone, nothing to report
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
