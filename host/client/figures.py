"""The two pictures of a drawing run: ``drawn.png`` (ink over the plan) and ``error.png``.

``error.png`` follows the paper's Fig. 7b: tracking error against time above, the robot's
orientation angle θ below.  Both use matplotlib's Agg canvas directly (no pyplot state, no
display needed).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from numpy.typing import NDArray

Stroke = NDArray[np.float64]  # (n, 2) pen positions in mm


def runs(xy: NDArray[np.float64], pen: NDArray[np.bool_], down: bool) -> list[Stroke]:
    """The maximal runs of points whose pen state is ``down``; pen-up runs include the
    pen-down points on either side, so a transit is drawn from stroke end to stroke start."""
    xy = np.asarray(xy, np.float64)
    pen = np.asarray(pen, bool)
    mask = pen if down else ~pen
    out: list[Stroke] = []
    edges = np.flatnonzero(np.diff(np.concatenate(([0], mask.astype(np.int8), [0]))))
    for start, stop in zip(edges[::2], edges[1::2], strict=True):
        if not down:
            start, stop = max(start - 1, 0), min(stop + 1, len(xy))
        if stop - start >= 2 or (down and stop - start == 1):
            out.append(xy[start:stop])
    return out


def _save(fig: Figure, path: str | Path) -> Path:
    p = Path(path)
    FigureCanvasAgg(fig)
    fig.savefig(p, metadata={"Software": None})
    return p


def render_drawn(
    path: str | Path,
    plan_xy: NDArray[np.float64],
    plan_pen: NDArray[np.bool_],
    ink: Sequence[Stroke],
    *,
    title: str,
    ink_label: str = "drawn",
    y_down: bool = True,
) -> Path:
    """Draw the ``ink`` strokes in black over a faint copy of the plan; returns the path."""
    fig = Figure(figsize=(8, 6.4), dpi=120, layout="constrained")
    ax = fig.add_subplot()
    for i, s in enumerate(runs(plan_xy, plan_pen, down=True)):
        ax.plot(
            s[:, 0],
            s[:, 1],
            color="#9ecae1",
            lw=2.4,
            alpha=0.6,
            solid_capstyle="round",
            label="plan" if i == 0 else None,
        )
    for s in runs(plan_xy, plan_pen, down=False):
        ax.plot(s[:, 0], s[:, 1], color="#c6dbef", lw=0.6, ls=":")
    for i, s in enumerate(ink):
        if len(s) == 1:
            ax.plot(s[:, 0], s[:, 1], "k.", ms=1.5, label=ink_label if i == 0 else None)
        else:
            ax.plot(s[:, 0], s[:, 1], color="black", lw=0.7, label=ink_label if i == 0 else None)
    ax.set_aspect("equal")
    if y_down:
        ax.invert_yaxis()
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_title(title, fontsize=10)
    ax.grid(True, lw=0.3, alpha=0.5)
    if len(plan_xy) or ink:
        ax.legend(loc="upper right", fontsize=8, framealpha=0.8)
    return _save(fig, path)


def render_error(
    path: str | Path,
    t_s: NDArray[np.float64],
    error_mm: NDArray[np.float64],
    theta_rad: NDArray[np.float64] | None,
    *,
    title: str,
    pen_down: NDArray[np.bool_] | None = None,
) -> Path:
    """Tracking error (mm) and orientation θ (deg) against robot time, as in Fig. 7b."""
    rows = 2 if theta_rad is not None else 1
    fig = Figure(figsize=(8, 2.6 * rows + 0.6), dpi=120, layout="constrained")
    axes = fig.subplots(rows, 1, sharex=True, squeeze=False)[:, 0]
    t = np.asarray(t_s, np.float64)
    e = np.asarray(error_mm, np.float64)
    ax = axes[0]
    ax.plot(t, e, color="tab:red", lw=0.8, label="tracking error")
    if pen_down is not None and len(t):
        ax.fill_between(
            t,
            0,
            1,
            where=np.asarray(pen_down, bool),
            step="post",
            transform=ax.get_xaxis_transform(),
            color="0.92",
            label="pen down",
        )
    ax.set_ylabel("error (mm)")
    ax.set_ylim(bottom=0)
    ax.grid(True, lw=0.3)
    ax.legend(loc="upper right", fontsize=8)
    ax.set_title(title, fontsize=10)
    if theta_rad is not None:
        axes[1].plot(t, np.degrees(np.unwrap(np.asarray(theta_rad, np.float64))), lw=0.8)
        axes[1].set_ylabel("θ (deg)")
        axes[1].grid(True, lw=0.3)
    axes[-1].set_xlabel("robot time (s)")
    return _save(fig, path)
