"""Plant profiles: how the physical robot differs from the one its firmware believes in.

The robot profile (:mod:`firmware_model.profile`) is what the firmware knows: r, L, D, the
motor's rating, gains.  A :class:`PlantProfile` is the physical world the emulator's float64
plant (:mod:`firmware_model.plant`) simulates around it: manufacturing spread of the wheels,
the wheel base and the pen holder, gearbox backlash, motor friction, the battery, the
contact with the paper and the body's mass.  Every parameter has a documented meaning, unit,
allowed range and a default with its source (:data:`PARAMETERS`); ``ideal`` sets every
imperfection to its neutral value and runs today's exact linear plant, ``realistic`` is a
plausible small robot of the paper's size.  Both ship as TOML in ``firmware_model/plants``;
:func:`load_plant` reads those names or a ``FILE.toml`` (keys are the field names, missing
keys keep the ideal value, or those of ``base = "realistic"`` when the file names a shipped
plant to start from), every value range-checked with a one-line
:class:`~protocol.errors.ConfigError`.

Per-unit spread: ``*_tol`` parameters are tolerances; :meth:`PlantProfile.unit` draws this
unit's true values uniformly in ±tol from the plant seed (a separate stream from the
encoder phases), so the same seed is the same physical robot, bit for bit.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any, NamedTuple

from protocol.errors import ConfigError
from protocol.tomlconfig import from_mapping, load_toml

#: Names of the plant profiles shipped in firmware_model/plants/.
SHIPPED = ("ideal", "realistic")
#: The plant the user-facing entry points default to (OWNERS.md fixed decision).
DEFAULT_PLANT = "realistic"
#: Default ``substeps``: the non-ideal plant's integration step is Ts / 10 = 0.1 ms.
DEFAULT_SUBSTEPS = 10


class Param(NamedTuple):
    """One documented plant parameter."""

    unit: str
    low: float
    high: float
    meaning: str
    source: str


#: Meaning, unit, allowed range and the source of the ``realistic`` value, per field.
PARAMETERS: dict[str, Param] = {
    "wheel_radius_tol": Param(
        "1",
        0.0,
        0.05,
        "each wheel's true radius is r (1 + u tol), u uniform in [-1, 1] per wheel from the seed",
        "0.5-1 % is typical of moulded rubber tyres on hobby wheels; 0.75 %",
    ),
    "wheel_base_tol": Param(
        "1",
        0.0,
        0.10,
        "true half wheel distance is L (1 + u tol): where the tyres really touch the paper",
        "tyres a few mm wide against 2L = 24.5 mm: the contact line is uncertain by ~0.5 mm; 2 %",
    ),
    "pen_offset_tol_mm": Param(
        "mm",
        0.0,
        5.0,
        "true pen offset is D + u tol (the pen holder's placement)",
        "a hand-fitted pen holder; ±1 mm",
    ),
    "backlash_deg": Param(
        "deg",
        0.0,
        5.0,
        "gearbox dead band at the wheel: the wheel moves only when the gear output pushes it "
        "(play operator, Nordin & Gutman 2002)",
        "0.5-2° at the output of cheap spur gearboxes; 1°",
    ),
    "coulomb_friction": Param(
        "1",
        0.0,
        0.2,
        "Coulomb (kinetic) friction torque of motor and gearbox, as a fraction of the stall "
        "torque Kt V/R at the rated voltage",
        "a few % of stall torque for small brushed gearmotors; 2 %",
    ),
    "static_friction": Param(
        "1",
        0.0,
        0.2,
        "breakaway (static) friction torque, fraction of stall torque, >= coulomb_friction: "
        "the motor dead zone",
        "somewhat above the kinetic friction; 3 %",
    ),
    "supply_v": Param(
        "V",
        0.0,
        24.0,
        "battery voltage behind the PWM; 0 = the robot profile's rated supply",
        "a 3-cell Li-ion pack at nominal charge against the 12 V rating; 11.1 V",
    ),
    "mass_kg": Param(
        "kg",
        0.0,
        5.0,
        "body mass carried by the wheels, reflected to the motors through r and the gear; "
        "0 = the profile's lumped load (its mechanical time constant)",
        "a small FPGA robot with battery; 0.5 kg",
    ),
    "yaw_inertia_kgm2": Param(
        "kg m²",
        0.0,
        0.1,
        "body moment of inertia about the vertical axis through the axle centre, reflected to "
        "the motors (couples the wheels); used with mass_kg > 0",
        "m (a² + b²)/12 for 0.5 kg over 60 x 80 mm: 4.2e-4 kg m²",
    ),
    "rotor_inertia_kgm2": Param(
        "kg m²",
        0.0,
        1e-4,
        "motor rotor (and first gear) inertia at the motor shaft; used with mass_kg > 0",
        "10-30 g cm² for 12 V motors of this size; 1.5e-6 kg m²",
    ),
    "drive_load_fraction": Param(
        "1",
        0.0,
        1.0,
        "share of the weight on the two drive wheels (the rest on caster and pen)",
        "the wheels sit under the body's centre; 0.8",
    ),
    "traction_mu": Param(
        "1",
        0.0,
        1.5,
        "tyre-paper friction coefficient; a wheel slips when its force exceeds mu N "
        "(0 = no traction limit)",
        "rubber on paper is 0.6-0.9, but realistic ships 0: the firmware steps its wheel "
        "set-points once per Tc, so the PID drives the wheels at ~50 m/s² (measured), 30x "
        "what mu N transmits for this body; with mu = 0.7 a drawing fails (RESULTS.md)",
    ),
    "pen_normal_n": Param(
        "N",
        0.0,
        2.0,
        "pen spring force on the paper while the pen is down",
        "0.1-0.5 N for a sprung felt-tip holder; 0.3 N",
    ),
    "pen_mu": Param(
        "1",
        0.0,
        1.0,
        "pen tip friction coefficient: drag mu F_n opposes the tip's motion, a torque about "
        "the axle at offset D",
        "felt and ballpoint tips on paper 0.2-0.4; 0.3",
    ),
    "caster_drag_n": Param(
        "N",
        0.0,
        1.0,
        "rolling resistance of the caster, opposing the body's forward motion",
        "Crr ~ 0.03 of ~0.1 kg on a small ball caster with paper: 0.03 N",
    ),
    "substeps": Param(
        "1",
        1,
        100,
        "not an imperfection: the integration step of a non-ideal plant is Ts / substeps "
        "(an integer; the ideal plant is exact and ignores it)",
        "0.1 ms, a fifth of the motor's electrical time constant La/R = 0.5 ms; 10 "
        "(python tools/plant_substeps.py: realtime factor and ink against finer steps)",
    ),
}

#: Parameters that are integers; the rest are floats.
INTEGER_PARAMETERS = frozenset({"substeps"})


@dataclass(frozen=True)
class PlantProfile:
    """The physical robot's imperfections (see :data:`PARAMETERS`); defaults are ideal."""

    wheel_radius_tol: float = 0.0
    wheel_base_tol: float = 0.0
    pen_offset_tol_mm: float = 0.0
    backlash_deg: float = 0.0
    coulomb_friction: float = 0.0
    static_friction: float = 0.0
    supply_v: float = 0.0
    mass_kg: float = 0.0
    yaw_inertia_kgm2: float = 0.0
    rotor_inertia_kgm2: float = 0.0
    drive_load_fraction: float = 1.0
    traction_mu: float = 0.0
    pen_normal_n: float = 0.0
    pen_mu: float = 0.0
    caster_drag_n: float = 0.0
    substeps: int = DEFAULT_SUBSTEPS
    name: str = "custom"

    def __post_init__(self) -> None:
        for key, spec in PARAMETERS.items():
            value = getattr(self, key)
            if key in INTEGER_PARAMETERS:
                if not isinstance(value, int) or isinstance(value, bool):
                    raise ConfigError(f"plant {key} must be an integer, got {value!r}")
            elif not (isinstance(value, float) and math.isfinite(value)):
                raise ConfigError(f"plant {key} must be a finite number, got {value!r}")
            if not spec.low <= value <= spec.high:
                raise ConfigError(
                    f"plant {key} = {value:g} {spec.unit} is outside its range "
                    f"[{spec.low:g}, {spec.high:g}]"
                )
        if self.static_friction < self.coulomb_friction:
            raise ConfigError("plant static_friction must be >= coulomb_friction")
        if self.mass_kg > 0 and (self.yaw_inertia_kgm2 <= 0 or self.rotor_inertia_kgm2 <= 0):
            raise ConfigError("plant mass_kg > 0 needs yaw_inertia_kgm2 and rotor_inertia_kgm2 > 0")
        if self.traction_mu > 0 and (self.mass_kg <= 0 or self.drive_load_fraction <= 0):
            raise ConfigError("plant traction_mu > 0 needs mass_kg > 0 and drive_load_fraction > 0")

    @property
    def is_ideal(self) -> bool:
        """Every imperfection neutral: the plant runs today's exact linear integration."""
        return all(
            getattr(self, f.name) == f.default
            for f in dataclasses.fields(self)
            if f.name not in ("name", "substeps")
        )

    def unit(self, seed: int) -> PlantUnit:
        """This unit's drawn manufacturing spread (deterministic in ``seed``)."""
        import numpy as np

        u = np.random.default_rng([int(seed), 0x11]).uniform(-1.0, 1.0, 4)
        return PlantUnit(
            r1_scale=1.0 + float(u[0]) * self.wheel_radius_tol,
            r2_scale=1.0 + float(u[1]) * self.wheel_radius_tol,
            l_scale=1.0 + float(u[2]) * self.wheel_base_tol,
            d_offset_mm=float(u[3]) * self.pen_offset_tol_mm,
        )

    def only(self, *names: str) -> PlantProfile:
        """This profile with every imperfection except ``names`` neutral (cause breakdowns)."""
        ideal = PlantProfile()
        keep = {n: getattr(self, n) for n in names}
        name = f"{self.name}:{'+'.join(names)}"
        return dataclasses.replace(ideal, name=name, substeps=self.substeps, **keep)


