"""Plant profiles: documented ranges, the ideal plant is today's, the realistic one errs like
the paper's robot, deterministically; physical checks of the dead zone and the backlash."""

from __future__ import annotations

import dataclasses
import math
import re
from pathlib import Path

import numpy as np
import pytest

from firmware_model.plant import (
    N_SUB,
    PS_PSI,
    PS_TH,
    PS_W,
    new_plant_state,
    plant_params,
    plant_step,
)
from firmware_model.plant_profile import (
    DEFAULT_SUBSTEPS,
    IDEAL_PLANT,
    PARAMETERS,
    SHIPPED,
    PlantProfile,
    load_plant,
)
from firmware_model.profile import DEFAULT_PROFILE as P
from firmware_model.reference import Reference
from firmware_model.sim import simulate
from host.commands.sim import load_path
from protocol.errors import ConfigError

REALISTIC = load_plant("realistic")


def _run(path: str, plant: PlantProfile, seed: int = 0) -> object:
    target = load_path(path, 50.0, P.tc_ms / 1000)
    return simulate(Reference.from_xy(target.xy, target.pen_down), P, plant=plant, seed=seed)


@pytest.mark.parametrize("name", SHIPPED)
def test_every_shipped_value_is_documented_and_inside_its_range(name: str) -> None:
    plant = load_plant(name)
    fields = {f.name for f in dataclasses.fields(PlantProfile)} - {"name"}
    assert fields == set(PARAMETERS)
    for key, spec in PARAMETERS.items():
        assert spec.low <= getattr(plant, key) <= spec.high, key
        assert spec.unit and spec.meaning and spec.source
    assert plant.name == name


def test_a_value_outside_its_range_is_a_one_line_error(tmp_path) -> None:  # type: ignore[no-untyped-def]
    bad = tmp_path / "bad.toml"
    bad.write_text("[plant]\nbacklash_deg = 9.0\n")
    with pytest.raises(ConfigError) as err:
        load_plant(str(bad))
    text = str(err.value)
    assert "\n" not in text and "backlash_deg = 9" in text and "[0, 5]" in text
    with pytest.raises(ConfigError, match=r"must be ideal or realistic or a FILE\.toml"):
        load_plant("rubber")


def test_the_ideal_plant_is_todays_plant_bit_for_bit() -> None:
    assert load_plant("ideal").is_ideal and IDEAL_PLANT.is_ideal
    res = _run("circle", load_plant("ideal"))
    # The ink digest of `omnipen sim circle --D 50 --speed-mm-s 50` on main without plant
    # profiles (41c81a8) was 4aca4d20...; rtlmodel12's latencies (L_PID, L_TRAJ) since gave
    # this one, which the ideal plant reproduces (checked against main at fb11e28).
    assert res.ink_digest == "3290a101d7c2d7c56a90a783c37995ff0dcba37619ec14c7edb393fdc211f834"


#: The realistic plant's ink on each path (main at 1f06c4d, before ``substeps`` existed).
REALISTIC_INK = {
    "circle": "fbffdaa949f70d92cadc27949fc72262f7dc2cb232c242feaaa0c44358601d9f",
    "square": "f58469705cb9b4c932af6ddbc0d618a1e47659737eac9b5d45a4d8f7de6db1f2",
}


@pytest.mark.parametrize(("path", "measured"), [("circle", 2.362), ("square", 2.543)])
def test_the_realistic_plant_errs_like_the_papers_robot(path: str, measured: float) -> None:
    a = _run(path, REALISTIC)
    assert a.ink_digest == REALISTIC_INK[path]  # bit for bit: any change to the plant shows
    b = _run(path, REALISTIC)
    print(f"\n{path}: Hausdorff {a.max_error_mm:.3f} mm, e(k) {a.ek_max_mm:.3f} mm")
    # The paper measured up to 3.0 mm on hardware; omnipen's figure sits near it.
    assert 0.2 <= a.max_error_mm <= 3.0
    assert a.max_error_mm == pytest.approx(measured, abs=0.01)
    assert a.ink_digest == b.ink_digest and a.trace_digest == b.trace_digest  # same seed
    assert _run(path, REALISTIC, seed=1).ink_digest != a.ink_digest  # another unit


def _plant(**kw: float) -> tuple[np.ndarray, np.ndarray]:
    fp = plant_params(P, dataclasses.replace(IDEAL_PLANT, **kw), 0)
    return new_plant_state(0), fp


