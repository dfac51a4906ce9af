"""``omnipen sim``: JSON figures, and one-line errors for bad values."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import pytest

from firmware_model.continuous import PAPER_R_MM
from host.cli import main
from host.planner import PlanConfig, save_plan
from host.planner.pipeline import plan_image

#: Options that pin the plant the tracking margins below were measured on (`omnipen sim`
#: defaults to the realistic plant).
PLANT: list[str] = ["--plant", "ideal"]
#: Regression margin for the discrete law on the paper's circle and square at 50 mm/s, ideal
#: plant: measured max e(k) 0.0117 mm (circle) and 0.0118 mm (square); the float reference
#: differs from the fixed-point run by 0.00007 and 0.00064 mm.  (Acceptance target: 0.5 mm.)
TRACKING_MM = 0.025
FIXED_VS_FLOAT_MM = 0.002

REQUIRED = (
    "joint_displacement_rad",
    "max_error_mm",
    "rms_error_mm",
    "duration_s",
    "path_length_mm",
)


def _json(capsys: pytest.CaptureFixture[str], argv: list[str]) -> dict[str, Any]:
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert out.count("\n") == 1
    result: dict[str, Any] = json.loads(out)
    return result


def test_continuous_json_fields(capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["sim", "square", "--law", "continuous", "--D", "12.25", "--theta0", "90", "--json"]
    out = _json(capsys, [*argv, "--dt-ms", "4"])
    for key in REQUIRED:
        assert isinstance(out[key], float)
    assert out["path_length_mm"] == 400.0
    assert out["duration_s"] == 8.0
    assert out["joint_displacement_rad"] == pytest.approx(math.sqrt(2) * 400.0 / PAPER_R_MM)


def test_speed_and_gain_change_the_run(capsys: pytest.CaptureFixture[str]) -> None:
    base = ["sim", "circle", "--law", "continuous", "--D", "50", "--json", "--dt-ms", "4"]
    slow = _json(capsys, [*base, "--speed-mm-s", "25", "--delta-deg", "5"])
    fast = _json(capsys, [*base, "--speed-mm-s", "100", "--delta-deg", "5", "--k", "40"])
    assert slow["duration_s"] == pytest.approx(4 * float(fast["duration_s"]))
    # section 3.1: error ∝ speed / gain, so 4x speed and 2x gain doubles it
    ratio = float(fast["max_error_mm"]) / float(slow["max_error_mm"])
    assert ratio == pytest.approx(2.0, rel=0.02)
    assert float(slow["max_abs_e1_mm"]) == pytest.approx(float(slow["iss_bound_mm"]), rel=0.02)


def test_text_output(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["sim", "circle", "--law", "continuous", "--dt-ms", "5"]) == 0
    out = capsys.readouterr().out
    assert "joint_displacement_rad" in out and "{" not in out


@pytest.mark.parametrize(
    "argv",
    [
        ["--D", "0"],
        ["--D", "abc"],
        ["--theta0", "inf"],
        ["--k", "-1"],
        ["--speed-mm-s", "0"],
        ["--law", "other"],
        ["--dt-ms", "nan"],
    ],
)
def test_bad_values_are_usage_errors(capsys: pytest.CaptureFixture[str], argv: list[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["sim", "circle", *argv])
    assert exc.value.code == 2
    assert "error:" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["no-such-plan.json", "--law", "continuous"], "no such file"),
        (["circle", "--k", "3"], "--k applies to --law continuous only"),
        (["circle", "--law", "continuous", "--float"], "--float applies to --law discrete"),
        # It asked numpy for 114 TiB (a MemoryError traceback):
        (["circle", "--speed-mm-s", "1e-9"], "the plan would need 1.57e+13 points"),
    ],
)
def test_user_errors_are_one_line(
    capsys: pytest.CaptureFixture[str], argv: list[str], message: str
) -> None:
    assert main(["sim", *argv]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err


@pytest.mark.parametrize("path", ["circle", "square"])
def test_discrete_law_tracks_within_its_margin(
    capsys: pytest.CaptureFixture[str], path: str
) -> None:
    out = _json(capsys, ["sim", path, "--D", "50", "--speed-mm-s", "50", "--json", *PLANT])
    for key in REQUIRED:
        assert isinstance(out[key], float)
    assert out["fixed_point"] is True and out["overflow_flags"] == 0
    assert 0.0 < float(out["ek_max_error_mm"]) <= TRACKING_MM
    assert float(out["max_error_mm"]) <= TRACKING_MM  # Hausdorff: 0.0076 and 0.0134 mm
    ref = _json(capsys, ["sim", path, "--D", "50", "--float", "--json", *PLANT])
    assert ref["fixed_point"] is False
    assert ref["ink_digest"] != out["ink_digest"]
    assert float(ref["ek_max_error_mm"]) == pytest.approx(
        float(out["ek_max_error_mm"]), abs=FIXED_VS_FLOAT_MM
    )


def test_discrete_and_continuous_joint_displacement_agree(
    capsys: pytest.CaptureFixture[str],
) -> None:
    base = ["sim", "circle", "--D", "30", "--theta0", "60", "--json"]
    disc = _json(capsys, [*base, *PLANT])
    cont = _json(capsys, [*base, "--law", "continuous", "--dt-ms", "4"])
    theta_d = float(disc["joint_displacement_rad"])
    theta_c = float(cont["joint_displacement_rad"])
    assert theta_d == pytest.approx(theta_c, rel=0.03)


def test_plan_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    img = np.full((80, 120), 255, np.uint8)
    cv2.rectangle(img, (20, 20), (100, 60), 0, 3)
    plan = plan_image(img, PlanConfig(width_mm=60.0, height_mm=40.0))
    path = tmp_path / "rect.json"
    save_plan(plan, path)
    out = _json(capsys, ["sim", str(path), "--json", *PLANT])
    assert out["duration_s"] == pytest.approx((len(plan.points_mm) - 1) * plan.tc_s, abs=1.0)
    # measured 0.0534 mm on the ideal plant with the default (fast) sampling since its 0.75 px
    # chord tolerance (0.0341 mm at 0.5 px); 0.0078 mm with the paper's sampling
    assert float(out["ek_max_error_mm"]) < 0.08
    cont = _json(capsys, ["sim", str(path), "--law", "continuous", "--dt-ms", "5", "--json"])
    steps = np.diff(plan.points_mm, axis=0)
    assert cont["path_length_mm"] == pytest.approx(float(np.hypot(*steps.T).sum()))
    assert main(["sim", str(path), "--speed-mm-s", "20"]) == 1
    assert "applies to circle and square only" in capsys.readouterr().err
