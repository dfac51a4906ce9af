"""Run UMBmark on a connected robot and compute its calibrated geometry.

:func:`calibrate` draws the patterns of :mod:`host.client.calibration` one job each (a new
session per job, SET_POSE at the origin with yaw 0, so the robot is "placed at the start"
for every run as UMBmark asks; an emulator puts its virtual robot there), asks a
:data:`Measure` callback for each run's return error, and returns the corrected geometry
with UMBmark's E_max,syst before and after the correction (the "after" runs are drawn with
the corrected geometry sent in CONFIGURE, protocol 1.1).

:func:`ink_measure` is the ``--auto`` callback: on an emulator it reads the return error
from the true ink (SIM_REPORT's ink ends, protocol 1.1).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from host.client.calibration import (
    LEAD_OUT_MM,
    Geometry,
    Pattern,
    UMBmark,
    half_turn_pattern,
    pen_offset_from_half_turn,
    square_pattern,
    umbmark,
)
from host.client.job import DrawJob, JobOptions, JobResult
from host.client.robot import RobotSettings
from host.client.session import Session
from protocol.errors import ConfigError
from protocol.events import LinkConfig

#: ``measure(what, run, result)``: for a square run (``what`` "cw" or "ccw") where the pen's
#: line ends against where it began, (x, y) in mm; for "half-turn" the distance between the
#: ink's ends in x.
Measure = Callable[[str, int, JobResult], tuple[float, float]]


@dataclass(frozen=True)
class CalibrationPlan:
    """What to draw: UMBmark's square side, runs per direction, pen speed."""

    size_mm: float = 100.0
    runs: int = 5
    speed_mm_s: float = 50.0
    estimate_d: bool = True
    iterations: int = 1  # UMBmark passes, each correcting on top of the last

    def __post_init__(self) -> None:
        if not (math.isfinite(self.size_mm) and 5.0 <= self.size_mm <= 1000.0):
            raise ConfigError(f"--size-mm must be 5 .. 1000 mm, got {self.size_mm:g}")
        if not 1 <= self.runs <= 100:
            raise ConfigError(f"--runs must be 1 .. 100, got {self.runs}")
        if not 1 <= self.iterations <= 10:
            raise ConfigError(f"--iterations must be 1 .. 10, got {self.iterations}")
        if not (math.isfinite(self.speed_mm_s) and 1.0 <= self.speed_mm_s <= 100.0):
            raise ConfigError(f"--speed-mm-s must be 1 .. 100 mm/s, got {self.speed_mm_s:g}")


@dataclass
class Calibration:
    """The result: geometry before/after, UMBmark before/after, the settings to keep."""

    nominal: Geometry
    corrected: Geometry
    passes: list[UMBmark]  # the first is "before", the last "after" (on ``corrected``)
    settings: RobotSettings
    errors: dict[str, list[tuple[float, float]]] = field(default_factory=dict)
    half_turn_chord_mm: float | None = None

    @property
    def before(self) -> UMBmark:
        return self.passes[0]

    @property
    def after(self) -> UMBmark:
        return self.passes[-1]

    def to_json(self) -> dict[str, Any]:
        n, c = self.nominal, self.corrected
        return {
            "before_mm": self.before.e_max_syst_mm,
            "after_mm": self.after.e_max_syst_mm,
            "passes_mm": [p.e_max_syst_mm for p in self.passes],
            "alpha_deg": math.degrees(self.before.alpha_rad),
            "beta_deg": math.degrees(self.before.beta_rad),
            "ed": (c.r1_mm / c.r2_mm) / (n.r1_mm / n.r2_mm),  # all passes together
            "eb": c.l_mm / n.l_mm,
            "nominal": dataclasses.asdict(self.nominal),
            "corrected": dataclasses.asdict(self.corrected),
            "half_turn_chord_mm": self.half_turn_chord_mm,
            "errors_mm": self.errors,
        }


