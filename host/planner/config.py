"""Planner options: the frozen :class:`PlanConfig`, loadable from a TOML table.

Every knob of the picture-to-trajectory pipeline lives here, with the units in its name.
``load_plan_config(path)`` reads the ``[plan]`` table of a TOML file (or the whole file when
it has no such table) through :func:`protocol.tomlconfig.from_mapping`, so unknown keys and
wrong types are reported as :class:`~protocol.errors.ConfigError`.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any

from protocol.errors import ConfigError, PlanError
from protocol.tomlconfig import from_mapping, load_toml

#: The paper's trajectory control period Tc (s).
TC_S_DEFAULT = 0.020
#: Largest pen move per Tc on each axis (mm); the robot profile's default must equal this.
D_MAX_MM_DEFAULT = 2.0
#: Pen servo settle time after a pen up/down command (s): the robot profile's pen_settle_ms.
PEN_SETTLE_S_DEFAULT = 0.150
#: Largest drawing area side and start coordinate magnitude (mm): 10 m, far beyond any sheet
#: the robot draws on, and far inside the wire's int32 µm range (±2147 m), so a plan within
#: it always fits the wire.  Larger sizes are refused before any planning work starts.
MAX_SIZE_MM = 10_000.0
#: Most pen points a plan may hold: 22 h of robot time at Tc = 20 ms, about 1 GB to plan
#: (a 38-million-point plan took 9.4 GB).  Sampling that would need more, as a pen speed,
#: acceleration or d_max near zero does, is refused before its arrays are allocated.
MAX_PLAN_POINTS = 4_000_000
#: Tc bounds (s): the device's Tc is a whole number of its 1 ms PID periods.
TC_S_MIN = 0.001
TC_S_MAX = 1.0

ORDERS = ("greedy", "improved")
SAMPLINGS = ("fast", "paper", "arclength")
MERGES = ("auto", "on", "off")


@dataclasses.dataclass(frozen=True)
class PlanConfig:
    """All planner options.  Lengths in mm unless the name says px, times in s.

    ``canny_low = canny_high = 0`` selects automatic Canny thresholds from the median grey
    level: ``(1 - canny_sigma) * median`` and ``(1 + canny_sigma) * median``.
    """

    # picture -> edges
    blur_ksize: int = 3  # Gaussian blur kernel (odd), 0 = no blur
    canny_low: float = 0.0
    canny_high: float = 0.0
    canny_sigma: float = 0.33
    # edges -> curves -> order
    min_curve_px: int = 2  # drop traced curves shorter than this (2 = keep all, as the paper)
    order: str = "improved"  # "greedy" (paper) or "improved" (greedy + 2-opt/Or-opt)
    # fewer pen lifts (host/planner/merge.py); "auto" merges in fast sampling only
    merge: str = "auto"
    merge_gap_px: float = 3.0  # a curve end may jump this far to an edge pixel
    bridge_mm: float = 40.0  # longest pen-down bridge along the edges between two curves
    jump_mm: float = 3.0  # longest straight pen-down jump between strokes drawn in a row
    jump_budget: float = 0.005  # off-edge jump ink as a fraction of the curves' length
    lift_mm: float = 0.0  # pen travel a lift is worth when joining ordered strokes (0: derived)
    min_stroke_mm: float = 0.0  # skip strokes shorter than this (0 = draw all)
    # simplification and smoothing
    epsilon_px: float = 1.0  # Douglas–Peucker tolerance
    degree: int = 3  # B-spline degree, 1 or 3
    fit_tolerance_px: float = 1.0  # add knots where |y_t - x_t| exceeds this; 0 = DP knots only
    # placement on paper: origin bottom-left of the drawing area, x right, y up
    width_mm: float = 150.0
    height_mm: float = 120.0
    margin_mm: float = 5.0
    start_x_mm: float = 0.0
    start_y_mm: float = 0.0
    # sampling every Tc
    tc_s: float = TC_S_DEFAULT
    # "fast": time-optimal motion (host/planner/motion.py); "paper": one pixel index per Tc;
    # "arclength": trapezoidal speed profile per curve
    sampling: str = "fast"
    max_speed_mm_s: float = 20.0  # pen-down speed limit in arc-length mode
    accel_mm_s2: float = 100.0  # acceleration limit (arc-length mode and all pen-up moves)
    travel_speed_mm_s: float = 50.0  # pen-up transit speed limit
    d_max_mm: float = D_MAX_MM_DEFAULT
    pen_settle_s: float = PEN_SETTLE_S_DEFAULT
    # fast sampling: robot profile TOML ("" = the paper's robot) and limits, 0 = derived from it
    robot_profile: str = ""
    start_theta_deg: float = 0.0  # robot heading at the start (SET_POSE of the drawing job)
    fast_speed_mm_s: float = 0.0
    fast_travel_speed_mm_s: float = 0.0
    fast_accel_mm_s2: float = 0.0
    chord_tolerance_px: float = 0.75  # sagitta of a Tc chord on a curve (fast sampling)

    def __post_init__(self) -> None:
        if self.blur_ksize < 0 or (self.blur_ksize and self.blur_ksize % 2 == 0):
            raise ConfigError(f"blur_ksize must be 0 or odd, got {self.blur_ksize}")
        if not 0.0 <= self.canny_low <= self.canny_high:
            raise ConfigError("canny thresholds must satisfy 0 <= canny_low <= canny_high")
        if not 0.0 < self.canny_sigma < 1.0:
            raise ConfigError(f"canny_sigma must be in (0, 1), got {self.canny_sigma}")
        if self.min_curve_px < 2:
            raise ConfigError(f"min_curve_px must be >= 2, got {self.min_curve_px}")
        if self.order not in ORDERS:
            raise ConfigError(f"order must be one of {', '.join(ORDERS)}, got {self.order!r}")
        if self.sampling not in SAMPLINGS:
            raise ConfigError(
                f"sampling must be one of {', '.join(SAMPLINGS)}, got {self.sampling!r}"
            )
        if self.merge not in MERGES:
            raise ConfigError(f"merge must be one of {', '.join(MERGES)}, got {self.merge!r}")
        if self.degree not in (1, 3):
            raise ConfigError(f"degree must be 1 or 3, got {self.degree}")
        positive = (
            "epsilon_px",
            "width_mm",
            "height_mm",
            "tc_s",
            "max_speed_mm_s",
            "accel_mm_s2",
            "travel_speed_mm_s",
            "d_max_mm",
        )
        for name in positive:
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ConfigError(f"{name} must be a positive number, got {value}")
        for name in (
            "margin_mm",
            "pen_settle_s",
            "start_x_mm",
            "start_y_mm",
            "fit_tolerance_px",
            "start_theta_deg",
        ):
            if not math.isfinite(getattr(self, name)):
                raise ConfigError(f"{name} must be finite")
        for name in (
            "merge_gap_px",
            "bridge_mm",
            "jump_mm",
            "jump_budget",
            "lift_mm",
            "min_stroke_mm",
            "fast_speed_mm_s",
            "fast_travel_speed_mm_s",
            "fast_accel_mm_s2",
            "chord_tolerance_px",
        ):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ConfigError(f"{name} must be a number >= 0, got {value}")
        for name in ("width_mm", "height_mm", "start_x_mm", "start_y_mm"):
            if abs(getattr(self, name)) > MAX_SIZE_MM:
                raise ConfigError(
                    f"{name} must be at most {MAX_SIZE_MM:g} mm (10 m) in size, "
                    f"got {getattr(self, name):g}"
                )
        if not TC_S_MIN <= self.tc_s <= TC_S_MAX:
            raise ConfigError(
                f"tc_s must be {TC_S_MIN:g} .. {TC_S_MAX:g} s (a whole number of the device's "
                f"1 ms PID periods), got {self.tc_s:g}"
            )
        if self.margin_mm < 0 or self.pen_settle_s < 0 or self.fit_tolerance_px < 0:
            raise ConfigError("margin_mm, pen_settle_s and fit_tolerance_px must be >= 0")
        if 2 * self.margin_mm >= min(self.width_mm, self.height_mm):
            raise ConfigError("margins leave no drawing area")

    @property
    def merges(self) -> bool:
        """Whether curves are joined into longer strokes (``merge``; auto = fast sampling)."""
        return self.merge == "on" or (self.merge == "auto" and self.sampling == "fast")

    @property
    def start_mm(self) -> tuple[float, float]:
        """Where the pen is before the plan starts (mm)."""
        return (self.start_x_mm, self.start_y_mm)

    def to_dict(self) -> dict[str, Any]:
        """The options as a plain TOML/JSON-compatible mapping."""
        return dataclasses.asdict(self)


def check_plan_points(count: float, tc_s: float) -> None:
    """PlanError if sampling is about to make more than :data:`MAX_PLAN_POINTS` points."""
    if count > MAX_PLAN_POINTS:
        raise PlanError(
            f"the plan would need {count:.3g} points ({count * tc_s / 3600:.3g} h of robot time "
            f"at Tc {tc_s * 1000:g} ms), more than {MAX_PLAN_POINTS:,}: raise the speed, the "
            "acceleration, --d-max or --tc-ms"
        )


def load_plan_config(path: str | Path) -> PlanConfig:
    """Read a PlanConfig from the ``[plan]`` table of a TOML file (or the whole file)."""
    data = load_toml(path)
    table = data.get("plan", data)
    if not isinstance(table, dict):
        raise ConfigError(f"{path}: [plan] must be a table")
    return from_mapping(PlanConfig, table, where=str(path))
