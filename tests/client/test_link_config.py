"""Which link settings ``omnipen draw`` uses for which port (host.client.drawing.link_config)."""

from __future__ import annotations

import pytest

from host.client.drawing import (
    EMULATOR_FREE_RUN_STATUS_HZ,
    DrawRequest,
    free_run_status_hz,
    link_config,
)
from host.commands.draw import EMULATOR_MAX_SPEED
from protocol.events import LinkConfig

FIXED = LinkConfig().rto_min_us  # 0: the fixed rto_us


@pytest.mark.parametrize(
    ("port", "speed", "faults", "emulator_args", "window", "rto_us", "rto_min_us"),
    [
        # --speed max: the timeout follows the round trip (noisy: from 20 ms, clean: 50 ms)
        ("emu", "max", "", (), 4, 50_000, 10_000),
        ("emu", "max", "drop=0.005", (), 4, 20_000, 10_000),
        ("emu", "max", "", ("--faults", "flip=0.01"), 4, 20_000, 10_000),
        ("emu", "max", "", ("--faults=flip=0.01",), 4, 20_000, 10_000),
        ("emu", "10", "", (), 4, 50_000, FIXED),  # a numeric speed: fixed 50 ms
        ("emu", "10", "drop=0.005", (), 1, 50_000, FIXED),
        ("emu", "1", "", (), LinkConfig().window, LinkConfig().rto_us, FIXED),  # real time
        ("/dev/rfcomm0", "max", "", (), LinkConfig().window, LinkConfig().rto_us, FIXED),
    ],
)
def test_link_config_by_port_speed_and_faults(
    port: str,
    speed: str,
    faults: str,
    emulator_args: tuple[str, ...],
    window: int,
    rto_us: int,
    rto_min_us: int,
) -> None:
    req = DrawRequest(plan=None, port=port, speed=speed, faults=faults, emulator_args=emulator_args)
    cfg = link_config(req)
    assert (cfg.window, cfg.rto_us, cfg.rto_min_us) == (window, rto_us, rto_min_us)


def test_an_explicit_link_config_wins() -> None:
    mine = LinkConfig(window=2)
    assert link_config(DrawRequest(plan=None, link=mine)) is mine


@pytest.mark.parametrize(
    ("watchdog_ms", "status_hz"),
    [
        (0, None),  # watchdog off: the emulator's own rate
        (1000, None),  # the default watchdog: 2 Hz keeps it fed
        (65535, None),
        (800, 2.1),
        (600, 3.2),
        (450, 5.0),
        (300, 10.0),
        (200, 10.0),
    ],
)
def test_the_emulator_status_rate_keeps_a_short_watchdog_fed(
    watchdog_ms: int, status_hz: float | None
) -> None:
    assert free_run_status_hz(watchdog_ms) == status_hz


def test_the_host_knows_the_emulator_free_run_rate_and_speed_limit() -> None:
    from firmware_model.emulator.cli import MAX_SPEED
    from firmware_model.emulator.device import FREE_RUN_STATUS_HZ

    assert EMULATOR_FREE_RUN_STATUS_HZ == FREE_RUN_STATUS_HZ
    assert EMULATOR_MAX_SPEED == MAX_SPEED
