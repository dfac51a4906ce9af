"""Float64 model of the paper's *continuous-time* tracking law (eq. 8), for analysis only.

This module is **outside the fixed-point datapath**: the device runs the discrete law of
eqs. 10–13 (see :mod:`firmware_model.sim`).  It integrates the closed loop of eqs. 1–8 to
reproduce the simulations of section 6 (Figs. 5 and 6: joint displacement against initial yaw)
and the error bound of section 3.1, with the reference paths both laws share.

Closed loop, per batch element (pen ``p = (x, y)``, yaw ``θ``, wheel angles ``θ1, θ2``)::

    u      = ṗ_r(t) + K (p_r(t) − p)               eq. 8, K = diag(k1, k2)
    θ̇_w    = J⁻¹(θ + δ(t)) u                       eq. 7 at the estimated yaw θ̂ = θ + δ
    ṗ      = J(θ) θ̇_w                              eqs. 5–6, the true kinematics
    θ̇      = r (θ̇1 − θ̇2) / (2L)                    eqs. 1–2
    Θ̇      = ‖θ̇_w‖                                 joint displacement, section 6

Integrator: classical fixed-step RK4 with step ``h ≤ dt`` (default 1 ms).  Each smooth piece of
the reference (a square's side, a circle) is integrated on its own with a step that divides it
exactly, so no step straddles a velocity discontinuity.  ``Θ`` is the sixth state, so it gets
the same fourth-order accuracy.  Everything is vectorised over a batch of ``(D, θ0)`` values.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

#: Wheel radius r and half wheel distance L of the paper's robot (section 6), in mm.
PAPER_R_MM = 56.25
PAPER_L_MM = 12.25
#: Proportional gains of the paper's simulations (section 6), in 1/s.
PAPER_K = 20.0

FloatArray = NDArray[np.float64]
Delta = float | Callable[[float], float]


class Segment(ABC):
    """One smooth piece of a reference trajectory, defined on ``[t0, t1]``."""

    t0: float
    t1: float

    @abstractmethod
    def position(self, t: FloatArray) -> FloatArray:
        """Reference pen position (mm) at times ``t`` (s); shape ``t.shape + (2,)``."""

    @abstractmethod
    def velocity(self, t: FloatArray) -> FloatArray:
        """Reference pen velocity (mm/s) at times ``t``; shape ``t.shape + (2,)``."""

    @property
    @abstractmethod
    def length(self) -> float:
        """Arc length of the piece (mm)."""


@dataclass(frozen=True)
class Line(Segment):
    """Constant-velocity motion from ``p0`` at ``t0`` to ``p1`` at ``t1``."""

    p0: tuple[float, float]
    p1: tuple[float, float]
    t0: float
    t1: float

    def _v(self) -> FloatArray:
        return (np.asarray(self.p1) - np.asarray(self.p0)) / (self.t1 - self.t0)

    def position(self, t: FloatArray) -> FloatArray:
        s = np.asarray(t, dtype=np.float64)[..., None] - self.t0
        return np.asarray(self.p0) + s * self._v()

    def velocity(self, t: FloatArray) -> FloatArray:
        return np.broadcast_to(self._v(), (*np.shape(t), 2)).copy()

    @property
    def length(self) -> float:
        return math.dist(self.p0, self.p1)


@dataclass(frozen=True)
class Arc(Segment):
    """Uniform circular motion ``c + R (cos(φ0 + ωτ), sin(φ0 + ωτ))``, ``τ = t − t0``."""

    center: tuple[float, float]
    radius: float
    phase0: float
    omega: float
    t0: float
    t1: float

    def _phase(self, t: FloatArray) -> FloatArray:
        return self.phase0 + self.omega * (np.asarray(t, dtype=np.float64) - self.t0)

    def position(self, t: FloatArray) -> FloatArray:
        a = self._phase(t)
        return np.asarray(self.center) + self.radius * np.stack([np.cos(a), np.sin(a)], axis=-1)

    def velocity(self, t: FloatArray) -> FloatArray:
        a = self._phase(t)
        return self.radius * self.omega * np.stack([-np.sin(a), np.cos(a)], axis=-1)

    @property
    def length(self) -> float:
        return abs(self.radius * self.omega) * (self.t1 - self.t0)


@dataclass(frozen=True)
class Path:
    """A reference trajectory: consecutive smooth segments, starting at ``t = 0``."""

    segments: tuple[Segment, ...]

    def __post_init__(self) -> None:
        if not self.segments:
            raise ValueError("a path needs at least one segment")
        if self.segments[0].t0 != 0.0:
            raise ValueError("a path starts at t = 0")
        for a, b in zip(self.segments, self.segments[1:], strict=False):
            if a.t1 != b.t0:
                raise ValueError("path segments must be contiguous in time")
        for seg in self.segments:
            if not seg.t1 > seg.t0:
                raise ValueError("every segment needs a positive duration")

    @property
    def duration(self) -> float:
        """Total duration (s)."""
        return self.segments[-1].t1

    @property
    def length(self) -> float:
        """Total arc length S (mm)."""
        return math.fsum(s.length for s in self.segments)

    def position(self, t: ArrayLike) -> FloatArray:
        """Reference position at times ``t``, clamped to ``[0, duration]``."""
        return self._at(t, "position")

    def _at(self, t: ArrayLike, what: str) -> FloatArray:
        tt = np.clip(np.asarray(t, dtype=np.float64), 0.0, self.duration)
        starts = np.array([s.t0 for s in self.segments])
        which = np.clip(np.searchsorted(starts, tt, side="right") - 1, 0, len(self.segments) - 1)
        out = np.empty((*tt.shape, 2))
        for i, seg in enumerate(self.segments):
            mask = which == i
            if np.any(mask):
                out[mask] = getattr(seg, what)(tt[mask])
        return out

    def velocity(self, t: ArrayLike) -> FloatArray:
        """Reference velocity at times ``t`` (right-continuous at segment joins)."""
        return self._at(t, "velocity")

    def sample(self, period_s: float) -> FloatArray:
        """Reference positions at ``t = 0, T, 2T, …`` up to and including the end, ``(N, 2)``."""
        n = math.ceil(self.duration / period_s - 1e-9)
        t = np.minimum(np.arange(n + 1) * period_s, self.duration)
        return self.position(t)


def circle(radius_mm: float = 50.0, speed_mm_s: float = 50.0) -> Path:
    """Section 6's circle ``(R cos ωt, R sin ωt)``, one turn at constant speed.

    The paper prints ``y_r = R cos ωt``, a typo: that is a line segment, not a circle of length
    ``2πR``.
    """
    _positive(radius_mm=radius_mm, speed_mm_s=speed_mm_s)
    omega = speed_mm_s / radius_mm
    return Path((Arc((0.0, 0.0), radius_mm, 0.0, omega, 0.0, 2.0 * math.pi / omega),))


def square(side_mm: float = 100.0, speed_mm_s: float = 50.0) -> Path:
    """Section 6's square, counter-clockwise from the origin corner, at constant speed."""
    _positive(side_mm=side_mm, speed_mm_s=speed_mm_s)
    corners = [(0.0, 0.0), (side_mm, 0.0), (side_mm, side_mm), (0.0, side_mm), (0.0, 0.0)]
    return polyline(corners, speed_mm_s)


