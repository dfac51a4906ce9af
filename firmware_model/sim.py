"""Headless simulation: run a reference trajectory through the device core and plant in-process.

No protocol, no pty: :func:`simulate` places the robot, sets the odometry pose, streams the
reference points into the device's buffer as fast as it frees slots (so there is never an
underrun), runs the cycle-accurate core until EVENT done, and returns a :class:`SimResult` of
numpy arrays.  The emulator, ``omnipen sim`` and the paper reproduction build on it.

Usage::

    from firmware_model.reference import circle
    from firmware_model.sim import simulate

    res = simulate(circle(50.0, 50.0))            # fixed-point device, paper profile
    ref = simulate(circle(50.0, 50.0), fixed=False)   # float64 reference controller
    print(res.ek_max_mm, res.max_error_mm, res.ink_digest)   # e(k), Hausdorff

Initial conditions: the pen starts on the first reference point (or ``start_mm``) with true yaw
``theta0``; the odometry is told yaw ``theta0 + delta`` (an injected orientation-estimate
error δ, paper section 3.1).  Reference coordinates are rounded to whole µm, as on the wire.

Per-tick arrays cover the job, from the tick that takes point 0 to the tick that reports done.
Row k holds the state *at* tick k, before that tick's step: ``true_xy`` (plant pen tip),
``est_xy``/``est_yaw`` (odometry, eqs. 14-16), ``wheel_counts``, ``wheel_rad``, and what the
tick commanded: ``step_xy`` (Δx, Δy after d_max), ``dtheta`` (ΔΘ after the clamp),
``setpoints`` (after accumulation).  ``error_mm[k]`` is the paper's tracking error
``|r(k-1) - x(k)|``: the true pen at tick k against the point whose final step was commanded
at tick k-1 (NaN on other ticks).
"""

from __future__ import annotations

import hashlib
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from firmware_model.device import TICK_FIELDS, DeviceCore
from firmware_model.ink import strokes_digest
from firmware_model.metrics import contact_strokes, path_deviation, two_sided
from firmware_model.plant_profile import IDEAL_PLANT, PlantProfile
from firmware_model.profile import DEFAULT_PROFILE, RobotProfile
from firmware_model.reference import Reference
from protocol.errors import ConfigError
from protocol.messages import DeviceState, EventKind

_F = {name: i for i, name in enumerate(TICK_FIELDS)}


