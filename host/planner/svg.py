"""SVG preview of a plan: pen-down strokes solid, pen-up moves dotted, on the paper outline.

The SVG's user unit is 1 mm and its y axis points down, so a plan point (x, y) is drawn at
(x, H - y) where H is the paper height; the viewBox covers the drawing area (the plan's
``width_mm`` × ``height_mm``) and grows to include any point outside it (e.g. the pen start).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from host.planner.plan import Plan
from protocol.errors import PlanError


def _polyline(points: NDArray[np.float64], height: float, style: str) -> str:
    coords = " ".join(f"{x:.3f},{height - y:.3f}" for x, y in points)
    return f'<polyline points="{coords}" {style}/>'


def svg_text(plan: Plan) -> str:
    """The SVG document for ``plan``."""
    w, h = plan.config.width_mm, plan.config.height_mm
    lo = np.minimum(plan.points_mm.min(axis=0), 0.0)
    hi = np.maximum(plan.points_mm.max(axis=0), (w, h))
    x0, y0 = float(lo[0]), float(h - hi[1])
    vw, vh = float(hi[0] - lo[0]), float(hi[1] - lo[1])
    parts = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{vw:.3f}mm" height="{vh:.3f}mm" '
        f'viewBox="{x0:.3f} {y0:.3f} {vw:.3f} {vh:.3f}">',
        f'<rect x="0" y="0" width="{w:.3f}" height="{h:.3f}" fill="white" stroke="#bbbbbb" '
        'stroke-width="0.3"/>',
        '<g id="pen-up" fill="none" stroke="#d04040" stroke-width="0.2" '
        'stroke-dasharray="0.4 0.8">',
    ]
    parts += [_polyline(m, h, "") for m in plan.moves if len(m) > 1]
    parts.append("</g>")
    parts.append(
        '<g id="pen-down" fill="none" stroke="black" stroke-width="0.3" '
        'stroke-linecap="round" stroke-linejoin="round">'
    )
    parts += [_polyline(s, h, "") for s in plan.strokes if len(s) > 1]
    parts.append("</g>")
    parts.append("</svg>")
    return "\n".join(parts) + "\n"


def write_svg(plan: Plan, path: str | Path) -> None:
    """Write the SVG preview of ``plan`` to ``path``."""
    try:
        Path(path).write_text(svg_text(plan), encoding="utf-8")
    except OSError as err:
        raise PlanError(f"{path}: cannot write SVG ({err.strerror})") from err
