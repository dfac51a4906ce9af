"""SVG preview: pen-down strokes solid, pen-up moves dotted, y flipped to SVG's downward axis."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from host.planner import Plan, PlanConfig, write_svg

from .test_planfile import _stats


def test_strokes_moves_and_flip(tmp_path: Path) -> None:
    pts = np.array([[0, 0], [10, 10], [20, 10], [20, 10], [30, 5], [40, 5]], float)
    pen = np.array([False, True, True, False, True, True])
    plan = Plan(pts, pen, 0.02, (0.0, 0.0), _stats(), PlanConfig(width_mm=100, height_mm=50))
    path = tmp_path / "p.svg"
    write_svg(plan, path)
    svg = path.read_text()
    up, down = svg.split('id="pen-down"')
    strokes = re.findall(r'points="([^"]+)"', down)
    moves = re.findall(r'points="([^"]+)"', up.split('id="pen-up"')[1])
    assert strokes == ["10.000,40.000 20.000,40.000", "30.000,45.000 40.000,45.000"]
    assert moves == ["0.000,50.000 10.000,40.000", "20.000,40.000 20.000,40.000 30.000,45.000"]
    assert 'viewBox="0.000 0.000 100.000 50.000"' in svg
    assert 'width="100.000mm"' in svg
