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
    """A photo-like head and shoulders: textured wall, hair strands, shaded face, knit sweater."""
    rng = np.random.default_rng(seed)
    h, w = height, width
    s = min(w, h) / 210.0
    area = (w * h) / (280 * 210)
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
    img = 165.0 + 30.0 * (xx / w) + 30.0 * _fractal(rng, h, w, max(8, min(w, h) // 5), gain=0.8)
    cx, cy = 0.5 * w, 0.47 * h
    ax, ay = 0.15 * w, 0.3 * h
    # hair mass behind the head
    hair = ((xx - cx) / (1.35 * ax)) ** 2 + ((yy - cy + 0.12 * ay) / (1.2 * ay)) ** 2 < 1.0
    img = np.where(hair, 60.0 + 15.0 * _smooth_noise(rng, h, w, 16), img)
    # shoulders with a knit sweater
    shoulders = (yy > 0.8 * h) & (np.abs(xx - cx) < 0.42 * w - 0.25 * (h - yy))
    img = np.where(shoulders, 95.0 + 8.0 * _smooth_noise(rng, h, w, 12), img)
    out = img.astype(np.float32)
    t1 = max(1, round(s))
    row = max(3, round(5 * s))
    for y in range(int(0.82 * h), h, row):
        xs = np.arange(int(cx - 0.42 * w), int(cx + 0.42 * w), row)
        zig = np.stack([xs, y + (row // 2) * (np.arange(len(xs)) % 2)], 1).astype(np.int32)
        cv2.polylines(out, [zig], False, 60.0, t1, _AA)
    out = np.where(shoulders, out, img).astype(np.float32)
    # neck, ears and face with side lighting
    cv2.rectangle(
        out,
        (int(cx - 0.45 * ax), int(cy + 0.8 * ay)),
        (int(cx + 0.45 * ax), int(0.84 * h)),
        150.0,
        cv2.FILLED,
        _AA,
    )
    for side in (-1, 1):
        cv2.ellipse(
            out,
            (int(cx + side * ax), int(cy)),
            (int(0.16 * ax), int(0.18 * ay)),
            0,
            0,
            360,
            165.0,
            cv2.FILLED,
            _AA,
        )
    r = ((xx - cx) / ax) ** 2 + ((yy - cy) / ay) ** 2
    shade = 205.0 - 50.0 * ((xx - cx) / ax + 0.3).clip(0, 2) - 20.0 * r
    out = np.where(r < 1.0, shade + 4.0 * _smooth_noise(rng, h, w, 30), out).astype(np.float32)
    for _ in range(int(260 * area)):  # hair strands over the crown
        a0 = rng.uniform(np.pi * 0.95, np.pi * 2.05)
        bend = rng.uniform(-0.25, 0.25)
        rr0 = rng.uniform(0.9, 1.25)
        pts = []
        for j in range(10):
            a = a0 + bend * j / 9
            rr = rr0 + 0.12 * j / 9
            pts.append((cx + ax * 1.1 * rr * np.cos(a), cy - 0.1 * ay + ay * 1.05 * rr * np.sin(a)))
        cv2.polylines(
            out,
            [np.rint(np.array(pts)).astype(np.int32)],
            False,
            float(rng.uniform(15, 140)),
            t1,
            _AA,
        )
    for side in (-1, 1):  # eyes with iris and pupil, brows
        ex, ey = int(cx + side * 0.4 * ax), int(cy - 0.12 * ay)
        cv2.ellipse(
            out, (ex, ey), (int(0.2 * ax), int(0.08 * ay)), 0, 0, 360, 240.0, cv2.FILLED, _AA
        )
        cv2.circle(out, (ex, ey), max(2, int(0.07 * ay)), 110.0, cv2.FILLED, _AA)
        cv2.circle(out, (ex, ey), max(1, int(0.035 * ay)), 20.0, cv2.FILLED, _AA)
        cv2.ellipse(
            out,
            (ex, ey - int(0.16 * ay)),
            (int(0.24 * ax), int(0.05 * ay)),
            0,
            190,
            350,
            50.0,
            max(1, round(3 * s)),
            _AA,
        )
    cv2.ellipse(
        out,
        (int(cx), int(cy + 0.5 * ay)),
        (int(0.32 * ax), int(0.07 * ay)),
        0,
        0,
        360,
        120.0,
        cv2.FILLED,
        _AA,
    )  # lips
    cv2.line(
        out,
        (int(cx - 0.3 * ax), int(cy + 0.5 * ay)),
        (int(cx + 0.3 * ax), int(cy + 0.5 * ay)),
        70.0,
        t1,
        _AA,
    )
    cv2.ellipse(
        out,
        (int(cx + 0.05 * ax), int(cy + 0.22 * ay)),
        (int(0.12 * ax), int(0.06 * ay)),
        0,
        0,
        180,
        120.0,
        t1,
        _AA,
    )  # nose
    cv2.line(
        out,
        (int(cx), int(cy - 0.05 * ay)),
        (int(cx + 0.08 * ax), int(cy + 0.2 * ay)),
        140.0,
        t1,
        _AA,
    )
    for _ in range(int(25 * area)):  # freckles
        fx, fy = cx + rng.normal(0, 0.35 * ax), cy + 0.15 * ay + rng.normal(0, 0.1 * ay)
        cv2.circle(out, (int(fx), int(fy)), max(1, round(s)), 140.0, cv2.FILLED, _AA)
    return _finish(out, rng, noise=3.0)


#: name -> generator, as used by tools/make_test_pictures.py and the benchmarks
PICTURES = {"line_drawing": line_drawing, "natural_scene": natural_scene, "portrait": portrait}
