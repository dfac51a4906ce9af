"""The README's first command draws the bundled example, which tools/make_example.py makes.

The command's ``omnipen`` part is run as written, in a scratch folder that has the repo's
``examples/`` (so its outputs land in the scratch folder's ``omnipen-out/``).
"""

from __future__ import annotations

import json
import re
import shlex
import subprocess
import sys
from pathlib import Path

from tests.e2e.conftest import EMU_PLANT_ARGS
from tests.figure_checks import drawn_png_figures, svg_strokes

REPO = Path(__file__).resolve().parents[2]


def first_command() -> str:
    text = (REPO / "README.md").read_text(encoding="utf-8")
    block = re.search(r"```sh\n(.*?)\n```", text, re.S)
    assert block is not None
    return block.group(1).strip()


def test_bundled_example_is_what_the_generator_makes(tmp_path: Path) -> None:
    out = tmp_path / "house.png"
    subprocess.run([sys.executable, str(REPO / "tools" / "make_example.py"), str(out)], check=True)
    assert out.read_bytes() == (REPO / "examples" / "house.png").read_bytes()
    assert out.stat().st_size < 20_000


def test_readme_first_command_draws_the_example(tmp_path: Path) -> None:
    cmd = first_command()
    tail = cmd.split("&&")[-1].strip()
    argv = shlex.split(tail)
    assert argv[0].endswith("omnipen") and argv[1] == "draw"
    (tmp_path / "examples").symlink_to(REPO / "examples")
    proc = subprocess.run(
        [sys.executable, "-m", "host", *argv[1:], "--no-progress", *EMU_PLANT_ARGS],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
        env={"PYTHONPATH": str(REPO), "PATH": "/usr/bin:/bin"},
    )
    assert proc.returncode == 0, proc.stderr
    out = tmp_path / "omnipen-out" / "house"
    report = json.loads((out / "report.json").read_text())
    estimate = re.search(r"estimated drawing time[^\d]*([\d.]+) ?s", proc.stdout)
    assert estimate is not None, proc.stdout
    shape, plan_px, covered = drawn_png_figures(out / "drawn.png")
    print(
        f"\nhouse: max e(k) {report['ek_max_error_mm']:.4f} mm, "
        f"estimate {estimate.group(1)} s, "
        f"duration {report['duration_s']:.2f} s; drawn.png {plan_px} plan px, {covered:.3f} inked"
    )
    assert svg_strokes(out / "plan.svg") > 0 and (out / "error.png").is_file()
    assert shape == (768, 960, 3) and covered >= 0.97  # measured 0.993 of 6299 plan px
    assert report["completed"] and report["underruns"] == 0
    # measured (fast sampling, the default since issue 10): estimate 13.6 s for 13.64 s of robot
    # time; e(k) 0.112 mm on the ideal plant (0.0100 mm with the paper's sampling)
    assert abs(float(estimate.group(1)) - report["duration_s"]) <= 0.02 * report["duration_s"]
    assert report["ek_max_error_mm"] <= 0.25