class PlantUnit(NamedTuple):
    """One unit's true geometry relative to the nominal (believed) robot."""

    r1_scale: float  # wheel 1 (right) true radius / believed r
    r2_scale: float  # wheel 2 (left)
    l_scale: float  # true L / believed L
    d_offset_mm: float  # true D - believed D


#: Imperfection groups for the RESULTS.md cause breakdown (each run alone on the ideal plant).
CAUSES: dict[str, tuple[str, ...]] = {
    "wheel radii": ("wheel_radius_tol",),
    "wheel base": ("wheel_base_tol",),
    "pen offset D": ("pen_offset_tol_mm",),
    "backlash": ("backlash_deg",),
    "motor friction (dead zone)": ("coulomb_friction", "static_friction"),
    "supply voltage": ("supply_v",),
    "mass and yaw inertia": ("mass_kg", "yaw_inertia_kgm2", "rotor_inertia_kgm2"),
    "traction limit (slip)": (
        "traction_mu",
        "mass_kg",
        "yaw_inertia_kgm2",
        "rotor_inertia_kgm2",
        "drive_load_fraction",
    ),
    "pen and caster drag": ("pen_normal_n", "pen_mu", "caster_drag_n"),
}


def load_plant(spec: str | Path) -> PlantProfile:
    """``ideal``, ``realistic`` or a TOML file (top level or ``[plant]``); ConfigError if bad."""
    text = str(spec)
    if text in SHIPPED:
        source = resources.files("firmware_model") / "plants" / f"{text}.toml"
        with resources.as_file(source) as path:
            return _from_toml(path, text)
    if not text.endswith(".toml"):
        raise ConfigError(f"--plant must be {' or '.join(SHIPPED)} or a FILE.toml, got {text!r}")
    return _from_toml(Path(text), Path(text).stem)


