"""At ``--speed max`` the device's periodic traffic is set for compressed time, and the robot
draws the same ink with a fraction of the emulator's steps (``DeviceConfig.free_run``)."""

from __future__ import annotations

import argparse
from pathlib import Path

import pytest

from firmware_model.emulator import cli
from firmware_model.emulator.cosim import cosimulate
from firmware_model.emulator.device import DeviceConfig, EmulatedDevice
from firmware_model.emulator.hold import HoldPolicy
from firmware_model.emulator.scripted_host import ScriptedHost
from firmware_model.emulator.wallsim import run_two_clocks
from firmware_model.profile import DEFAULT_PROFILE
from protocol.events import LinkConfig

from .helpers import square, zigzag

_DEFAULT = LinkConfig()


@pytest.mark.parametrize(
    ("argv", "status_hz", "ack_interval_us", "credit_step"),
    [
        ([], 10.0, _DEFAULT.ack_interval_us, _DEFAULT.credit_step),
        (["--speed", "50"], 10.0, _DEFAULT.ack_interval_us, _DEFAULT.credit_step),
        (["--speed", "1", "--status-hz", "3"], 3.0, _DEFAULT.ack_interval_us, 16),
        (["--speed", "max"], 2.0, 1_000_000, 64),
        (["--speed", "max", "--status-hz", "10"], 10.0, 1_000_000, 64),
        (["--speed", "max", "--status-hz", "0"], 0.0, 1_000_000, 64),
    ],
)
def test_speed_max_sets_the_periodic_traffic(
    argv: list[str], status_hz: float, ack_interval_us: int, credit_step: int
) -> None:
    parser = argparse.ArgumentParser()
    cli.add_arguments(parser)
    config, _ = cli.build(parser.parse_args([*argv, "--boot-epoch", "1"]))
    assert config.status_hz == status_hz
    assert config.link.ack_interval_us == ack_interval_us
    assert config.link.credit_step == credit_step


def test_the_credit_step_stays_within_a_quarter_of_a_small_buffer() -> None:
    small = DeviceConfig(profile=DEFAULT_PROFILE.replace(buffer_capacity=100))
    assert small.free_run().link.credit_step == 25
    tiny = DeviceConfig(profile=DEFAULT_PROFILE.replace(buffer_capacity=40))
    assert tiny.free_run().link.credit_step == _DEFAULT.credit_step  # never below the default
    smaller = DeviceConfig(profile=DEFAULT_PROFILE.replace(buffer_capacity=8))
    assert smaller.free_run().link.credit_step == 8  # nor above the capacity
    large = DeviceConfig(profile=DEFAULT_PROFILE.replace(buffer_capacity=1024))
    assert large.free_run().link.credit_step == 64


def test_free_run_traffic_draws_the_same_ink_in_a_fraction_of_the_steps() -> None:
    points = zigzag(10)
    runs = {}
    for name, config in (("default", DeviceConfig()), ("free_run", DeviceConfig().free_run())):
        res = cosimulate(EmulatedDevice(config), ScriptedHost(points), speed=None)
        assert res.finished
        dev = res.device
        assert [e["kind"] for e in dev.event_log] == ["done"]
        runs[name] = (dev.core.ink_digest(), dev.steps, dev.counters.status_sent)
    assert runs["free_run"][0] == runs["default"][0]
    # Measured 164 / 304 device steps here (a short drawing: the session's set-up and end
    # weigh in); 299 / 1167 on tools/profile_emulator.py's 60 s zigzag.
    steps = runs["free_run"][1], runs["default"][1]
    assert steps[0] < 0.6 * steps[1], steps
    statuses = runs["free_run"][2], runs["default"][2]
    assert 4 * statuses[0] <= statuses[1] <= 6 * statuses[0], statuses


def test_until_output_stops_at_a_status_and_until_reply_runs_past_it() -> None:
    """The hold rule hands the host every byte at once (``until_output``); the free run
    needs to look again only after a frame that asks for an answer (``until_reply``)."""
    stops = {}
    for flag in ("until_output", "until_reply"):
        res = cosimulate(
            EmulatedDevice(DeviceConfig()),
            ScriptedHost(zigzag(2)),
            speed=None,
            until_done=False,
            max_cycles=100_000_000,
        )
        dev = res.device
        first_status, sent, start = dev._next_status, dev.counters.status_sent, dev.now
        assert first_status is not None
        dev.run_until(start + 50_000_000, **{flag: True})
        stops[flag] = (dev.now, dev.counters.status_sent - sent, first_status)
    now, statuses, first_status = stops["until_output"]
    assert now == first_status and statuses == 1, stops
    now, statuses, first_status = stops["until_reply"]
    assert now > first_status and statuses >= 5, stops


@pytest.mark.parametrize("watchdog_ms", [600, 1000])
def test_free_run_status_keeps_a_configured_watchdog_fed_without_holds(watchdog_ms: int) -> None:
    """The real runner against the scripted host on a simulated wall clock: with the STATUS
    rate ``omnipen draw`` passes for the robot's watchdog, the host's answers feed it and
    virtual time is held once at most (at the job's start).  With 2 Hz, a 600 ms watchdog
    was held again and again in this drawing (the review of d6d931b)."""
    from host.client.drawing import free_run_status_hz
    from host.client.robot import RobotSettings

    configure = RobotSettings(watchdog_ms=watchdog_ms).configure(
        DEFAULT_PROFILE.counts_per_wheel_rev
    )
    config = DeviceConfig().free_run(status_hz=free_run_status_hz(watchdog_ms))
    run = run_two_clocks(
        EmulatedDevice(config), ScriptedHost(zigzag(20), configure=configure), rate=400.0
    )
    assert run.finished
    assert [e["kind"] for e in run.device.event_log] == ["done"]
    assert run.runner.gate.holds <= 1, run.runner.gate.holds
    assert run.runner.stats.answer_waits == 0


