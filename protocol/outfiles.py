"""Checks on files a command writes when it is done, shared by the host's and the emulator's
command lines (this is the lowest layer both import, as for the error tree).

A long run must never end in a failed write, so the folder is checked when the command line
is read: :func:`output_file` is an argparse ``type=``.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path


def output_file(text: str) -> Path:
    """A file to write later: its folder must exist and be writable now (argparse ``type=``:
    :class:`argparse.ArgumentTypeError` with a one-line message otherwise)."""
    path = Path(text)
    folder = path.parent
    if path.is_dir():
        raise argparse.ArgumentTypeError(f"{text}: is a folder, not a file name")
    if not folder.is_dir():
        raise argparse.ArgumentTypeError(f"{text}: no such folder {str(folder)!r}")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise argparse.ArgumentTypeError(f"{text}: the folder {str(folder)!r} is not writable")
    return path
