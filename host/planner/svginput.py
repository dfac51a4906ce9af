"""SVG input: vector art (paths, shapes, transforms, viewBox, units) -> polylines -> Plan.

svgelements parses the file, applies every transform and the viewBox (user units become CSS
px, 96 per inch) and gives each shape as lines, arcs and quadratic/cubic Béziers.  Each
segment is flattened densely and then resampled by arc length, keeping every segment end
point (so corners stay sharp), at one vertex per ``min(max_speed_mm_s * tc_s, d_max_mm)`` of
paper.  The polylines go straight to curve ordering and trajectory sampling: no Canny, no
B-spline smoothing (a degree-1 spline through the vertices is the polyline itself).

Placement.  SVG's y axis points down from the page's top-left corner; the paper's points up
from the drawing area's bottom-left corner.  The SVG page's top-left corner is put on the
drawing area's top-left corner, so ``x_paper = x_svg`` and ``y_paper = height_mm - y_svg``
(all mm):

* when the root ``<svg>`` states its ``width`` and ``height`` in an absolute unit (mm, cm, in,
  pt, pc, Q or px at 96 px per inch) the art keeps that physical size, and art that reaches
  outside the drawing area is refused (use ``fit=True`` or a larger area);
* otherwise (unitless or percentage sizes), or with ``fit=True``, the bounding box of the art
  is scaled uniformly to the largest size inside the margins and centred, as a picture is.

Before anything is flattened the bounding boxes are checked against
:data:`~host.planner.config.MAX_SIZE_MM`, so art whose coordinates would leave the wire's
int32 µm range is refused at once, before the numba planner stages are even imported.
:func:`plan_art` also plans polylines that come from elsewhere (the vpype plugin).
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import re
from collections.abc import Iterable, Sequence
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from host.planner.config import MAX_SIZE_MM, TC_S_DEFAULT, PlanConfig, check_plan_points
from host.planner.placement import Placement
from host.planner.plan import Plan, plan_from_points
from protocol.errors import PlanError

#: mm per CSS px (1/96 in), exactly; vpype's unit.
MM_PER_PX = 25.4 / 96.0
#: mm per px as svgelements converts lengths (it takes 1 mm = 0.0393701 in), so that an SVG in
#: mm comes back in exactly its own numbers; 1 in becomes 25.4000254 mm (1 ppm).
SVG_MM_PER_PX = 1.0 / (96.0 * 0.0393701)
_ABSOLUTE = re.compile(r"^\s*[-+]?[0-9.eE+-]+\s*(mm|cm|in|pt|pc|q|px)\s*$", re.IGNORECASE)
_FLATTEN_PER_STEP = 8  # dense samples per output vertex before arc-length resampling
_KEEP_TURN_RAD = math.radians(10)  # polyline vertices turning more than this are corners
_INKSCAPE_LABEL = "{http://www.inkscape.org/namespaces/inkscape}label"


@dataclasses.dataclass(frozen=True)
class VectorArt:
    """Vector art in mm, SVG orientation: x right, y down, origin at the page's top-left.

    ``pieces`` are the drawable subpaths as dense polylines with a mask of the vertices that
    must be kept (segment ends, corners); a closed subpath repeats its first vertex.
    ``page_mm`` is the physical page size when the source states one, else None.
    """

    pieces: tuple[tuple[NDArray[np.float64], NDArray[np.bool_]], ...]
    page_mm: tuple[float, float] | None
    name: str = "svg"

    def bbox(self) -> tuple[float, float, float, float]:
        """(xmin, ymin, xmax, ymax) of every vertex, mm."""
        pts = np.vstack([p for p, _ in self.pieces])
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        return float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])


@dataclasses.dataclass(frozen=True)
class SvgShape:
    """One parsed SVG shape (svgelements, transforms applied) and its exact bounding box."""

    path: object  # svgelements.Path
    bbox_mm: tuple[float, float, float, float]


def polyline_art(
    lines: Iterable[NDArray[np.float64]], page_mm: tuple[float, float] | None, name: str
) -> VectorArt:
    """VectorArt from plain polylines (mm, y down): vertices turning > 10 degrees are kept."""
    pieces = []
    for line in lines:
        pts = np.asarray(line, np.float64).reshape(-1, 2)
        pts = pts[_distinct(pts)]
        if len(pts) < 2:
            continue
        keep = np.zeros(len(pts), np.bool_)
        keep[[0, -1]] = True
        d = np.diff(pts, axis=0)
        ang = np.arctan2(d[:, 1], d[:, 0])
        turn = np.abs(np.angle(np.exp(1j * np.diff(ang))))
        keep[1:-1] |= turn > _KEEP_TURN_RAD
        pieces.append((pts, keep))
    return VectorArt(tuple(pieces), page_mm, name)


# ------------------------------------------------------------------------ reading SVG


def parse_svg(
    path: str | Path, layers: Sequence[str] = ()
) -> tuple[list[SvgShape], tuple[float, float] | None]:
    """The drawable shapes of an SVG file (in ``layers`` only, if given) and its page size.

    A layer is a group whose ``id`` or ``inkscape:label`` equals one of ``layers``.
    """
    import xml.etree.ElementTree as ET

    import svgelements as se

    p = Path(path)
    if not p.is_file():
        raise PlanError(f"{p}: no such file")
    try:
        svg = se.SVG.parse(str(p), ppi=96.0)
    except ET.ParseError as err:
        raise PlanError(f"{p}: not a readable SVG file ({err})") from err
    except (ValueError, TypeError, AttributeError, IndexError, KeyError) as err:
        raise PlanError(f"{p}: not a readable SVG file ({type(err).__name__}: {err})") from err
    if not isinstance(svg, se.SVG):
        raise PlanError(f"{p}: not an SVG file (no <svg> root)")
    page = None
    width, height = svg.values.get("width"), svg.values.get("height")
    if width and height and _ABSOLUTE.match(str(width)) and _ABSOLUTE.match(str(height)):
        page = (float(svg.width) * SVG_MM_PER_PX, float(svg.height) * SVG_MM_PER_PX)
    found: set[str] = set()
    shapes: list[SvgShape] = []

    def walk(node: Iterable[object], selected: bool) -> None:
        for child in node:
            if isinstance(child, se.Shape):
                if selected:
                    _add_shape(child, shapes)
            elif isinstance(child, se.Group | se.Use):
                names = {str(child.id)} if getattr(child, "id", None) else set()
                label = child.values.get(_INKSCAPE_LABEL)
                if label:
                    names.add(str(label))
                hit = names & set(layers)
                found.update(hit)
                walk(child, selected or bool(hit))

    walk(svg, not layers)
    missing = [name for name in layers if name not in found]
    if missing:
        raise PlanError(f"{p}: no layer (group id or inkscape:label) named {', '.join(missing)}")
    if not shapes:
        where = f" in layer {', '.join(layers)}" if layers else ""
        raise PlanError(f"{p}: no drawable path{where} (text and images are not drawn)")
    return shapes, page


def _add_shape(shape: object, out: list[SvgShape]) -> None:
    import svgelements as se

    path = abs(se.Path(shape))  # abs() applies the transform to the segments
    if len(path) == 0:
        return
    box = path.bbox()
    if box is None:
        return
    bb = tuple(float(v) * SVG_MM_PER_PX for v in box)
    if not all(math.isfinite(v) for v in bb):
        raise PlanError("an SVG shape has non-finite coordinates")
    out.append(SvgShape(path, (bb[0], bb[1], bb[2], bb[3])))


def flatten_shapes(
    shapes: Sequence[SvgShape], step_mm: float, tc_s: float = TC_S_DEFAULT
) -> list[tuple[NDArray, NDArray]]:
    """Dense polylines (mm, y down) of every subpath, segment ends marked to keep (``tc_s``:
    the plan's period, for the size check's message)."""
    import svgelements as se

    h = step_mm / _FLATTEN_PER_STEP
    made = 0
    pieces: list[tuple[NDArray[np.float64], NDArray[np.bool_]]] = []
    for shape in shapes:
        subpath: list[tuple[NDArray[np.float64], NDArray[np.bool_]]] = []
        for seg in shape.path:  # type: ignore[attr-defined]
            if isinstance(seg, se.Move):
                _close_piece(subpath, pieces)
                continue
            if seg.start is None or seg.end is None:
                continue
            if not subpath:
                subpath.append((np.array([[seg.start.x, seg.start.y]]), np.ones(1, np.bool_)))
            if isinstance(seg, se.Line | se.Close):  # Close is a line back to the start
                t = np.ones(1)
            else:  # a curve: its length from a coarse polyline sets the dense count
                coarse = np.asarray(seg.npoint(np.linspace(0.0, 1.0, 33)), np.float64)
                length_mm = float(np.hypot(*np.diff(coarse, axis=0).T).sum()) * SVG_MM_PER_PX
                n = max(4, math.ceil(length_mm / h))
                made += n
                check_plan_points(made / _FLATTEN_PER_STEP, tc_s)  # before the arrays
                t = np.arange(1, n + 1) / n
            xy = np.asarray(seg.npoint(t), np.float64).reshape(-1, 2)
            xy[-1] = (seg.end.x, seg.end.y)
            keep = np.zeros(len(t), np.bool_)
            keep[-1] = True
            subpath.append((xy, keep))
        _close_piece(subpath, pieces)
    return pieces


def _close_piece(
    subpath: list[tuple[NDArray[np.float64], NDArray[np.bool_]]],
    pieces: list[tuple[NDArray[np.float64], NDArray[np.bool_]]],
) -> None:
    """Move the subpath gathered so far (SVG px) into ``pieces`` (mm), if it has a length."""
    if subpath:
        xy = np.vstack([p for p, _ in subpath]) * SVG_MM_PER_PX
        keep = np.concatenate([k for _, k in subpath])
        good = _distinct(xy)
        if good.sum() >= 2:
            pieces.append((xy[good], keep[good]))
    subpath.clear()


# ------------------------------------------------------------------------ planning


def step_mm(config: PlanConfig) -> float:
    """Paper distance between pen-down vertices: the pen-down speed limit times Tc."""
    return min(config.max_speed_mm_s * config.tc_s, config.d_max_mm)


def art_placement(
    bbox: tuple[float, float, float, float],
    page_mm: tuple[float, float] | None,
    config: PlanConfig,
    *,
    fit: bool,
    name: str,
) -> Placement:
    """The map from art mm (y down) to paper mm (y up); PlanError if it leaves the area."""
    x0, y0, x1, y1 = bbox
    if max(abs(v) for v in bbox) > MAX_SIZE_MM:
        raise PlanError(
            f"{name}: coordinates reach {max(abs(v) for v in bbox):.4g} mm, beyond the "
            f"{MAX_SIZE_MM:g} mm (10 m) limit (the wire carries int32 µm)"
        )
    w_area, h_area, m = config.width_mm, config.height_mm, config.margin_mm
    if page_mm is not None and not fit:
        # Physical size: page top-left on the area's top-left, x_p = x, y_p = H - y.
        if x0 < -1e-9 or y0 < -1e-9 or x1 > w_area + 1e-9 or y1 > h_area + 1e-9:
            raise PlanError(
                f"{name}: the art spans x {x0:.1f}..{x1:.1f} mm, y {y0:.1f}..{y1:.1f} mm from "
                f"the page's top-left corner, beyond the {w_area:g} x {h_area:g} mm drawing "
                "area: give --fit, or a larger --width-mm/--height-mm"
            )
        return _placement(1.0, 0.0, h_area)
    bw, bh = x1 - x0, y1 - y0
    if max(bw, bh) <= 0:
        raise PlanError(f"{name}: the art has no extent (every path is a single point)")
    aw, ah = w_area - 2 * m, h_area - 2 * m
    s = min(aw / bw if bw > 0 else math.inf, ah / bh if bh > 0 else math.inf)
    # centred: x_p = m + (aw - bw s)/2 + s (x - x0), y_p = m + (ah - bh s)/2 + s (y1 - y)
    a = m + (aw - bw * s) / 2 - s * x0
    b = m + (ah - bh * s) / 2 + s * y1
    return _placement(s, a, b)


def _placement(s: float, a: float, b: float) -> Placement:
    """Placement with x_p = a + s x and y_p = b - s y (art mm, y down).

    Placement maps (col, row) to x0 + (col + 0.5) s and y0 + (rows - row - 0.5) s: with
    rows = 0 these are the offsets that cancel its pixel-centre half step.
    """
    return Placement(scale=s, x0=a - 0.5 * s, y0=b + 0.5 * s, rows=0)


def resample(
    points: NDArray[np.float64], keep: NDArray[np.bool_], step: float
) -> NDArray[np.float64]:
    """``points`` resampled by arc length at most ``step`` apart, through every kept vertex."""
    idx = np.flatnonzero(keep)
    if idx[0] != 0:
        idx = np.concatenate(([0], idx))
    if idx[-1] != len(points) - 1:
        idx = np.concatenate((idx, [len(points) - 1]))
    out = [points[:1]]
    for a, b in itertools.pairwise(idx):
        run = points[a : b + 1]
        cum = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(run, axis=0).T))))
        n = max(1, math.ceil(cum[-1] / step - 1e-9))
        target = cum[-1] * np.arange(1, n + 1) / n
        seg = np.column_stack([np.interp(target, cum, run[:, k]) for k in (0, 1)])
        seg[-1] = run[-1]
        out.append(seg)
    return np.vstack(out)


def plan_svg(
    path: str | Path,
    config: PlanConfig | None = None,
    *,
    fit: bool = False,
    layers: Sequence[str] = (),
) -> Plan:
    """Plan the SVG file at ``path`` (see the module docstring for size and placement)."""
    cfg = config or PlanConfig()
    shapes, page = parse_svg(path, layers)
    boxes = np.array([s.bbox_mm for s in shapes])
    bbox = (
        float(boxes[:, 0].min()),
        float(boxes[:, 1].min()),
        float(boxes[:, 2].max()),
        float(boxes[:, 3].max()),
    )
    name = Path(path).name
    placement = art_placement(bbox, page, cfg, fit=fit, name=name)
    pieces = flatten_shapes(shapes, step_mm(cfg) / placement.scale, cfg.tc_s)
    if not pieces:
        raise PlanError(f"{name}: no drawable path (every path has zero length)")
    return _plan(VectorArt(tuple(pieces), page, name), placement, cfg)


def plan_art(art: VectorArt, config: PlanConfig | None = None, *, fit: bool = False) -> Plan:
    """Plan polylines given in mm, y down (e.g. a vpype document)."""
    cfg = config or PlanConfig()
    if not art.pieces:
        raise PlanError(f"{art.name}: no drawable path")
    placement = art_placement(art.bbox(), art.page_mm, cfg, fit=fit, name=art.name)
    return _plan(art, placement, cfg)


def _plan(art: VectorArt, placement: Placement, cfg: PlanConfig) -> Plan:
    # numba/SciPy stages load only now, so bad input is refused before their import cost
    from host.planner.bspline import SplineBatch
    from host.planner.ordering import greedy_order, improve_order, travel_length
    from host.planner.pipeline import rotate_loops
    from host.planner.trajectory import build_trajectory

    step = step_mm(cfg) / placement.scale
    length = sum(float(np.hypot(*np.diff(p, axis=0).T).sum()) for p, _ in art.pieces)
    check_plan_points(length / step + len(art.pieces), cfg.tc_s)  # before resampling
    curves = [resample(p, k, step) for p, k in art.pieces]
    lengths = np.array([len(c) for c in curves], np.int64)
    offsets = np.concatenate(([0], np.cumsum(lengths)))
    points = np.vstack(curves)
    starts = placement.to_mm(points[offsets[:-1]])
    ends = placement.to_mm(points[offsets[1:] - 1])
    closed = [i for i, c in enumerate(curves) if len(c) > 3 and np.array_equal(c[0], c[-1])]
    loops = {i: placement.to_mm(curves[i][:-1]) for i in closed}
    origin = np.array(cfg.start_mm, np.float64)
    greedy = greedy_order(starts, ends, origin)
    improved, istarts, iends = improve_order(greedy, starts, ends, origin, loops)
    order = improved if cfg.order == "improved" else greedy
    points = rotate_loops(points, offsets, order.seams)
    spline = SplineBatch(  # degree 1 with a knot at every vertex: exactly the polylines
        degree=1,
        lengths=lengths,
        knot_offsets=offsets,
        knots=np.arange(len(points)) - np.repeat(offsets[:-1], lengths),
        ctrl_offsets=offsets,
        ctrl=points,
    )
    traj = build_trajectory(spline, order, placement, cfg)
    plan = plan_from_points(traj.points, traj.pen_down, cfg)
    stats = dataclasses.replace(
        plan.stats,
        curves=len(curves),
        open_curves=len(curves) - len(closed),
        closed_curves=len(closed),
        curve_pixels=len(points),
        knots=len(points),
        control_points=len(points),
        degree=1,
        travel_greedy_mm=travel_length(greedy, starts, ends, origin),
        travel_improved_mm=travel_length(improved, istarts, iends, origin),
        order=cfg.order,
        scale_mm_per_px=placement.scale,
    )
    return dataclasses.replace(plan, stats=stats)


def _distinct(pts: NDArray[np.float64]) -> NDArray[np.bool_]:
    """Mask of the vertices that differ from their predecessor (the first always)."""
    return np.concatenate(([True], np.any(np.diff(pts, axis=0) != 0, axis=1)))
