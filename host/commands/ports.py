"""List serial ports and say which ones have an omnipen robot (or emulator) answering.

Lists the ports pyserial finds (USB serial adapters, /dev/rfcomm* Bluetooth links, on-board
UARTs and symlinks to them), plus any PORT given (an emulator's /dev/pts/N or its --link
path, a pyserial URL).  Each port is opened and sent HELLO; a device that answers within
--timeout seconds is shown with its firmware, protocol version, boot epoch and geometry.
A port in use by a drawing is reported busy and left alone.

Examples:
  omnipen ports
  omnipen ports /tmp/omnipen0 socket://raspberrypi:5000
"""

from __future__ import annotations

import argparse
import json
import sys

from host.commands.argtypes import number


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("ports", nargs="*", metavar="PORT", help="more ports to probe")
    parser.add_argument(
        "--timeout",
        type=number(above=0),
        default=0.6,
        metavar="S",
        help="HELLO wait per port (0.6 s)",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object per port")


def run(args: argparse.Namespace) -> int:
    from host.client.probe import scan

    found = scan(args.ports, args.timeout)
    if args.json:
        for p in found:
            d = p.device_info
            row = {
                "device": p.device,
                "description": p.description,
                "omnipen": d is not None,
                "firmware_id": d.firmware_id if d else None,
                "protocol": f"{d.proto_major}.{d.proto_minor}" if d else None,
                "boot_epoch": d.boot_epoch if d else None,
                "simulated": d.simulated if d else None,
                "problem": p.problem,
            }
            json.dump(row, sys.stdout)
            sys.stdout.write("\n")
        return 0
    if not found:
        print("no serial ports found (give an emulator's port as an argument to probe it)")
        return 0
    width = max(len(p.device) for p in found)
    for p in found:
        desc = f" ({p.description})" if p.description else ""
        if p.device_info is not None:
            print(f"{p.device:<{width}}  omnipen: {p.device_info.describe()}{desc}")
        else:
            print(f"{p.device:<{width}}  no omnipen device: {p.problem}{desc}")
    answered = sum(p.answered for p in found)
    print(f"{answered} of {len(found)} port(s) answered")
    return 0