def _speeds_after_a_step(plant: PlantProfile) -> np.ndarray:
    ps, fp = new_plant_state(0), plant_params(P, plant, 0)
    for _ in range(10):  # 10 ms at constant duties, from rest
        plant_step(ps, fp, 1000.0, -600.0)
    return np.array([ps[PS_W], ps[3 + PS_W]])


def test_sub_steps_converge_to_the_exact_motor_at_first_order() -> None:
    """A non-ideal plant whose only difference is a stated (rated) supply is the ideal motor
    integrated in ``substeps`` (current exact with the speed held): its speed error against
    the exact zero-order hold halves with each doubling of the sub-steps."""
    exact = _speeds_after_a_step(IDEAL_PLANT)
    err = {}
    for n in (5, 10, 20):
        plant = dataclasses.replace(IDEAL_PLANT, supply_v=P.supply_v, substeps=n)
        assert not plant.is_ideal
        err[n] = np.abs(_speeds_after_a_step(plant) / exact - 1.0)
    assert err[10] == pytest.approx([0.00404, 0.00404], rel=0.02)  # measured 0.004041 both
    assert err[5] / err[20] == pytest.approx([3.90, 3.90], rel=0.02)  # measured 3.899


def test_substeps_is_an_integer_in_range_and_not_an_imperfection(tmp_path: Path) -> None:
    assert dataclasses.replace(IDEAL_PLANT, substeps=3).is_ideal  # the exact plant ignores it
    assert REALISTIC.substeps == DEFAULT_SUBSTEPS == N_SUB == 10
    assert REALISTIC.only("backlash_deg").substeps == REALISTIC.substeps
    for text, error in (("2.5", "substeps must be int, got float"),
                        ("0", "substeps = 0 1 is outside its range [1, 100]"),
                        ("101", "outside its range [1, 100]")):  # fmt: skip
        bad = tmp_path / "bad.toml"
        bad.write_text(f"[plant]\nsubsteps = {text}\n")
        with pytest.raises(ConfigError, match=re.escape(error)):
            load_plant(str(bad))
    with pytest.raises(ConfigError, match="plant substeps must be an integer, got True"):
        PlantProfile(substeps=True)


def test_a_duty_below_the_dead_zone_does_not_turn_the_motor() -> None:
    ps, fp = _plant(coulomb_friction=0.02, static_friction=0.03)
    # Breakaway needs 3 % of the stall torque: 3 % of the PWM range at stall, i.e. ~61 LSB;
    # the no-load current's friction adds a little.  40 LSB stays stuck, 120 LSB turns.
    for _ in range(200):
        plant_step(ps, fp, 40.0, 120.0)
    assert ps[PS_W] == 0.0 and ps[PS_TH] == 0.0
    assert ps[3 + PS_W] > 10.0


def test_backlash_loses_the_dead_band_at_a_reversal() -> None:
    band = math.radians(1.0)
    ps, fp = _plant(backlash_deg=1.0)
    gear = P.gear_ratio
    for pwm in (300.0, -300.0):  # forward, then back
        for _ in range(150):
            plant_step(ps, fp, pwm, pwm)
        lag = ps[PS_TH] / gear - ps[PS_PSI]
        # The wheel trails the gear output by half the band in the direction of motion.
        assert lag == pytest.approx(math.copysign(band / 2, pwm), abs=1e-12)


def test_a_plant_file_may_start_from_a_shipped_plant(tmp_path: Path) -> None:
    fast = tmp_path / "fast.toml"
    fast.write_text('[plant]\nbase = "realistic"\nsubsteps = 3\nbacklash_deg = 2.0\n')
    assert load_plant(str(fast)) == dataclasses.replace(
        REALISTIC, substeps=3, backlash_deg=2.0, name="fast"
    )
    alone = tmp_path / "alone.toml"
    alone.write_text("[plant]\nsubsteps = 3\n")  # no base: every other key is neutral
    assert load_plant(str(alone)).is_ideal and load_plant(str(alone)).name == "alone"  # stem
    alone.write_text('[plant]\nname = "mine"\n')
    assert load_plant(str(alone)).name == "mine"
    for base, message in (('"rubber"', "base must be ideal or realistic, got 'rubber'"),
                          ("3", "base must be ideal or realistic, got 3")):  # fmt: skip
        bad = tmp_path / "bad.toml"
        bad.write_text(f"[plant]\nbase = {base}\n")
        with pytest.raises(ConfigError, match=re.escape(message)):
            load_plant(str(bad))
    fast.write_text('[plant]\nbase = "realistic"\nbacklash_deg = 9.0\n')
    with pytest.raises(ConfigError, match=r"backlash_deg = 9 deg is outside its range"):
        load_plant(str(fast))