def ink_measure(what: str, run: int, result: JobResult) -> tuple[float, float]:
    """``--auto``: the return error from the emulator's true ink (SIM_REPORT ink ends)."""
    rep = result.sim_report
    if rep is None or rep.ink_ends is None:
        raise ConfigError(
            "--auto needs an emulator that reports its ink ends (SIM capability, protocol 1.1)"
        )
    e = rep.ink_ends
    dx, dy = (e.last_x_um - e.first_x_um) / 1000.0, (e.last_y_um - e.first_y_um) / 1000.0
    return (math.hypot(dx, dy), 0.0) if what == "half-turn" else (dx, dy)


def _with_geometry(settings: RobotSettings, g: Geometry) -> RobotSettings:
    return dataclasses.replace(settings, r1_mm=g.r1_mm, r2_mm=g.r2_mm, l_mm=g.l_mm, d_mm=g.d_mm)


class _Runner:
    def __init__(self, port: str, link: LinkConfig | None, say: Callable[[str], None]) -> None:
        self.port, self.link, self.say = port, link, say

    def draw(self, pattern: Pattern, settings: RobotSettings, tc_s: float) -> JobResult:
        session = Session(self.port, link_config=self.link)
        job = DrawJob(
            session,
            pattern.xy,
            pattern.pen_down,
            tc_s,
            JobOptions(robot=settings, progress=False),
            say=lambda _text: None,
        )
        result = job.run()
        if not result.completed:
            raise ConfigError(f"calibration run stopped: {result.stopped_by}")
        return result


def calibrate(
    port: str,
    plan: CalibrationPlan,
    measure: Measure,
    *,
    base: RobotSettings | None = None,
    link: LinkConfig | None = None,
    say: Callable[[str], None] = print,
) -> Calibration:
    """UMBmark before and after the correction on the robot at ``port`` (module docstring)."""
    runner = _Runner(port, link, say)
    settings = base or RobotSettings()
    info = Session(port, link_config=link)
    device = info.open()
    info.close()
    if device.proto_minor < 1:
        raise ConfigError(
            f"the device speaks protocol {device.proto_major}.{device.proto_minor}: it cannot "
            "take the calibrated geometry (CONFIGURE geometry needs 1.1)"
        )
    nominal = Geometry(
        settings.r1_mm or device.r_mm,
        settings.r2_mm or device.r_mm,
        settings.l_mm or device.l_mm,
        settings.d_mm or device.d_mm,
    )
    step = plan.speed_mm_s * device.tc_s
    errors: dict[str, list[tuple[float, float]]] = {}

    def bench(g: Geometry, tag: str) -> UMBmark:
        s = _with_geometry(settings, g)
        for direction in ("cw", "ccw"):
            square = square_pattern(plan.size_mm, g.d_mm, direction == "cw", step)
            got = errors.setdefault(f"{tag}_{direction}", [])
            for k in range(plan.runs):
                end = measure(direction, k, runner.draw(square, s, device.tc_s))
                e = (end[0] - LEAD_OUT_MM, end[1])  # the return error
                got.append(e)
                say(f"{tag} {direction} run {k + 1}/{plan.runs}: return error "
                    f"x {e[0]:+.3f} mm, y {e[1]:+.3f} mm")  # fmt: skip
        return umbmark(
            errors[f"{tag}_cw"], errors[f"{tag}_ccw"], plan.size_mm, 2 * g.l_mm, d_mm=g.d_mm
        )

    passes = []
    corrected = nominal
    for k in range(plan.iterations):
        passes.append(bench(corrected, "before" if k == 0 else f"pass{k + 1}"))
        corrected = corrected.corrected(passes[-1])
    chord = None
    if plan.estimate_d:
        turn = half_turn_pattern(corrected.d_mm, step)
        run = runner.draw(turn, _with_geometry(settings, corrected), device.tc_s)
        chord = measure("half-turn", 0, run)[0]
        say(f"half turn: ink ends {chord:.3f} mm apart")
        corrected = dataclasses.replace(corrected, d_mm=pen_offset_from_half_turn(chord))
    passes.append(bench(corrected, "after"))
    return Calibration(
        nominal=nominal,
        corrected=corrected,
        passes=passes,
        settings=_with_geometry(settings, corrected),
        errors=errors,
        half_turn_chord_mm=chord,
    )
