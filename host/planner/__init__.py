"""The host planner: a picture becomes a pen trajectory sampled every Tc (paper sections 4-5).

Pipeline (one module per step)::

    image.py       load (OpenCV, gray), optional Gaussian blur, Canny (auto thresholds)
    curves.py      the paper's three-phase curve search on the P1..P8 window
    ordering.py    curve order: the paper's greedy nearest neighbour, or greedy + 2-opt/Or-opt
    simplify.py    Douglas–Peucker knot indices
    bspline.py     least-squares B-spline, degree 1 or 3 (eqs. 17-25), banded normal equations
    fidelity.py    distance of the traced pixels to the fitted curves
    placement.py   pixels -> mm on the paper
    trajectory.py  sampling every Tc, d_max, pen-up moves, pen up/down dwell
    pipeline.py    plan_image(): all of the above
    planfile.py    versioned JSON plan file;  svg.py: SVG preview

Coordinates of a Plan: mm, x right, y up, origin at the bottom-left corner of the drawing area;
the pen starts at ``start_mm`` (default (0, 0)) and the plan's first point is the start.

Public API (stable)::

    PlanConfig                 frozen options; load_plan_config(path) reads TOML [plan]
    plan_image(source, config) -> Plan     source: path or uint8 gray/BGR array
    Plan, PlanStats            frozen results (points_mm, pen_down, tc_s, start_mm, stats, strokes)
    save_plan(plan, path), load_plan(path) -> Plan
    write_svg(plan, path)
    douglas_peucker(points, epsilon) -> knot indices
    fit_bspline(points, knots, degree) -> control points; eval_bspline(...)
"""

from __future__ import annotations

from host.planner.config import PlanConfig, load_plan_config
from host.planner.plan import Plan, PlanStats
from host.planner.planfile import load_plan, save_plan

__all__ = [
    "Plan",
    "PlanConfig",
    "PlanStats",
    "load_plan",
    "load_plan_config",
    "save_plan",
]
