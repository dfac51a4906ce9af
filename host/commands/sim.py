"""Simulate tracking a path in-process: the paper's circle, square, or a plan file.

PATH is ``circle`` (R = 50 mm, from (R, 0), counter-clockwise), ``square`` (side 100 mm, from
the origin corner, counter-clockwise) or a plan file written by the planner.

--law discrete (default) runs the device's trajectory law of eqs. 10-13 on the firmware model
(fixed point; --float for the float reference controller) with the float64 plant.
--law continuous integrates the float law of eq. 8 (fixed-step RK4, --dt-ms, default 1 ms);
it is an analysis model outside the firmware datapath, used for the paper's Figs. 5 and 6.

--plant (discrete law) is the physical robot: realistic (default) errs like a real one
(wheel spread, backlash, friction, drag; firmware_model/plant_profile.py), ideal is exactly
what the firmware believes; --plant-seed picks the unit.

The pen starts on the path's first point with yaw --theta0.  Discrete law: max_error_mm is
the Hausdorff distance between the ink and the path (the larger of ink_to_plan_mm and
plan_to_ink_mm); ek_max_error_mm and rms_error_mm are the paper's e(k), the true pen at tick
k against the point commanded at tick k - 1.  Continuous law: max/rms_error_mm are
‖reference − true pen position‖ over the run.  Joint displacement is Θ = ∫ ‖(θ̇1, θ̇2)‖ dt.
"""

from __future__ import annotations

import argparse
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from firmware_model.plant_profile import DEFAULT_PLANT, add_plant_arguments
from host.commands.argtypes import number
from protocol.errors import ConfigError

PATH_NAMES = ("circle", "square")
LAWS = ("discrete", "continuous")
#: The paper's experiments: D = 50 mm at 50 mm/s (section 6).
DEFAULT_D_MM = 50.0
DEFAULT_SPEED_MM_S = 50.0


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("path", metavar="PATH", help="circle, square, or a plan file")
    parser.add_argument("--law", choices=LAWS, default="discrete", help="default: discrete")
    parser.add_argument(
        "--D", dest="D_mm", type=number(above=0), metavar="MM", help="pen offset D (mm)"
    )
    parser.add_argument(
        "--theta0",
        dest="theta0_deg",
        type=number(),
        default=0.0,
        metavar="DEG",
        help="initial yaw θ0 (degrees, default 0)",
    )
    parser.add_argument(
        "--k",
        type=number(above=0),
        metavar="GAIN",
        help="continuous law: gains k1 = k2 (1/s, default 20)",
    )
    parser.add_argument(
        "--speed-mm-s",
        dest="speed_mm_s",
        type=number(above=0),
        metavar="V",
        help="circle/square: pen speed (mm/s, default 50)",
    )
    parser.add_argument(
        "--delta-deg",
        type=number(),
        metavar="DEG",
        help="orientation estimate error δ = θ̂ − θ at the start (degrees, default 0)",
    )
    parser.add_argument(
        "--dt-ms",
        type=number(above=0),
        metavar="MS",
        help="continuous law: RK4 step (ms, default 1)",
    )
    parser.add_argument(
        "--float", dest="use_float", action="store_true", help="discrete law: float reference"
    )
    parser.add_argument("--profile", metavar="TOML", help="robot profile (default: the paper's)")
    parser.add_argument(
        "--robot",
        metavar="TOML",
        help="discrete law: robot settings the firmware is configured with, as `omnipen draw "
        "--robot` sends them (e.g. from `omnipen calibrate`); the physical robot is unchanged",
    )
    add_plant_arguments(parser)
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def run(args: argparse.Namespace) -> int:
    summary = simulate_path(
        args.path,
        law=args.law,
        D_mm=args.D_mm,
        theta0_deg=args.theta0_deg,
        k=args.k,
        speed_mm_s=args.speed_mm_s,
        delta_deg=args.delta_deg,
        dt_ms=args.dt_ms,
        use_float=args.use_float,
        profile_path=args.profile,
        plant=args.plant if args.law == "discrete" else None,
        plant_seed=args.plant_seed,
        robot_path=args.robot,
    )
    if args.json:
        print(json.dumps(summary, sort_keys=True))
    else:
        width = max(map(len, summary))
        for key, value in summary.items():
            print(f"{key:<{width}}  {value}")
    return 0


