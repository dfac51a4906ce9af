"""What fixed point costs: the fixed-point device against the float64 reference controller.

Two measures, both on the same plant (tools/fixed_vs_float.py prints them):

* **closed loop**: simulate the job twice, fixed and float, and take the largest distance
  between the two true pen positions, at every Tc tick and along the 1 ms path.  This includes
  how the loop amplifies a one-count difference (encoder quantisation makes the servo's
  residual at each tick jitter by a few counts), so it is compared with the same measure
  between two fixed-point runs that differ only in the encoders' initial phase
  (``noise_floor_um``), a difference no controller can see.
* **lockstep**: replay the float odometry and law on the fixed run's own encoder counts and
  reference points, so both controllers see identical inputs every tick.  The largest
  difference of the odometry pen estimates (``odometry_um``) and of the pen positions the two
  commands aim at (``command_um``, eq. 10 evaluated in float64 on each controller's estimate and
  wheel increments) is the cost of the arithmetic alone.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from firmware_model import ctrl_float
from firmware_model.ctrl_layout import CS_DT, CS_PX, CS_PY, CS_SIZE, CS_TH
from firmware_model.params import float_params
from firmware_model.plant import FP_COUNTS_PER_RAD, PS_PHASE1, PS_TH, new_plant_state, plant_params
from firmware_model.profile import DEFAULT_PROFILE, RobotProfile
from firmware_model.reference import Reference
from firmware_model.sim import SimResult, simulate


@dataclass(frozen=True)
class FixedFloatComparison:
    """Differences between the fixed-point device and the float reference, in µm."""

    closed_loop_tick_um: float
    closed_loop_path_um: float
    noise_floor_um: float
    odometry_um: float
    command_um: float
    fixed: SimResult
    float_: SimResult


def _max_dist_um(a: np.ndarray, b: np.ndarray) -> float:
    n = min(len(a), len(b))
    return float(np.hypot(*(a[:n] - b[:n]).T).max() * 1000.0) if n else 0.0


def _aim(
    p: RobotProfile, x: float, y: float, th: float, t1: float, t2: float
) -> tuple[float, float]:
    """Pen position a step aims at: eq. (10) from (x, y, θ) and wheel increments in counts."""
    k = 2.0 * math.pi / p.counts_per_wheel_rev
    ds = p.r_mm * (t1 + t2) * k / 2.0
    dom = p.r_mm * (t1 - t2) * k / (2.0 * p.l_mm)
    c, s = math.cos(th), math.sin(th)
    return (
        x + c * (p.d_mm + ds) - p.d_mm * math.cos(th + dom),
        y + s * (p.d_mm + ds) - p.d_mm * math.sin(th + dom),
    )


def lockstep(result: SimResult, theta_est0: float) -> tuple[float, float]:
    """``(odometry_um, command_um)`` of the float controller shadowing fixed run ``result``.

    ``theta_est0`` is the yaw the odometry was initialised with (θ0 + δ).
    """
    p = result.profile
    fp = plant_params(p)
    cp = float_params(p)
    ps = new_plant_state(result.seed)
    cs = np.zeros(CS_SIZE)

    def feed(counts: np.ndarray) -> None:
        for w in range(2):
            phase = ps[PS_PHASE1 + w]
            ps[3 * w + PS_TH] = (float(counts[w]) + 0.5 - phase) / fp[FP_COUNTS_PER_RAD]

    sx, sy = result.reference.x_mm[0], result.reference.y_mm[0]
    bam = round(theta_est0 / (2.0 * math.pi) * 2.0**32) & 0xFFFF_FFFF  # as SET_POSE carries it
    feed(np.zeros(2))
    ctrl_float.set_pose(
        cs, cp, ps, fp, round(sx * 1000) / 1000, round(sy * 1000) / 1000, bam * math.tau / 2**32
    )
    odo = 0.0
    cmd = 0.0
    for k in range(len(result.t_s)):
        feed(result.wheel_counts[k])
        ctrl = bool(result.control[k])
        tx, ty = result.ref_xy[k] if ctrl else (0.0, 0.0)
        ctrl_float.traj_tick(cs, cp, ps, fp, tx, ty, 1 if ctrl else 0)
        fx, fy, fth = cs[CS_PX], cs[CS_PY], cs[CS_TH]
        ex, ey = result.est_xy[k]
        odo = max(odo, math.hypot(fx - ex, fy - ey))
        if ctrl:
            a = _aim(p, fx, fy, fth, cs[CS_DT], cs[CS_DT + 1])
            b = _aim(p, ex, ey, result.est_yaw[k], *result.dtheta[k])
            cmd = max(cmd, math.hypot(a[0] - b[0], a[1] - b[1]))
    return odo * 1000.0, cmd * 1000.0


def compare(
    reference: Reference,
    profile: RobotProfile = DEFAULT_PROFILE,
    *,
    theta0: float = 0.0,
    delta: float = 0.0,
    seed: int = 0,
    floor_seed: int = 1,
) -> FixedFloatComparison:
    """Both measures of the module docstring for one reference."""
    fx = simulate(reference, profile, fixed=True, seed=seed, theta0=theta0, delta=delta)
    fl = simulate(reference, profile, fixed=False, seed=seed, theta0=theta0, delta=delta)
    other = simulate(reference, profile, fixed=True, seed=floor_seed, theta0=theta0, delta=delta)
    odo, cmd = lockstep(fx, theta0 + delta)
    return FixedFloatComparison(
        closed_loop_tick_um=_max_dist_um(fx.true_xy, fl.true_xy),
        closed_loop_path_um=_max_dist_um(fx.path_xy, fl.path_xy),
        noise_floor_um=_max_dist_um(fx.true_xy, other.true_xy),
        odometry_um=odo,
        command_um=cmd,
        fixed=fx,
        float_=fl,
    )
