"""Odometry calibration of the pen robot: UMBmark (Borenstein & Feng 1996), adapted.

UMBmark drives a square of side S with 90° turns on the spot, n times clockwise and n times
counter-clockwise, and measures where the robot ends against where it started.  The pen robot
tracks its pen, not its axle, but the pen patterns of :func:`square_pattern` make the *axle*
drive exactly UMBmark's square: on a leg the pen moves along the heading (the law of eqs.
11-13 then gives ΔΩ = 0, so the axle moves with it), and at a corner the pen follows an arc of
radius D about the axle (ΔS = 0: the robot turns on the spot).  The robot starts with yaw 0,
so x is along its initial heading and y to its left.

What is measured is the pen's return error.  With the pen at -D along the heading, a final
yaw error Δθ moves the pen by -D Δθ along y only, so the x errors are those of the axle and
UMBmark's formulas, which use x only, hold unchanged.  The y errors carry the same two
unknowns with a longer lever (see :func:`umbmark`), and unlike x they are nearly blind to
gearbox backlash, which shifts x by ~0.4 mm per run in both directions and would be read as
a wheel-base error; so by default α and β are the least-squares fit of all four centroid
coordinates, which reduces to Borenstein & Feng's x formulas when y is left out.

Borenstein & Feng (1996), "Measurement and correction of systematic odometry errors in mobile
robots", IEEE Trans. Robotics and Automation 12(6), section 5:

* α = (x_cw + x_ccw) / (-4 L)  (rad; turn error, type A)
* β = (x_cw - x_ccw) / (-4 L)  (rad; curvature of a straight leg, type B)
* R = (L / 2) / sin(β / 2),  E_d = (R + b/2) / (R - b/2),  E_b = (π/2) / (π/2 - α)
* corrected wheel diameters D_L = 2 / (E_d + 1) · D_a,  D_R = 2 / (1/E_d + 1) · D_a
  (their mean stays D_a), corrected wheel base b_actual = E_b · b_nominal
* E_max,syst = max(|centroid of the cw errors|, |centroid of the ccw errors|)

where L is the side (here ``size_mm``), b = 2 L_robot the wheel distance, x_cw, x_ccw the
x centroids of the return errors.  The derivation of these signs in this frame (start
heading +x, counter-clockwise = turning left) is in tests/client/test_calibration.py, which
checks the formulas against a kinematic robot with known errors.

UMBmark cannot see the common scale of both radii (it scales the square, and is absorbed
into E_b); the pen offset D, invisible to it too, is estimated from a second pattern
(:func:`half_turn_pattern`): a half turn on the spot with the pen down, whose ends lie 2 D
apart once the turn is right.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

Errors = Sequence[tuple[float, float]]


def _arc_points(
    centre: NDArray[np.float64], radius: float, a0: float, a1: float, step_mm: float
) -> NDArray[np.float64]:
    n = max(1, math.ceil(abs(a1 - a0) * radius / step_mm))
    a = a0 + (a1 - a0) * np.arange(1, n + 1) / n
    return centre + radius * np.c_[np.cos(a), np.sin(a)]


#: Gearbox backlash would bias both patterns; each move that matters is therefore preceded
#: and followed by motion in the same sense, so the wheels' dead bands are taken up:
#: a pen-up lead-in of LEAD_IN_MM along x before the square, a pen-down lead-out of
#: LEAD_OUT_MM along x after its last turn (the wheel that reversed for that turn reverses
#: again; else its whole band stays as a final yaw error, D times it at the pen), and a
#: pen-up PRE_TURN_RAD on the spot before the half turn.
LEAD_IN_MM = 5.0
LEAD_OUT_MM = 5.0
PRE_TURN_RAD = math.radians(10.0)


class Pattern(NamedTuple):
    """Pen points, one per Tc, and their pen states."""

    xy: NDArray[np.float64]
    pen_down: NDArray[np.bool_]


def _with_lead(up: list[NDArray[np.float64]], down: NDArray[np.float64]) -> Pattern:
    xy = np.vstack([*up, down]) if up else down
    pen = np.r_[np.zeros(sum(len(u) for u in up), bool), np.ones(len(down), bool)]
    return Pattern(xy, pen)


def square_pattern(size_mm: float, d_mm: float, clockwise: bool, step_mm: float) -> Pattern:
    """Pen points (one per Tc, ``step_mm`` apart) that drive the axle around UMBmark's
    square of side ``size_mm``: pen up from (-LEAD_IN_MM, 0) with yaw 0, pen at -D, down
    at the origin, around and back to the origin, on by :data:`LEAD_OUT_MM` along x."""
    turn = -math.pi / 2 if clockwise else math.pi / 2
    pen = np.zeros(2)
    yaw = 0.0
    pts = [pen.copy()]
    for _ in range(4):
        heading = np.array([math.cos(yaw), math.sin(yaw)])
        n = max(1, math.ceil(size_mm / step_mm))
        leg = pen + size_mm * heading * (np.arange(1, n + 1) / n)[:, None]
        pts.extend(leg)
        pen = leg[-1]
        axle = pen + d_mm * heading
        # The pen sits at angle yaw + π about the axle; the turn sweeps it by ``turn``.
        arc = _arc_points(axle, d_mm, yaw + math.pi, yaw + math.pi + turn, step_mm)
        pts.extend(arc)
        yaw += turn
        pen = axle - d_mm * np.array([math.cos(yaw), math.sin(yaw)])
        pts[-1] = pen
    pts[-1] = np.zeros(2)  # exactly back at the start (removes rounding)
    n = max(1, math.ceil(LEAD_OUT_MM / step_mm))
    pts.extend(np.c_[LEAD_OUT_MM * np.arange(1, n + 1) / n, np.zeros(n)])
    n = max(1, math.ceil(LEAD_IN_MM / step_mm))
    lead = np.c_[LEAD_IN_MM * (np.arange(n) / n - 1.0), np.zeros(n)]
    return _with_lead([lead], np.array(pts))


def half_turn_pattern(d_mm: float, step_mm: float) -> Pattern:
    """A half turn on the spot (counter-clockwise) about the axle at (D, 0): pen up from the
    origin (yaw 0) through PRE_TURN_RAD, then pen down through another π."""
    axle = np.array([d_mm, 0.0])
    a0 = math.pi + PRE_TURN_RAD
    pre = _arc_points(axle, d_mm, math.pi, a0, step_mm)
    down = _arc_points(axle, d_mm, a0, a0 + math.pi, step_mm)
    return _with_lead([np.zeros((1, 2)), pre[:-1]], np.vstack([pre[-1:], down]))


@dataclass(frozen=True)
class UMBmark:
    """The outcome of one UMBmark evaluation (lengths in mm, angles in rad)."""

    centroid_cw: tuple[float, float]
    centroid_ccw: tuple[float, float]
    alpha_rad: float
    beta_rad: float
    ed: float  # E_d: wheel 1 (right) diameter / wheel 2 (left)
    eb: float  # E_b: actual / nominal wheel base

    @property
    def e_max_syst_mm(self) -> float:
        """UMBmark's E_max,syst: the farther of the two centroids from the start."""
        return max(math.hypot(*self.centroid_cw), math.hypot(*self.centroid_ccw))


