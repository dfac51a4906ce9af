"""``plan_image``: picture -> :class:`~host.planner.plan.Plan`, all planner stages in a row.

load/Canny -> three-phase curve search -> placement on paper -> merging curves into strokes
(fast sampling) -> curve order (greedy and
improved; ``config.order`` picks the one used) -> Douglas–Peucker knots -> least-squares
B-spline -> fidelity -> sampling every Tc.  ``plan_stages`` returns the intermediate results
too (for previews, benchmarks and the paper reproduction); both are pure and deterministic.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Mapping
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from host.planner.bspline import SplineBatch, fit_bspline_refined
from host.planner.config import PlanConfig
from host.planner.curves import CurveSearch, search_curves
from host.planner.fidelity import Fidelity, fit_fidelity, ink_fidelity
from host.planner.image import Edges, detect_edges, load_gray
from host.planner.merge import Merged, join_hops, merge_curves, skip_short
from host.planner.motion import MotionLimits, check_motion
from host.planner.ordering import Order, greedy_order, improve_order, travel_length
from host.planner.placement import Placement
from host.planner.plan import Plan, PlanStats, estimate_duration_s, ink_runs
from host.planner.simplify import douglas_peucker_batch
from host.planner.trajectory import Trajectory, build_trajectory
from protocol.errors import ImageError


@dataclasses.dataclass(frozen=True)
class Stages:
    """Everything ``plan_image`` computes on the way to the plan."""

    gray: NDArray[np.uint8]
    edges: Edges
    search: CurveSearch
    points_px: NDArray[np.float64]  # (M, 2) x = col, y = row; closed curves repeat their start
    offsets: NDArray[np.int64]  # curve i = points_px[offsets[i]:offsets[i+1]]
    placement: Placement
    greedy: Order
    improved: Order
    dp_knots: NDArray[np.bool_]  # DP keep-mask over points_px (after seam rotation)
    knots: NDArray[np.bool_]  # final knots: DP plus refinement
    spline: SplineBatch
    fidelity: Fidelity
    trajectory: Trajectory
    plan: Plan
    seconds: dict[str, float]  # wall time per stage (not part of the plan)
    merged: Merged | None  # the joined curves (None when not merging)


def curve_polylines(
    search: CurveSearch, min_len: int = 2
) -> tuple[NDArray[np.float64], NDArray[np.int64], int]:
    """Drawable polylines (x = col, y = row) of the found curves, closed ones closed.

    Returns points, offsets, and the number of pixels dropped in curves shorter than min_len.
    """
    lengths = np.diff(search.offsets)
    keep = lengths >= min_len
    dropped = int(lengths[~keep].sum())
    xy = np.column_stack([search.cols, search.rows]).astype(np.float64)
    pixel_curve = np.repeat(np.arange(search.count), lengths)
    sel = keep[pixel_curve]
    xy, pixel_curve = xy[sel], pixel_curve[sel]
    new_len = lengths[keep] + search.closed[keep]
    offsets = np.concatenate(([0], np.cumsum(new_len)))
    out = np.empty((int(offsets[-1]), 2))
    close = search.closed[keep]
    # place each curve's pixels, then its first pixel again at the end when closed
    idx_in = np.arange(len(xy)) - np.repeat(np.cumsum(lengths[keep]) - lengths[keep], lengths[keep])
    out[np.repeat(offsets[:-1], lengths[keep]) + idx_in] = xy
    firsts = offsets[:-1][close]
    out[offsets[1:][close] - 1] = out[firsts]
    return out, offsets, dropped


def rotate_loops(
    points: NDArray[np.float64], offsets: NDArray[np.int64], seams: Mapping[int, int]
) -> NDArray[np.float64]:
    """Closed curves restarted at their seam pixel (each stays closed)."""
    if not seams:
        return points
    out = points.copy()
    for c, j in seams.items():
        a, b = offsets[c], offsets[c + 1]
        loop = points[a : b - 1]
        out[a : b - 1] = np.roll(loop, -j, axis=0)
        out[b - 1] = out[a]
    return out


def plan_image(source: str | Path | NDArray[np.uint8], config: PlanConfig | None = None) -> Plan:
    """Plan the picture at ``source`` (a path, or a uint8 gray/BGR/BGRA array)."""
    return plan_stages(source, config).plan


def plan_stages(
    source: str | Path | NDArray[np.uint8],
    config: PlanConfig | None = None,
    *,
    clock: Callable[[], float] = time.perf_counter,
) -> Stages:
    """Like :func:`plan_image`, returning every intermediate result and stage timings."""
    cfg = config or PlanConfig()
    seconds: dict[str, float] = {}
    t = clock()

    def lap(name: str) -> None:
        nonlocal t
        now = clock()
        seconds[name] = now - t
        t = now

    name = source if isinstance(source, str | Path) else "image"
    gray = load_gray(source)
    edges = detect_edges(
        gray,
        blur_ksize=cfg.blur_ksize,
        low=cfg.canny_low,
        high=cfg.canny_high,
        sigma=cfg.canny_sigma,
    )
    if not edges.mask.any():
        raise ImageError(f"{name}: no edges found (try a smaller --canny threshold)")
    lap("edges")
    search = search_curves(edges.mask)
    points, offsets, dropped = curve_polylines(search, cfg.min_curve_px)
    if len(offsets) < 2:
        raise ImageError(f"{name}: no curves left after removing salt and branch points")
    lap("curves")
    placement = Placement.fit(gray.shape, cfg.width_mm, cfg.height_mm, cfg.margin_mm)
    closed_flags = search.closed[np.diff(search.offsets) >= cfg.min_curve_px]
    merged = None
    if cfg.merges:
        merged = merge_curves(
            points,
            offsets,
            closed_flags,
            edges.mask,
            gap_px=cfg.merge_gap_px,
            bridge_px=cfg.bridge_mm / placement.scale,
        )
        points, offsets, closed_flags = merged.points, merged.offsets, merged.closed
    skipped = 0
    if cfg.min_stroke_mm > 0:
        points, offsets, closed_flags, skipped = skip_short(
            points, offsets, closed_flags, cfg.min_stroke_mm / placement.scale
        )
        if len(offsets) < 2:
            raise ImageError(f"{name}: no strokes left longer than min_stroke_mm")
    lap("merge")
    starts = placement.to_mm(points[offsets[:-1]])
    ends = placement.to_mm(points[offsets[1:] - 1])
    origin = np.array(cfg.start_mm, np.float64)
    closed = np.flatnonzero(closed_flags)
    loops = {int(c): placement.to_mm(points[offsets[c] : offsets[c + 1] - 1]) for c in closed}
    greedy = greedy_order(starts, ends, origin)
    improved, istarts, iends = improve_order(
        greedy, starts, ends, origin, loops, chebyshev=cfg.sampling == "fast"
    )
    order = improved if cfg.order == "improved" else greedy
    points = rotate_loops(points, offsets, order.seams)
    hops = None
    if cfg.merges:
        hops, order = join_hops(
            points,
            offsets,
            order,
            edges.mask,
            gap_px=cfg.merge_gap_px,
            lift_px=lift_mm(cfg, placement.scale) / placement.scale,
            bridge_px=(cfg.bridge_mm + lift_mm(cfg, placement.scale)) / placement.scale,
            jump_px=cfg.jump_mm / placement.scale,
            jump_budget=cfg.jump_budget,
        )
        points, offsets = hops.points, hops.offsets
    lap("order")
    dp_knots = douglas_peucker_batch(points, offsets, cfg.epsilon_px)
    lap("simplify")
    spline, knots = fit_bspline_refined(points, offsets, dp_knots, cfg.degree, cfg.fit_tolerance_px)
    lap("bspline")
    fidelity = fit_fidelity(points, offsets, spline)
    lap("fidelity")
    traj = build_trajectory(spline, order, placement, cfg)
    lap("trajectory")
    edges_px = np.column_stack(np.nonzero(edges.mask)[::-1]).astype(np.int32)
    ink = ink_fidelity(
        ink_runs(traj.points, traj.pen_down),
        placement.to_mm(edges_px.astype(np.float64)),
        placement.scale,
    )
    peak, _ = check_motion(
        traj.points,
        float(np.radians(cfg.start_theta_deg)),
        MotionLimits.from_config(cfg, placement.scale),
        traj.pen_down,
    )
    lap("fidelity")
    stats = _stats(
        gray=gray,
        edges=edges,
        search=search,
        dropped=dropped,
        offsets=offsets,
        dp_knots=dp_knots,
        spline=spline,
        fidelity=fidelity,
        placement=placement,
        travel=(
            travel_length(greedy, starts, ends, origin),
            travel_length(improved, istarts, iends, origin),
        ),
        traj=traj,
        cfg=cfg,
    )
    stats = dataclasses.replace(
        stats,
        coverage=ink.coverage,
        excess=ink.excess,
        merge_joins=sum(m.joins for m in (merged, hops) if m is not None),
        bridge_length_mm=sum(m.bridge_px for m in (merged, hops) if m is not None)
        * placement.scale,
        skipped_strokes=skipped,
        peak_pen_speed_mm_s=peak.pen_speed_mm_s,
        peak_pen_accel_mm_s2=peak.pen_accel_mm_s2,
        peak_wheel_speed_rad_s=peak.wheel_speed_rad_s,
        peak_wheel_accel_rad_s2=peak.wheel_accel_rad_s2,
    )
    plan = Plan(traj.points, traj.pen_down, cfg.tc_s, cfg.start_mm, stats, cfg, placement, edges_px)
    return Stages(
        gray,
        edges,
        search,
        points,
        offsets,
        placement,
        greedy,
        improved,
        dp_knots,
        knots,
        spline,
        fidelity,
        traj,
        plan,
        seconds,
        merged,
    )


#: Speed (fraction of the per-axis d_max speed) assumed for a pen-down bridge when weighing
#: it against a pen lift's two servo holds.
BRIDGE_SPEED_FRACTION = 0.6


def lift_mm(cfg: PlanConfig, scale_mm_per_px: float) -> float:
    """The pen travel a pen lift costs in time: its two servo holds (whole Tc ticks) at
    :data:`BRIDGE_SPEED_FRACTION` of the d_max speed, unless ``cfg.lift_mm`` says."""
    if cfg.lift_mm > 0:
        return cfg.lift_mm
    limits = MotionLimits.from_config(cfg, scale_mm_per_px)
    hold_s = math.ceil(cfg.pen_settle_s / cfg.tc_s - 1e-9) * cfg.tc_s
    return 2.0 * hold_s * BRIDGE_SPEED_FRACTION * limits.step_max_mm / limits.tc_s


def _stats(
    *,
    gray: NDArray[np.uint8],
    edges: Edges,
    search: CurveSearch,
    dropped: int,
    offsets: NDArray[np.int64],
    dp_knots: NDArray[np.bool_],
    spline: SplineBatch,
    fidelity: Fidelity,
    placement: Placement,
    travel: tuple[float, float],
    traj: Trajectory,
    cfg: PlanConfig,
) -> PlanStats:
    kept = np.diff(search.offsets) >= cfg.min_curve_px
    curves = int(kept.sum())  # traced curves (strokes may join several: pen_lifts)
    closed = int(search.closed[kept].sum())
    step = np.diff(traj.points, axis=0)
    length = np.hypot(step[:, 0], step[:, 1])
    inked = traj.pen_down[1:]  # a step into a pen-down point inks (fast: from the drop point)
    return PlanStats(
        image_width=int(gray.shape[1]),
        image_height=int(gray.shape[0]),
        canny_low=float(edges.low),
        canny_high=float(edges.high),
        edge_pixels=search.edge_pixels,
        salt_removed_phase1=search.salt_phase1,
        branch_removed_phase1=search.branch_phase1,
        salt_removed_phase3=search.salt_phase3,
        short_curve_pixels_dropped=dropped,
        curve_pixels=int(np.diff(search.offsets)[kept].sum()),
        curves=curves,
        open_curves=curves - closed,
        closed_curves=closed,
        knots=int(dp_knots.sum()),
        knots_added=int(spline.knots.size - dp_knots.sum()),
        control_points=len(spline.ctrl),
        degree=cfg.degree,
        fit_max_error_px=fidelity.max_px,
        fit_rms_error_px=fidelity.rms_px,
        travel_greedy_mm=travel[0],
        travel_improved_mm=travel[1],
        order=cfg.order,
        scale_mm_per_px=placement.scale,
        samples=len(traj.points),
        pen_lifts=len(ink_runs(traj.points, traj.pen_down)),
        ink_length_mm=float(length[inked].sum()),
        travel_length_mm=float(length[~inked].sum()),
        max_step_mm=float(np.abs(step).max()) if len(step) else 0.0,
        estimated_duration_s=estimate_duration_s(traj.pen_down, cfg.tc_s, cfg.pen_settle_s),
    )
