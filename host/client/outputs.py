"""The four files of a drawing run: plan.svg, drawn.png, error.png and report.json.

Where the figures come from:

* an emulator we started (``trace`` given: the emulator's ``--trace`` archive): the true
  pen-down path it drew and its per-tick true tracking error and yaw;
* any other device: the odometry trace from STATUS telemetry, and the tracking error of each
  sample against the reference segment being executed (:mod:`host.client.telemetry`).

Error figures in report.json: ``max_error_mm`` is the Hausdorff distance between the ink
(the emulator's true pen path, else the odometry's) and the plan's pen-down segments, the
larger of ``ink_to_plan_mm`` and ``plan_to_ink_mm`` (:func:`firmware_model.metrics.two_sided`);
``ek_max_error_mm`` and ``rms_error_mm`` are the paper's e(k), from the device's SIM_REPORT
(emulators), else from odometry.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from host.client.figure_process import Job, render_here
from host.client.job import JobResult
from host.client.report import Report, write_report

Arrays = Mapping[str, NDArray[Any]]


def trace_ink(trace: Arrays) -> list[NDArray[np.float64]]:
    """The true pen-down strokes of an emulator trace archive (keys ink_xy_mm, ink_stroke)."""
    xy = np.asarray(trace["ink_xy_mm"], np.float64).reshape(-1, 2)
    ids = np.asarray(trace["ink_stroke"])
    if len(xy) == 0:
        return []
    cuts = np.flatnonzero(np.diff(ids)) + 1
    return [s for s in np.split(xy, cuts) if len(s)]


def trace_error(
    trace: Arrays,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_]]:
    """(t_s, error_mm, yaw_rad, pen_down) per tick of an emulator trace (empty without ticks).

    The error is the device's own e(k) (what SIM_REPORT summarises): at the tick after a step
    that reached its point, the distance from the true pen tip to that point.
    """
    need = ("tick_t_s", "tick_reached", "tick_ref_x", "tick_ref_y", "tick_true_x", "tick_true_y")
    if not all(k in trace for k in need) or len(trace["tick_t_s"]) < 2:
        empty = np.zeros(0)
        return empty, empty, empty, np.zeros(0, bool)
    t = np.asarray(trace["tick_t_s"], np.float64)
    reached = np.asarray(trace["tick_reached"]) > 0
    ref = np.c_[trace["tick_ref_x"], trace["tick_ref_y"]].astype(np.float64)
    true = np.c_[trace["tick_true_x"], trace["tick_true_y"]].astype(np.float64)
    yaw = np.asarray(trace.get("tick_true_yaw", np.zeros(len(t))), np.float64)
    pen = np.asarray(trace.get("tick_pen_down", np.zeros(len(t)))) > 0
    after = reached[:-1]
    err = np.hypot(*(true[1:] - ref[:-1]).T)[after]
    return t[1:][after], err, yaw[1:][after], pen[1:][after]


def build_report(
    result: JobResult,
    *,
    input_name: str,
    port: str,
    plan_stats: Any,
    odometry_error: NDArray[np.float64],
    odometry_ink_mm: float,
) -> Report:
    """The report of ``result`` (see :class:`~host.client.report.Report` for the keys)."""
    rep = Report(
        input=input_name,
        port=port,
        completed=result.completed,
        stopped_by=result.stopped_by,
        duration_s=result.duration_s,
        wall_s=result.wall_s,
        estimated_duration_s=float(plan_stats.estimated_duration_s),
        points=result.points,
        points_executed=result.points_executed,
        travel_length_mm=float(plan_stats.travel_length_mm),
        frames_sent=result.link.frames_sent,
        frames_retransmitted=result.link.retransmits,
        frames_received=result.link.frames_received,
        crc_errors=result.link.crc_errors,
        naks=len(result.naks),
        underruns=result.underruns,
        reconnects=result.reconnects,
    )
    last = result.telemetry.last
    if last is not None:
        rep.device_crc_errors = last.crc_errors
    d = result.device
    rep.device = {
        "firmware_id": d.firmware_id,
        "protocol": f"{d.proto_major}.{d.proto_minor}",
        "boot_epoch": f"{d.boot_epoch:08x}",
        "simulated": d.simulated,
        "tc_s": d.tc_s,
        "buffer_capacity": d.buffer_capacity,
        "reboots": result.reboots,
    }
    sim = result.sim_report
    if sim is not None:
        rep.error_source = "sim"
        rep.ink_length_mm = sim.ink_length_um / 1000
        rep.ek_max_error_mm = rep.max_error_mm = sim.max_error_um / 1000
        rep.rms_error_mm = sim.rms_error_um / 1000
        rep.ink_trace_sha256 = sim.ink_sha256.hex()
    else:
        rep.error_source = "odometry"
        rep.ink_length_mm = odometry_ink_mm
        if len(odometry_error):
            rep.ek_max_error_mm = rep.max_error_mm = float(odometry_error.max())
            rep.rms_error_mm = float(np.sqrt(np.mean(odometry_error**2)))
    return rep


def add_fidelity(report: Report, plan: Any, ink: list[NDArray[np.float64]]) -> None:
    """``coverage`` and ``excess`` of the drawn ``ink`` against the plan's picture edges
    (host/planner/fidelity.py); left None for a plan without a picture."""
    centres = plan.edge_centres_mm() if hasattr(plan, "edge_centres_mm") else np.zeros((0, 2))
    if not len(centres):
        return
    from host.planner.fidelity import ink_fidelity

    fid = ink_fidelity(ink, centres, plan.placement.scale)
    report.coverage, report.excess = fid.coverage, fid.excess


def set_two_sided(
    report: Report,
    ink: list[NDArray[np.float64]],
    points_mm: Any,
    pen_down: Any,
    *,
    from_point: int = 0,
) -> None:
    """Fill the two-sided error keys of ``report`` from ``ink`` against the plan, whose
    points before ``from_point`` were drawn out of the ink's sight (a resumed job)."""
    from firmware_model.metrics import two_sided

    strokes = [np.asarray(s, np.float64) for s in ink if len(s)]
    points = np.asarray(points_mm, np.float64)[from_point:]
    if not strokes or not len(points):
        return
    a, b = two_sided(strokes, points, np.asarray(pen_down, bool)[from_point:])
    report.error_from_point = from_point
    report.ink_to_plan_mm, report.plan_to_ink_mm = a, b
    report.max_error_mm = max(a, b)


