"""`omnipen draw` end to end: clean, separately started emulator, faults, dropped link, ESTOP.

Virtual time at ``--speed max`` through a real pty; with ``pytest --port PORT`` the tests
that do not need the emulator's SIM report or fault injection run against a real robot.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
from scipy.spatial import cKDTree

from host.client.drawing import DrawRequest, draw
from host.client.outputs import trace_error, trace_ink
from host.planner.pipeline import plan_image
from protocol import messages as m
from tests.e2e.conftest import (
    ACCEPTANCE_MM,
    EMU_TRACKING_MM,
    Run,
    draw_cli,
    port_args,
)
from tests.figure_checks import drawn_png_figures, error_png_figures, svg_strokes

REQUIRED_KEYS = (
    "duration_s", "wall_s", "points", "ink_length_mm", "travel_length_mm", "max_error_mm",
    "rms_error_mm", "frames_sent", "frames_retransmitted", "crc_errors", "underruns",
    "ink_trace_sha256",
)  # fmt: skip
FAULTS = "flip=0.01,drop=0.005,dup=0.001"
EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "house.png"
#: Regression margin for the two-sided distance of the emulator's ink from the plan (ideal
#: plant): measured ink->plan 0.0248 mm, plan->ink 0.0236 mm (acceptance target 0.5 mm).
HAUSDORFF_MM = 0.05


def densify(strokes: list[np.ndarray], step_mm: float = 0.05) -> np.ndarray:
    """Points every ``step_mm`` (or closer) along every polyline."""
    out = []
    for s in strokes:
        if len(s) == 1:
            out.append(s)
            continue
        seg = np.diff(s, axis=0)
        n = np.maximum(1, np.ceil(np.hypot(*seg.T) / step_mm)).astype(int)
        for a, d, k in zip(s[:-1], seg, n, strict=True):
            out.append(a + np.linspace(0, 1, k, endpoint=False)[:, None] * d)
        out.append(s[-1:])
    return np.concatenate(out)


def hausdorff_parts(a: list[np.ndarray], b: list[np.ndarray]) -> tuple[float, float]:
    """(max distance a→b, max distance b→a) between two sets of polylines, in mm."""
    pa, pb = densify(a), densify(b)
    return float(cKDTree(pb).query(pa)[0].max()), float(cKDTree(pa).query(pb)[0].max())


def test_clean_drawing_writes_the_four_outputs_and_meets_the_targets(
    clean_run: Run, plan: Any, port_option: str
) -> None:
    assert clean_run.code == 0
    assert svg_strokes(clean_run.out / "plan.svg") == sum(len(s) > 1 for s in plan.strokes)
    shape, plan_px, covered = drawn_png_figures(clean_run.out / "drawn.png")
    eshape, ecols = error_png_figures(clean_run.out / "error.png")
    rep = clean_run.report
    print(
        f"\nclean run: max e(k) {rep['ek_max_error_mm']:.4f} mm; drawn.png {shape}, "
        f"{plan_px} plan px, {covered:.3f} under ink; error.png {eshape}, curve {ecols:.3f}"
    )
    # drawn.png is 8 x 6.4 in at 120 dpi; measured: 2875 plan px, 0.991 of them under ink.
    assert shape == (768, 960, 3) and plan_px > 2000 and covered >= 0.97
    assert eshape[1] == 960 and ecols >= 0.6  # measured 0.820: the curve spans the time axis
    assert set(REQUIRED_KEYS) <= rep.keys()
    assert rep["completed"] and rep["points"] == rep["points_executed"] == len(plan.points_mm)
    assert rep["ek_max_error_mm"] <= (EMU_TRACKING_MM if port_option == "emu" else ACCEPTANCE_MM)
    assert rep["underruns"] == 0
    assert rep["duration_s"] >= len(plan.points_mm) * plan.tc_s  # one point per Tc at most
    # robot time is dated from the tick that takes point 0, as the estimate counts (measured:
    # equal; before, the idle ticks while the first batch was sent were counted too)
    assert rep["duration_s"] == pytest.approx(rep["estimated_duration_s"], abs=0.5 * plan.tc_s)


def test_no_figures_writes_the_other_outputs_and_the_same_ink(
    clean_run: Run, plan_file: Path, tmp_path: Path, emulator_only: None
) -> None:
    run = draw_cli(plan_file, tmp_path, *port_args("emu"), "--no-figures")
    assert run.code == 0
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == ["job.json", "plan.svg", "report.json", "trace.npz"]
    assert run.report["ink_trace_sha256"] == clean_run.report["ink_trace_sha256"]
    assert run.report["max_error_mm"] == clean_run.report["max_error_mm"]


def test_drawn_ink_matches_the_plan_within_half_a_millimetre(
    clean_run: Run, plan: Any, emulator_only: None
) -> None:
    with np.load(clean_run.out / "trace.npz") as npz:
        trace = {k: npz[k] for k in npz.files}
    ink = trace_ink(trace)
    assert len(ink) == len(plan.strokes)
    ink_to_plan, plan_to_ink = hausdorff_parts(ink, plan.strokes)
    print(f"\nHausdorff parts: ink->plan {ink_to_plan:.4f} mm, plan->ink {plan_to_ink:.4f} mm")
    assert ink_to_plan <= HAUSDORFF_MM and plan_to_ink <= HAUSDORFF_MM
    # report.json's two-sided figures against this independent densified oracle (its 0.05 mm
    # step bounds the difference by 0.025 mm).
    rep = clean_run.report
    assert rep["ink_to_plan_mm"] == pytest.approx(ink_to_plan, abs=0.026)
    assert rep["plan_to_ink_mm"] == pytest.approx(plan_to_ink, abs=0.026)
    assert rep["max_error_mm"] == max(rep["ink_to_plan_mm"], rep["plan_to_ink_mm"])
    assert len(clean_run.report["ink_trace_sha256"]) == 64
    # error.png plots the same e(k) that the device summarised in SIM_REPORT (µm rounding)
    _, err, _, _ = trace_error(trace)
    assert len(err) == len(plan.points_mm)
    assert abs(err.max() - clean_run.report["ek_max_error_mm"]) <= 0.0005
    assert abs(np.sqrt(np.mean(err**2)) - clean_run.report["rms_error_mm"]) <= 0.0005


@pytest.mark.parametrize("how", ["pts", "rfcomm0-symlink"])
def test_separately_started_emulator_draws_the_same_ink(
    how: str, plan_file: Path, clean_run: Run, tmp_path: Path, emulator_only: None
) -> None:
    from firmware_model.emulator.spawn import spawn

    link = tmp_path / "rfcomm0"  # stands in for /dev/rfcomm0
    with spawn(speed="max", plant="ideal", link=link if how != "pts" else None) as emu:
        port = emu.pty if how == "pts" else str(link)
        run = draw_cli(plan_file, tmp_path / "out", "--port", port)
    assert run.code == 0 and run.report["port"] == port
    assert run.report["ink_trace_sha256"] == clean_run.report["ink_trace_sha256"]


def test_faulty_link_draws_the_same_ink_with_retransmissions(
    plan_file: Path, clean_run: Run, tmp_path: Path, emulator_only: None
) -> None:
    run = draw_cli(plan_file, tmp_path, *port_args("emu"), "--faults", FAULTS, "--seed", "7")
    rep = run.report
    assert run.code == 0 and rep["completed"]
    assert rep["ink_trace_sha256"] == clean_run.report["ink_trace_sha256"]
    assert rep["frames_retransmitted"] > 0 and rep["crc_errors"] > 0
    assert rep["underruns"] == 0


def test_dropped_link_reconnects_and_draws_the_same_ink(
    tmp_path: Path, emulator_only: None
) -> None:
    """The house (2551 points, more than the 256-point buffer) so that the stream has to be
    resumed after the hang-up, not just the device left to finish its buffer."""
    from firmware_model.emulator.spawn import spawn

    plan = plan_image(EXAMPLE)
    lines: list[str] = []
    # Each drawing on a freshly started emulator: a second job on the same one starts from
    # the robot's state after the first (wheel encoder phase, controller registers).
    clean = draw(DrawRequest(plan=plan, port="emu", speed="max", out_dir=tmp_path / "a",
                             progress=False), say=lines.append)  # fmt: skip
    dropped: list[int] = []
    with spawn(speed="max") as emu:

        def drop_once(executed: int) -> None:
            if not dropped and executed >= len(plan.points_mm) // 3:
                dropped.append(executed)
                emu.drop_link()

        request = DrawRequest(
            plan=plan, port=emu.port, out_dir=tmp_path / "b", progress=False, on_progress=drop_once
        )
        lost = draw(request, say=lines.append)
    assert dropped and lost.report.reconnects == 1 and lost.report.completed
    assert any("resuming the stream" in line for line in lines), lines
    assert lost.report.points_executed == len(plan.points_mm)
    assert lost.report.ink_trace_sha256 == clean.report.ink_trace_sha256


def test_ctrl_c_sends_estop_and_leaves_the_pen_up(
    plan: Any, device_port: str, tmp_path: Path
) -> None:
    def interrupt(executed: int) -> None:
        if executed >= len(plan.points_mm) // 3:
            raise KeyboardInterrupt

    out = draw(
        DrawRequest(plan=plan, port=device_port, out_dir=tmp_path, progress=False,
                    on_progress=interrupt), say=lambda s: None,
    )  # fmt: skip
    rep = out.report
    assert not rep.completed and rep.stopped_by is not None
    assert rep.stopped_by.endswith("ESTOP sent, pen up")
    assert len(plan.points_mm) // 3 <= rep.points_executed < rep.points
    last = out.result.telemetry.last
    assert last is not None and last.state is m.DeviceState.ESTOP and not last.pen_down
    assert (tmp_path / "report.json").exists() and (tmp_path / "drawn.png").exists()


@pytest.mark.parametrize("restart", [False, True], ids=["stop", "restart"])
def test_device_reboot_mid_drawing_is_detected(
    restart: bool, plan: Any, clean_run: Run, tmp_path: Path, emulator_only: None
) -> None:
    """The emulator behind /tmp/.../rfcomm0 is replaced by a new one (a new boot epoch):
    the client says so and stops, or with restart draws the whole picture again."""
    from firmware_model.emulator.spawn import spawn
    from protocol.errors import DeviceRebootedError

    link = tmp_path / "rfcomm0"
    emus = [spawn(speed="max", plant="ideal", link=link, boot_epoch=1)]

    def reboot_once(executed: int) -> None:
        if len(emus) == 1 and executed >= len(plan.points_mm) // 3:
            emus[0].stop()
            emus.append(spawn(speed="max", plant="ideal", link=link, boot_epoch=2))

    request = DrawRequest(plan=plan, port=str(link), out_dir=tmp_path / "out", progress=False,
                          on_progress=reboot_once, restart_on_reboot=restart)  # fmt: skip
    lines: list[str] = []
    try:
        if not restart:
            with pytest.raises(DeviceRebootedError, match=r"boot epoch 00000001 -> 00000002"):
                draw(request, say=lines.append)
            return
        out = draw(request, say=lines.append)
    finally:
        for emu in emus:
            emu.stop()
    assert len(emus) == 2 and out.report.completed and out.report.device["reboots"] == 1
    assert out.report.ink_trace_sha256 == clean_run.report["ink_trace_sha256"]
