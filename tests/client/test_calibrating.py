"""`omnipen calibrate`'s loop on the realistic plant, drawn in-process on the firmware model.

The drawer below stands in for a robot on a port: each pattern is one job of
:func:`firmware_model.sim.simulate` on the realistic plant (unit 0, as `omnipen calibrate
--port emu --plant realistic` gets), configured with the run's settings as CONFIGURE would,
and the return error is read from the true ink (what --auto reads from SIM_REPORT).  Small
squares keep it short; the command itself runs on the emulator (its figures: report).
"""

from __future__ import annotations

import io

import numpy as np
import pytest

from firmware_model.plant_profile import load_plant
from firmware_model.profile import DEFAULT_PROFILE as P
from firmware_model.reference import Reference
from firmware_model.sim import simulate
from host.client.calibrating import CalibrationPlan, Run, calibrate, ink_measure
from host.client.calibration import Geometry, Pattern
from host.client.robot import RobotSettings
from host.commands.sim import load_path
from protocol.errors import ConfigError

PLANT = load_plant("realistic")


def sim_draw(pattern: Pattern, settings: RobotSettings) -> Run:
    ref = Reference.from_xy(pattern.xy, pattern.pen_down)
    res = simulate(ref, P, plant=PLANT, firmware=settings.profile_changes())
    ink = [s for s in res.ink if len(s)]
    return Run((*ink[0][0], *ink[-1][-1]))


def test_calibration_cuts_umbmark_and_the_circle_error() -> None:
    plan = CalibrationPlan(size_mm=40.0, runs=1)
    nominal = Geometry(P.r_mm, P.r_mm, P.l_mm, P.d_mm)
    cal = calibrate(sim_draw, nominal, P.tc_ms / 1000, plan, ink_measure, say=lambda _: None)
    before, after = cal.before.e_max_syst_mm, cal.after.e_max_syst_mm
    target = load_path("circle", 50.0, P.tc_ms / 1000)
    ref = Reference.from_xy(target.xy, target.pen_down)
    raw = simulate(ref, P, plant=PLANT).max_error_mm
    fixed = simulate(ref, P, plant=PLANT, firmware=cal.settings.profile_changes()).max_error_mm
    true_d = P.d_mm + PLANT.unit(0).d_offset_mm
    print(
        f"\nE_max,syst {before:.3f} -> {after:.3f} mm; circle {raw:.3f} -> {fixed:.3f} mm; "
        f"D {cal.corrected.d_mm:.3f} mm (true {true_d:.3f})"
    )
    # Measured: E_max,syst 7.750 -> 0.971 mm on these 40 mm squares (the backlash's share is
    # larger on small squares; the command's 100 mm default gives 20.3 -> 0.91 mm on the
    # emulator), circle 2.36 -> 0.43 mm (before L_PID/L_TRAJ), D within 0.001 mm.
    assert after <= before / 6
    assert fixed * 4 <= raw
    assert abs(cal.corrected.d_mm - true_d) < 0.01
    assert np.isfinite(cal.to_json()["ed"])


def test_manual_measurements_are_read_from_stdin(monkeypatch: pytest.MonkeyPatch) -> None:
    from host.commands.calibrate import _ask

    monkeypatch.setattr("sys.stdin", io.StringIO("1.5\nabc def\n5.25, -0.5\n98.6\n"))
    assert _ask("cw", 0, None) == (5.25, -0.5)  # a lone number and words are asked again
    assert _ask("half-turn", 0, None) == (98.6, 0.0)
    with pytest.raises(ConfigError, match="end of input"):
        _ask("ccw", 1, None)
