"""What `omnipen plan` and `omnipen draw` accept as INPUT, each turned into a Plan.

* ``*.svg``: vector art (:mod:`host.planner.svginput`: no Canny, curves drawn as they are);
* ``camera:N``, or a video file (``.mp4``, ``.avi``, ...): one frame (:mod:`.capture`), then
  planned as a picture;
* anything else: a picture file OpenCV decodes (:func:`host.planner.pipeline.plan_image`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from host.planner.config import PlanConfig
from host.planner.plan import Plan
from protocol.errors import PlanError

SVG_SUFFIXES = (".svg",)
VIDEO_SUFFIXES = (".mp4", ".avi", ".mov", ".mkv", ".webm", ".m4v", ".mpg", ".mpeg", ".wmv")
CAMERA_PREFIX = "camera:"
#: The wire carries int32 µm: no plan coordinate may reach this many mm.
WIRE_LIMIT_MM = (2**31 - 1) / 1000.0


@dataclass(frozen=True)
class InputOptions:
    """Options that choose what of the input is drawn (not PlanConfig: no effect on a plan)."""

    fit: bool = False  # SVG: fit into the drawing area even if the SVG states a size
    layers: tuple[str, ...] = ()  # SVG: only these groups (id or inkscape:label)
    frame: int | None = None  # video: this frame (default 0)
    sharpest: bool = False  # video: the sharpest frame


def is_svg(source: str | Path) -> bool:
    return Path(str(source)).suffix.lower() in SVG_SUFFIXES


def is_video(source: str | Path) -> bool:
    return Path(str(source)).suffix.lower() in VIDEO_SUFFIXES


def is_camera(source: str | Path) -> bool:
    return str(source).startswith(CAMERA_PREFIX)


def check_wire_range(plan: Plan, where: str) -> Plan:
    """``plan`` if every coordinate fits the wire's int32 µm, else PlanError."""
    reach = float(abs(plan.points_mm).max())
    if reach * 1000.0 >= 2**31 - 0.5:
        raise PlanError(
            f"{where}: coordinates reach {reach:.4g} mm, beyond the wire's int32 µm range "
            f"(±{WIRE_LIMIT_MM:.0f} mm)"
        )
    return plan


def plan_input(source: str | Path, config: PlanConfig, options: InputOptions | None = None) -> Plan:
    """Plan ``source`` (see the module docstring) with ``config``."""
    opts = options or InputOptions()
    svg_only = [f for f, on in (("--fit", opts.fit), ("--layer", bool(opts.layers))) if on]
    video_only = [
        f for f, on in (("--frame", opts.frame is not None), ("--sharpest", opts.sharpest)) if on
    ]
    if svg_only and not is_svg(source):
        raise PlanError(f"{', '.join(svg_only)}: applies to an SVG input only")
    if video_only and not is_video(source):
        raise PlanError(f"{', '.join(video_only)}: applies to a video input only")
    if opts.frame is not None and opts.sharpest:
        raise PlanError("give --frame or --sharpest, not both")
    if is_svg(source):
        from host.planner.svginput import plan_svg

        return plan_svg(source, config, fit=opts.fit, layers=opts.layers)
    from host.planner import capture

    picture: str | Path | NDArray[np.uint8] = source
    if is_camera(source):
        picture = capture.camera_frame(str(source))
    elif is_video(source):
        picture = capture.video_frame(source, opts.frame, sharpest=opts.sharpest)
    from firmware_model.numba_start import import_numba

    import_numba()  # before the planner's kernels import it (start-up time)
    from host.planner.pipeline import plan_image  # after the frame: bad input fails fast

    return plan_image(picture, config)
