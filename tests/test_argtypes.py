"""The shared argparse parsers (host.commands.argtypes) and the planning options that
`omnipen plan` and `omnipen draw` share (host.commands.plan.add_plan_options)."""

from __future__ import annotations

import argparse
import dataclasses
import os
from pathlib import Path

import pytest

from host.cli import build_parser
from host.commands.argtypes import number, odd_or_zero, output_file
from host.commands.draw import load_input
from host.commands.plan import plan_config, plan_options_given
from host.planner.config import PlanConfig
from protocol.errors import ConfigError

ACCEPTED = [
    (number(), "-2.5", -2.5),
    (number(), "1e3", 1000.0),
    (number(above=0), "0.001", 0.001),
    (number(at_least=0), "0", 0.0),
    (number(at_least=1, at_most=2), "2", 2.0),
    (number(int), "-7", -7),
    (number(int, at_least=0), "0", 0),
    (number(int, at_least=0), "1" + "0" * 400, 10**400),
    (odd_or_zero, "0", 0),
    (odd_or_zero, "7", 7),
]

REJECTED = [
    (number(), "x", "not a number: 'x'"),
    (number(), "inf", "must be a finite number: 'inf'"),
    (number(), "nan", "must be a finite number: 'nan'"),
    (number(above=0), "0", "must be a positive number: '0'"),
    (number(above=0), "inf", "must be a positive number: 'inf'"),
    (number(at_least=0), "-1", "must be a number >= 0: '-1'"),
    (number(above=0.5), "0.5", "must be a number > 0.5: '0.5'"),
    (number(at_least=1, at_most=2), "2.5", "must be a number >= 1 and <= 2: '2.5'"),
    (number(int), "1.5", "not an integer: '1.5'"),
    (number(int, at_least=2), "1", "must be >= 2: '1'"),
    (number(int, above=0), "0", "must be a positive integer: '0'"),
    (odd_or_zero, "4", "must be 0 or an odd kernel size: '4'"),
    (odd_or_zero, "-3", "must be 0 or an odd kernel size: '-3'"),
    (odd_or_zero, "three", "not an integer: 'three'"),
]


@pytest.mark.parametrize(("parse", "text", "expected"), ACCEPTED)
def test_accepted_values(parse: object, text: str, expected: float) -> None:
    assert callable(parse)
    value = parse(text)
    assert value == expected and type(value) is type(expected)


@pytest.mark.parametrize(("parse", "text", "message"), REJECTED)
def test_rejected_values_say_why(parse: object, text: str, message: str) -> None:
    assert callable(parse)
    with pytest.raises(argparse.ArgumentTypeError) as exc:
        parse(text)
    assert str(exc.value) == message


