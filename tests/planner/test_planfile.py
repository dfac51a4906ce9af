"""The plan file: exact round trip, and rejection of bad or unknown documents."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from host.planner import Plan, PlanConfig, PlanStats, load_plan, save_plan
from host.planner.plan import plan_from_points
from host.planner.planfile import VERSION, plan_to_dict
from protocol.errors import PlanError


def _stats() -> PlanStats:
    values: dict[str, Any] = {}
    for i, f in enumerate(dataclasses.fields(PlanStats)):
        values[f.name] = {"int": i, "float": i + 0.1, "str": "greedy"}[str(f.type)]
    return PlanStats(**values)


def _plan() -> Plan:
    rng = np.random.default_rng(7)
    pts = rng.uniform(0, 100, (50, 2))
    pts[0] = (0.0, 0.0)
    pen = rng.random(50) < 0.5
    pen[0] = False
    return Plan(pts, pen, 0.02, (0.0, 0.0), _stats(), PlanConfig(epsilon_px=0.5))


def test_round_trip_is_bit_exact(tmp_path: Path) -> None:
    plan = _plan()
    path = tmp_path / "p.json"
    save_plan(plan, path)
    back = load_plan(path)
    assert back.points_mm.tobytes() == plan.points_mm.tobytes()
    assert np.array_equal(back.pen_down, plan.pen_down)
    assert back.stats == plan.stats
    assert back.config == plan.config
    assert back.tc_s == plan.tc_s and back.start_mm == plan.start_mm


def test_plan_is_read_only() -> None:
    plan = _plan()
    with pytest.raises(ValueError):
        plan.points_mm[0, 0] = 1.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        plan.tc_s = 1.0  # type: ignore[misc]


def test_strokes_are_the_pen_down_runs() -> None:
    pts = np.arange(12, dtype=float).reshape(6, 2)
    pen = np.array([False, True, True, False, True, False])
    plan = Plan(pts, pen, 0.02, (0.0, 1.0), _stats(), PlanConfig())
    assert [s.tolist() for s in plan.strokes] == [[[2, 3], [4, 5]], [[8, 9]]]


def _mutated(change: dict[str, Any]) -> dict[str, Any]:
    doc = plan_to_dict(_plan())
    doc.update(change)
    return doc


@pytest.mark.parametrize(
    ("doc", "message"),
    [
        (_mutated({"version": VERSION + 1}), "unsupported plan version 2"),
        (_mutated({"version": "1"}), "unsupported plan version '1'"),
        (_mutated({"format": "svg"}), "not an omnipen plan"),
        (_mutated({"pen_down": [2] * 50}), "pen_down must be a list of 0/1"),
        (_mutated({"pen_down": [0] * 49}), "pen_down must have shape"),
        (_mutated({"start_mm": [1.0, 0.0]}), "first point must be start_mm"),
        (_mutated({"points_mm": [[0.0, 0.0, 1.0]] * 50}), "points_mm must have shape"),
        (_mutated({"tc_s": "fast"}), "tc_s must be a number"),
        (_mutated({"stats": {"curves": 1}}), "stats fields do not match"),
        (_mutated({"config": {"degree": 2}}), "degree must be 1 or 3"),
        ([1, 2], "not an omnipen plan"),
    ],
)
def test_bad_documents_are_rejected(tmp_path: Path, doc: Any, message: str) -> None:
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(doc))
    with pytest.raises(PlanError, match=message):
        load_plan(path)


def test_unreadable_files(tmp_path: Path) -> None:
    with pytest.raises(PlanError, match="cannot read plan"):
        load_plan(tmp_path / "missing.json")
    (tmp_path / "x.json").write_text("{nope")
    with pytest.raises(PlanError, match="invalid JSON"):
        load_plan(tmp_path / "x.json")


def test_plan_from_points(tmp_path: Path) -> None:
    pts = np.array([[1.0, 1.0], [1.0, 1.0], [2.0, 1.0], [2.0, 1.0], [2.0, 3.0]])
    plan = plan_from_points(pts, np.array([False, True, True, False, False]))
    s = plan.stats
    assert plan.start_mm == (1.0, 1.0) and plan.config.start_mm == (1.0, 1.0)
    assert (s.samples, s.pen_lifts, s.ink_length_mm, s.travel_length_mm) == (5, 1, 1.0, 2.0)
    # 5 points, plus 8 ticks of servo hold at each of the 2 pen changes
    assert s.estimated_duration_s == pytest.approx((5 + 2 * 8) * 0.02)
    save_plan(plan, tmp_path / "p.json")
    assert load_plan(tmp_path / "p.json").stats == s
    with pytest.raises(PlanError):
        plan_from_points(pts, np.array([True]))
