"""``python -m firmware_model.emulator``: the emulator without the omnipen CLI (used by spawn)."""

from __future__ import annotations

import argparse
import os
import sys

from firmware_model.emulator.cli import add_arguments, run
from protocol.errors import OmnipenError


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m firmware_model.emulator",
        description="The emulated omnipen robot behind a pseudo-terminal.",
    )
    add_arguments(parser)
    args = parser.parse_args(argv)
    try:
        return run(args)
    except OmnipenError as err:
        print(f"emulator: error: {err}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    code = main()
    # The outputs (trace, paper, record, summary) are written and closed by now; skip the
    # interpreter's teardown of numba and LLVM, which took about 1 s that a drawing host
    # waits for in EmulatorProcess.stop.
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)
