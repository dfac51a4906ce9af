"""``omnipen sim``: JSON figures, and one-line errors for bad values."""

from __future__ import annotations

import json
import math

import pytest

from firmware_model.continuous import PAPER_R_MM
from host.cli import main

REQUIRED = (
    "joint_displacement_rad",
    "max_error_mm",
    "rms_error_mm",
    "duration_s",
    "path_length_mm",
)


def _json(capsys: pytest.CaptureFixture[str], argv: list[str]) -> dict[str, object]:
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert out.count("\n") == 1
    result: dict[str, object] = json.loads(out)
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
    assert slow["duration_s"] == pytest.approx(4 * float(fast["duration_s"]))  # type: ignore[arg-type]
    # section 3.1: error ∝ speed / gain, so 4x speed and 2x gain doubles it
    ratio = float(fast["max_error_mm"]) / float(slow["max_error_mm"])  # type: ignore[arg-type]
    assert ratio == pytest.approx(2.0, rel=0.02)
    assert float(slow["max_abs_e1_mm"]) == pytest.approx(float(slow["iss_bound_mm"]), rel=0.02)  # type: ignore[arg-type]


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
    ],
)
def test_user_errors_are_one_line(
    capsys: pytest.CaptureFixture[str], argv: list[str], message: str
) -> None:
    assert main(["sim", *argv]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err
