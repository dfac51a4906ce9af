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
        [sys.executable, "-m", "host", *argv[1:], "--no-progress"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
        env={"PYTHONPATH": str(REPO), "PATH": "/usr/bin:/bin"},
    )
    assert proc.returncode == 0, proc.stderr
    assert "estimated drawing time" in proc.stdout
    out = tmp_path / "omnipen-out" / "house"
    for name in ("plan.svg", "drawn.png", "error.png", "report.json"):
        assert (out / name).stat().st_size > 0
    report = json.loads((out / "report.json").read_text())
    assert report["completed"] and report["underruns"] == 0
    # The README command runs on the default, realistic plant (firmware_model/plants): the
    # Hausdorff distance ink <-> plan measured 5.047 mm.
    assert 0.2 <= report["max_error_mm"] <= 10.0
