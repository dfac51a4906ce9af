"""End-to-end fixtures: a small picture and its plan, and one clean drawing to compare with.

Every drawing here goes through a real pty (or, with ``pytest --port PORT``, a real robot):
``omnipen draw`` starts the emulator at ``--speed max`` for ``--port emu``.  The clean run is
made once per session; the other tests compare their ``ink_trace_sha256`` with it.
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import pytest

import host.client.figures  # noqa: F401  (see below)
from host.cli import main
from host.planner import PlanConfig, load_plan, save_plan
from host.planner.pipeline import plan_image

# matplotlib imported once per test process: the in-process draws below render their figures
# here instead of starting a figure child each (omnipen draw's way of hiding the import, which
# tests/e2e/test_figure_process.py checks).


def small_picture() -> np.ndarray:
    """80 x 60 px: a filled rectangle and a filled disc (two closed curves, one pen lift)."""
    img = np.full((60, 80), 230, np.uint8)
    cv2.rectangle(img, (10, 10), (40, 45), 60, cv2.FILLED)
    cv2.circle(img, (60, 30), 12, 90, cv2.FILLED)
    return img


@pytest.fixture(scope="session")
def plan_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The small picture planned on a 40 x 30 mm sheet (about 325 points, 7 s robot time).

    Paper sampling: the tests that interrupt a drawing need it to last that long (fast
    sampling draws it in under 2 s)."""
    d = tmp_path_factory.mktemp("plan")
    png = d / "small.png"
    cv2.imwrite(str(png), small_picture())
    path = d / "small.plan.json"
    save_plan(
        plan_image(png, PlanConfig(width_mm=40, height_mm=30, margin_mm=2, sampling="paper")), path
    )
    return path


@pytest.fixture(scope="session")
def plan(plan_file: Path) -> Any:
    return load_plan(plan_file)


#: Options that pin the emulator's plant for tests whose margins were measured on it (the
#: emulator defaults to the realistic plant).
EMU_PLANT_ARGS: tuple[str, ...] = ("--plant", "ideal")
#: Regression margin for e(k) of an emulated drawing (ideal plant): the clean small-picture
#: run measures 0.0060 mm, the README's house 0.0100 mm.  On a real robot the acceptance target
#: (0.5 mm) applies instead.
EMU_TRACKING_MM = 0.02
ACCEPTANCE_MM = 0.5


def port_args(port: str) -> list[str]:
    """``omnipen draw`` options for the device under test."""
    if port == "emu":
        return ["--port", "emu", "--speed", "max", *EMU_PLANT_ARGS]
    return ["--port", port]


@dataclass(frozen=True)
class Run:
    """One ``omnipen draw`` run: exit code, report.json and the output folder."""

    code: int
    report: dict[str, Any]
    out: Path


def draw_cli(plan_file: Path, out: Path, *args: str) -> Run:
    code = main(["draw", str(plan_file), "--out", str(out), "--no-progress", *args])
    report = json.loads((out / "report.json").read_text()) if code in (0, 130) else {}
    return Run(code, report, out)


@pytest.fixture(scope="session")
def clean_run(plan_file: Path, port_option: str, tmp_path_factory: pytest.TempPathFactory) -> Run:
    """The reference drawing: clean link, through ``--port emu`` (or the given device)."""
    return draw_cli(plan_file, tmp_path_factory.mktemp("clean"), *port_args(port_option))


@pytest.fixture
def emulator_only(port_option: str) -> None:
    """Skip on real hardware: the test needs the emulator's SIM report or fault injection."""
    if port_option != "emu":
        pytest.skip("needs the emulator (SIM capability / fault injection)")


@pytest.fixture
def device_port(port_option: str) -> Iterator[str]:
    """A port with a device behind it: an emulator started separately, or the real robot."""
    if port_option != "emu":
        yield port_option
        return
    from firmware_model.emulator.spawn import spawn

    with spawn(speed="max", plant="ideal") as emu:
        yield emu.port
