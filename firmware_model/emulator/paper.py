"""Virtual paper: render the plant's true pen-down path as PNG or SVG at a stated resolution.

Strokes are polylines in paper millimetres (x right, y up, the robot's world frame).  The
sheet covers the ink's bounding box plus ``margin_mm`` on every side (or the box given by
``extent``); its lower-left corner is recorded in the SVG (``data-origin-mm``) and in the
PNG's text chunk, and the PNG carries its resolution as a pHYs chunk (``px_per_mm`` × 25.4
dpi), so ``1 px = 1 / px_per_mm`` mm exactly.  The PNG is rasterised with OpenCV
(anti-aliased polylines with sub-pixel vertices), written by Pillow to keep the metadata.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from protocol.errors import ConfigError

Stroke = NDArray[np.float64]
#: Sub-pixel bits for cv2.polylines (vertices on a 1/16 px grid).
_SHIFT = 4


@dataclass(frozen=True)
class PaperStyle:
    """How the virtual paper is drawn."""

    px_per_mm: float = 10.0
    pen_width_mm: float = 0.5
    margin_mm: float = 5.0

    def __post_init__(self) -> None:
        if not 0.5 <= self.px_per_mm <= 200.0:
            raise ConfigError(f"paper resolution {self.px_per_mm} px/mm must be in [0.5, 200]")
        if self.pen_width_mm <= 0 or self.margin_mm < 0:
            raise ConfigError("pen width must be > 0 and margin >= 0")


def extent_of(strokes: Sequence[Stroke], margin_mm: float) -> tuple[float, float, float, float]:
    """(x0, y0, x1, y1) in mm: the strokes' bounding box grown by ``margin_mm``."""
    pts = [s for s in strokes if len(s)]
    if not pts:
        return (-margin_mm, -margin_mm, margin_mm, margin_mm)
    allp = np.concatenate(pts)
    lo = allp.min(axis=0) - margin_mm
    hi = allp.max(axis=0) + margin_mm
    return (float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1]))


def render_array(
    strokes: Sequence[Stroke],
    style: PaperStyle = PaperStyle(),
    extent: tuple[float, float, float, float] | None = None,
) -> tuple[NDArray[np.uint8], tuple[float, float, float, float]]:
    """Grey image (255 = paper, 0 = ink) and the extent it covers, in mm."""
    import cv2

    box = extent or extent_of(strokes, style.margin_mm)
    x0, y0, x1, y1 = box
    k = style.px_per_mm
    w = max(1, round((x1 - x0) * k))
    h = max(1, round((y1 - y0) * k))
    img = np.full((h, w), 255, dtype=np.uint8)
    scale = k * (1 << _SHIFT)
    thick = max(1, round(style.pen_width_mm * k))
    for s in strokes:
        if len(s) == 0:
            continue
        px = np.empty((len(s), 2), dtype=np.int32)
        px[:, 0] = np.round((s[:, 0] - x0) * scale)
        px[:, 1] = np.round((y1 - s[:, 1]) * scale)
        if len(s) == 1:
            c = (int(px[0, 0]), int(px[0, 1]))
            cv2.circle(img, c, (thick * (1 << _SHIFT)) // 2, 0, -1, cv2.LINE_AA, _SHIFT)
        else:
            cv2.polylines(img, [px], False, 0, thick, cv2.LINE_AA, _SHIFT)
    return img, box


def write_png(
    path: str | Path, strokes: Sequence[Stroke], style: PaperStyle = PaperStyle()
) -> Path:
    """Write the virtual paper as a PNG whose pHYs chunk states ``style.px_per_mm``."""
    from PIL import Image, PngImagePlugin

    img, box = render_array(strokes, style)
    info = PngImagePlugin.PngInfo()
    info.add_text("omnipen:px_per_mm", f"{style.px_per_mm:g}")
    info.add_text("omnipen:origin_mm", f"{box[0]:.3f},{box[1]:.3f}")
    dpi = style.px_per_mm * 25.4
    p = Path(path)
    Image.fromarray(img, mode="L").save(p, pnginfo=info, dpi=(dpi, dpi))
    return p


def svg_text(strokes: Sequence[Stroke], style: PaperStyle = PaperStyle()) -> str:
    """An SVG document in mm units (y flipped so the paper's y axis points up)."""
    x0, y0, x1, y1 = extent_of(strokes, style.margin_mm)
    w, h = x1 - x0, y1 - y0
    lines = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{w:.3f}mm" height="{h:.3f}mm" '
        f'viewBox="0 0 {w:.3f} {h:.3f}" data-origin-mm="{x0:.3f} {y0:.3f}">',
        f'<rect width="{w:.3f}" height="{h:.3f}" fill="white"/>',
        f'<g fill="none" stroke="black" stroke-width="{style.pen_width_mm:g}" '
        'stroke-linecap="round" stroke-linejoin="round">',
    ]
    for s in strokes:
        if len(s) == 0:
            continue
        pts = " ".join(f"{x - x0:.3f},{y1 - y:.3f}" for x, y in s)
        if len(s) == 1:
            pts = f"{pts} {pts}"
        lines.append(f'<polyline points="{pts}"/>')
    lines += ["</g>", "</svg>", ""]
    return "\n".join(lines)


def write_paper(
    path: str | Path, strokes: Sequence[Stroke], style: PaperStyle = PaperStyle()
) -> Path:
    """Write PNG or SVG by the file's suffix."""
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix == ".png":
        return write_png(p, strokes, style)
    if suffix == ".svg":
        p.write_text(svg_text(strokes, style), encoding="utf-8")
        return p
    raise ConfigError(f"{p}: paper output must end in .png or .svg")