@dataclass(frozen=True)
class PathInput:
    """A path to track: the continuous-time curve, and its points and pen states every Tc."""

    name: str
    curve: Any  # firmware_model.continuous.Path
    xy: Any  # (N, 2) mm, one point per Tc
    pen_down: Any  # (N,) bool
    tc_s: float


def simulate_path(
    path: str,
    *,
    law: str = "discrete",
    D_mm: float | None = None,
    theta0_deg: float = 0.0,
    k: float | None = None,
    speed_mm_s: float | None = None,
    delta_deg: float | None = None,
    dt_ms: float | None = None,
    use_float: bool = False,
    profile_path: str | None = None,
    plant: str | None = DEFAULT_PLANT,
    plant_seed: int = 0,
    robot_path: str | None = None,
) -> dict[str, Any]:
    """Run one simulation and return the figures ``--json`` prints (ConfigError on bad input).

    ``plant`` (discrete law only; None there means ideal) is ``ideal``, ``realistic`` or a
    plant TOML file, ``plant_seed`` the unit."""
    if law not in LAWS:
        raise ConfigError(f"law must be one of {', '.join(LAWS)}, got {law!r}")
    if law == "discrete":
        for name, value in (("--k", k), ("--dt-ms", dt_ms)):
            if value is not None:
                raise ConfigError(f"{name} applies to --law continuous only")
    elif use_float:
        raise ConfigError("--float applies to --law discrete only (the continuous law is float)")
    elif robot_path:
        raise ConfigError("--robot applies to --law discrete only")
    profile = robot_profile(D_mm, profile_path)
    target = load_path(path, speed_mm_s, profile.tc_ms / 1000.0)
    summary: dict[str, Any] = {
        "path": path,
        "law": law,
        "D_mm": profile.d_mm,
        "theta0_deg": theta0_deg,
        "delta_deg": delta_deg or 0.0,
        "path_length_mm": target.curve.length,
    }
    if law == "continuous":
        summary.update(
            continuous_summary(target, profile, theta0_deg, k, delta_deg or 0.0, dt_ms or 1.0)
        )
    else:
        from firmware_model.plant_profile import IDEAL_PLANT, load_plant
        from firmware_model.sim import simulate
        from host.client.robot import load_robot_settings

        physical = IDEAL_PLANT if plant is None else load_plant(plant)
        firmware = load_robot_settings(robot_path).profile_changes() if robot_path else None
        summary["plant"] = physical.name
        summary["plant_seed"] = plant_seed
        res = simulate(
            reference_of(target),
            profile,
            fixed=not use_float,
            theta0=math.radians(theta0_deg),
            delta=math.radians(delta_deg or 0.0),
            plant=physical,
            seed=plant_seed,
            firmware=firmware,
        )
        summary.update(discrete_summary(res))
    return summary


def robot_profile(D_mm: float | None, profile_path: str | None = None) -> Any:
    """The paper's robot profile (or ``profile_path``'s), with D replaced if given."""
    from firmware_model.profile import DEFAULT_PROFILE, load_profile

    profile = DEFAULT_PROFILE if profile_path is None else load_profile(profile_path)
    return profile if D_mm is None else profile.replace(d_mm=D_mm)


def continuous_summary(
    target: PathInput,
    profile: Any,
    theta0_deg: float,
    k: float | None,
    delta_deg: float,
    dt_ms: float,
) -> dict[str, Any]:
    """Figures of the continuous law (eq. 8) along ``target.curve``."""
    from firmware_model import continuous

    gain = continuous.PAPER_K if k is None else k
    curve = target.curve
    res = continuous.simulate_continuous(
        curve,
        D_mm=profile.d_mm,
        theta0_rad=math.radians(theta0_deg),
        r_mm=profile.r_mm,
        L_mm=profile.l_mm,
        k=gain,
        delta=math.radians(delta_deg),
        dt=dt_ms / 1000.0,
    )
    out: dict[str, Any] = {
        "k": gain,
        "dt_ms": dt_ms,
        "integrator": "rk4-fixed-step",
        "duration_s": curve.duration,
        "joint_displacement_rad": float(res.joint_displacement_rad),
        "isotropic_displacement_rad": continuous.isotropic_displacement_rad(
            curve.length, profile.r_mm
        ),
        "max_error_mm": float(res.max_error_mm),
        "rms_error_mm": float(res.rms_error_mm),
        "max_abs_e1_mm": float(res.max_abs_error_xy_mm[0]),
        "max_abs_e2_mm": float(res.max_abs_error_xy_mm[1]),
        "final_yaw_deg": math.degrees(float(res.final_yaw_rad)),
    }
    if delta_deg:
        m = continuous.max_axis_speed_mm_s(curve)
        out["iss_bound_mm"] = continuous.iss_error_bound_mm(math.radians(delta_deg), m, gain)
    return out


