"""Shared pytest set-up: hypothesis profiles and seed, and the ``--port`` option for hardware tests.

Hypothesis profiles (select with ``HYPOTHESIS_PROFILE=<name>``):

* ``ci`` (default): 40 examples per test, no deadline, no example database, so a run is
  determined by its seed; keeps the suite fast on 2 cores.
* ``thorough``: 5000 examples per test, for deep fuzzing before a release or when touching
  numerics (docs/TESTING.md: how long it takes).

The seed rotates with the code but stays reproducible: ``HYPOTHESIS_SEED=N`` if set, else the
low 32 bits of the checked-out commit (``git rev-parse HEAD``), else 0.  It is printed in the
session header (``hypothesis seed: N ...``); ``HYPOTHESIS_SEED=N pytest ...`` replays a run.

Hardware tests take the ``device_port`` fixture: the emulator by default, or a real robot with
``pytest --port /dev/rfcomm0``.
"""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings

settings.register_profile(
    "ci",
    max_examples=40,
    deadline=None,
    database=None,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.register_profile(
    "thorough",
    max_examples=5000,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


def hypothesis_seed() -> tuple[int, str]:
    """The session's hypothesis seed and where it came from."""
    given = os.environ.get("HYPOTHESIS_SEED", "").strip()
    if given:
        return int(given), "HYPOTHESIS_SEED"
    try:
        head = subprocess.run(
            ["git", "rev-parse", "HEAD"],
            cwd=Path(__file__).resolve().parent,
            capture_output=True,
            text=True,
            timeout=10,
            check=True,
        ).stdout.strip()
        return int(head[:8], 16), f"commit {head[:12]}"
    except (OSError, ValueError, subprocess.SubprocessError):
        return 0, "default (no HYPOTHESIS_SEED, no git)"


SEED, SEED_SOURCE = hypothesis_seed()


@pytest.hookimpl(tryfirst=True)
def pytest_configure(config: pytest.Config) -> None:
    # Hand the seed to hypothesis's own plugin (it reads the option in its pytest_configure),
    # unless --hypothesis-seed was given on the command line.
    if config.getoption("hypothesis_seed", None) is None:
        config.option.hypothesis_seed = str(SEED)


def pytest_report_header(config: pytest.Config) -> str:
    seed = config.getoption("hypothesis_seed", None)
    source = SEED_SOURCE if seed == str(SEED) else "--hypothesis-seed"
    return f"hypothesis seed: {seed} ({source}; replay with HYPOTHESIS_SEED={seed})"


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addoption(
        "--port",
        default="emu",
        help="port for hardware tests: 'emu' (default, start an emulator) or a device path/URL",
    )


@pytest.fixture(scope="session")
def port_option(request: pytest.FixtureRequest) -> str:
    """The ``--port`` value: ``emu`` or a real device's path or pyserial URL."""
    return str(request.config.getoption("--port"))
