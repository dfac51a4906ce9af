"""tools/rtl.py: argument errors and the cosim dispatch give one-line messages (the build
itself runs minutes of synthesis and lives outside the suite: see docs/RTL.md)."""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path

import pytest

TOOL = Path(__file__).resolve().parents[2] / "tools" / "rtl.py"


def run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, str(TOOL), *args], capture_output=True, text=True)


def test_build_needs_out() -> None:
    proc = run("build")
    assert proc.returncode == 2 and "--out" in proc.stderr and "Traceback" not in proc.stderr


@pytest.mark.skipif(
    importlib.util.find_spec("firmware_model.rtl.cosim") is not None,
    reason="cosim exists: its own tests cover it",
)
def test_cosim_missing_is_one_line() -> None:
    proc = run("cosim", "--ticks", "10")
    assert proc.returncode == 2
    assert proc.stderr.strip().count("\n") == 0 and "cosim" in proc.stderr
