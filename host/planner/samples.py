"""Deterministic synthetic test pictures (OpenCV drawing + seeded numpy noise).

* :func:`line_drawing` — black strokes on white: circles, boxes, a spiral, zig-zags, text.
* :func:`natural_scene` — a photo-like landscape: graded sky and sun, layered hills with
  textured fill, a lake, trees with noisy crowns, a house, grass texture, blur and sensor noise.
* :func:`portrait` — a photo-like head: shaded face, hair strands, eyes, mouth, noisy backdrop.

Scenes are laid out in relative coordinates, so any size gives the same picture at another
resolution (the benchmarks use this for their scaling tables).  Same arguments -> identical
pixels.
"""

from __future__ import annotations

import cv2
import numpy as np
from numpy.typing import NDArray

_AA = cv2.LINE_AA


def _smooth_noise(rng: np.random.Generator, h: int, w: int, cells: int) -> NDArray[np.float32]:
    """Band-limited noise in [-1, 1]: a cells×cells random grid upsampled bicubically."""
    grid = rng.uniform(-1.0, 1.0, (cells, cells)).astype(np.float32)
    up = cv2.resize(grid, (w, h), interpolation=cv2.INTER_CUBIC)
    return np.asarray(np.clip(up, -1.0, 1.0), np.float32)


