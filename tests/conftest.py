"""Shared pytest set-up: hypothesis profiles and the ``--port`` option for hardware tests.

Hypothesis profiles (select with ``HYPOTHESIS_PROFILE=<name>``):

* ``ci`` (default): few examples, no deadline; keeps the suite fast on 2 cores.
* ``thorough``: many examples, for deep fuzzing before a release or when touching numerics.

Hardware tests take the ``device_port`` fixture: the emulator by default, or a real robot with
``pytest --port /dev/rfcomm0``.
"""

from __future__ import annotations

import os

import pytest
from hypothesis import HealthCheck, settings

settings.register_profile(
    "ci",
    max_examples=40,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.register_profile(
    "thorough",
    max_examples=5000,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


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