@dataclass(frozen=True)
class SimResult:
    """Outcome of :func:`simulate`; arrays per Tc tick (n) and per Ts sample (m)."""

    profile: RobotProfile
    fixed: bool
    seed: int
    reference: Reference
    done: bool  # EVENT done arrived before the tick limit
    t_s: NDArray[np.float64]  # (n,) time since the job started
    index: NDArray[np.int64]  # (n,) executing point, -1 before the first
    ref_xy: NDArray[np.float64]  # (n, 2) executing reference point (NaN if none)
    true_xy: NDArray[np.float64]  # (n, 2) plant pen tip
    true_yaw: NDArray[np.float64]  # (n,)
    est_xy: NDArray[np.float64]  # (n, 2) odometry pen estimate
    est_yaw: NDArray[np.float64]  # (n,) unwrapped
    step_xy: NDArray[np.float64]  # (n, 2) commanded Δx, Δy
    wheel_counts: NDArray[np.int64]  # (n, 2) encoder counters
    wheel_rad: NDArray[np.float64]  # (n, 2) true wheel angles
    setpoints: NDArray[np.float64]  # (n, 2) wheel set-points, counts
    dtheta: NDArray[np.float64]  # (n, 2) ΔΘ1, ΔΘ2, counts
    control: NDArray[np.bool_]  # (n,) the law ran
    reached: NDArray[np.bool_]  # (n,) the step completed its point
    pen_down: NDArray[np.bool_]  # (n,) servo command
    error_mm: NDArray[np.float64]  # (n,) |r(k-1) - x(k)|, NaN where undefined
    path_t_s: NDArray[np.float64]  # (m,) 1 ms true path
    path_xy: NDArray[np.float64]  # (m, 2)
    path_contact: NDArray[np.bool_]  # (m,)
    ink: tuple[NDArray[np.float64], ...]  # pen-down strokes, mm
    underruns: int
    overflow_flags: int  # 0 unless a checked register overflowed (fixed model)
    dmax_steps: int  # steps shortened by the d_max rule
    clamp_steps: int  # steps scaled by the ΔΘmax clamp
    _trace: tuple[NDArray[np.float64], NDArray[np.float64]] = field(repr=False, compare=False)
    _cache: dict[str, Any] = field(default_factory=dict, repr=False, compare=False)

    @property
    def trace_digest(self) -> str:
        """Hex SHA-256 of every per-tick row (TICK_FIELDS) and of the 1 ms path (x, y,
        contact), as little-endian float64: computed on first use (hashing megabytes costs
        more than a short simulation)."""
        if "trace" not in self._cache:
            h = hashlib.sha256()
            for a in self._trace:
                h.update(np.ascontiguousarray(a, dtype="<f8").tobytes())
            self._cache["trace"] = h.hexdigest()
        return str(self._cache["trace"])

    @property
    def ink_digest(self) -> str:
        """Hex SHA-256 of the ink, as SIM_REPORT (:mod:`firmware_model.ink`): computed on
        first use, like :attr:`trace_digest`."""
        if "ink" not in self._cache:
            self._cache["ink"] = strokes_digest(self.ink).hex()
        return str(self._cache["ink"])

    @property
    def ek_max_mm(self) -> float:
        """Largest tracking error e(k) over the job (0 if there is none): the paper's measure."""
        e = self.error_mm[np.isfinite(self.error_mm)]
        return float(e.max()) if len(e) else 0.0

    def two_sided_mm(self) -> tuple[float, float]:
        """``(ink_to_plan, plan_to_ink)``, mm: :func:`firmware_model.metrics.two_sided` of
        the pen-down 1 ms path against the reference's pen-down segments (µm-rounded)."""
        if "ink_to_plan" not in self._cache:
            ref = self.reference
            xy = np.round(ref.xy * 1000.0) / 1000.0
            ink = contact_strokes(self.path_xy, self.path_contact)
            a, b = two_sided(ink, xy, ref.pen_down)
            self._cache["ink_to_plan"], self._cache["plan_to_ink"] = a, b
        return self._cache["ink_to_plan"], self._cache["plan_to_ink"]

    @property
    def max_error_mm(self) -> float:
        """The Hausdorff distance between ink and plan: the larger of :meth:`two_sided_mm`."""
        return max(self.two_sided_mm())

    @property
    def rms_error_mm(self) -> float:
        """RMS tracking error e(k) (the paper's measure)."""
        e = self.error_mm[np.isfinite(self.error_mm)]
        return float(np.sqrt(np.mean(e * e))) if len(e) else 0.0

    def path_deviation_mm(self) -> float:
        """Largest distance of the inked 1 ms path from the reference's pen-down segments."""
        if "dev" not in self._cache:
            ref = self.reference
            xy = np.round(ref.xy * 1000.0) / 1000.0
            self._cache["dev"] = path_deviation(self.path_xy, self.path_contact, xy, ref.pen_down)
        return self._cache["dev"]