def _finish(img: NDArray[np.float32], rng: np.random.Generator, noise: float) -> NDArray[np.uint8]:
    h, w = img.shape
    k = max(3, (min(h, w) // 300) * 2 + 1)
    img = np.asarray(cv2.GaussianBlur(img, (k, k), 0), np.float32)
    img = img + rng.normal(0.0, noise, img.shape).astype(np.float32)
    return np.clip(np.rint(img), 0, 255).astype(np.uint8)


def line_drawing(width: int = 640, height: int = 480) -> NDArray[np.uint8]:
    """Black line art on white."""
    img = np.full((height, width), 255, np.uint8)
    s = min(width, height) / 480.0

    def p(x: float, y: float) -> tuple[int, int]:
        return round(x * width), round(y * height)

    t = max(1, round(2 * s))
    cv2.circle(img, p(0.22, 0.3), int(70 * s), 0, t, _AA)
    cv2.circle(img, p(0.22, 0.3), int(35 * s), 0, t, _AA)
    cv2.rectangle(img, p(0.5, 0.1), p(0.9, 0.45), 0, t, _AA)
    cv2.line(img, p(0.5, 0.1), p(0.9, 0.45), 0, t, _AA)
    cv2.ellipse(img, p(0.7, 0.28), (int(50 * s), int(25 * s)), 30, 0, 360, 0, t, _AA)
    ang = np.linspace(0, 6 * np.pi, 400)
    r = (4 + 9 * ang) * s
    spiral = np.stack([0.25 * width + r * np.cos(ang), 0.72 * height + r * np.sin(ang)], 1)
    cv2.polylines(img, [np.rint(spiral).astype(np.int32)], False, 0, t, _AA)
    zig = [p(0.5 + 0.05 * i, 0.62 + (0.08 if i % 2 else 0.0)) for i in range(9)]
    cv2.polylines(img, [np.array(zig, np.int32)], False, 0, t, _AA)
    font_scale = 1.2 * s
    cv2.putText(img, "omnipen", p(0.5, 0.9), cv2.FONT_HERSHEY_SIMPLEX, font_scale, 0, t, _AA)
    return img


def _fractal(
    rng: np.random.Generator, h: int, w: int, finest: int, gain: float = 0.6
) -> NDArray[np.float32]:
    """Sum of octaves of smooth noise (4 cells up to ``finest`` cells), amplitude x gain."""
    out = np.zeros((h, w), np.float32)
    cells, amp = 4, 1.0
    while cells <= finest:
        out += amp * _smooth_noise(rng, h, w, cells)
        cells, amp = cells * 2, amp * gain
    return out


def natural_scene(width: int = 1024, height: int = 768, seed: int = 1) -> NDArray[np.uint8]:
    """A photo-like landscape with gradients, multi-scale texture and noise."""
    rng = np.random.default_rng(seed)
    h, w = height, width
    area = (w * h) / (1024 * 768)
    fine = max(8, min(w, h) // 6)
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
    img = 205.0 - 80.0 * (yy / h) + 22.0 * _fractal(rng, h, w, 32)  # sky with clouds
    sun = (0.8 * w, 0.16 * h)
    dist = np.hypot(xx - sun[0], yy - sun[1]) / min(w, h)
    img += 40.0 * np.exp(-((dist / 0.1) ** 2))
    img[dist < 0.05] = 250.0
    # mountain layers: fractal ridge lines, rocky fractal texture, darker towards the front
    x = np.arange(w, dtype=np.float32) / w
    for base, amp, shade in ((0.38, 0.12, 150.0), (0.5, 0.09, 120.0), (0.62, 0.06, 95.0)):
        phase = rng.uniform(0, 2 * np.pi, 3)
        ridge = base - amp * (
            np.abs(np.sin(np.pi * (1.7 * x) + phase[0]))
            + 0.4 * np.abs(np.sin(np.pi * (4.3 * x) + phase[1]))
            + 0.15 * np.sin(np.pi * (11.0 * x) + phase[2])
        )
        ridge = ridge + 0.012 * _fractal(rng, 1, w, max(8, w // 8))[0]
        below = yy >= (ridge * h)[None, :]
        rock = 45.0 * _fractal(rng, h, w, fine, gain=0.9)
        img = np.where(below, shade + rock - 40.0 * (yy / h - base), img)
    # lake with horizontal ripples
    shore = 0.8 * h + 0.1 * h * np.cos((xx / w) * 3.0)
    lake = (yy > 0.78 * h) & (xx < 0.6 * w) & (yy < shore)
    ripples = 16.0 * np.sin(yy * (0.9 * 768 / h) * 2.0 + 3.0 * _smooth_noise(rng, h, w, 12))
    img = np.where(lake, 165.0 + ripples + 8.0 * _fractal(rng, h, w, 16), img)
    out = img.astype(np.float32)
    s = min(w, h) / 768.0
    # grass blades in the foreground
    thick = max(1, round(2 * s))
    for _ in range(int(2500 * area)):
        gx, gy = rng.uniform(0, w), rng.uniform(0.86, 1.02) * h
        if gy < 0.8 * h + 0.1 * h * np.cos((gx / w) * 3.0) and gx < 0.6 * w:
            continue
        ln, ang = rng.uniform(8, 22) * s, rng.uniform(-0.5, 0.5)
        tip = (int(gx + ln * np.sin(ang)), int(gy - ln * np.cos(ang)))
        cv2.line(out, (int(gx), int(gy)), tip, float(rng.uniform(10, 200)), thick, _AA)
    # house with brick courses, a tiled roof and windows
    x0, y0 = int(0.62 * w), int(0.6 * h)
    hw, hh = int(0.18 * w), int(0.16 * h)
    cv2.rectangle(out, (x0, y0), (x0 + hw, y0 + hh), 175.0, cv2.FILLED, _AA)
    course = max(3, int(9 * s))
    for k, yb in enumerate(range(y0 + course, y0 + hh, course)):
        cv2.line(out, (x0, yb), (x0 + hw, yb), 110.0, thick, _AA)
        for xb in range(x0 + (k % 2) * course, x0 + hw, 2 * course):
            cv2.line(out, (xb, yb - course), (xb, yb), 110.0, thick, _AA)
    roof = np.array(
        [
            [x0 - int(0.02 * w), y0],
            [x0 + hw // 2, y0 - int(0.1 * h)],
            [x0 + hw + int(0.02 * w), y0],
        ],
        np.int32,
    )
    cv2.fillPoly(out, [roof], 70.0, _AA)
    for k in range(1, 6):
        yr = y0 - int(0.1 * h * k / 6)
        half = int((hw / 2 + 0.02 * w) * (1 - k / 6))
        cv2.line(out, (x0 + hw // 2 - half, yr), (x0 + hw // 2 + half, yr), 100.0, 1, _AA)
    for i in range(2):
        wx = x0 + int((0.15 + 0.5 * i) * hw)
        cv2.rectangle(out, (wx, y0 + hh // 5), (wx + hw // 5, y0 + hh // 2), 235.0, cv2.FILLED, _AA)
        cv2.line(out, (wx + hw // 10, y0 + hh // 5), (wx + hw // 10, y0 + hh // 2), 90.0, 1, _AA)
    cv2.rectangle(
        out,
        (x0 + int(0.42 * hw), y0 + int(0.55 * hh)),
        (x0 + int(0.58 * hw), y0 + hh),
        80.0,
        cv2.FILLED,
        _AA,
    )
    # trees: trunks and crowns of many small leaf blobs
    for _ in range(max(3, int(14 * area**0.5))):
        tx, ty = rng.uniform(0.03, 0.55) * w, rng.uniform(0.6, 0.76) * h
        cv2.rectangle(
            out,
            (int(tx - 5 * s), int(ty)),
            (int(tx + 5 * s), int(ty + 70 * s)),
            45.0,
            cv2.FILLED,
            _AA,
        )
        for _ in range(90):
            cx, cy = tx + rng.normal(0, 22 * s), ty - 25 * s + rng.normal(0, 18 * s)
            cv2.circle(
                out,
                (int(cx), int(cy)),
                max(1, int(rng.uniform(3, 9) * s)),
                float(rng.uniform(15, 150)),
                cv2.FILLED,
                _AA,
            )
    return _finish(out, rng, noise=4.0)


def portrait(width: int = 280, height: int = 210, seed: int = 2) -> NDArray[np.uint8]:
    """A photo-like head and shoulders with shading, hair strands and noise."""
    rng = np.random.default_rng(seed)
    h, w = height, width
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
    img = 170.0 + 40.0 * (xx / w) + 10.0 * _smooth_noise(rng, h, w, 8)
    cx, cy = 0.5 * w, 0.45 * h
    ax, ay = 0.17 * w, 0.3 * h
    r = ((xx - cx) / ax) ** 2 + ((yy - cy) / ay) ** 2
    face = r < 1.0
    shade = 190.0 - 45.0 * ((xx - cx) / ax + 0.3).clip(0, 2) - 15.0 * r
    img = np.where(face, shade, img)
    shoulders = (yy > 0.78 * h) & (np.abs(xx - cx) < 0.38 * w - 0.2 * (h - yy))
    img = np.where(shoulders, 80.0 + 10.0 * _smooth_noise(rng, h, w, 12), img)
    out = img.astype(np.float32)
    s = min(w, h) / 210.0
    for k in range(140):  # hair strands across the top of the head
        a0 = rng.uniform(np.pi * 1.05, np.pi * 1.95)
        pts = []
        for j in range(12):
            a = a0 + 0.02 * j * (1 if k % 2 else -1)
            rr = 1.0 + 0.08 * j / 11 + rng.normal(0, 0.01)
            pts.append((cx + ax * 1.05 * rr * np.cos(a), cy + ay * 1.02 * rr * np.sin(a)))
        cv2.polylines(
            out,
            [np.rint(np.array(pts)).astype(np.int32)],
            False,
            float(rng.uniform(20, 70)),
            max(1, round(s)),
            _AA,
        )
    for side in (-1, 1):  # eyes, brows
        ex, ey = int(cx + side * 0.38 * ax), int(cy - 0.15 * ay)
        cv2.ellipse(
            out, (ex, ey), (int(0.18 * ax), int(0.07 * ay)), 0, 0, 360, 235.0, cv2.FILLED, _AA
        )
        cv2.circle(out, (ex, ey), int(0.06 * ay), 40.0, cv2.FILLED, _AA)
        cv2.ellipse(
            out,
            (ex, ey - int(0.14 * ay)),
            (int(0.22 * ax), int(0.05 * ay)),
            0,
            190,
            350,
            60.0,
            max(1, round(2 * s)),
            _AA,
        )
    cv2.ellipse(
        out,
        (int(cx), int(cy + 0.45 * ay)),
        (int(0.35 * ax), int(0.09 * ay)),
        0,
        10,
        170,
        90.0,
        max(1, round(2 * s)),
        _AA,
    )
    cv2.line(
        out,
        (int(cx), int(cy)),
        (int(cx - 0.08 * ax), int(cy + 0.22 * ay)),
        120.0,
        max(1, round(s)),
        _AA,
    )
    return _finish(out, rng, noise=3.0)


#: name -> generator, as used by tools/make_test_pictures.py and the benchmarks
PICTURES = {"line_drawing": line_drawing, "natural_scene": natural_scene, "portrait": portrait}
