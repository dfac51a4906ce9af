"""Video input: a clip the test writes (cv2.VideoWriter, mp4v) drawn with `omnipen draw`.

Frame k holds a dark rectangle 20 + 8k px wide; frame 3 alone is sharp (the others are blurred),
so --frame N and --sharpest can each be told apart from frame 0 by the rectangle they give.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import ClassVar

import cv2
import numpy as np
import pytest

from host.cli import main
from host.planner.capture import video_frame
from tests.e2e.conftest import EMU_PLANT_ARGS

FRAMES, SHARP = 5, 3


def _frame(k: int) -> np.ndarray:
    img = np.full((60, 80, 3), 230, np.uint8)
    cv2.rectangle(img, (10, 10), (30 + 8 * k, 45), (60, 60, 60), cv2.FILLED)
    return img if k == SHARP else cv2.GaussianBlur(img, (5, 5), 1.5)


@pytest.fixture(scope="module")
def clip(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("video") / "clip.mp4"
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), 10, (80, 60))
    assert writer.isOpened(), "this OpenCV build cannot write mp4v"
    for k in range(FRAMES):
        writer.write(_frame(k))
    writer.release()
    return path


def _right_edge(img: np.ndarray) -> int:
    """Last column of the rectangle: where row 27's grey level falls below the mid-level."""
    row = cv2.cvtColor(img, cv2.COLOR_BGR2GRAY)[27].astype(int)
    return int(np.flatnonzero(row < 145).max())


@pytest.mark.parametrize(("frame", "sharpest", "k"), [(None, False, 0), (2, False, 2),
                         (None, True, SHARP)], ids=["default", "frame-2", "sharpest"])  # fmt: skip
def test_frame_selection(clip: Path, frame: int | None, sharpest: bool, k: int) -> None:
    assert abs(_right_edge(video_frame(clip, frame, sharpest=sharpest)) - (30 + 8 * k)) <= 1


def test_frame_beyond_the_end_is_a_one_line_error(clip: Path) -> None:
    from protocol.errors import ImageError

    with pytest.raises(ImageError, match=f"has {FRAMES} frames, no frame 9"):
        video_frame(clip, 9)


def test_draw_a_frame_of_a_video(clip: Path, tmp_path: Path) -> None:
    out = tmp_path / "out"
    args = ["draw", str(clip), "--speed", "max", "--out", str(out), "--no-progress",
            "--width-mm", "40", "--height-mm", "30", "--margin-mm", "2"]  # fmt: skip
    assert main([*args, *EMU_PLANT_ARGS]) == 0
    report = json.loads((out / "report.json").read_text())
    assert report["completed"] and report["input"] == "clip.mp4"
    # frame 0's rectangle, 20 x 35 px between edge centres, at min(36/80, 26/60) mm/px
    expected = 2 * (20 + 35) * min(36 / 80, 26 / 60)
    # measured -2.2 % (fast sampling's corners at a 0.75 px chord tolerance; -0.9 % at 0.5 px)
    assert report["ink_length_mm"] == pytest.approx(expected, rel=0.035)


class _FakeCamera:
    """cv2.VideoCapture stand-in: frame k is all k (so the warm-up is visible)."""

    opened: ClassVar[list[object]] = []

    def __init__(self, device: object) -> None:
        self.device, self.k = device, 0
        _FakeCamera.opened.append(device)

    def isOpened(self) -> bool:
        return self.device == 0

    def read(self) -> tuple[bool, np.ndarray]:
        self.k += 1
        return True, np.full((4, 4, 3), self.k, np.uint8)

    def release(self) -> None:
        pass


def test_camera_frame_after_warm_up(monkeypatch: pytest.MonkeyPatch) -> None:
    from host.planner import capture
    from protocol.errors import ImageError

    monkeypatch.setattr(capture.cv2, "VideoCapture", _FakeCamera)
    assert int(capture.camera_frame("camera:0")[0, 0, 0]) == 6  # 5 warm-up frames, then one
    assert _FakeCamera.opened[-1] == 0  # the device number, not the string
    with pytest.raises(ImageError, match="camera:1: cannot open the capture device"):
        capture.camera_frame("camera:1")