def simulate(
    reference: Reference,
    profile: RobotProfile = DEFAULT_PROFILE,
    *,
    fixed: bool = True,
    seed: int = 0,
    theta0: float = 0.0,
    delta: float = 0.0,
    start_mm: tuple[float, float] | None = None,
    max_ticks: int | None = None,
    plant: PlantProfile = IDEAL_PLANT,
    firmware: Mapping[str, Any] | None = None,
) -> SimResult:
    """Run ``reference`` (one point per Tc) on the device model; see the module docstring.

    ``fixed=False`` uses the float64 reference controller.  ``plant`` is the physical robot
    (default ideal; ``seed`` also draws its manufacturing spread).  ``firmware`` changes
    what the firmware believes (RobotProfile fields, as a CONFIGURE would, e.g. calibrated
    wheel radii), leaving the physical robot built from ``profile``.  ``max_ticks`` bounds the run
    (default: four ticks per point plus 1000); ``SimResult.done`` says whether it finished.
    """
    core = DeviceCore(profile, seed=seed, fixed=fixed, record=True, plant=plant)
    if firmware:
        core.configure(**firmware)
    cycle0, done = drive(
        core, reference, theta0=theta0, delta=delta, start_mm=start_mm, max_ticks=max_ticks
    )
    return _result(core, reference, profile, fixed, seed, cycle0, done)


def drive(
    core: DeviceCore,
    reference: Reference,
    *,
    theta0: float = 0.0,
    delta: float = 0.0,
    start_mm: tuple[float, float] | None = None,
    max_ticks: int | None = None,
) -> tuple[int, bool]:
    """:func:`simulate`'s job on a fresh ``core`` the caller built (e.g. one that records
    its registers): place the robot, set the pose, stream ``reference`` and run until EVENT
    done or the tick limit.  Returns the cycle the job started at and whether it finished."""
    if not math.isfinite(theta0) or not math.isfinite(delta):
        raise ConfigError("theta0 and delta must be finite")
    wd_ticks = _watchdog_ticks(core)
    if wd_ticks >= 1:
        # The host below kicks the watchdog at least every `wd_ticks` ticks, so it never
        # expires: switching it off changes nothing but lets a call run a whole buffer.
        core.configure(watchdog_ms=0)
        wd_ticks = _TICKS_PER_CALL
    sx, sy = start_mm if start_mm is not None else (reference.x_mm[0], reference.y_mm[0])
    sx_um, sy_um = round(sx * 1000.0), round(sy * 1000.0)
    core.place_robot(sx_um / 1000.0, sy_um / 1000.0, theta0)
    bam = round((theta0 + delta) / (2.0 * math.pi) * 2.0**32) & 0xFFFF_FFFF
    core.set_pose(sx_um, sy_um, bam, place_plant=False)
    pts = _wire_points(reference)
    n = len(pts)
    limit = max_ticks if max_ticks is not None else 4 * n + 1000
    cycle0 = core.cycle
    sent = core.push_points(0, pts[: core.free_slots], end_of_job=n <= core.free_slots)
    tc = core.plant_profile.tc_cycles  # the profile it was built from, as simulate's
    ticks = 0
    while ticks < limit:
        # Several ticks per call while nothing can differ from going tick by tick: DONE needs
        # an empty buffer (a tick takes at most one point, so not within `buffer_level`
        # ticks), the refill below keeps the buffer from running dry, and the watchdog
        # (kicked after each call, the in-process host being always alive) cannot expire.
        k = max(1, min(_TICKS_PER_CALL, core.buffer_level, limit - ticks, wd_ticks))
        core.run_until(core.next_traj_tick_cycle() + k * tc - 1)
        ticks += k
        core.kick_watchdog()
        if core.state in (DeviceState.ESTOP, DeviceState.FAULT):
            break
        if sent < n and core.free_slots:
            room = core.free_slots
            sent += core.push_points(sent, pts[sent : sent + room], end_of_job=sent + room >= n)
        if any(ev.kind is EventKind.DONE for ev in core.pop_events()):
            return cycle0, True
    return cycle0, False


