"""The plan file: a versioned JSON document holding a :class:`~host.planner.plan.Plan`.

Schema, version 1 (all lengths mm, x right, y up, origin bottom-left of the drawing area)::

    {
      "format": "omnipen-plan",
      "version": 1,
      "tc_s": 0.02,
      "start_mm": [x, y],
      "points_mm": [[x, y], ...],      # N points, points_mm[0] == start_mm
      "pen_down": [0, 1, ...],         # N pen states, 1 = down
      "stats": {...},                  # PlanStats fields
      "config": {...},                 # PlanConfig fields used to make the plan
      "placement": {                   # the picture on the paper (absent: no picture)
        "scale_mm_per_px": s, "x0_mm": x0, "y0_mm": y0, "rows": H
      },
      "edges_px": [[col, row], ...]    # the picture's Canny edge pixels (with placement)
    }

Pixel (col, row) covers [col, col + 1] x [row, row + 1]; its centre is on the paper at
``x = x0 + (col + 0.5) s``, ``y = y0 + (H - row - 0.5) s`` (H = picture rows), so a third party
can recompute ``stats.coverage`` and ``stats.excess`` (host/planner/fidelity.py): the fraction
of edge pixels whose centre lies within 1.5 px (1.5 s mm) of the pen-down path, and the fraction
of the pen-down path (sampled every 0.1 px of arc length) farther than that from every edge
pixel centre.  The pen-down path of a run of pen-down points starts at the point before the
run, where the robot stands while the pen drops.  Files without ``placement`` (older
version-1 files, plans from given points) still load; stats fields added since read as 0.

Floats are written with Python's shortest round-trip repr, so ``load_plan(save_plan(p))``
reproduces every coordinate bit for bit.  Any other ``format``/``version``, a missing or
mistyped field, or inconsistent lengths raise :class:`~protocol.errors.PlanError`.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Any

import numpy as np

from host.planner.config import PlanConfig
from host.planner.placement import Placement
from host.planner.plan import Plan, PlanStats
from protocol.errors import ConfigError, PlanError
from protocol.tomlconfig import from_mapping

FORMAT = "omnipen-plan"
VERSION = 1


def plan_to_dict(plan: Plan) -> dict[str, Any]:
    """The JSON document of ``plan`` as Python objects."""
    out: dict[str, Any] = {
        "format": FORMAT,
        "version": VERSION,
        "tc_s": plan.tc_s,
        "start_mm": list(plan.start_mm),
        "points_mm": plan.points_mm.tolist(),
        "pen_down": plan.pen_down.astype(int).tolist(),
        "stats": plan.stats.to_dict(),
        "config": plan.config.to_dict(),
    }
    if plan.placement is not None:
        out["placement"] = plan.placement.to_dict()
        edges = plan.edges_px if plan.edges_px is not None else np.zeros((0, 2), np.int32)
        out["edges_px"] = np.asarray(edges).tolist()
    return out


def save_plan(plan: Plan, path: str | Path) -> None:
    """Write ``plan`` to ``path`` as JSON (version :data:`VERSION`)."""
    text = json.dumps(plan_to_dict(plan), separators=(",", ":"))
    try:
        Path(path).write_text(text + "\n", encoding="utf-8")
    except OSError as err:
        raise PlanError(f"{path}: cannot write plan ({err.strerror})") from err


def load_plan(path: str | Path) -> Plan:
    """Read a plan file written by :func:`save_plan`."""
    try:
        text = Path(path).read_text(encoding="utf-8")
    except OSError as err:
        raise PlanError(f"{path}: cannot read plan ({err.strerror})") from err
    except UnicodeDecodeError as err:
        raise PlanError(f"{path}: not a plan file (not UTF-8 text)") from err
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as err:
        raise PlanError(f"{path}: not a plan file (invalid JSON: {err.msg})") from err
    return plan_from_dict(doc, where=str(path))


def plan_from_dict(doc: Any, *, where: str = "plan") -> Plan:
    """Validate a decoded plan document and build the Plan."""
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise PlanError(f"{where}: not an omnipen plan (format must be {FORMAT!r})")
    version = doc.get("version")
    if type(version) is not int or version != VERSION:
        raise PlanError(
            f"{where}: unsupported plan version {version!r} (this omnipen reads version {VERSION})"
        )
    missing = [
        k for k in ("tc_s", "start_mm", "points_mm", "pen_down", "stats", "config") if k not in doc
    ]
    if missing:
        raise PlanError(f"{where}: missing field(s) {', '.join(missing)}")
    try:
        points = np.asarray(doc["points_mm"], dtype=np.float64)
        pen_raw = np.asarray(doc["pen_down"])
        start = np.asarray(doc["start_mm"], dtype=np.float64)
    except (TypeError, ValueError) as err:
        raise PlanError(f"{where}: malformed points_mm, pen_down or start_mm") from err
    if pen_raw.ndim != 1 or not np.isin(pen_raw, (0, 1)).all() or pen_raw.dtype.kind not in "iub":
        raise PlanError(f"{where}: pen_down must be a list of 0/1")
    if start.shape != (2,):
        raise PlanError(f"{where}: start_mm must be [x, y]")
    if points.ndim != 2 or points.shape[1:] != (2,) or len(points) == 0:
        raise PlanError(f"{where}: points_mm must have shape (N, 2), N >= 1")
    if not np.array_equal(points[0], start):
        raise PlanError(f"{where}: the first point must be start_mm")
    tc = doc["tc_s"]
    if isinstance(tc, bool) or not isinstance(tc, int | float):
        raise PlanError(f"{where}: tc_s must be a number")
    try:
        stats = _stats_from(doc["stats"])
        config = from_mapping(PlanConfig, doc["config"], where=f"{where}: config")
    except ConfigError as err:
        raise PlanError(str(err)) from err
    placement, edges = _placement_from(doc, where)
    return Plan(
        points_mm=points,
        pen_down=pen_raw.astype(bool),
        tc_s=float(tc),
        start_mm=(float(start[0]), float(start[1])),
        stats=stats,
        config=config,
        placement=placement,
        edges_px=edges,
    )


def _placement_from(doc: dict[str, Any], where: str) -> tuple[Placement | None, Any]:
    if "placement" not in doc:
        return None, None
    data = doc["placement"]
    keys = ("scale_mm_per_px", "x0_mm", "y0_mm", "rows")
    if not isinstance(data, dict) or sorted(data) != sorted(keys):
        raise PlanError(f"{where}: placement must be {{{', '.join(keys)}}}")
    nums = [data[k] for k in keys]
    if any(isinstance(v, bool) or not isinstance(v, int | float) for v in nums):
        raise PlanError(f"{where}: placement values must be numbers")
    if type(data["rows"]) is not int or not data["scale_mm_per_px"] > 0:
        raise PlanError(f"{where}: placement rows must be an integer, scale positive")
    try:
        edges = np.asarray(doc.get("edges_px", []), dtype=np.int32).reshape(-1, 2)
    except (TypeError, ValueError) as err:
        raise PlanError(f"{where}: edges_px must be a list of [col, row]") from err
    return Placement(float(nums[0]), float(nums[1]), float(nums[2]), data["rows"]), edges


def _stats_from(data: Any) -> PlanStats:
    if not isinstance(data, dict):
        raise PlanError("stats must be an object")
    fields = dataclasses.fields(PlanStats)
    names = {f.name for f in fields}
    required = {f.name for f in fields if f.default is dataclasses.MISSING}
    if not required <= set(data) <= names:
        raise PlanError("stats fields do not match this plan version")
    return from_mapping(PlanStats, data, where="stats")
