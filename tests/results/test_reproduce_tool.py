"""tools/reproduce_paper.py helpers: the island outline, D lists, sweep checks."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]


def _tool() -> ModuleType:
    name = "reproduce_paper"
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, ROOT / "tools" / "reproduce_paper.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod


rp = _tool()


def _segments_cross(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray) -> bool:
    def orient(p: np.ndarray, q: np.ndarray, r: np.ndarray) -> float:
        return float((q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0]))

    return orient(a, b, c) * orient(a, b, d) < 0 and orient(c, d, a) * orient(c, d, b) < 0


def test_island_outline_is_a_closed_simple_seeded_curve() -> None:
    xy = rp.island_outline(1105, seed=7)
    assert xy.shape == (1105, 2)
    np.testing.assert_array_equal(xy[0], xy[-1])
    assert xy.min(axis=0) == pytest.approx([0.0, 0.0], abs=0.05)
    assert xy.max(axis=0) == pytest.approx([160.0, 80.0], abs=0.05)
    np.testing.assert_array_equal(xy, rp.island_outline(1105, seed=7))
    assert not np.array_equal(xy, rp.island_outline(1105, seed=8))
    steps = np.hypot(*np.diff(xy, axis=0).T)
    assert np.all(np.abs(steps / steps.mean() - 1.0) < 0.15)  # uniform in arc length
    # simple: no two non-adjacent edges cross (coarse check on every 5th vertex)
    p = xy[::5]
    for i in range(len(p) - 1):
        for j in range(i + 2, len(p) - 1):
            if i == 0 and j == len(p) - 2:
                continue
            assert not _segments_cross(p[i], p[i + 1], p[j], p[j + 1]), (i, j)


def test_parse_d_list() -> None:
    assert rp.parse_d_list("3,6.5") == [3.0, 6.5]
    assert rp.parse_d_list("2:10:2") == [2.0, 4.0, 6.0, 8.0, 10.0]


def test_sweep_summary_detects_a_rise() -> None:
    theta = np.array([[3.0, 3.0, 3.0], [2.0, 2.5, 1.0], [1.0, 2.4, 1.2]])
    sw = rp.Sweep(
        "circle", np.array([5.0, 12.25, 20.0]), np.array([0.0, 120.0, 240.0]), theta, 100.0
    )
    s = sw.summary()
    assert s["monotone_in_D"] is False
    assert s["first_rise_D_mm"] == [12.25, 20.0]
    assert s["min_drop_rad"] == pytest.approx(-0.2)
    assert s["worst_case_monotone_in_D"] is True
    assert s["max_rel_dev_at_L"] == pytest.approx(abs(1.0 / sw.isotropic_rad - 1.0))
    falling = rp.Sweep("square", sw.D_mm, sw.theta0_deg[:2], theta[:, :2], 100.0)
    assert falling.summary()["monotone_in_D"] is True


def test_map_experiment_counts() -> None:
    run = rp.map_experiment(points=300, epsilon_mm=2.0, drawing_time_s=3.0)
    s = run.summary
    assert s["outline_points"] == 300
    assert s["cubic_control_points"] == s["dp_knots"] + 2
    assert len(run.cubic_ref) == s["reference_ticks"] == 151
    np.testing.assert_allclose(run.cubic_ref[0], run.outline[0], atol=1e-9)
    np.testing.assert_allclose(run.linear_ref[-1], run.outline[-1], atol=1e-9)
    assert 0.0 < s["cubic_max_error_mm"] < 0.5