def _centroid(errors: Errors) -> tuple[float, float]:
    if not errors:
        raise ValueError("UMBmark needs at least one run per direction")
    a = np.asarray(errors, np.float64)
    return float(a[:, 0].mean()), float(a[:, 1].mean())


def umbmark(
    cw: Errors,
    ccw: Errors,
    size_mm: float,
    wheel_base_mm: float,
    *,
    d_mm: float | None = None,
    lead_out_mm: float = LEAD_OUT_MM,
) -> UMBmark:
    """Borenstein & Feng's formulas (module docstring) for return errors (x, y) in mm.

    ``d_mm=None``: α and β from x only, exactly the published formulas.  Else, to first
    order in u = α + β and v = β - α (tests/client/test_calibration.py derives the signs)::

        x_cw = -2 S u    y_cw = -K u    x_ccw = 2 S v    y_ccw = -K v,   K = 2 S + 4 D - 4 e

    (the axle's error, the pen's -D Δθ with Δθ = 4u or 4v, and the lead-out e turned by Δθ),
    and u, v are their least-squares solution.
    """
    c_cw, c_ccw = _centroid(cw), _centroid(ccw)
    s = size_mm
    if d_mm is None:
        alpha = (c_cw[0] + c_ccw[0]) / (-4.0 * s)
        beta = (c_cw[0] - c_ccw[0]) / (-4.0 * s)
    else:
        k = 2.0 * s + 4.0 * d_mm - 4.0 * lead_out_mm
        norm = 4.0 * s * s + k * k
        u = -(2.0 * s * c_cw[0] + k * c_cw[1]) / norm
        v = (2.0 * s * c_ccw[0] - k * c_ccw[1]) / norm
        alpha, beta = (u - v) / 2.0, (u + v) / 2.0
    if abs(beta) < 1e-12:
        ed = 1.0
    else:
        radius = (size_mm / 2.0) / math.sin(beta / 2.0)
        ed = (radius + wheel_base_mm / 2.0) / (radius - wheel_base_mm / 2.0)
    eb = (math.pi / 2.0) / (math.pi / 2.0 - alpha)
    return UMBmark(c_cw, c_ccw, alpha, beta, ed, eb)


@dataclass(frozen=True)
class Geometry:
    """Wheel radii (1 = right), half wheel distance L and pen offset D, mm."""

    r1_mm: float
    r2_mm: float
    l_mm: float
    d_mm: float

    def corrected(self, result: UMBmark) -> Geometry:
        """This geometry with UMBmark's corrections applied on top (the corrections are
        relative to what the odometry used during the runs)."""
        c_left = 2.0 / (result.ed + 1.0)
        c_right = 2.0 / (1.0 / result.ed + 1.0)
        return Geometry(self.r1_mm * c_right, self.r2_mm * c_left, self.l_mm * result.eb, self.d_mm)


def pen_offset_from_half_turn(chord_mm: float) -> float:
    """D from the distance between the two ends of :func:`half_turn_pattern`'s ink."""
    return chord_mm / 2.0
