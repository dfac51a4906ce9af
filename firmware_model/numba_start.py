"""Import numba without the import of coverage.py that it makes for nothing.

``numba.misc.coverage_support`` imports ``coverage`` whenever it is installed (here a
development dependency, for tools/mutation.py).  numba only uses it with
``NUMBA_JIT_COVERAGE=1`` inside a running coverage session, and the import costs about 0.15 s
of CPU in every process that plans a picture or runs the emulator, at the start of
``omnipen draw``, when three processes share the cores.  :func:`import_numba` imports numba
with ``coverage`` hidden from it, unless coverage is already loaded (a measured process) or
JIT coverage is asked for; the module stays importable for everyone else afterwards.
"""

from __future__ import annotations

import importlib
import os
import sys


def import_numba() -> None:
    """Import numba (once per process), hiding an idle coverage.py from it."""
    if "numba" in sys.modules:
        return
    if "coverage" in sys.modules or os.environ.get("NUMBA_JIT_COVERAGE", "0").strip() not in (
        "",
        "0",
    ):
        importlib.import_module("numba")
        return
    sys.modules["coverage"] = None  # type: ignore[assignment]  # ``import coverage`` fails
    try:
        numba = importlib.import_module("numba")
    finally:
        if "coverage" in sys.modules and sys.modules["coverage"] is None:
            del sys.modules["coverage"]
    if numba.core.config.JIT_COVERAGE:  # asked for in a .numba_config.yaml
        importlib.reload(importlib.import_module("numba.misc.coverage_support"))
