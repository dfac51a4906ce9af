"""host.client.figure_process: the figures a child renders are those the host renders.

The child imports matplotlib itself and renders the first figure in a forked copy; the files
must be byte for byte the ones :func:`render_here` writes from the same arguments, and a
child that died leaves the host to render them (never a missing figure).  A child told to
wait for a file (the emulator's ready file) starts at the host's word, or at its jobs.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from host.client.figure_process import BEGIN, FigureProcess, Job, render_here, wait_for


def jobs(out: Path) -> list[Job]:
    t = np.linspace(0.0, 2.0, 101)
    xy = np.c_[np.cos(t), np.sin(t)] * 20.0
    pen = t > 0.3
    drawn = dict(
        path=out / "drawn.png",
        plan_xy=xy,
        plan_pen=pen,
        ink=[xy[40:] + 0.1, xy[10:12]],
        title="drawn",
        ink_label="ink",
    )
    error = dict(
        path=out / "error.png",
        t_s=t,
        error_mm=np.abs(np.sin(5 * t)),
        theta_rad=t * 3.0,
        title="error",
        pen_down=pen,
    )
    return [("render_drawn", drawn), ("render_error", error)]


def test_the_child_renders_the_same_bytes_and_a_dead_child_is_replaced(tmp_path: Path) -> None:
    here, child, dead = (tmp_path / name for name in ("here", "child", "dead"))
    for d in (here, child, dead):
        d.mkdir()
    render_here(jobs(here))
    # Waiting for a file that never comes: begin() lets the child import (as would the jobs,
    # or the host's closing stdin: the same wake-up, test_the_wait_ends_...).
    with FigureProcess(after=tmp_path / "never") as figures:
        figures.begin()
        figures.render(jobs(child))
    with FigureProcess() as figures:
        assert figures._proc is not None
        figures._proc.kill()
        figures.begin()  # no error for a dead child
        figures.render(jobs(dead))
    for name in ("drawn.png", "error.png"):
        expected = (here / name).read_bytes()
        assert len(expected) > 1000
        for d in (child, dead):
            assert (d / name).read_bytes() == expected, d.name


def test_the_wait_ends_with_the_file_the_host_or_the_timeout(tmp_path: Path) -> None:
    r, w = os.pipe()
    with os.fdopen(r, "rb") as stdin, os.fdopen(w, "wb") as host:
        ready = tmp_path / "ready.json"
        ready.write_text("{}")
        wait_for(ready, stdin)  # there already
        wait_for(tmp_path / "never", stdin, timeout_s=0.0)
        host.write(BEGIN)
        host.flush()
        wait_for(tmp_path / "never", stdin)  # would take AFTER_TIMEOUT_S without the byte
        assert stdin.read(1) == BEGIN
        host.close()
        wait_for(tmp_path / "never", stdin)  # the host closed stdin (end of file)
