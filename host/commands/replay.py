"""Re-run an emulator record file headless and check that it reproduces the recorded run.

`omnipen emulator --record FILE` logs every byte the device received with its virtual
arrival cycle.  This command feeds the same bytes at the same cycles into a fresh device
built from the recorded configuration and prints the run digest (every byte the device
sent, with its cycle, plus the ink) and the ink digest.  Exit status 0 if both are
bit-identical to the recorded run, 1 if not.

Example:
  omnipen replay run.npz [--paper replay.png] [--json]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from host.commands.argtypes import output_file


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("file", type=Path, help="record file written by omnipen emulator --record")
    parser.add_argument(
        "--paper",
        type=output_file,
        action="append",
        default=[],
        metavar="OUT.png|OUT.svg",
        help="also write the replayed virtual paper",
    )
    parser.add_argument("--json", action="store_true", help="print the result as JSON")


def run(args: argparse.Namespace) -> int:
    from firmware_model.emulator.paper import write_paper
    from firmware_model.emulator.replay import replay
    from protocol.errors import ReplayError
    from protocol.provenance import describe

    result = replay(args.file)
    for path in args.paper:
        write_paper(path, result.device.core.ink_strokes())
    same = result.identical
    if args.json:
        print(
            json.dumps(
                {
                    "identical": same,
                    "run_digest": result.run_digest,
                    "ink_sha256": result.ink_sha256,
                    "recorded_run_digest": result.recorded_run_digest,
                    "recorded_ink_sha256": result.recorded_ink_sha256,
                    "end_cycle": result.end_cycle,
                    "bytes_replayed": result.bytes_replayed,
                    "recorded_by": result.recorded_by,
                }
            )
        )
    else:
        print(
            f"replayed {result.bytes_replayed} bytes to cycle {result.end_cycle} "
            f"(recorded by {describe(result.recorded_by)})"
        )
        print(f"run digest  {result.run_digest}")
        print(f"ink sha256  {result.ink_sha256}")
    if not same:
        raise ReplayError(result.difference())
    if not args.json:
        print("identical to the recorded run")
    return 0