def _wire_points(reference: Reference) -> Any:
    """The reference as wire points ``(x_um, y_um, pen)``, coordinates rounded to whole µm
    (half to even, as Python's ``round``): an int64 array, or tuples of Python ints where
    µm would not fit 40 bits."""
    x_mm, y_mm, pen = reference.x_mm, reference.y_mm, reference.pen_down
    if max(np.abs(x_mm).max(), np.abs(y_mm).max()) < 1e9:
        return np.column_stack([np.rint(x_mm * 1000.0), np.rint(y_mm * 1000.0), pen]).astype(
            np.int64
        )
    return [
        (round(x * 1000.0), round(y * 1000.0), bool(p))
        for x, y, p in zip(x_mm.tolist(), y_mm.tolist(), pen.tolist(), strict=True)
    ]


#: Most Tc ticks per DeviceCore.run_until call in :func:`simulate` (the buffer is refilled
#: between calls, so it never holds fewer than its capacity minus this).
_TICKS_PER_CALL = 256


def _watchdog_ticks(core: DeviceCore) -> int:
    """Whole ticks that may pass between two kicks without the watchdog expiring."""
    wd = core.profile.cycles(core.profile.watchdog_ms)
    return (wd - 1) // core.profile.tc_cycles if wd else _TICKS_PER_CALL


def _result(
    core: DeviceCore,
    reference: Reference,
    profile: RobotProfile,
    fixed: bool,
    seed: int,
    cycle0: int,
    done: bool,
) -> SimResult:
    rows = core.tick_records()
    rows = rows[np.searchsorted(rows[:, _F["cycle"]], cycle0, side="right") :]  # cycles rise

    def col(name: str) -> NDArray[np.float64]:
        return rows[:, _F[name]]

    def pair(a: str, b: str) -> NDArray[np.float64]:
        i = _F[a]  # TICK_FIELDS keeps each pair side by side: one strided copy
        assert _F[b] == i + 1
        return rows[:, i : i + 2].copy()

    clock = float(profile.clock_hz)
    reached = col("reached").astype(bool)
    ref_xy = pair("ref_x", "ref_y")
    true_xy = pair("true_x", "true_y")
    error = np.full(len(rows), np.nan)
    if len(rows) > 1:
        prev = np.flatnonzero(reached[:-1])
        # np.take gathers rows far faster than fancy indexing (the same values).
        d = np.take(true_xy, prev + 1, axis=0) - np.take(ref_xy, prev, axis=0)
        error[prev + 1] = np.hypot(d[:, 0], d[:, 1])
    cycles, path = core.true_path()
    last = int(rows[-1, _F["cycle"]]) if len(rows) else cycle0
    # The samples in (cycle0, last]: a slice, as the cycles increase.
    a, b = np.searchsorted(cycles, (cycle0, last), side="right").tolist()
    cycles, path = cycles[a:b], path[a:b]
    path_t_s = np.subtract(cycles, cycle0, dtype=np.float64)
    path_t_s /= clock  # in place (the path is long: each temporary is new memory)
    status = core.status()
    return SimResult(
        profile=profile,
        fixed=fixed,
        seed=seed,
        reference=reference,
        done=done,
        t_s=(col("cycle") - cycle0) / clock,
        index=col("index").astype(np.int64),
        ref_xy=ref_xy,
        true_xy=true_xy,
        true_yaw=col("true_yaw"),
        est_xy=pair("est_x", "est_y"),
        est_yaw=np.unwrap(col("est_yaw")),
        step_xy=pair("step_x", "step_y"),
        wheel_counts=pair("wheel1", "wheel2").astype(np.int64),
        wheel_rad=pair("wheel1_rad", "wheel2_rad"),
        setpoints=pair("setpoint1", "setpoint2"),
        dtheta=pair("dtheta1", "dtheta2"),
        control=col("control").astype(bool),
        reached=reached,
        pen_down=col("pen_down").astype(bool),
        error_mm=error,
        path_t_s=path_t_s,
        path_xy=path[:, :2],
        path_contact=path[:, 2] > 0.5,
        ink=tuple(core.ink_strokes()),
        _trace=(rows, path),
        underruns=status.underruns,
        overflow_flags=status.overflow_flags,
        dmax_steps=status.dmax_steps,
        clamp_steps=status.clamp_steps,
    )