def write_outputs(
    out_dir: str | Path,
    plan: Any,
    result: JobResult,
    *,
    input_name: str,
    port: str,
    trace: Arrays | None = None,
    figures: bool = True,
    render: Callable[[Sequence[Job]], None] = render_here,
) -> tuple[Report, dict[str, Path]]:
    """Write the four outputs into ``out_dir``; returns the report and the paths.

    ``figures=False`` leaves out drawn.png and error.png; ``render`` draws them (default: in
    this process; :class:`~host.client.figure_process.FigureProcess` in a child).
    """
    from host.planner.svg import write_svg

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = {"plan": out / "plan.svg"}
    if figures:
        paths.update(drawn=out / "drawn.png", error=out / "error.png")
    paths["report"] = out / "report.json"
    write_svg(plan, paths["plan"])
    tel = result.telemetry
    tick, odo_err = tel.tracking_error(plan.points_mm)
    odo_ink = tel.ink()
    odo_len = float(sum(np.hypot(*np.diff(s, axis=0).T).sum() for s in odo_ink if len(s) > 1))
    report = build_report(
        result,
        input_name=input_name,
        port=port,
        plan_stats=plan.stats,
        odometry_error=odo_err,
        odometry_ink_mm=odo_len,
    )
    true_err = trace_error(trace) if trace is not None else None
    if true_err is not None and not len(true_err[0]):
        true_err = None
    seen_from = 0
    if trace is not None and "ink_xy_mm" in trace:
        ink, label = trace_ink(trace), "drawn (emulator: true pen path)"
    else:
        ink, label = odo_ink, "drawn (odometry)"
        seen_from = result.observed_from_point
    add_fidelity(report, plan, ink)
    set_two_sided(report, ink, plan.points_mm, plan.pen_down, from_point=seen_from)
    write_report(report, paths["report"])
    if figures:
        series = _error_series(result, true_err, tick, odo_err)
        render(_figure_jobs(paths, plan, result, report, input_name, (ink, label), series))
    return report, paths


ErrorSeries = tuple[Any, Any, Any, Any, str]  # t_s, error_mm, theta_rad, pen_down, source


def _error_series(
    result: JobResult, true_err: Any, tick: NDArray[Any], odo_err: NDArray[np.float64]
) -> ErrorSeries:
    """error.png's curves: the emulator's true error if known, else odometry's."""
    if true_err is not None:
        t, e, yaw, pen = true_err
        t = t - t[0] if len(t) else t
        return t, e, yaw, pen, "true pen tip vs reference (emulator)"
    t0 = result.start_tick or 0
    a = result.telemetry.arrays()
    keep = np.isin(a["tick"], tick)
    yaw = a["theta_rad"][keep] if keep.any() else None
    return (tick - t0) * result.device.tc_s, odo_err, yaw, None, "odometry vs reference segment"


def _figure_jobs(
    paths: Mapping[str, Path],
    plan: Any,
    result: JobResult,
    report: Report,
    input_name: str,
    ink: tuple[list[NDArray[np.float64]], str],
    series: ErrorSeries,
) -> list[Job]:
    """The arguments of drawn.png's and error.png's renderers (``ink``: strokes and label)."""
    err_text = f"max error {report.max_error_mm:.3f} mm" if report.max_error_mm is not None else ""
    status = "complete" if result.completed else f"stopped ({result.stopped_by})"
    drawn = dict(
        path=paths["drawn"],
        plan_xy=plan.points_mm,
        plan_pen=plan.pen_down,
        ink=ink[0],
        title=(
            f"{input_name}: {status}, {result.points_executed}/{result.points} points, "
            f"{report.ink_length_mm:.0f} mm ink, {err_text}"
        ),
        ink_label=ink[1],
        y_down=False,
    )
    t, e, yaw, pen, source = series
    error = dict(
        path=paths["error"],
        t_s=t,
        error_mm=e,
        theta_rad=yaw,
        title=f"tracking error, {source}; report: {err_text} ({report.error_source})",
        pen_down=pen,
    )
    return [("render_drawn", drawn), ("render_error", error)]
