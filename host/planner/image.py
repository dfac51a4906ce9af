"""Picture loading and Canny edge detection (the paper's input stage, section 5).

``load_gray`` accepts a path to anything OpenCV decodes (PNG, JPEG, BMP, TIFF, ...) or a uint8
array (gray, BGR or BGRA) and returns a 2-D uint8 gray image.  ``detect_edges`` optionally blurs
it and runs ``cv2.Canny``; with both thresholds 0 they are set from the median grey level m as
``(1 - sigma) m`` and ``(1 + sigma) m``.  Failures raise :class:`~protocol.errors.ImageError`.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import cv2
import numpy as np
from numpy.typing import NDArray

from protocol.errors import ImageError


def load_gray(source: str | Path | NDArray[np.uint8]) -> NDArray[np.uint8]:
    """The picture as a 2-D uint8 gray image."""
    if isinstance(source, np.ndarray):
        return _gray_from_array(source)
    path = Path(source)
    try:
        data = path.read_bytes()
    except FileNotFoundError as err:
        raise ImageError(f"{path}: no such file") from err
    except IsADirectoryError as err:
        raise ImageError(f"{path}: is a directory, not an image") from err
    except OSError as err:
        raise ImageError(f"{path}: cannot read ({err.strerror})") from err
    if not data:
        raise ImageError(f"{path}: empty file")
    gray = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_GRAYSCALE)
    if gray is None or gray.size == 0:
        raise ImageError(f"{path}: not a readable image")
    return np.ascontiguousarray(gray, dtype=np.uint8)


def _gray_from_array(img: NDArray[np.uint8]) -> NDArray[np.uint8]:
    if img.dtype != np.uint8:
        raise ImageError(f"image array must be uint8, got {img.dtype}")
    if img.size == 0:
        raise ImageError("empty image")
    if img.ndim == 2:
        return np.ascontiguousarray(img)
    if img.ndim == 3 and img.shape[2] == 3:
        return np.asarray(cv2.cvtColor(img, cv2.COLOR_BGR2GRAY), np.uint8)
    if img.ndim == 3 and img.shape[2] == 4:
        return np.asarray(cv2.cvtColor(img, cv2.COLOR_BGRA2GRAY), np.uint8)
    raise ImageError(f"image array must be (H, W), (H, W, 3) or (H, W, 4), got {img.shape}")


@dataclasses.dataclass(frozen=True)
class Edges:
    """A binary edge map and the thresholds that made it."""

    mask: NDArray[np.bool_]  # (H, W), True = edge pixel
    low: float
    high: float


def canny_thresholds(gray: NDArray[np.uint8], sigma: float) -> tuple[float, float]:
    """Automatic Canny thresholds from the median grey level."""
    median = float(np.median(gray))
    return max(0.0, (1.0 - sigma) * median), min(255.0, (1.0 + sigma) * median)


def detect_edges(
    gray: NDArray[np.uint8],
    *,
    blur_ksize: int = 3,
    low: float = 0.0,
    high: float = 0.0,
    sigma: float = 0.33,
) -> Edges:
    """Blur (if ``blur_ksize``) and run Canny; thresholds 0, 0 mean automatic."""
    img = np.asarray(
        cv2.GaussianBlur(gray, (blur_ksize, blur_ksize), 0) if blur_ksize else gray, np.uint8
    )
    if low == 0.0 and high == 0.0:
        low, high = canny_thresholds(img, sigma)
    mask = cv2.Canny(img, low, high) > 0
    return Edges(mask=mask, low=low, high=high)
