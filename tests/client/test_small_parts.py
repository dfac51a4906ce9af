"""Backoff policy, report writer, progress arithmetic, telemetry and the two figures."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from host.client.backoff import Backoff
from host.client.figures import render_drawn, render_error, runs
from host.client.progress import Progress, cumulative_ink_mm
from host.client.report import Report, write_report
from host.client.telemetry import Telemetry
from protocol import messages as m
from protocol.errors import ConfigError
from protocol.spec import SAMPLES
from tests.figure_checks import drawn_png_figures, error_png_figures


def test_backoff_grows_caps_and_respects_the_deadline() -> None:
    waits = list(Backoff(initial_s=0.1, factor=2, max_s=0.5, total_s=2.0).delays())
    assert waits[:4] == [0.1, 0.2, 0.4, 0.5]
    assert all(w <= 0.5 for w in waits)
    assert sum(waits) == pytest.approx(2.0)
    assert list(Backoff(total_s=0).delays()) == []


@pytest.mark.parametrize("kwargs", [{"initial_s": 0}, {"factor": 0.5}, {"max_s": 0.01}])
def test_backoff_rejects_nonsense(kwargs: dict[str, float]) -> None:
    with pytest.raises(ConfigError):
        Backoff(**kwargs)


def test_report_has_the_required_keys(tmp_path: Path) -> None:
    rep = Report(points=3, duration_s=1.23456789, ink_trace_sha256="ab" * 32)
    data = json.loads(write_report(rep, tmp_path / "report.json").read_text())
    required = {
        "duration_s", "wall_s", "points", "ink_length_mm", "travel_length_mm", "max_error_mm",
        "rms_error_mm", "frames_sent", "frames_retransmitted", "crc_errors", "underruns",
        "ink_trace_sha256",
    }  # fmt: skip
    assert required <= data.keys()
    assert data["duration_s"] == 1.234568 and data["points"] == 3


def test_cumulative_ink_counts_only_pen_down_segments() -> None:
    xy = np.array([[0, 0], [3, 4], [6, 8], [6, 9], [6, 10]], float)
    pen = np.array([True, True, False, True, True])
    assert cumulative_ink_mm(xy, pen).tolist() == [0, 5, 5, 5, 6]


def test_progress_is_monotone_and_clamped() -> None:
    bar = Progress(np.arange(5.0), enabled=False)
    bar.update(3, 0)
    bar.update(1, 0)  # an old ACK arriving late never moves the bar back
    assert bar.executed == 3
    bar.update(99, 2)
    assert bar.executed == 5
    bar.close()


def test_runs_split_strokes_and_transits() -> None:
    xy = np.arange(16.0).reshape(8, 2)
    pen = np.array([0, 1, 1, 0, 0, 1, 1, 1], bool)
    assert [r[:, 0].tolist() for r in runs(xy, pen, True)] == [[2, 4], [10, 12, 14]]
    assert [r[:, 0].tolist() for r in runs(xy, pen, False)] == [[0, 2], [4, 6, 8, 10]]


def test_figures_are_png_files(tmp_path: Path) -> None:
    t = np.linspace(0, 1, 50)
    xy = np.c_[t * 10, t * 5]
    pen = t > 0.2
    a = render_drawn(tmp_path / "d.png", xy, pen, runs(xy, pen, True), title="t")
    b = render_error(tmp_path / "e.png", t, t**2, t, title="t", pen_down=pen)
    shape, plan_px, covered = drawn_png_figures(a)
    # 8 x 6.4 in at 120 dpi; the ink is the plan's own strokes: measured 0.995 covered (the
    # plan line's round caps stick out past the ink's ends)
    assert shape == (768, 960, 3) and plan_px > 100 and covered >= 0.99
    eshape, columns = error_png_figures(b)
    assert eshape == (696, 960, 3) and columns > 0.6  # 8 x 5.8 in; the curve spans the axis


def test_the_last_status_is_the_newest_by_tick_until_a_reboot() -> None:
    at = [dataclasses.replace(SAMPLES[m.MsgType.STATUS], tick=t) for t in (10, 15, 12, 3)]
    tel = Telemetry()
    assert tel.last is None
    for st in at[:3]:  # a retransmitted answer (tick 12) arrives after telemetry of tick 15
        tel.add_status(st)
    assert tel.last is at[1]
    tel.rebooted()  # the tick count starts again
    tel.add_status(at[3])
    assert tel.last is at[3] and len(tel.statuses) == 4


def test_the_output_folder_is_made_or_refused_in_one_line(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from host.client.drawing import make_out_dir

    assert make_out_dir(tmp_path / "a" / "b") == tmp_path / "a" / "b"
    assert (tmp_path / "a" / "b").is_dir()
    (tmp_path / "f").write_text("")
    with pytest.raises(ConfigError, match=r"f/out: cannot create the output folder \("):
        make_out_dir(tmp_path / "f" / "out")
    monkeypatch.setattr("os.access", lambda path, mode: False)  # root may write anywhere
    with pytest.raises(ConfigError, match=r"/a/b: the output folder is not writable$"):
        make_out_dir(tmp_path / "a" / "b")
