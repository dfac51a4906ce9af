"""The planner's product: a :class:`Plan`, one pen point per control period Tc.

Coordinates are mm on the paper, x right, y up, origin at the bottom-left corner of the drawing
area.  ``points_mm[0]`` is ``start_mm``, where the pen is before the job (pen up); the device
executes ``points_mm[k]`` with pen state ``pen_down[k]`` at tick k, so a plan of N points lasts
``N * tc_s`` seconds plus the servo holds: where a point's pen state differs from the servo, the
device holds at the previous point for the settle time (:func:`estimate_duration_s`).
Consecutive points never differ by more than ``d_max_mm`` on either axis.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from host.planner.config import PlanConfig
from host.planner.placement import Placement
from protocol.errors import PlanError


@dataclasses.dataclass(frozen=True)
class PlanStats:
    """Figures describing how a plan was made and what it will draw."""

    image_width: int
    image_height: int
    canny_low: float
    canny_high: float
    edge_pixels: int  # Canny output
    salt_removed_phase1: int  # 8-connect = 0
    branch_removed_phase1: int  # 4-connect > 2
    salt_removed_phase3: int  # isolated pixels left over after phases 1-2
    short_curve_pixels_dropped: int  # pixels in curves shorter than min_curve_px
    curve_pixels: int  # pixels assigned to a drawn curve (each exactly once)
    curves: int
    open_curves: int
    closed_curves: int
    knots: int  # Douglas–Peucker points, summed over curves
    knots_added: int  # extra knots from fit refinement (fit_tolerance_px)
    control_points: int  # B-spline control points, summed over curves
    degree: int
    fit_max_error_px: float  # max distance traced pixel -> fitted curve
    fit_rms_error_px: float
    travel_greedy_mm: float  # pen-up travel of the paper's greedy order
    travel_improved_mm: float  # pen-up travel after 2-opt / Or-opt
    order: str
    scale_mm_per_px: float
    samples: int  # points in the plan
    pen_lifts: int
    ink_length_mm: float
    travel_length_mm: float
    max_step_mm: float  # largest per-axis move between consecutive points
    estimated_duration_s: float
    # fidelity to the picture's Canny edges (host/planner/fidelity.py), pen-down path
    coverage: float = 0.0
    excess: float = 0.0
    # fewer pen lifts (host/planner/merge.py)
    merge_joins: int = 0
    bridge_length_mm: float = 0.0
    skipped_strokes: int = 0
    # peaks of the planned motion through eqs. 10-13 (host/planner/motion.py)
    peak_pen_speed_mm_s: float = 0.0
    peak_pen_accel_mm_s2: float = 0.0
    peak_wheel_speed_rad_s: float = 0.0
    peak_wheel_accel_rad_s2: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        """The figures as a JSON-compatible mapping."""
        return dataclasses.asdict(self)


@dataclasses.dataclass(frozen=True, eq=False)
class Plan:
    """A pen trajectory sampled every ``tc_s`` (see the module docstring for conventions)."""

    points_mm: NDArray[np.float64]  # (N, 2)
    pen_down: NDArray[np.bool_]  # (N,)
    tc_s: float
    start_mm: tuple[float, float]
    stats: PlanStats
    config: PlanConfig
    placement: Placement | None = None  # pixel -> mm map of the picture (None: no picture)
    edges_px: NDArray[np.int32] | None = None  # (K, 2) Canny edge pixels (col, row)

    def __post_init__(self) -> None:
        pts = np.array(self.points_mm, dtype=np.float64)
        pen = np.array(self.pen_down, dtype=np.bool_)
        if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) == 0:
            raise PlanError(f"points_mm must have shape (N, 2), N >= 1, got {pts.shape}")
        if pen.shape != (len(pts),):
            raise PlanError(f"pen_down must have shape ({len(pts)},), got {pen.shape}")
        if not np.isfinite(pts).all():
            raise PlanError("points_mm contains non-finite values")
        if not (np.isfinite(self.tc_s) and self.tc_s > 0):
            raise PlanError(f"tc_s must be positive, got {self.tc_s}")
        pts.setflags(write=False)
        pen.setflags(write=False)
        object.__setattr__(self, "points_mm", pts)
        object.__setattr__(self, "pen_down", pen)
        object.__setattr__(self, "start_mm", (float(self.start_mm[0]), float(self.start_mm[1])))

    @property
    def strokes(self) -> list[NDArray[np.float64]]:
        """The pen-down runs of ``points_mm``, one (M, 2) array per stroke, in drawing order."""
        return [self.points_mm[a:b] for a, b in _runs(self.pen_down, True)]

    @property
    def ink(self) -> list[NDArray[np.float64]]:
        """The pen-down path as the device inks it: each pen-down run with the point before
        it, where the robot stands while the pen drops (for the first point: itself)."""
        return ink_runs(self.points_mm, self.pen_down)

    def edge_centres_mm(self) -> NDArray[np.float64]:
        """Centres of the picture's edge pixels on the paper (mm); empty without a picture."""
        if self.placement is None or self.edges_px is None:
            return np.zeros((0, 2))
        return self.placement.to_mm(np.asarray(self.edges_px, np.float64))

    @property
    def moves(self) -> list[NDArray[np.float64]]:
        """The pen-up runs, each including the last pen-down point before it (if any)."""
        out = []
        for a, b in _runs(self.pen_down, False):
            out.append(self.points_mm[max(a - 1, 0) : b + (1 if b < len(self.pen_down) else 0)])
        return out


