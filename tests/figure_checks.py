"""Checks of the pictures and SVG a drawing run writes, by decoding them (OpenCV, XML)."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import cv2
import numpy as np


def drawn_png_figures(path: Path) -> tuple[tuple[int, ...], int, float]:
    """Decode drawn.png: (shape, plan pixels, fraction of plan pixels with ink within 3 px).

    Plan pixels are the faint blue of the plan strokes (#9ecae1 at alpha 0.6 over white), less
    the legend's sample; ink pixels are dark.  Ink drawn over its plan covers nearly all of the
    plan's pixels; missing or displaced ink leaves them bare."""
    img = cv2.imread(str(path), cv2.IMREAD_COLOR)
    assert img is not None, f"{path} does not decode"
    bgr_plan = np.array([237, 223, 197])  # (0.6 · #9ecae1 + 0.4 · white), BGR
    plan = np.abs(img.astype(int) - bgr_plan).max(axis=2) <= 12
    ink = (img.max(axis=2) < 100).astype(np.uint8)
    near_ink = cv2.dilate(ink, np.ones((7, 7), np.uint8)) > 0
    # The legend's plan sample is the one plan-coloured bar with no ink next to it.
    bare = (plan & ~near_ink).astype(np.uint8)
    count, labels, stats, _ = cv2.connectedComponentsWithStats(bare, connectivity=8)
    if count > 1:
        legend = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
        plan &= labels != legend
    n = int(plan.sum())
    return img.shape, n, float((plan & near_ink).sum() / max(n, 1))


def error_png_figures(path: Path) -> tuple[tuple[int, ...], float]:
    """Decode error.png: (shape, fraction of the image's columns the red error curve crosses)."""
    img = cv2.imread(str(path), cv2.IMREAD_COLOR)
    assert img is not None, f"{path} does not decode"
    red = np.abs(img.astype(int) - np.array([40, 39, 214])).max(axis=2) <= 40  # tab:red, BGR
    return img.shape, float(red.any(axis=0).mean())


def svg_strokes(path: Path) -> int:
    """Pen-down polylines in plan.svg (parsed as XML)."""
    ns = {"svg": "http://www.w3.org/2000/svg"}
    root = ET.parse(path).getroot()
    group = root.find("svg:g[@id='pen-down']", ns)
    assert group is not None
    return len(group.findall("svg:polyline", ns))
