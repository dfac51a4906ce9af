"""Write the planner's synthetic test pictures as PNG files (deterministic, seeded).

Pictures (see host/planner/samples.py): line_drawing.png (640x480), natural_scene.png
(1024x768), natural_scene_small.png (315x213, the paper's building size) and portrait.png
(280x210, the paper's portrait size).

Usage: ``python tools/make_test_pictures.py [OUT_DIR]`` (default ``out/pictures``).
"""

from __future__ import annotations

import sys
from pathlib import Path

import cv2
import numpy as np
from numpy.typing import NDArray

from host.planner.samples import line_drawing, natural_scene, portrait


def pictures() -> dict[str, NDArray[np.uint8]]:
    """File name -> picture."""
    return {
        "line_drawing.png": line_drawing(640, 480),
        "natural_scene.png": natural_scene(1024, 768),
        "natural_scene_small.png": natural_scene(315, 213),
        "portrait.png": portrait(280, 210),
    }


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    out = Path(args[0]) if args else Path("out/pictures")
    out.mkdir(parents=True, exist_ok=True)
    for name, img in pictures().items():
        ok, buf = cv2.imencode(".png", img)
        if not ok:
            print(f"make_test_pictures: cannot encode {name}", file=sys.stderr)
            return 1
        (out / name).write_bytes(buf.tobytes())
        print(f"wrote {out / name} ({img.shape[1]}x{img.shape[0]})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
