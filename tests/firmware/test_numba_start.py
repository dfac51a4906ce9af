"""firmware_model.numba_start: numba imported without coverage.py, which stays importable."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

CHECK = """
import sys
from firmware_model.numba_start import import_numba
import_numba()
import numba.misc.coverage_support as support
print("coverage" in sys.modules, support.coverage_available)
import coverage
print(coverage.Coverage is not None)
"""


@pytest.mark.parametrize(
    ("env", "want"),
    [({}, "False False\nTrue\n"), ({"NUMBA_JIT_COVERAGE": "1"}, "True True\nTrue\n")],
)
def test_numba_skips_an_idle_coverage_import(env: dict[str, str], want: str) -> None:
    pytest.importorskip("coverage")
    out = subprocess.run(
        [sys.executable, "-c", CHECK],
        capture_output=True,
        text=True,
        check=True,
        env={**os.environ, **env},
    )
    assert out.stdout == want