def polyline(points: ArrayLike, speed_mm_s: float) -> Path:
    """Constant-speed motion along the vertices ``points`` (``(N, 2)``, mm); zero-length
    edges are dropped."""
    _positive(speed_mm_s=speed_mm_s)
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 2:
        raise ValueError("points must have shape (N, 2) with N >= 2")
    keep = np.concatenate([[True], np.hypot(*np.diff(pts, axis=0).T) > 0.0])
    pts = pts[keep]
    if len(pts) < 2:
        raise ValueError("the polyline has zero length")
    times = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(pts, axis=0).T))]) / speed_mm_s
    return timed_polyline(pts, times)


def timed_polyline(points: ArrayLike, times_s: ArrayLike) -> Path:
    """Piecewise-linear motion through ``points[i]`` at ``times_s[i]`` (strictly increasing,
    starting at 0), e.g. a plan's per-tick reference sampled every ``Tc``."""
    pts = np.asarray(points, dtype=np.float64)
    ts = np.asarray(times_s, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 2 or ts.shape != (len(pts),):
        raise ValueError("need (N, 2) points with N >= 2 and N matching times")
    segs = tuple(
        Line(
            (float(a[0]), float(a[1])),
            (float(b[0]), float(b[1])),
            float(t0),
            float(t1),
        )
        for a, b, t0, t1 in zip(pts[:-1], pts[1:], ts[:-1], ts[1:], strict=True)
    )
    return Path(segs)


def _positive(**values: float) -> None:
    for name, v in values.items():
        if not (math.isfinite(v) and v > 0.0):
            raise ValueError(f"{name} must be a positive finite number, got {v!r}")


@dataclass(frozen=True)
class ContinuousResult:
    """Outcome of :func:`simulate_continuous`; arrays have the broadcast batch shape ``B``.

    ``trace_*`` are filled only with ``record=True``: one row per RK4 step end, plus ``t = 0``.
    """

    joint_displacement_rad: FloatArray  # Θ = ∫ ‖θ̇_w‖ dt, shape B
    max_error_mm: FloatArray  # max over step ends of ‖p_r − p‖, shape B
    rms_error_mm: FloatArray  # sqrt(∫ ‖p_r − p‖² dt / T), right-endpoint rule, shape B
    max_abs_error_xy_mm: FloatArray  # max over step ends of (|e1|, |e2|), shape B + (2,)
    final_yaw_rad: FloatArray  # θ(T), unwrapped, shape B
    duration_s: float
    path_length_mm: float
    trace_t: FloatArray | None = None  # (M,)
    trace_ref: FloatArray | None = None  # (M, 2)
    trace_pen: FloatArray | None = None  # (M,) + B + (2,)
    trace_yaw: FloatArray | None = None  # (M,) + B
    trace_wheels: FloatArray | None = None  # (M,) + B + (2,)


def inverse_jacobian_rates(
    u: FloatArray, yaw: FloatArray, rho: FloatArray, r_mm: float
) -> FloatArray:
    """Wheel rates ``J⁻¹(yaw) u`` of eq. 7; ``u`` is ``(..., 2)`` in mm/s, result in rad/s."""
    c, s = np.cos(yaw), np.sin(yaw)
    ux, uy = u[..., 0], u[..., 1]
    w1 = ((c + s / rho) * ux + (s - c / rho) * uy) / r_mm
    w2 = ((c - s / rho) * ux + (s + c / rho) * uy) / r_mm
    return np.stack([w1, w2], axis=-1)


def jacobian_velocity(w: FloatArray, yaw: FloatArray, rho: FloatArray, r_mm: float) -> FloatArray:
    """Pen velocity ``J(yaw) θ̇_w`` of eq. 6; ``w`` is ``(..., 2)`` in rad/s, result in mm/s."""
    c, s = np.cos(yaw), np.sin(yaw)
    w1, w2 = w[..., 0], w[..., 1]
    vx = 0.5 * r_mm * ((c + rho * s) * w1 + (c - rho * s) * w2)
    vy = 0.5 * r_mm * ((s - rho * c) * w1 + (s + rho * c) * w2)
    return np.stack([vx, vy], axis=-1)


def _gains_and_batch(
    k: float | Sequence[float], D_mm: ArrayLike, theta0_rad: ArrayLike
) -> tuple[float, float, FloatArray, FloatArray]:
    """Validated gains and the broadcast ``(D, θ0)`` batch."""
    k1, k2 = (float(k), float(k)) if isinstance(k, int | float) else (float(k[0]), float(k[1]))
    _positive(k1=k1, k2=k2)
    D, th0 = np.broadcast_arrays(
        np.asarray(D_mm, dtype=np.float64), np.asarray(theta0_rad, dtype=np.float64)
    )
    if not np.all(np.isfinite(D) & (D > 0.0)):
        raise ValueError("D_mm must be positive and finite (the law needs ρ = D/L > 0)")
    if not np.all(np.isfinite(th0)):
        raise ValueError("theta0_rad must be finite")
    return k1, k2, D, th0


def simulate_continuous(
    path: Path,
    *,
    D_mm: ArrayLike,
    theta0_rad: ArrayLike,
    r_mm: float = PAPER_R_MM,
    L_mm: float = PAPER_L_MM,
    k: float | Sequence[float] = PAPER_K,
    delta: Delta = 0.0,
    initial_offset_mm: tuple[float, float] = (0.0, 0.0),
    dt: float = 1e-3,
    record: bool = False,
    engine: Literal["auto", "numpy"] = "auto",
) -> ContinuousResult:
    """Integrate the closed loop of eq. 8 along ``path`` for every ``(D, θ0)`` in the batch.

    ``D_mm`` and ``theta0_rad`` broadcast against each other.  The pen starts at the path's
    first point plus ``initial_offset_mm``; ``delta`` is the orientation-estimate error
    ``θ̂ − θ`` (rad), a constant or a function of time.  ``engine="auto"`` runs the compiled
    integrator where it applies (lines and arcs, a constant ``delta``, no ``record``) and the
    vectorised numpy one otherwise; ``"numpy"`` always runs the latter, the reference the
    compiled one is tested against bit for bit.
    """
    if engine not in ("auto", "numpy"):
        raise ValueError(f"engine must be 'auto' or 'numpy', got {engine!r}")
    _positive(r_mm=r_mm, L_mm=L_mm, dt=dt)
    k1, k2, D, th0 = _gains_and_batch(k, D_mm, theta0_rad)
    lines_and_arcs = all(isinstance(g, Line | Arc) for g in path.segments)
    if engine == "auto" and not record and not callable(delta) and lines_and_arcs:
        params = (k1, k2, r_mm, L_mm, float(delta))
        return _simulate_compiled(path, D, th0, params, initial_offset_mm, dt)
    rho = D / L_mm
    batch = D.shape
    delta_of = delta if callable(delta) else _constant(float(delta))
    gains = np.array([k1, k2])

    def deriv(seg: Segment, t: float, st: FloatArray) -> FloatArray:
        ref_p = seg.position(np.array(t))
        ref_v = seg.velocity(np.array(t))
        pen, yaw = st[..., 0:2], st[..., 2]
        u = ref_v + gains * (ref_p - pen)  # eq. 8
        w = inverse_jacobian_rates(u, yaw + delta_of(t), rho, r_mm)
        out = np.empty_like(st)
        out[..., 0:2] = jacobian_velocity(w, yaw, rho, r_mm)
        out[..., 2] = r_mm * (w[..., 0] - w[..., 1]) / (2.0 * L_mm)
        out[..., 3:5] = w
        out[..., 5] = np.hypot(w[..., 0], w[..., 1])
        return out

    # state: x, y, θ, θ1, θ2, Θ
    state = np.zeros((*batch, 6))
    start = path.segments[0].position(np.array(0.0))
    state[..., 0:2] = start + np.asarray(initial_offset_mm, dtype=np.float64)
    state[..., 2] = th0

    def err_of(st: FloatArray, seg: Segment, t: float) -> FloatArray:
        return seg.position(np.array(t)) - st[..., 0:2]

    e0 = err_of(state, path.segments[0], 0.0)
    max_err = np.hypot(e0[..., 0], e0[..., 1])
    max_xy = np.abs(e0)
    sq_int = np.zeros(batch)
    traces: list[tuple[float, FloatArray, FloatArray]] = []
    if record:
        traces.append((0.0, start.copy(), state.copy()))

    for seg in path.segments:
        n = max(1, math.ceil((seg.t1 - seg.t0) / dt - 1e-9))
        h = (seg.t1 - seg.t0) / n
        for i in range(n):
            t = seg.t0 + i * h
            k_1 = deriv(seg, t, state)
            k_2 = deriv(seg, t + 0.5 * h, state + 0.5 * h * k_1)
            k_3 = deriv(seg, t + 0.5 * h, state + 0.5 * h * k_2)
            k_4 = deriv(seg, t + h, state + h * k_3)
            state = state + (h / 6.0) * (k_1 + 2.0 * k_2 + 2.0 * k_3 + k_4)
            t_end = seg.t0 + (i + 1) * h
            e = err_of(state, seg, t_end)
            en = np.hypot(e[..., 0], e[..., 1])
            max_err = np.maximum(max_err, en)
            max_xy = np.maximum(max_xy, np.abs(e))
            sq_int = sq_int + en * en * h
            if record:
                traces.append((t_end, seg.position(np.array(t_end)), state.copy()))

    result = ContinuousResult(
        joint_displacement_rad=state[..., 5].copy(),
        max_error_mm=max_err,
        rms_error_mm=np.sqrt(sq_int / path.duration),
        max_abs_error_xy_mm=max_xy,
        final_yaw_rad=state[..., 2].copy(),
        duration_s=path.duration,
        path_length_mm=path.length,
    )
    if not record:
        return result
    st = np.stack([s for _, _, s in traces])
    return ContinuousResult(
        **{
            **result.__dict__,
            "trace_t": np.array([t for t, _, _ in traces]),
            "trace_ref": np.stack([p for _, p, _ in traces]),
            "trace_pen": st[..., 0:2],
            "trace_yaw": st[..., 2],
            "trace_wheels": st[..., 3:5],
        }
    )


def _constant(value: float) -> Callable[[float], float]:
    def f(_t: float) -> float:
        return value

    return f


def isotropic_displacement_rad(path_length_mm: float, r_mm: float = PAPER_R_MM) -> float:
    """``Θ = √2 S / r``: the joint displacement at ρ = 1 with the pen on the path (section 6)."""
    return math.sqrt(2.0) * path_length_mm / r_mm


def max_axis_speed_mm_s(path: Path, period_s: float = 1e-3) -> float:
    """``m = max(|ẋ_r|, |ẏ_r|)`` of section 3.1, sampled every ``period_s`` and at the joins."""
    t = np.concatenate([np.arange(0.0, path.duration, period_s), [s.t0 for s in path.segments]])
    return float(np.abs(path.velocity(t)).max())


def iss_error_bound_mm(delta_rad: float, m_mm_s: float, k: float) -> float:
    """Section 3.1's approximate bound ``|e_i| ≤ δ m / k_i`` on the tracking error (mm)."""
    return abs(delta_rad) * m_mm_s / k


# ---- the compiled integrator ---------------------------------------------------------------------
# The same RK4, operation for operation, as simulate_continuous's numpy integrator, one batch
# element at a time; reference segments are rows of a table: kind (0 line, 1 arc), t0, t1 and
# 5 parameters (line: p0, v; arc: centre, R, φ0, ω).

_LINE, _ARC = 0.0, 1.0


def _segment_table(path: Path) -> FloatArray:
    rows = []
    for g in path.segments:
        if isinstance(g, Line):
            v = g._v()
            rows.append([_LINE, g.t0, g.t1, g.p0[0], g.p0[1], v[0], v[1], 0.0])
        else:
            assert isinstance(g, Arc)
            rows.append([_ARC, g.t0, g.t1, *g.center, g.radius, g.phase0, g.omega])
    return np.array(rows, dtype=np.float64)


@njit(cache=True)
def _ref(seg: FloatArray, t: float) -> tuple[float, float, float, float]:
    """Reference position and velocity of one segment row at ``t``."""
    if seg[0] == _LINE:
        s = t - seg[1]
        return seg[3] + s * seg[5], seg[4] + s * seg[6], seg[5], seg[6]
    a = seg[6] + seg[7] * (t - seg[1])
    rw = seg[5] * seg[7]
    return (
        seg[3] + seg[5] * math.cos(a),
        seg[4] + seg[5] * math.sin(a),
        rw * -math.sin(a),
        rw * math.cos(a),
    )


@njit(cache=True)
def _deriv(
    seg: FloatArray, t: float, st: FloatArray, out: FloatArray, rho: float, p: FloatArray
) -> None:
    """``out = f(t, st)`` of the closed loop (module doc); ``p`` = k1, k2, r, L, δ."""
    k1, k2, r, big_l, delta = p[0], p[1], p[2], p[3], p[4]
    rpx, rpy, rvx, rvy = _ref(seg, t)
    ux = rvx + k1 * (rpx - st[0])  # eq. 8
    uy = rvy + k2 * (rpy - st[1])
    c, s = math.cos(st[2]), math.sin(st[2])
    ch, sh = (c, s) if delta == 0.0 else (math.cos(st[2] + delta), math.sin(st[2] + delta))
    w1 = ((ch + sh / rho) * ux + (sh - ch / rho) * uy) / r  # eq. 7
    w2 = ((ch - sh / rho) * ux + (sh + ch / rho) * uy) / r
    out[0] = 0.5 * r * ((c + rho * s) * w1 + (c - rho * s) * w2)  # eq. 6
    out[1] = 0.5 * r * ((s - rho * c) * w1 + (s + rho * c) * w2)
    out[2] = r * (w1 - w2) / (2.0 * big_l)
    out[3] = w1
    out[4] = w2
    out[5] = math.hypot(w1, w2)


@njit(cache=True)
def _rk4_batch(
    segs: FloatArray, state0: FloatArray, rho: FloatArray, p: FloatArray, dt: float
) -> FloatArray:
    """Integrate every row of ``state0`` (x, y, θ, θ1, θ2, Θ); returns per row the final
    state, max ‖e‖, max |e1|, max |e2| and ∫‖e‖² dt (columns 0–5, 6, 7, 8, 9)."""
    nb = state0.shape[0]
    res = np.zeros((nb, 10))
    k_1, k_2, k_3, k_4, tmp = np.empty(6), np.empty(6), np.empty(6), np.empty(6), np.empty(6)
    for b in range(nb):
        st = state0[b].copy()
        rx, ry, _, _ = _ref(segs[0], 0.0)
        ex, ey = rx - st[0], ry - st[1]
        max_e, max_x, max_y, sq = math.hypot(ex, ey), abs(ex), abs(ey), 0.0
        for j in range(segs.shape[0]):
            seg = segs[j]
            n = max(1, math.ceil((seg[2] - seg[1]) / dt - 1e-9))
            h = (seg[2] - seg[1]) / n
            for i in range(n):
                t = seg[1] + i * h
                _deriv(seg, t, st, k_1, rho[b], p)
                for q in range(6):
                    tmp[q] = st[q] + 0.5 * h * k_1[q]
                _deriv(seg, t + 0.5 * h, tmp, k_2, rho[b], p)
                for q in range(6):
                    tmp[q] = st[q] + 0.5 * h * k_2[q]
                _deriv(seg, t + 0.5 * h, tmp, k_3, rho[b], p)
                for q in range(6):
                    tmp[q] = st[q] + h * k_3[q]
                _deriv(seg, t + h, tmp, k_4, rho[b], p)
                for q in range(6):
                    st[q] = st[q] + (h / 6.0) * (k_1[q] + 2.0 * k_2[q] + 2.0 * k_3[q] + k_4[q])
                rx, ry, _, _ = _ref(seg, seg[1] + (i + 1) * h)
                ex, ey = rx - st[0], ry - st[1]
                en = math.hypot(ex, ey)
                max_e, max_x, max_y = max(max_e, en), max(max_x, abs(ex)), max(max_y, abs(ey))
                sq = sq + en * en * h
        res[b, 0:6] = st
        res[b, 6], res[b, 7], res[b, 8], res[b, 9] = max_e, max_x, max_y, sq
    return res


def _simulate_compiled(
    path: Path,
    D: FloatArray,
    th0: FloatArray,
    params: tuple[float, float, float, float, float],
    initial_offset_mm: tuple[float, float],
    dt: float,
) -> ContinuousResult:
    """:func:`simulate_continuous` through :func:`_rk4_batch` on the validated batch;
    ``params`` is k1, k2, r, L, δ."""
    batch = D.shape
    state = np.zeros((D.size, 6))
    start = path.segments[0].position(np.array(0.0))
    state[:, 0:2] = start + np.asarray(initial_offset_mm, dtype=np.float64)
    state[:, 2] = th0.ravel()
    out = _rk4_batch(_segment_table(path), state, (D / params[3]).ravel(), np.array(params), dt)
    return ContinuousResult(
        joint_displacement_rad=out[:, 5].reshape(batch),
        max_error_mm=out[:, 6].reshape(batch),
        rms_error_mm=np.sqrt(out[:, 9] / path.duration).reshape(batch),
        max_abs_error_xy_mm=out[:, 7:9].reshape((*batch, 2)),
        final_yaw_rad=out[:, 2].reshape(batch),
        duration_s=path.duration,
        path_length_mm=path.length,
    )
