"""``omnipen plan``: table-driven exit codes and messages, JSON output, plan and SVG files."""

from __future__ import annotations

import json
import re
from pathlib import Path

import cv2
import numpy as np
import pytest

from host.cli import main
from host.planner import load_plan
from host.planner.samples import portrait

REQUIRED_KEYS = {
    "edge_pixels",
    "curves",
    "control_points",
    "samples",
    "ink_length_mm",
    "travel_length_mm",
    "estimated_duration_s",
    "fit_max_error_px",
}


@pytest.fixture
def files(tmp_path: Path) -> Path:
    cv2.imwrite(str(tmp_path / "portrait.png"), portrait(140, 105))
    cv2.imwrite(str(tmp_path / "flat.png"), np.full((40, 40), 90, np.uint8))
    (tmp_path / "empty.png").write_bytes(b"")
    (tmp_path / "text.png").write_text("hello")
    (tmp_path / "config.toml").write_text("[plan]\ndegree = 1\nwidth_mm = 80\n")
    (tmp_path / "bad.toml").write_text("[plan]\nbogus = 1\n")
    return tmp_path


CASES = [
    # (arguments, exit code, text expected on stdout (0) or as the one-line stderr (1, 2))
    (["portrait.png"], 0, r"edge pixels\s+\d+"),
    (["portrait.png", "--order", "greedy"], 0, r"using greedy"),
    (["portrait.png", "--sampling", "arclength", "--speed", "10"], 0, r"samples"),
    (["portrait.png", "--config", "config.toml"], 0, r"degree 1"),
    (["portrait.png", "--config", "config.toml", "--degree", "3"], 0, r"degree 3"),
    (["missing.png"], 1, r"^omnipen plan: error: .*missing\.png: no such file$"),
    (["empty.png"], 1, r"^omnipen plan: error: .*empty\.png: empty file$"),
    (["text.png"], 1, r"^omnipen plan: error: .*text\.png: not a readable image$"),
    (["flat.png"], 1, r"^omnipen plan: error: .*flat\.png: no edges found"),
    (["portrait.png", "--config", "bad.toml"], 1, r"unknown key\(s\) bogus"),
    (["portrait.png", "--config", "nope.toml"], 1, r"nope\.toml: no such file"),
    (["portrait.png", "--margin-mm", "70"], 1, r"margins leave no drawing area"),
    (["portrait.png", "--epsilon", "0"], 2, r"--epsilon: must be a positive number"),
    (["portrait.png", "--width-mm", "x"], 2, r"--width-mm: not a number"),
    (["portrait.png", "--blur", "4"], 2, r"--blur: must be 0 or an odd kernel size"),
    (["portrait.png", "--degree", "2"], 2, r"--degree: invalid choice"),
    (["portrait.png", "--min-curve", "1"], 2, r"--min-curve: must be >= 2"),
    (["portrait.png", "--canny", "5"], 2, r"--canny: expected 2 arguments"),
    (["portrait.png", "--merge", "off", "--json"], 0, r'"merge_joins": 0,'),
    (["portrait.png", "--min-stroke-mm", "1000"], 1, r"no strokes left longer than"),
    (["portrait.png", "--robot-profile", "nope.toml"], 1, r"nope\.toml: no such file"),
    (["portrait.png", "--merge", "maybe"], 2, r"--merge: invalid choice"),
    (["portrait.png", "--bridge-mm", "-1"], 2, r"--bridge-mm: must be"),
]


@pytest.mark.parametrize(("argv", "code", "pattern"), CASES)
def test_plan_command(
    files: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
    argv: list[str],
    code: int,
    pattern: str,
) -> None:
    monkeypatch.chdir(files)
    if code == 2:
        with pytest.raises(SystemExit) as exc:
            main(["plan", *argv])
        assert exc.value.code == 2
        assert re.search(pattern, capsys.readouterr().err)
        return
    assert main(["plan", *argv]) == code
    out, err = capsys.readouterr()
    if code == 0:
        assert re.search(pattern, out) and err == ""
    else:
        assert out == "" and len(err.strip().splitlines()) == 1
        assert re.search(pattern, err.strip()), err


def test_json_output_and_files(
    files: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.chdir(files)
    argv = ["plan", "portrait.png", "--json", "-o", "p.json", "--svg", "p.svg", "--start", "1", "2"]
    assert main(argv) == 0
    stats = json.loads(capsys.readouterr().out)
    assert stats.keys() >= REQUIRED_KEYS
    plan = load_plan(files / "p.json")
    assert plan.stats.to_dict() == stats
    assert plan.points_mm[0].tolist() == [1.0, 2.0]
    svg = (files / "p.svg").read_text()
    assert svg.count('stroke-dasharray="0.4 0.8"') == 1
    down = svg.split('id="pen-down"')[1]
    assert down.count("<polyline") == len(plan.strokes)