def test_an_output_file_needs_a_writable_folder_now(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Checked when the command line is read, not when a long run writes its result."""
    assert output_file(str(tmp_path / "robot.toml")) == tmp_path / "robot.toml"
    monkeypatch.chdir(tmp_path)
    assert output_file("plan.json") == Path("plan.json")  # the current folder
    (tmp_path / "a-file").write_text("")
    for text, message in (
        (str(tmp_path / "missing" / "x.toml"), f"no such folder '{tmp_path / 'missing'}'"),
        (str(tmp_path / "a-file" / "x.toml"), f"no such folder '{tmp_path / 'a-file'}'"),
        (str(tmp_path), "is a folder, not a file name"),
    ):
        with pytest.raises(argparse.ArgumentTypeError) as exc:
            output_file(text)
        assert str(exc.value) == f"{text}: {message}"
    # Root may write anywhere, so the permission check is taken from os.access: a folder
    # that exists but may not be written (or entered).
    monkeypatch.setattr("os.access", lambda path, mode: mode != os.W_OK | os.X_OK)
    with pytest.raises(argparse.ArgumentTypeError, match=r"the folder '\.' is not writable"):
        output_file("plan.json")


def test_bad_bounds_are_programming_errors() -> None:
    with pytest.raises(ValueError, match="one lower bound"):
        number(above=0, at_least=0)
    with pytest.raises(TypeError, match="int or float"):
        number(str)  # type: ignore[arg-type]


# the same planning options for both commands, as (plan argv, draw argv)
PLAN_ARGV = [
    "--width-mm", "90", "--height-mm", "70", "--margin-mm", "2", "--start", "1", "-2",
    "--blur", "5", "--canny", "10", "40", "--min-curve", "4", "--order", "greedy",
    "--epsilon", "1.5", "--degree", "1", "--fit-tolerance", "0", "--sampling", "arclength",
    "--tc-ms", "10", "--accel", "80", "--travel-speed", "40", "--d-max", "1.5",
    "--settle-ms", "120", "--merge", "on", "--bridge-mm", "3", "--jump-mm", "4",
    "--min-stroke-mm", "0.5", "--robot-profile", "robot.toml",
]  # fmt: skip
#: PlanConfig fields that only a --config TOML sets (fast sampling's fine tuning)
CONFIG_ONLY = {"merge_gap_px", "jump_budget", "lift_mm", "start_theta_deg", "fast_speed_mm_s",
               "fast_travel_speed_mm_s", "fast_accel_mm_s2", "chord_tolerance_px"}  # fmt: skip
EXPECTED = dataclasses.replace(
    PlanConfig(),
    width_mm=90.0, height_mm=70.0, margin_mm=2.0, start_x_mm=1.0, start_y_mm=-2.0,
    blur_ksize=5, canny_low=10.0, canny_high=40.0, min_curve_px=4, order="greedy",
    epsilon_px=1.5, degree=1, fit_tolerance_px=0.0, sampling="arclength", tc_s=0.010,
    max_speed_mm_s=7.0, accel_mm_s2=80.0, travel_speed_mm_s=40.0, d_max_mm=1.5,
    pen_settle_s=0.120, merge="on", bridge_mm=3.0, jump_mm=4.0, min_stroke_mm=0.5,
    robot_profile="robot.toml",
)  # fmt: skip


def _parse(*argv: str) -> argparse.Namespace:
    return build_parser().parse_args(list(argv))


def test_every_planning_option_reaches_the_plan_config() -> None:
    assert all(getattr(EXPECTED, f.name) != f.default for f in dataclasses.fields(PlanConfig)
               if f.name != "canny_sigma" and f.name not in CONFIG_ONLY)  # fmt: skip
    plan_args = _parse("plan", "in.png", *PLAN_ARGV, "--speed", "7")
    draw_args = _parse("draw", "in.png", *PLAN_ARGV, "--pen-speed", "7", "--speed", "3")
    assert plan_config(plan_args) == EXPECTED
    assert plan_config(draw_args) == EXPECTED
    assert draw_args.speed == "3"  # draw's --speed stays the emulator's


def test_both_commands_have_the_same_planning_options() -> None:
    plan_flags = set(_parse("plan", "in.png").plan_options.values())
    draw_flags = set(_parse("draw", "in.png").plan_options.values())
    assert "--speed" in plan_flags and "--pen-speed" not in plan_flags
    assert draw_flags == plan_flags - {"--speed"} | {"--pen-speed"}
    assert {"--config", "--tc-ms", "--blur", "--settle-ms"} <= plan_flags


def test_config_file_then_options(tmp_path: Path) -> None:
    toml = tmp_path / "plan.toml"
    toml.write_text("[plan]\ndegree = 1\nwidth_mm = 80\n")
    args = _parse("draw", "in.png", "--config", str(toml), "--width-mm", "60")
    assert plan_config(args) == dataclasses.replace(PlanConfig(), degree=1, width_mm=60.0)
    assert plan_options_given(args) == ["--config", "--width-mm"]


def test_draw_rejects_planning_options_for_a_plan_file(tmp_path: Path) -> None:
    plan_file = tmp_path / "house.json"
    plan_file.write_text("{}")
    args = _parse("draw", str(plan_file), "--blur", "5", "--pen-speed", "9", "--speed", "2")
    with pytest.raises(ConfigError, match=r"^--blur, --pen-speed: planning options apply"):
        load_input(args)
