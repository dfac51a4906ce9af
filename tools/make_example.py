"""Generate the bundled example picture ``examples/house.png`` with OpenCV.

The picture is a flat-shaded drawing (filled regions of distinct grey levels, no outlines), so
Canny finds one edge per region boundary and the robot draws a clean line drawing of a house
with a roof, chimney, door, windows, a tree, the sun and the ground.  Everything is integer
geometry drawn without anti-aliasing, so the PNG is byte-identical on every run.

Usage: ``python tools/make_example.py [OUT.png]`` (default ``examples/house.png``).
"""

from __future__ import annotations

import sys
from pathlib import Path

import cv2
import numpy as np
from numpy.typing import NDArray

WIDTH, HEIGHT = 320, 240
DEFAULT_OUT = Path(__file__).resolve().parent.parent / "examples" / "house.png"


def draw_house() -> NDArray[np.uint8]:
    """The example picture as a HEIGHT×WIDTH grey image."""
    # Grey levels differ by >= 100 wherever an outline should be drawn: the planner's
    # automatic Canny thresholds (from the median, the sky) ignore weaker steps, so the
    # crown/trunk and roof/chimney pairs (10 and 0 apart) merge into one silhouette each.
    img = np.full((HEIGHT, WIDTH), 240, np.uint8)  # sky
    line = cv2.LINE_8
    cv2.rectangle(img, (0, 200), (WIDTH - 1, HEIGHT - 1), 20, cv2.FILLED, line)  # ground
    cv2.circle(img, (270, 48), 24, 130, cv2.FILLED, line)  # sun
    cv2.rectangle(img, (70, 110), (190, 199), 120, cv2.FILLED, line)  # walls
    roof = np.array([[55, 112], [130, 50], [205, 112]], np.int32)
    cv2.rectangle(img, (160, 55), (178, 95), 20, cv2.FILLED, line)  # chimney, behind the roof
    cv2.fillPoly(img, [roof], 20, line)
    cv2.rectangle(img, (115, 145), (145, 199), 225, cv2.FILLED, line)  # door
    cv2.circle(img, (139, 174), 3, 40, cv2.FILLED, line)  # door knob
    for x0 in (82, 157):  # two windows with a cross of glazing bars
        cv2.rectangle(img, (x0, 125), (x0 + 24, 149), 250, cv2.FILLED, line)
        cv2.line(img, (x0 + 12, 125), (x0 + 12, 149), 120, 2, line)
        cv2.line(img, (x0, 137), (x0 + 24, 137), 120, 2, line)
    cv2.rectangle(img, (245, 150), (255, 199), 120, cv2.FILLED, line)  # trunk
    cv2.circle(img, (250, 130), 28, 110, cv2.FILLED, line)  # crown
    return img


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    out = Path(args[0]) if args else DEFAULT_OUT
    out.parent.mkdir(parents=True, exist_ok=True)
    ok, buf = cv2.imencode(".png", draw_house(), [cv2.IMWRITE_PNG_COMPRESSION, 9])
    if not ok:
        print(f"make_example: cannot encode {out}", file=sys.stderr)
        return 1
    out.write_bytes(buf.tobytes())
    print(f"wrote {out} ({WIDTH}x{HEIGHT}, {len(buf)} bytes)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
