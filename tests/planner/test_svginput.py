"""SVG input: geometry drawn through the emulator, viewBox/transform placement, units, layers.

The oracles are independent of svgelements: exact lengths (2 pi r, the square's perimeter, the
cubic's length by dense evaluation of its Bernstein form) and the SVG spec's viewBox
(preserveAspectRatio xMidYMid meet) and transform maths written out by hand.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from host.cli import main
from host.client.outputs import trace_ink
from host.planner import PlanConfig
from host.planner.svginput import MM_PER_PX, plan_art, plan_svg, polyline_art
from protocol.errors import PlanError
from tests.e2e.conftest import EMU_PLANT_ARGS

CUBIC = ((20.0, 100.0), (40.0, 70.0), (80.0, 130.0), (120.0, 90.0))
SHAPES = f"""<svg xmlns="http://www.w3.org/2000/svg" width="150mm" height="120mm"
 viewBox="0 0 150 120">
  <circle cx="35" cy="35" r="20"/>
  <path d="M 70 15 h 40 v 40 h -40 Z"/>
  <path d="M {CUBIC[0][0]} {CUBIC[0][1]} C {CUBIC[1][0]} {CUBIC[1][1]} {CUBIC[2][0]}
   {CUBIC[2][1]} {CUBIC[3][0]} {CUBIC[3][1]}"/>
</svg>"""


def _cubic(n: int) -> np.ndarray:
    t = np.linspace(0.0, 1.0, n)[:, None]
    p = np.array(CUBIC)
    return (
        (1 - t) ** 3 * p[0] + 3 * (1 - t) ** 2 * t * p[1] + 3 * (1 - t) * t**2 * p[2] + t**3 * p[3]
    )


def _to_paper(xy: np.ndarray, height: float = 120.0) -> np.ndarray:
    """SVG mm (y down, page top-left) -> paper mm (y up): the documented placement."""
    return np.column_stack([xy[:, 0], height - xy[:, 1]])


def _write(tmp_path: Path, text: str, name: str = "art.svg") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def test_svg_shapes_draw_with_exact_lengths_and_extents(tmp_path: Path) -> None:
    svg = _write(tmp_path, SHAPES)
    out = tmp_path / "out"
    args = ["draw", str(svg), "--speed", "max", "--out", str(out), "--no-progress"]
    assert main([*args, *EMU_PLANT_ARGS]) == 0
    with np.load(out / "trace.npz") as npz:
        strokes = trace_ink({k: npz[k] for k in npz.files})
    cubic = _to_paper(_cubic(200_001))
    expected = {  # name: (exact length, exact (min, max) extents in paper mm)
        "circle": (2 * math.pi * 20, _to_paper(np.array([[15.0, 15.0], [55.0, 55.0]]))),
        "square": (160.0, _to_paper(np.array([[70.0, 15.0], [110.0, 55.0]]))),
        "cubic": (float(np.hypot(*np.diff(cubic, axis=0).T).sum()), cubic),
    }
    assert len(strokes) == 3
    for name, (length, pts) in expected.items():
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        centre = (lo + hi) / 2
        stroke = min(strokes, key=lambda s: float(np.hypot(*(s.mean(axis=0) - centre))))
        ink = float(np.hypot(*np.diff(stroke, axis=0).T).sum())
        # measured: circle +0.05 %, square +0.05 %, cubic +0.07 % (paper sampling); up to
        # +0.30 % (cubic) with the default fast sampling (+0.21 % at a 0.5 px chord tolerance)
        assert abs(ink / length - 1) < 0.005, (name, ink, length)
        ext = max(np.abs(stroke.min(axis=0) - lo).max(), np.abs(stroke.max(axis=0) - hi).max())
        print(f"{name}: ink {ink / length - 1:+.4%}, extents within {ext:.4f} mm")
        assert ext < 0.2, name  # fast sampling: 0.143 mm (square corners); paper: 0.017 mm


def test_viewbox_and_group_transform_land_where_a_browser_puts_them(tmp_path: Path) -> None:
    svg = _write(
        tmp_path,
        """<svg xmlns="http://www.w3.org/2000/svg" width="120mm" height="90mm"
 viewBox="10 20 200 100">
  <g transform="translate(60 50) rotate(30) scale(1.5 0.8)">
    <path d="M 0 0 L 40 0 L 40 30 Z"/>
  </g>
