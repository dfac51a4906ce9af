"""host.client.figure_process: the figures a child renders are those the host renders.

The child imports matplotlib itself and renders the first figure in a forked copy; the files
must be byte for byte the ones :func:`render_here` writes from the same arguments, and a
child that died leaves the host to render them (never a missing figure).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from host.client.figure_process import FigureProcess, Job, render_here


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
    with FigureProcess() as figures:
        figures.render(jobs(child))
    with FigureProcess() as figures:
        assert figures._proc is not None
        figures._proc.kill()
        figures.render(jobs(dead))
    for name in ("drawn.png", "error.png"):
        expected = (here / name).read_bytes()
        assert len(expected) > 1000
        assert (child / name).read_bytes() == expected
        assert (dead / name).read_bytes() == expected
