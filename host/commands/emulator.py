"""Run the emulated robot behind a pseudo-terminal, as a stand-in for /dev/rfcomm0.

The firmware model (cycle-accurate, fixed point) and the protocol's device side run behind
a raw pty whose path is printed (and, with --link, symlinked).  Open it like the real
robot's serial port: `omnipen draw --port /tmp/omnipen0`, pyserial, socat.  The host may
close and reopen the port at will; the device keeps its state.  SIGUSR1 hangs up on the host
(a lost Bluetooth link); Ctrl-C or SIGTERM stops and writes the outputs.

Time: the serial line runs at 115200 8N1 in virtual time (50 MHz cycles) both ways.  With
--speed max virtual time races ahead while the robot is drawing, and holds before an
underrun or watchdog expiry until the host writes (up to --hold-grace wall seconds), so an
idle host never makes the robot starve merely because of the speed-up.  See docs/EMULATOR.md.

Examples:
  omnipen emulator --link /tmp/omnipen0 --paper ink.png --paper ink.svg
  omnipen emulator --speed max --faults flip=0.01,drop=0.005,dup=0.001 --seed 7
  omnipen emulator --speed max --record run.npz    # then: omnipen replay run.npz
"""

from __future__ import annotations

import argparse


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from firmware_model.emulator.cli import add_arguments as emulator_arguments

    emulator_arguments(parser)


def run(args: argparse.Namespace) -> int:
    from firmware_model.emulator.cli import run as run_emulator

    return run_emulator(args)
