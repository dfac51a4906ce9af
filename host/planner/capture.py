"""Pictures from a camera or a video file (cv2.VideoCapture): the paper's live-camera host.

``camera:N`` opens capture device N and keeps the frame read after a short warm-up (auto
exposure settles in the first frames); a video file gives frame ``frame`` (default 0), or with
``sharpest`` the frame whose Laplacian has the largest variance (the usual focus measure).
The frame goes to the picture planner as a BGR array.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from pathlib import Path

import cv2
import numpy as np
from numpy.typing import NDArray

from protocol.errors import ImageError

CAMERA_PREFIX = "camera:"
_WARMUP_FRAMES = 5
_MAX_SCAN_FRAMES = 100_000  # --sharpest reads at most this many frames


def camera_frame(source: str) -> NDArray[np.uint8]:
    """One picture from ``camera:N``."""
    text = source[len(CAMERA_PREFIX) :]
    if not text.isdigit():
        raise ImageError(f"{source}: a camera is camera:N with N a device number, e.g. camera:0")
    with _native_stderr_silenced():
        cap = cv2.VideoCapture(int(text))
    try:
        if not cap.isOpened():
            raise ImageError(f"{source}: cannot open the capture device")
        frame = None
        for _ in range(_WARMUP_FRAMES + 1):
            ok, img = cap.read()
            if ok:
                frame = img
        if frame is None:
            raise ImageError(f"{source}: the capture device gave no picture")
        return np.asarray(frame, np.uint8)
    finally:
        cap.release()


def video_frame(path: str | Path, frame: int | None = None, *, sharpest: bool = False) -> NDArray:
    """Frame ``frame`` (default 0) of the video at ``path``, or its sharpest frame."""
    p = Path(path)
    if not p.is_file():
        raise ImageError(f"{p}: no such file")
    with _native_stderr_silenced():  # FFmpeg logs its complaints straight to fd 2
        cap = cv2.VideoCapture(str(p))
    try:
        if not cap.isOpened():
            raise ImageError(f"{p}: cannot open the video (not a video OpenCV can decode)")
        best: NDArray[np.uint8] | None = None
        best_score = -1.0
        index = 0
        want = 0 if frame is None else frame
        while index < _MAX_SCAN_FRAMES:
            ok, img = cap.read()
            if not ok:
                break
            if sharpest:
                gray = cv2.cvtColor(img, cv2.COLOR_BGR2GRAY) if img.ndim == 3 else img
                score = float(cv2.Laplacian(gray, cv2.CV_64F).var())
                if score > best_score:
                    best, best_score = np.asarray(img, np.uint8), score
            elif index == want:
                return np.asarray(img, np.uint8)
            index += 1
        if best is not None:
            return np.asarray(best, np.uint8)
        if index == 0:
            raise ImageError(f"{p}: cannot read a frame from the video")
        raise ImageError(f"{p}: has {index} frames, no frame {want} (frames count from 0)")
    finally:
        cap.release()


@contextlib.contextmanager
def _native_stderr_silenced() -> Iterator[None]:
    """Point file descriptor 2 at /dev/null meanwhile (OpenCV's back-ends write there)."""
    try:
        saved = os.dup(2)
    except OSError:  # no stderr at all: nothing to silence
        yield
        return
    null = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(null, 2)
        yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)
        os.close(null)
