"""Virtual paper rendering (PNG/SVG at a stated resolution) and record-file round trips."""

from __future__ import annotations

import json
import os
import pickle
import re
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from firmware_model.emulator.paper import PaperStyle, render_array, svg_text, write_paper
from firmware_model.emulator.record import Recorder, load_recording
from protocol.errors import ConfigError, ReplayError
from protocol.provenance import PROTOCOL_VERSION, describe, omnipen_version


def _square(side: float = 20.0) -> np.ndarray:
    return np.array([[0, 0], [side, 0], [side, side], [0, side], [0, 0]], dtype=float)


def test_png_has_ink_where_the_strokes_are_at_the_stated_resolution(tmp_path: Path) -> None:
    style = PaperStyle(px_per_mm=10.0, pen_width_mm=0.5, margin_mm=5.0)
    img, box = render_array([_square()], style)
    assert box == (-5.0, -5.0, 25.0, 25.0)
    assert img.shape == (300, 300)
    # Bottom edge y=0 mm is 25 mm below the top: row 250; x=10 mm is column 150.
    assert img[250, 150] < 64 and img[245, 150] == 255 and img[150, 150] == 255
    # Left edge x=0 mm: column 50.
    assert img[150, 50] < 64
    out = write_paper(tmp_path / "p.png", [_square()], style)
    with Image.open(out) as im:
        assert im.size == (300, 300)
        assert im.info["dpi"] == pytest.approx((254.0, 254.0), abs=0.01)
        assert im.info["omnipen:px_per_mm"] == "10"


def test_svg_is_in_millimetres_with_y_up(tmp_path: Path) -> None:
    text = svg_text([_square(10.0)], PaperStyle(margin_mm=1.0))
    assert 'width="12.000mm"' in text and 'viewBox="0 0 12.000 12.000"' in text
    pts = re.search(r'points="([^"]+)"', text)
    assert pts is not None
    first = pts.group(1).split()[0]
    assert first == "1.000,11.000"  # (0, 0) mm is near the bottom-left corner
    write_paper(tmp_path / "p.svg", [_square()], PaperStyle())
    with pytest.raises(ConfigError):
        write_paper(tmp_path / "p.jpg", [_square()], PaperStyle())


def test_empty_paper_renders() -> None:
    img, _ = render_array([], PaperStyle(px_per_mm=2.0))
    assert img.min() == 255


def test_record_round_trip(tmp_path: Path) -> None:
    rec = Recorder()
    rec.add(np.array([10, 20, 20], dtype=np.int64), b"\x00\x03\x11")
    rec.add(np.array([], dtype=np.int64), b"")
    rec.add(np.array([35], dtype=np.int64), b"\x13")
    path = rec.save(tmp_path / "r.npz", {"seed": 3}, {"end_cycle": 99})
    got = load_recording(path)
    assert got.data == b"\x00\x03\x11\x13"
    assert got.cycles.tolist() == [10, 20, 20, 35]
    assert got.meta["seed"] == 3 and got.result == {"end_cycle": 99}
    assert got.written_by == {"omnipen": omnipen_version(), "protocol": PROTOCOL_VERSION}
    assert rec.count == 4
    assert json.loads(str(np.load(path)["meta"])) == got.meta  # stored as it loads
    empty_cycles, empty_data = Recorder().arrays()
    assert len(empty_cycles) == 0 and empty_data == b""


def test_a_record_that_names_no_writer_loads(tmp_path: Path) -> None:
    """Records from before ``written_by`` existed still load, and say so."""
    path = tmp_path / "old.npz"
    meta = json.dumps({"format": "omnipen-record/1", "seed": 3})
    np.savez_compressed(path, cycle=np.zeros(0, np.uint64), data=np.zeros(0, np.uint8),
                        meta=np.array(meta), result=np.array("{}"))  # fmt: skip
    got = load_recording(path)
    assert got.written_by is None and describe(got.written_by) == "an unknown omnipen"
    assert describe({"omnipen": "0.1.0", "protocol": "1.2"}) == "omnipen 0.1.0, protocol 1.2"


def test_bad_record_files_are_one_line_errors(tmp_path: Path) -> None:
    with pytest.raises(ReplayError, match="no such file"):
        load_recording(tmp_path / "missing.npz")
    junk = tmp_path / "junk.npz"
    junk.write_bytes(b"not a zip")
    with pytest.raises(ReplayError, match=r"not an omnipen record file \(not a NumPy \.npz"):
        load_recording(junk)
    junk.write_bytes(bytes(range(256)) * 4)  # numpy takes this for a pickle
    with pytest.raises(ReplayError, match=r"^[^\n]*not a NumPy \.npz archive\)$"):
        load_recording(junk)
    np.savez(junk.with_suffix(".npz"), cycle=np.zeros(0, np.uint64), meta=np.array("{"))
    with pytest.raises(ReplayError, match=r"not an omnipen record file \(no data, result array\)"):
        load_recording(junk.with_suffix(".npz"))

    class Payload:  # a pickle that makes a folder when loaded
        def __reduce__(self) -> tuple[object, tuple[str]]:
            return os.mkdir, (str(tmp_path / "ran"),)

    junk.write_bytes(pickle.dumps(Payload()))
    with pytest.raises(ReplayError, match=r"not a NumPy \.npz archive"):
        load_recording(junk)
    assert not (tmp_path / "ran").exists()  # a record file never runs code
    np.save(junk.with_suffix(".npy"), np.zeros(3))
    with pytest.raises(ReplayError, match=r"not a NumPy \.npz archive"):
        load_recording(junk.with_suffix(".npy"))
    np.savez(junk.with_suffix(".npz"), cycle=np.zeros(0, np.uint64), data=np.zeros(0, np.uint8),
             meta=np.array("{"), result=np.array("{}"))  # fmt: skip
    with pytest.raises(ReplayError, match=r"corrupt record \(JSONDecodeError\)"):
        load_recording(junk.with_suffix(".npz"))
    meta = np.array(json.dumps({"format": "omnipen-record/1"}))
    for cycles, data in (([1, 2], [7]), ([2, 1], [7, 8])):  # a byte without a cycle; time back
        bad = tmp_path / "bad.npz"
        np.savez_compressed(bad, cycle=np.array(cycles, np.uint64), data=np.array(data, np.uint8),
                            meta=meta, result=np.array("{}"))  # fmt: skip
        with pytest.raises(ReplayError, match="corrupt record"):
            load_recording(bad)