def discrete_summary(res: Any) -> dict[str, Any]:
    """Figures of a :class:`firmware_model.sim.SimResult`.

    Θ here is the sum over Tc ticks of ‖(Δθ1, Δθ2)‖ of the true wheel angles.
    """
    import numpy as np

    if not res.done:
        raise ConfigError("the simulation did not finish (no EVENT done within the tick limit)")
    steps = np.diff(res.wheel_rad, axis=0)
    ink_to_plan, plan_to_ink = res.two_sided_mm()
    return {
        "fixed_point": res.fixed,
        "duration_s": float(res.t_s[-1] - res.t_s[0]),
        "ticks": len(res.t_s),
        "joint_displacement_rad": float(np.hypot(steps[:, 0], steps[:, 1]).sum()),
        "max_error_mm": max(ink_to_plan, plan_to_ink),
        "ink_to_plan_mm": ink_to_plan,
        "plan_to_ink_mm": plan_to_ink,
        "ek_max_error_mm": res.ek_max_mm,
        "rms_error_mm": res.rms_error_mm,
        "path_deviation_mm": res.path_deviation_mm(),
        "final_yaw_deg": math.degrees(float(res.true_yaw[-1])),
        "dmax_steps": res.dmax_steps,
        "clamp_steps": res.clamp_steps,
        "overflow_flags": res.overflow_flags,
        "ink_digest": res.ink_digest,
    }


def reference_of(target: PathInput) -> Any:
    """The per-Tc :class:`firmware_model.reference.Reference` of ``target``."""
    from firmware_model.reference import Reference

    return Reference.from_xy(target.xy, target.pen_down)


def load_path(path: str, speed_mm_s: float | None, tc_s: float) -> PathInput:
    """``circle``/``square`` at ``speed_mm_s`` (default 50), or a plan file (ConfigError if
    missing, unreadable, or made for another Tc)."""
    import numpy as np

    from firmware_model import continuous
    from host.planner.config import check_plan_points

    if speed_mm_s is not None and not (math.isfinite(speed_mm_s) and speed_mm_s > 0):
        raise ConfigError(f"--speed-mm-s must be > 0, got {speed_mm_s}")
    if path in PATH_NAMES:
        speed = speed_mm_s or DEFAULT_SPEED_MM_S
        curve = (
            continuous.circle(50.0, speed) if path == "circle" else continuous.square(100.0, speed)
        )
        check_plan_points(curve.duration / tc_s, tc_s)  # a speed near zero: before sampling
        xy = curve.sample(tc_s)
        return PathInput(path, curve, xy, np.ones(len(xy), bool), tc_s)
    if speed_mm_s is not None:
        raise ConfigError("--speed-mm-s applies to circle and square only (a plan has its timing)")
    from host.planner import load_plan

    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"PATH must be circle, square or a plan file; no such file: {path}")
    plan = load_plan(p)
    if len(plan.points_mm) < 2:
        raise ConfigError(f"{path}: the plan has fewer than two points")
    if not math.isclose(plan.tc_s, tc_s, rel_tol=1e-9):
        raise ConfigError(
            f"{path}: the plan is sampled every {plan.tc_s} s, the robot's Tc is {tc_s} s"
        )
    times = np.arange(len(plan.points_mm)) * plan.tc_s
    curve = continuous.timed_polyline(plan.points_mm, times)
    return PathInput(path, curve, np.array(plan.points_mm), np.array(plan.pen_down), plan.tc_s)