</svg>""",
    )
    plan = plan_svg(svg, PlanConfig(width_mm=120, height_mm=90, sampling="paper"))
    # SVG spec: user point -> group transform (translate . rotate . scale, right to left) ->
    # viewBox: meet scale s = min(120/200, 90/100) = 0.6, xMidYMid centres the 60 mm tall
    # content in 90 mm (offset 15 mm) -> mm from the page's top-left -> paper, y up.
    c, s_ = math.cos(math.radians(30)), math.sin(math.radians(30))
    group = np.array([[c, -s_, 60.0], [s_, c, 50.0], [0, 0, 1]]) @ np.diag([1.5, 0.8, 1.0])
    scale, ty = 0.6, (90 - 100 * 0.6) / 2
    view = np.array([[scale, 0, -10 * scale], [0, scale, -20 * scale + ty], [0, 0, 1]])
    corners = np.array([[0, 0, 1], [40, 0, 1], [40, 30, 1]], float) @ (view @ group).T
    expected = _to_paper(corners[:, :2], height=90.0)
    (stroke,) = plan.strokes
    for corner in expected:  # every corner is a vertex of the stroke
        assert np.hypot(*(stroke - corner).T).min() < 1e-9
    lo, hi = expected.min(axis=0), expected.max(axis=0)
    assert np.all(stroke.min(axis=0) > lo - 1e-9) and np.all(stroke.max(axis=0) < hi + 1e-9)


@pytest.mark.parametrize(
    ("size", "mm"),
    [('width="4cm" height="3cm"', 40.0), ('width="2in" height="1.5in"', 50.8),
     ('width="151.1811px" height="113.3858px"', 151.1811 * MM_PER_PX)],
    ids=["cm", "in", "px"],
)  # fmt: skip
def test_physical_units_keep_their_size(tmp_path: Path, size: str, mm: float) -> None:
    svg = _write(tmp_path, f'<svg xmlns="http://www.w3.org/2000/svg" {size} viewBox="0 0 4 3">'
                 '<rect x="0" y="0" width="4" height="3"/></svg>')  # fmt: skip
    (stroke,) = plan_svg(svg).strokes
    span = stroke.max(axis=0) - stroke.min(axis=0)
    assert span == pytest.approx([mm, mm * 0.75], abs=1e-4)  # svgelements' mm: 0.0393701 in
    assert stroke[:, 1].max() == pytest.approx(120.0, abs=1e-4)  # page top on the area's top


def test_unitless_or_fit_art_is_fitted_into_the_margins(tmp_path: Path) -> None:
    svg = _write(tmp_path, '<svg xmlns="http://www.w3.org/2000/svg" width="800" height="600">'
                 '<line x1="100" y1="100" x2="500" y2="300"/></svg>')  # fmt: skip
    cfg = PlanConfig(width_mm=150, height_mm=120, margin_mm=5, sampling="paper")
    (stroke,) = plan_svg(svg, cfg).strokes
    # bbox 400 x 200 into 140 x 110: scale 0.35, centred vertically (110 - 70) / 2 + 5 = 25
    assert stroke.min(axis=0) == pytest.approx([5.0, 25.0])
    assert stroke.max(axis=0) == pytest.approx([145.0, 95.0])
    mm = _write(tmp_path, SHAPES.replace("150mm", "300mm").replace("120mm", "240mm"), "big.svg")
    with pytest.raises(PlanError, match="beyond the 150 x 120 mm drawing area"):
        plan_svg(mm, cfg)
    fitted = np.vstack(plan_svg(mm, cfg, fit=True).strokes)
    lo, hi = fitted.min(axis=0), fitted.max(axis=0)
    assert np.all(lo >= 5 - 1e-6) and np.all(hi <= [145 + 1e-6, 115 + 1e-6])
    assert hi[1] - lo[1] == pytest.approx(110.0, abs=0.01)  # the height limits the scale
    assert (lo[0] - 5) == pytest.approx(145 - hi[0], abs=1e-6)  # centred across


def test_layers_select_groups_by_id_or_inkscape_label(tmp_path: Path) -> None:
    svg = _write(
        tmp_path,
        """<svg xmlns="http://www.w3.org/2000/svg"
 xmlns:inkscape="http://www.inkscape.org/namespaces/inkscape" width="100mm" height="100mm">
  <g id="layer1" inkscape:label="Outline"><rect x="10" y="10" width="20" height="20"/></g>
  <g id="hatch"><line x1="50" y1="50" x2="90" y2="50"/><line x1="50" y1="60" x2="90" y2="60"/></g>
</svg>""",
    )
    assert plan_svg(svg).stats.curves == 3
    assert plan_svg(svg, layers=("Outline",)).stats.curves == 1
    assert plan_svg(svg, layers=("hatch",)).stats.curves == 2
    assert plan_svg(svg, layers=("layer1", "hatch")).stats.curves == 3
    with pytest.raises(PlanError, match=r"no layer .* named nope"):
        plan_svg(svg, layers=("nope",))


def test_polyline_art_keeps_corners_and_refuses_huge_coordinates() -> None:
    square = np.array([[0, 0], [10, 0], [10, 10], [0, 10], [0, 0]], float)
    plan = plan_art(polyline_art([square], (20.0, 20.0), "square"), PlanConfig(width_mm=20,
                    height_mm=20, margin_mm=1, sampling="paper"))  # fmt: skip
    # (fast sampling passes 0.25 mm inside a right-angle corner: an open point of issue 10)
    (stroke,) = plan.strokes
    for corner in _to_paper(square, 20.0):
        assert np.hypot(*(stroke - corner).T).min() < 1e-9
    far = polyline_art([square * 1e7], None, "far")
    with pytest.raises(PlanError, match="beyond the 10000 mm"):
        plan_art(far)