def _from_toml(path: Path, name: str) -> PlantProfile:
    data = load_toml(path)
    table = data.get("plant", data)
    if not isinstance(table, dict):
        raise ConfigError(f"{path}: [plant] must be a table")
    table = dict(table)
    base = table.pop("base", None)
    if base is not None:  # a shipped plant, with this file's keys on top of it
        if base not in SHIPPED:
            raise ConfigError(f"{path}: base must be {' or '.join(SHIPPED)}, got {base!r}")
        table = {**dataclasses.asdict(load_plant(base)), "name": name, **table}
    try:
        plant = from_mapping(PlantProfile, table, where=str(path))
    except ConfigError as err:
        text = str(err)
        raise ConfigError(text if text.startswith(str(path)) else f"{path}: {text}") from None
    return plant if "name" in table else dataclasses.replace(plant, name=name)


IDEAL_PLANT = PlantProfile(name="ideal")


def plant_spec(text: str) -> str:
    """argparse ``type=`` for ``--plant``: the spec itself, once it loads (one-line error)."""
    try:
        load_plant(text)
    except ConfigError as err:
        raise argparse.ArgumentTypeError(str(err)) from None
    return text


def _seed(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if not 0 <= value < 2**32:
        raise argparse.ArgumentTypeError(f"must be an integer 0 .. 2^32 - 1: {text!r}")
    return value


def add_plant_arguments(parser: Any) -> None:
    """``--plant`` and ``--plant-seed`` on an argparse parser or argument group."""
    parser.add_argument(
        "--plant",
        type=plant_spec,
        default=DEFAULT_PLANT,
        metavar="ideal|realistic|FILE.toml",
        help=f"the physical robot's imperfections (default {DEFAULT_PLANT}; ideal = the "
        "robot exactly as the firmware believes it)",
    )
    parser.add_argument(
        "--plant-seed",
        type=_seed,
        default=0,
        metavar="N",
        help="which unit: seeds the manufacturing spread and encoder phases (default 0)",
    )
