"""plan_image end to end: fidelity on a photo-like picture, determinism, inputs and errors."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import cv2
import numpy as np
import pytest

from host.planner import PlanConfig, plan_image, save_plan
from host.planner.image import canny_thresholds, load_gray
from host.planner.pipeline import plan_stages
from host.planner.samples import PICTURES, natural_scene, portrait
from protocol.errors import ImageError


def test_fit_error_within_1_5_px_on_a_natural_picture_for_epsilon_1() -> None:
    cfg = PlanConfig(epsilon_px=1.0)
    stats = plan_image(natural_scene(1024, 768), cfg).stats
    assert stats.edge_pixels > 20_000
    assert stats.fit_max_error_px <= 1.5
    assert stats.fit_rms_error_px < stats.fit_max_error_px


def test_without_refinement_the_paper_knots_are_used_as_they_are() -> None:
    st = plan_stages(portrait(280, 210), PlanConfig(fit_tolerance_px=0.0, merge="off"))
    assert st.plan.stats.knots_added == 0
    assert np.array_equal(st.knots, st.dp_knots)
    assert st.plan.stats.control_points == st.plan.stats.knots + 2 * st.plan.stats.curves


def test_degree_1_control_points_are_the_knots() -> None:
    stats = plan_image(portrait(280, 210), PlanConfig(degree=1, fit_tolerance_px=0.0)).stats
    assert stats.control_points == stats.knots


def test_same_input_same_plan_bit_for_bit(tmp_path: Path) -> None:
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    save_plan(plan_image(portrait(280, 210)), a)
    save_plan(plan_image(portrait(280, 210)), b)
    assert a.read_bytes() == b.read_bytes()


def test_generators_are_deterministic() -> None:
    for make in PICTURES.values():
        one, two = make(160, 120), make(160, 120)
        assert one.dtype == np.uint8 and one.shape == (120, 160)
        assert np.array_equal(one, two)


def test_file_colour_and_gray_inputs_agree(tmp_path: Path) -> None:
    gray = portrait(280, 210)
    path = tmp_path / "p.png"
    cv2.imwrite(str(path), cv2.cvtColor(gray, cv2.COLOR_GRAY2BGR))
    from_file = plan_image(path).points_mm
    from_bgr = plan_image(cv2.cvtColor(gray, cv2.COLOR_GRAY2BGR)).points_mm
    from_gray = plan_image(gray).points_mm
    assert np.array_equal(from_file, from_gray) and np.array_equal(from_bgr, from_gray)
    assert np.array_equal(load_gray(cv2.cvtColor(gray, cv2.COLOR_GRAY2BGRA)), gray)


def test_automatic_canny_thresholds_follow_the_median() -> None:
    img = np.full((10, 10), 100, np.uint8)
    assert canny_thresholds(img, 0.33) == pytest.approx((67.0, 133.0))


def _missing(d: Path) -> Path:
    return d / "missing.png"


def _empty(d: Path) -> Path:
    (d / "empty.png").write_bytes(b"")
    return d / "empty.png"


def _junk(d: Path) -> Path:
    (d / "junk.png").write_bytes(b"not a png")
    return d / "junk.png"


def _directory(d: Path) -> Path:
    return d


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (_missing, "no such file"),
        (_empty, "empty file"),
        (_junk, "not a readable image"),
        (_directory, "is a directory"),
    ],
)
def test_unreadable_inputs(tmp_path: Path, make: Callable[[Path], Path], message: str) -> None:
    with pytest.raises(ImageError, match=message):
        plan_image(make(tmp_path))


@pytest.mark.parametrize(
    ("image", "message"),
    [
        (np.full((50, 60), 128, np.uint8), "no edges"),
        (np.zeros((0, 5), np.uint8), "empty image"),
        (np.zeros((5, 5), np.float32), "uint8"),
        (np.zeros((5, 5, 2), np.uint8), "must be \\(H, W\\)"),
    ],
)
def test_bad_arrays(image: np.ndarray, message: str) -> None:
    with pytest.raises(ImageError, match=message):
        plan_image(image)


def test_no_curves_left_is_an_error() -> None:
    with pytest.raises(ImageError, match="no curves left"):
        plan_image(portrait(140, 105), PlanConfig(min_curve_px=100_000))
