"""The vpype plugin: registered under vpype.plugins, exact px -> mm, draws like omnipen draw."""

from __future__ import annotations

import json
import tomllib
from pathlib import Path

import numpy as np
import pytest

vp = pytest.importorskip("vpype")
vpype_cli = pytest.importorskip("vpype_cli")

from host.vpype_plugin import document_art, omnipen  # noqa: E402
from tests.e2e.conftest import EMU_PLANT_ARGS  # noqa: E402

REPO = Path(__file__).resolve().parents[2]


def test_entry_point_and_extra_are_declared() -> None:
    project = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]
    assert project["entry-points"]["vpype.plugins"] == {"omnipen": "host.vpype_plugin:omnipen"}
    assert any(d.startswith("vpype") for d in project["optional-dependencies"]["vpype"])


def test_css_px_become_mm_exactly() -> None:
    doc = vp.Document(page_size=(96.0 * 4, 96.0 * 3))  # 4 x 3 in
    doc.add(vp.LineCollection([np.array([0, 96, 96 + 48j])]), 1)
    art = document_art(doc)
    assert art.page_mm == (101.6, 76.2)
    ((pts, keep),) = art.pieces
    assert pts.tolist() == [[0.0, 0.0], [25.4, 0.0], [25.4, 12.7]] and keep.all()


def test_pipeline_draws_and_writes_the_outputs(tmp_path: Path) -> None:
    svg = tmp_path / "art.svg"
    svg.write_text(
        '<svg xmlns="http://www.w3.org/2000/svg" width="60mm" height="40mm" viewBox="0 0 60 40">'
        '<path d="M 10 10 L 30 10 M 30 20 L 10 20"/></svg>'
    )
    if "omnipen" not in vpype_cli.cli.commands:  # the entry point needs a reinstall to show
        vpype_cli.cli.add_command(omnipen)
    out = tmp_path / "out"
    vpype_cli.execute(
        f"read {svg} linemerge linesort omnipen --port emu --speed max --out {out} --no-progress "
        + " ".join(EMU_PLANT_ARGS)
    )
    report = json.loads((out / "report.json").read_text())
    assert report["completed"] is True and report["input"] == "vpype document"
    assert {p.name for p in out.iterdir()} >= {"plan.svg", "drawn.png", "error.png", "trace.npz"}
    # two 20 mm lines (10 mm apart: linemerge's 0.05 mm tolerance leaves them apart)
    assert report["ink_length_mm"] == pytest.approx(40.0, abs=0.25)  # measured 40.12
