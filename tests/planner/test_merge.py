"""Merging curves into strokes: ink never moves farther than the merge tolerance from the
picture's edges, nothing traced is lost, and paper/arclength plans are exactly as before."""

from __future__ import annotations

import hashlib
from pathlib import Path

import cv2
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import cKDTree

from host.planner import PlanConfig, load_plan, plan_stages, save_plan
from host.planner.curves import search_curves
from host.planner.fidelity import ink_fidelity
from host.planner.merge import Merged, join_hops, merge_curves
from host.planner.ordering import greedy_order
from host.planner.pipeline import curve_polylines

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "house.png"


@st.composite
def masks(draw: st.DrawFn) -> np.ndarray:
    """A 64 x 64 edge map of 2-8 random one-pixel lines."""
    img = np.zeros((64, 64), np.uint8)
    for _ in range(draw(st.integers(2, 8))):
        a = (draw(st.integers(0, 63)), draw(st.integers(0, 63)))
        b = (draw(st.integers(0, 63)), draw(st.integers(0, 63)))
        cv2.line(img, a, b, 255, 1, cv2.LINE_8)
    return img > 0


def traced_curves(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The traced curves of ``mask`` as polylines: points, offsets, closed flags."""
    search = search_curves(mask)
    points, offsets, _ = curve_polylines(search)
    return points, offsets, search.closed[np.diff(search.offsets) >= 2]


def edge_distances(m: Merged, mask: np.ndarray, gap: float) -> tuple[np.ndarray, np.ndarray]:
    """Each point's distance to the nearest edge pixel, and those of the bridge points off
    the edges: farther than a bridge along the edges reaches (a diagonal step's midpoint is
    0.71 px from both pixels) or than half the gap it may jump."""
    edges = np.column_stack(np.nonzero(mask)[::-1]).astype(np.float64)
    d, _ = cKDTree(edges).query(m.points)
    reach = max(gap, np.sqrt(2.0)) / 2
    return d, d[m.bridge & (d > reach + 1e-9)]


@settings(max_examples=25, deadline=None)
@given(masks(), st.floats(1.0, 6.0), st.floats(0.0, 40.0), st.floats(0.0, 10.0))
def test_merging_never_moves_ink_beyond_its_tolerance(
    mask: np.ndarray, gap: float, bridge: float, jump: float
) -> None:
    points, offsets, closed = traced_curves(mask)
    if len(offsets) < 2:
        return
    m = merge_curves(
        points, offsets, closed, mask, gap_px=gap, bridge_px=bridge, jump_px=jump, jump_budget=0.05
    )
    d, along = edge_distances(m, mask, gap)
    lengths = np.diff(offsets)
    if jump <= gap:
        assert len(along) == 0
    else:  # off-edge jumps: each point at most half a jump from an edge, all within budget
        assert (along <= jump / 2 + 1e-9).all()
    assert (d[~m.bridge] == 0).all()  # traced pixels stay where they were
    # every traced pixel is drawn exactly once as a traced pixel, and chains = curves - joins
    assert int((~m.bridge).sum()) == int(lengths.sum())
    assert len(m.offsets) - 1 == len(lengths) - m.joins
    assert m.bridge_px <= max(bridge, jump) * m.joins + 1e-9


@settings(max_examples=25, deadline=None)
@given(masks(), st.floats(1.0, 6.0), st.floats(0.0, 30.0), st.floats(0.0, 10.0))
def test_joining_ordered_strokes_never_moves_ink_beyond_its_tolerance(
    mask: np.ndarray, gap: float, lift: float, jump: float
) -> None:
    points, offsets, _ = traced_curves(mask)
    if len(offsets) < 2:
        return
    starts, ends = points[offsets[:-1]], points[offsets[1:] - 1]
    order = greedy_order(starts, ends, np.zeros(2))
    budget = 0.05
    m, drawn = join_hops(
        points,
        offsets,
        order,
        mask,
        gap_px=gap,
        lift_px=lift,
        bridge_px=60.0,
        jump_px=jump,
        jump_budget=budget,
    )
    d, off = edge_distances(m, mask, gap)
    assert (d[~m.bridge] == 0).all()  # traced pixels stay where they were
    # every traced pixel drawn once, in the order's sequence, and strokes = curves - joins
    traced = np.vstack(
        [
            points[offsets[c] : offsets[c + 1]][:: -1 if r else 1]
            for c, r in zip(order.curves.tolist(), order.reversed.tolist(), strict=True)
        ]
    )
    assert np.array_equal(m.points[~m.bridge], traced)
    assert len(m.offsets) - 1 == len(order.curves) - m.joins
    assert drawn.curves.tolist() == list(range(len(m.offsets) - 1)) and not drawn.reversed.any()
    # a bridge point lies on the edges or on a jump, at most half the jump from an edge pixel;
    # off-edge jump ink stays within the budget
    if jump <= gap:
        assert len(off) == 0
    assert (off <= jump / 2 + 1e-9).all()
    step = np.hypot(*np.diff(points, axis=0).T)
    curve_len = float(step.sum() - step[offsets[1:-1] - 1].sum())
    assert len(off) <= budget * curve_len + 2 * m.joins  # points 1 px apart along a jump


def _digest(cfg: PlanConfig) -> str:
    plan = plan_stages(EXAMPLE, cfg).plan
    data = np.ascontiguousarray(plan.points_mm).tobytes() + plan.pen_down.tobytes()
    return hashlib.sha256(data).hexdigest()


def test_paper_and_arclength_plans_are_unchanged() -> None:
    # digests of the plans made before fast sampling and merging existed (commit 41c81a8)
    assert _digest(PlanConfig(sampling="paper")) == (
        "ba04bb0e9a1541746dc81ddc915451c4648680c232641913d7ff7032b7842096"
    )
    assert _digest(PlanConfig(sampling="arclength")) == (
        "a57b8b4ea222f7719c1218e54ff28850a34b9655175617d8859059e1f6bfdecc"
    )


def test_plan_file_carries_placement_and_edges_for_a_third_party(tmp_path: Path) -> None:
    plan = plan_stages(EXAMPLE, PlanConfig()).plan
    path = tmp_path / "p.json"
    save_plan(plan, path)
    back = load_plan(path)
    assert back.placement == plan.placement
    assert np.array_equal(back.edges_px, plan.edges_px)
    # coverage and excess recomputed from the file alone
    fid = ink_fidelity(back.ink, back.edge_centres_mm(), back.placement.scale)
    assert (fid.coverage, fid.excess) == (plan.stats.coverage, plan.stats.excess)
    assert plan.stats.coverage >= 0.98 and plan.stats.excess <= 0.02