@pytest.mark.parametrize(
    ("argv", "warned"),
    [
        (["--speed", "max", "--status-hz", "0"], True),
        (["--speed", "max"], False),
        (["--speed", "max", "--status-hz", "0.5"], False),
        (["--speed", "max", "--status-hz", "0", "--hold", "off"], False),
        (["--speed", "10", "--status-hz", "0"], False),
        (["--speed", "max", "--status-hz", "0", "--quiet"], False),
    ],
)
def test_status_hz_0_at_speed_max_is_warned_about(
    argv: list[str],
    warned: bool,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    """Nothing but the host's wall-clock keepalive then feeds the watchdog, and each watchdog
    margin is a hold that waits for it (test below); the emulator says so in one line."""
    from firmware_model.emulator import frontend

    class _NoRun:
        def __init__(self, config: DeviceConfig, options: object) -> None:
            pass

        def run(self) -> None:
            pass

    monkeypatch.setattr(frontend, "Frontend", _NoRun)
    parser = argparse.ArgumentParser()
    cli.add_arguments(parser)
    assert cli.run(parser.parse_args([*argv, "--boot-epoch", "1"])) == 0
    err = capsys.readouterr().err
    assert (err.count("\n"), "--status-hz 0 at --speed max" in err) == (int(warned), warned)


def test_without_status_a_host_with_nothing_to_send_is_held_for_at_every_watchdog_margin() -> None:
    """Why: a host on its own wall clock (keepalive every 100 ms) against --speed max."""

    held = {}
    for hz in (None, 0.0):
        config = DeviceConfig().free_run(status_hz=hz)
        run = run_two_clocks(EmulatedDevice(config), ScriptedHost(zigzag(10)), rate=400.0)
        assert run.finished and [e["kind"] for e in run.device.event_log] == ["done"]
        held[hz] = (run.runner.gate.holds, round(run.runner.gate.hold_wall_s, 3))
    assert held[None] == (0, 0.0)
    # measured 5 holds, 0.493 s of the run's 0.537 s of simulated wall time (at 2 Hz 0.044 s):
    # each waits for the host's next keepalive, up to 100 ms
    holds, wall_s = held[0.0]
    assert 3 <= holds <= 10 and wall_s >= 0.08 * holds, held


def _emulator_config(tmp_path: Path, buffer_capacity: int) -> tuple[DeviceConfig, HoldPolicy]:
    """What ``omnipen emulator --speed max --profile small.toml`` builds."""
    toml = tmp_path / "small.toml"
    toml.write_text(f"[robot]\nbuffer_capacity = {buffer_capacity}\n")
    parser = argparse.ArgumentParser()
    cli.add_arguments(parser)
    args = ["--speed", "max", "--profile", str(toml), "--plant", "ideal", "--boot-epoch", "1"]
    config, options = cli.build(parser.parse_args(args))
    return config, options.hold


@pytest.mark.parametrize("capacity", [24, 8])
def test_a_buffer_shorter_than_the_hold_margin_finishes_with_no_underrun(
    tmp_path: Path, capacity: int
) -> None:
    # 24 slots are 480 ms of points, under the 1 s hold margin: the device was always in
    # the hold window, where virtual time moved only with host bytes, while the host waited
    # for credit that only ticks could free.  Before the fix 1 point of 203 was executed in
    # 5 s of simulated wall time (0.023 s virtual, 50 holds); `omnipen draw
    # examples/house.png` against it stayed at point 0 for 80 s.  8 slots, fewer than the
    # credit step of 16: no credit ACK could fall due, and the 2 Hz STATUS kept the 1 s
    # keepalive ACK from being sent, so the host never heard of a free slot again (8 points,
    # an underrun, then nothing: 68 s of virtual time in 1 s of simulated wall time).
    config, hold = _emulator_config(tmp_path, capacity)
    assert config.profile.buffer_capacity * config.profile.tc_ms < hold.margin_cycles // 50_000
    clean = cosimulate(EmulatedDevice(DeviceConfig().free_run()), ScriptedHost(square(20.0)))
    run = run_two_clocks(
        EmulatedDevice(config), ScriptedHost(square(20.0)), rate=400.0, wall_limit_s=1.0
    )
    gate = run.runner.gate
    assert run.finished, (run.wall_s, run.device.now, run.host.describe())
    assert [e["kind"] for e in run.device.event_log] == ["done"] and gate.expired == 0
    # the hold still worked: the host refilled inside hold windows (measured 13 holds with
    # 24 slots, 25 with 8)
    assert gate.holds > 0
    assert run.device.core.ink_digest() == clean.device.core.ink_digest()
    assert run.wall_s < 0.04  # measured 0.017 s (24 slots) and 0.021 s (8) of wall time


def test_no_status_warning_for_a_robot_without_watchdog() -> None:
    from firmware_model.emulator.frontend import FrontendOptions

    options = FrontendOptions(speed=None)
    for watchdog_ms, warned in ((0, False), (1000, True)):
        profile = DEFAULT_PROFILE.replace(watchdog_ms=watchdog_ms)
        config = DeviceConfig(profile=profile, status_hz=0.0)
        assert (cli.slow_telemetry_warning(config, options) is not None) is warned