def estimate_duration_s(pen_down: NDArray[np.bool_], tc_s: float, settle_s: float) -> float:
    """Robot time to execute these points: one Tc per point, plus the device's servo hold.

    The device takes no new point for ``settle_s`` after each pen change (rounded up to whole
    Tc ticks, since it checks once per tick), and lifts the pen after the last point if it is
    still down.
    """
    pen = np.asarray(pen_down, np.bool_)
    changes = int(np.count_nonzero(pen[1:] != pen[:-1])) + int(pen[0]) + int(pen[-1])
    hold = math.ceil(settle_s / tc_s - 1e-9) if settle_s > 0 else 0
    return (len(pen) + changes * hold) * tc_s


def plan_from_points(
    points_mm: NDArray[np.float64],
    pen_down: NDArray[np.bool_],
    config: PlanConfig | None = None,
) -> Plan:
    """A Plan from explicit pen points (e.g. a test path); picture figures are zero.

    ``points_mm[0]`` becomes ``start_mm``; the points are used as given (one per
    ``config.tc_s``), so it is the caller's job to keep steps within ``d_max_mm``.
    """
    cfg = config or PlanConfig()
    pts = np.asarray(points_mm, np.float64)
    pen = np.asarray(pen_down, np.bool_)
    if pts.ndim != 2 or pts.shape[1:] != (2,) or len(pts) == 0 or pen.shape != (len(pts),):
        raise PlanError("points_mm must be (N, 2) with N >= 1 and pen_down (N,)")
    step = np.diff(pts, axis=0)
    length = np.hypot(step[:, 0], step[:, 1])
    inked = pen[:-1] & pen[1:]
    lifts = int(np.count_nonzero(pen[1:] & ~pen[:-1]) + int(pen[0]))
    zeros: dict[str, Any] = {
        f.name: 0 if f.type == "int" else 0.0
        for f in dataclasses.fields(PlanStats)
        if f.type != "str"
    }
    stats = PlanStats(**zeros, order="given")
    stats = dataclasses.replace(
        stats,
        degree=cfg.degree,
        samples=len(pts),
        pen_lifts=lifts,
        curves=lifts,
        open_curves=lifts,
        ink_length_mm=float(length[inked].sum()),
        travel_length_mm=float(length[~inked].sum()),
        max_step_mm=float(np.abs(step).max()) if len(step) else 0.0,
        estimated_duration_s=estimate_duration_s(pen, cfg.tc_s, cfg.pen_settle_s),
    )
    start = (float(pts[0, 0]), float(pts[0, 1]))
    return Plan(
        pts,
        pen,
        cfg.tc_s,
        start,
        stats,
        dataclasses.replace(cfg, start_x_mm=start[0], start_y_mm=start[1]),
    )


def ink_runs(points: NDArray[np.float64], pen_down: NDArray[np.bool_]) -> list[NDArray[np.float64]]:
    """Each pen-down run of ``points`` with the point before it (see :attr:`Plan.ink`)."""
    return [points[max(a - 1, 0) : b] for a, b in _runs(pen_down, True)]


def _runs(mask: NDArray[np.bool_], value: bool) -> list[tuple[int, int]]:
    """Half-open index ranges [a, b) where ``mask == value``."""
    m = np.concatenate(([False], mask == value, [False]))
    edges = np.flatnonzero(np.diff(m.astype(np.int8)))
    return list(zip(edges[::2].tolist(), edges[1::2].tolist(), strict=True))
