"""Run UMBmark on a robot and compute its calibrated geometry.

:func:`calibrate` draws the patterns of :mod:`host.client.calibration` through a
:data:`Drawer` (:func:`port_drawer`: one job and session per pattern on a connected robot,
SET_POSE at the origin with yaw 0, so the robot is "placed at the start" for every run as
UMBmark asks; an emulator puts its virtual robot there; tests draw on the firmware model
in-process), asks a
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
from typing import Any, NamedTuple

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
from host.client.session import DeviceInfo, Session
from protocol.errors import ConfigError
from protocol.events import LinkConfig


class Run(NamedTuple):
    """One drawn pattern: the first and last true ink sample (mm) if the device reports them
    (an emulator, protocol 1.1), else None, and the job result if drawn on a port."""

    ink_ends: tuple[float, float, float, float] | None
    result: JobResult | None = None


#: ``draw(pattern, settings)``: draw one pattern with CONFIGURE ``settings``, from rest at
#: the origin with yaw 0.
Drawer = Callable[[Pattern, RobotSettings], Run]

#: ``measure(what, run, drawn)``: for a square run (``what`` "cw" or "ccw") where the pen's
#: line ends against where it began, (x, y) in mm; for "half-turn" the distance between the
#: line's ends in x.
Measure = Callable[[str, int, Run], tuple[float, float]]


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


def ink_measure(what: str, run: int, drawn: Run) -> tuple[float, float]:
    """``--auto``: the return error from the emulator's true ink (SIM_REPORT ink ends)."""
    if drawn.ink_ends is None:
        raise ConfigError(
            "--auto needs an emulator that reports its ink ends (SIM capability, protocol 1.1)"
        )
    x0, y0, x1, y1 = drawn.ink_ends
    dx, dy = x1 - x0, y1 - y0
    return (math.hypot(dx, dy), 0.0) if what == "half-turn" else (dx, dy)


def _with_geometry(settings: RobotSettings, g: Geometry) -> RobotSettings:
    return dataclasses.replace(settings, r1_mm=g.r1_mm, r2_mm=g.r2_mm, l_mm=g.l_mm, d_mm=g.d_mm)


def port_device(port: str, link: LinkConfig | None = None) -> DeviceInfo:
    """The HELLO_REPLY of the robot at ``port``; ConfigError if it cannot take a geometry."""
    session = Session(port, link_config=link)
    device = session.open()
    session.close()
    if device.proto_minor < 1:
        raise ConfigError(
            f"the device speaks protocol {device.proto_major}.{device.proto_minor}: it cannot "
            "take the calibrated geometry (CONFIGURE geometry needs 1.1)"
        )
    return device


def port_drawer(port: str, device: DeviceInfo, link: LinkConfig | None = None) -> Drawer:
    """A :data:`Drawer` on the robot at ``port``: one job (and session) per pattern."""

    def draw(pattern: Pattern, settings: RobotSettings) -> Run:
        job = DrawJob(
            Session(port, link_config=link),
            pattern.xy,
            pattern.pen_down,
            device.tc_s,
            JobOptions(robot=settings, progress=False),
            say=lambda _text: None,
        )
        result = job.run()
        if not result.completed:
            raise ConfigError(f"calibration run stopped: {result.stopped_by}")
        rep = result.sim_report
        if rep is None or rep.ink_ends is None:
            return Run(None, result)
        e = rep.ink_ends
        ends = (e.first_x_um, e.first_y_um, e.last_x_um, e.last_y_um)
        return Run(tuple(v / 1000.0 for v in ends), result)  # type: ignore[arg-type]

    return draw


def device_geometry(device: DeviceInfo, settings: RobotSettings) -> Geometry:
    """The geometry the odometry uses: ``settings``' where set, else HELLO_REPLY's."""
    return Geometry(
        settings.r1_mm or device.r_mm,
        settings.r2_mm or device.r_mm,
        settings.l_mm or device.l_mm,
        settings.d_mm or device.d_mm,
    )


def calibrate(
    draw: Drawer,
    nominal: Geometry,
    tc_s: float,
    plan: CalibrationPlan,
    measure: Measure,
    *,
    base: RobotSettings | None = None,
    say: Callable[[str], None] = print,
) -> Calibration:
    """UMBmark before and after the correction, drawing with ``draw`` (module docstring);
    ``nominal`` is the geometry the robot's odometry starts from, ``tc_s`` its Tc."""
    settings = base or RobotSettings()
    step = plan.speed_mm_s * tc_s
    errors: dict[str, list[tuple[float, float]]] = {}

    def bench(g: Geometry, tag: str) -> UMBmark:
        s = _with_geometry(settings, g)
        for direction in ("cw", "ccw"):
            square = square_pattern(plan.size_mm, g.d_mm, direction == "cw", step)
            got = errors.setdefault(f"{tag}_{direction}", [])
            for k in range(plan.runs):
                end = measure(direction, k, draw(square, s))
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
        chord = measure("half-turn", 0, draw(turn, _with_geometry(settings, corrected)))[0]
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
