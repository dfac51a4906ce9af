"""The host planner: a picture becomes a pen trajectory sampled every Tc (paper sections 4-5).

Pipeline (one module per step)::

    image.py       load (OpenCV, gray), optional Gaussian blur, Canny (auto thresholds)
    curves.py      the paper's three-phase curve search on the P1..P8 window
    ordering.py    curve order: the paper's greedy nearest neighbour, or greedy + 2-opt/Or-opt
    simplify.py    Douglas–Peucker knot indices
    bspline.py     least-squares B-spline, degree 1 or 3 (eqs. 17-25), banded normal equations
    fidelity.py    distance of the traced pixels to the fitted curves
    placement.py   pixels -> mm on the paper
    merge.py       curves joined into longer pen-down strokes along the edges (fewer lifts)
    fidelity.py    also coverage / excess of ink against the picture's edges
    kinematics.py  the discrete inverse kinematics (eqs. 10-13) over planned points
    motion.py      time-optimal motion within pen, wheel and device limits (fast sampling)
    trajectory.py  sampling every Tc (fast, paper, arclength), d_max, pen-up moves
    pipeline.py    plan_image(): all of the above
    planfile.py    versioned JSON plan file;  svg.py: SVG preview
    svginput.py    SVG input: svgelements paths -> polylines -> ordering + trajectory (no Canny)
    capture.py     a frame from camera:N or a video file;  inputs.py: INPUT kind -> Plan

Coordinates of a Plan: mm, x right, y up, origin at the bottom-left corner of the drawing area;
the pen starts at ``start_mm`` (default (0, 0)) and the plan's first point is the start.

Public API (stable)::

    PlanConfig                 frozen options; load_plan_config(path) reads TOML [plan]
    plan_image(source, config=None) -> Plan     source: path or uint8 gray/BGR/BGRA array
    plan_stages(source, config=None) -> Stages  every intermediate result + stage timings
    Plan, PlanStats            frozen results (points_mm, pen_down, tc_s, start_mm, stats, strokes)
    plan_from_points(points_mm, pen_down, config=None) -> Plan   a given path (e.g. a test square)
    save_plan(plan, path), load_plan(path) -> Plan
    write_svg(plan, path)
    douglas_peucker(points, epsilon) -> knot indices
    fit_bspline(points, knots, degree=3) -> control points (n + d - 1, 2)
    eval_bspline(ctrl, knots, degree, u) -> points; open_knot_vector(knots, degree)

``Plan``, ``PlanConfig``, ``load_plan`` and ``save_plan`` import with numpy only; the rest
loads numba, SciPy and OpenCV on first use.  Each numba kernel calls only helpers from its
own module, so numba's per-file cache check (``cache=True``) never keeps stale code.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from host.planner.config import PlanConfig, load_plan_config
from host.planner.plan import Plan, PlanStats, plan_from_points
from host.planner.planfile import load_plan, save_plan

if TYPE_CHECKING:
    from host.planner.bspline import eval_bspline, fit_bspline, open_knot_vector
    from host.planner.pipeline import plan_image, plan_stages
    from host.planner.simplify import douglas_peucker
    from host.planner.svg import write_svg

# heavy (numba, OpenCV, SciPy) parts load on first use, so reading plans stays light
_LAZY = {
    "eval_bspline": "host.planner.bspline",
    "fit_bspline": "host.planner.bspline",
    "open_knot_vector": "host.planner.bspline",
    "plan_image": "host.planner.pipeline",
    "plan_stages": "host.planner.pipeline",
    "douglas_peucker": "host.planner.simplify",
    "write_svg": "host.planner.svg",
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "Plan",
    "PlanConfig",
    "PlanStats",
    "douglas_peucker",
    "eval_bspline",
    "fit_bspline",
    "load_plan",
    "load_plan_config",
    "open_knot_vector",
    "plan_from_points",
    "plan_image",
    "plan_stages",
    "save_plan",
    "write_svg",
]
