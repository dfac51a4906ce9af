"""Reproduce the experiments of Shih & Lin (2017), section 6, and write docs/RESULTS.md.

Usage (from the repository root)::

    python tools/reproduce_paper.py [--fast] [--out DIR]      figures + RESULTS.md (default docs/)
    python tools/reproduce_paper.py sweep --path circle|square [--D LIST] [--step-deg N] [--json]
    python tools/reproduce_paper.py map [--plant ideal|realistic|FILE.toml] [--json]
    python tools/reproduce_paper.py causes [--path circle|square] [--json]

The default run regenerates ``DIR/figures/*.png`` and ``DIR/RESULTS.md``.  Every number in the
results table is obtained by running the command printed beside it, in-process, exactly as a
reader would type it (``tests/results/test_results_table.py`` re-runs them).  ``--fast`` uses
coarse θ0 grids for the figures, skips the slow rows and writes to ``build/results-fast``
unless ``--out`` is given, so that it never overwrites the published page.

``sweep`` prints the joint displacement Θ(D, θ0) of the continuous law (eq. 8, k1 = k2 = 20)
over a grid, with the checks of Figs. 5 and 6.  ``map`` runs the map-outline experiment
(Fig. 9, 10) on a seeded synthetic island: Douglas–Peucker knots, cubic B-spline, and the
discrete law on the firmware model.  ``causes`` runs the realistic plant's imperfections one
at a time on the ideal plant (firmware_model.plant_profile.CAUSES) and prints each one's
share of the error.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import io
import json
import math
import re
import shlex
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from numpy.typing import NDArray

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from firmware_model import continuous  # noqa: E402

#: Pen offsets of Figs. 5 and 6: ρ = D/L ∈ {1/4, 1/2, 1, 2}.  Over this set Θ falls with D for
#: every θ0 (checked by ``sweep``); see RESULTS.md for why it stops doing so at larger D.
FIG_D_MM = (
    0.25 * continuous.PAPER_L_MM,
    0.5 * continuous.PAPER_L_MM,
    continuous.PAPER_L_MM,
    2.0 * continuous.PAPER_L_MM,
)
#: θ0 values of the "Θ = √2 S / r at D = L" check (issue 7).
ISOTROPY_THETA0_DEG = (0, 45, 90, 135, 180, 270)
TOOL = "python tools/reproduce_paper.py"

FloatArray = NDArray[np.float64]


# ---- the continuous law: Θ(D, θ0) sweeps (Figs. 5 and 6) --------------------------------------


def make_path(name: str, speed_mm_s: float = 50.0) -> continuous.Path:
    """The paper's circle (R = 50 mm) or square (side 100 mm)."""
    if name == "circle":
        return continuous.circle(50.0, speed_mm_s)
    if name == "square":
        return continuous.square(100.0, speed_mm_s)
    raise ValueError(f"path must be circle or square, got {name!r}")


@dataclass(frozen=True)
class Sweep:
    """Θ over a (D, θ0) grid for one path; ``theta`` has shape (len(D), len(θ0))."""

    path: str
    D_mm: FloatArray
    theta0_deg: FloatArray
    theta: FloatArray
    path_length_mm: float

    @property
    def isotropic_rad(self) -> float:
        return continuous.isotropic_displacement_rad(self.path_length_mm)

    def summary(self) -> dict[str, Any]:
        drops = self.theta[:-1] - self.theta[1:]  # > 0 where Θ falls from D_i to D_(i+1)
        rising = [
            [float(self.D_mm[i]), float(self.D_mm[i + 1])]
            for i in range(len(drops))
            if np.any(drops[i] <= 0.0)
        ]
        out: dict[str, Any] = {
            "path": self.path,
            "D_mm": [float(d) for d in self.D_mm],
            "theta0_count": len(self.theta0_deg),
            "theta0_step_deg": float(self.theta0_deg[1] - self.theta0_deg[0]),
            "path_length_mm": self.path_length_mm,
            "isotropic_rad": self.isotropic_rad,
            "theta_min_rad": [float(v) for v in self.theta.min(axis=1)],
            "theta_mean_rad": [float(v) for v in self.theta.mean(axis=1)],
            "theta_max_rad": [float(v) for v in self.theta.max(axis=1)],
            "monotone_in_D": not rising,
            "min_drop_rad": float(drops.min()) if len(drops) else math.nan,
            "first_rise_D_mm": rising[0] if rising else None,
            "worst_case_monotone_in_D": bool(np.all(np.diff(self.theta.max(axis=1)) < 0.0)),
            "argmin_mean_D_mm": float(self.D_mm[np.argmin(self.theta.mean(axis=1))]),
        }
        at_l = np.isclose(self.D_mm, continuous.PAPER_L_MM)
        if at_l.any():
            dev = np.abs(self.theta[at_l] / self.isotropic_rad - 1.0)
            out["max_rel_dev_at_L"] = float(dev.max())
        return out


def sweep(path_name: str, D_mm: Sequence[float], step_deg: float, *, dt: float = 1e-3) -> Sweep:
    """Θ for every D in ``D_mm`` and θ0 = 0, step, …, < 360° (continuous law, pen on path)."""
    path = make_path(path_name)
    th0 = np.arange(0.0, 360.0, step_deg)
    D = np.asarray(D_mm, dtype=np.float64)
    res = continuous.simulate_continuous(
        path, D_mm=D[:, None], theta0_rad=np.deg2rad(th0)[None, :], dt=dt
    )
    return Sweep(path_name, D, th0, res.joint_displacement_rad, path.length)


def parse_d_list(text: str) -> list[float]:
    """``"3,6.125,12.25"`` or ``"START:STOP:STEP"`` (STOP included) into a list of mm."""
    if ":" in text:
        a, b, s = (float(v) for v in text.split(":"))
        n = round((b - a) / s)
        return [a + i * s for i in range(n + 1)]
    return [float(v) for v in text.split(",") if v]


# ---- figures ------------------------------------------------------------------------------------


def _save(fig: Figure, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    FigureCanvasAgg(fig)
    fig.savefig(path, dpi=110, metadata={"Software": None})
    return path


def plot_sweep(sw: Sweep, path: Path, title: str) -> Path:
    """Θ against θ0, one curve per D (as the paper's Figs. 5 and 6)."""
    fig = Figure(figsize=(6.4, 4.2))
    ax = fig.add_subplot()
    th0 = np.append(sw.theta0_deg, 360.0)  # Θ is 360°-periodic in θ0: close the curves
    for D, row in zip(sw.D_mm, sw.theta, strict=True):
        label = f"D = {D:g} mm (ρ = {D / continuous.PAPER_L_MM:g})"
        ax.plot(th0, np.append(row, row[0]), label=label, lw=1.6 if np.isclose(D, 12.25) else 1.2)
    ax.axhline(sw.isotropic_rad, color="k", ls=":", lw=1, label="√2·S/r")
    ax.set_xlabel("initial yaw θ0 (deg)")
    ax.set_ylabel("joint displacement Θ (rad)")
    ax.set_xlim(0, 360)
    ax.set_xticks(range(0, 361, 45))
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return _save(fig, path)


def plot_wide_d(sweeps: Sequence[Sweep], path: Path) -> Path:
    """min / mean / max over θ0 of Θ against D, beyond the paper's range."""
    fig = Figure(figsize=(6.4, 4.2))
    ax = fig.add_subplot()
    for sw, color in zip(sweeps, ("C0", "C3"), strict=False):
        ax.fill_between(
            sw.D_mm,
            sw.theta.min(axis=1),
            sw.theta.max(axis=1),
            color=color,
            alpha=0.2,
            label=f"{sw.path}: min..max over θ0",
        )
        ax.plot(sw.D_mm, sw.theta.mean(axis=1), color=color, label=f"{sw.path}: mean over θ0")
    ax.axvline(continuous.PAPER_L_MM, color="k", ls=":", lw=1)
    ax.axvline(50.0, color="k", ls="--", lw=0.8)
    ax.text(continuous.PAPER_L_MM, ax.get_ylim()[0], " D = L", fontsize=8, va="bottom")
    ax.text(50.0, ax.get_ylim()[0], " D = R = 50 mm", fontsize=8, va="bottom")
    ax.set_xscale("log")
    ax.set_xlabel("pen offset D (mm)")
    ax.set_ylabel("joint displacement Θ (rad)")
    ax.set_title("Θ against D over all θ0 (continuous law, k = 20)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    fig.tight_layout()
    return _save(fig, path)


def plot_tracking(res: Any, path: Path, title: str) -> Path:
    """Figs. 7 and 8: (a) desired and drawn paths; (b) tracking error and yaw against time.

    ``res`` is a :class:`firmware_model.sim.SimResult`; the error is its per-tick e(k).
    """
    fig = Figure(figsize=(10.0, 4.4))
    ax = fig.add_subplot(1, 2, 1)
    ref = res.reference.xy
    ax.plot(ref[:, 0], ref[:, 1], color="0.65", lw=3.0, label="desired")
    ax.plot(res.path_xy[:, 0], res.path_xy[:, 1], color="C3", lw=0.8, label="drawn (true pen)")
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_title(f"(a) {title}", fontsize=10)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    ok = np.isfinite(res.error_mm)
    ax1 = fig.add_subplot(2, 2, 2)
    ax1.plot(res.t_s[ok], res.error_mm[ok] * 1000.0, color="C3", lw=0.9)
    ax1.set_ylabel("error e(k) (µm)")
    ax1.set_title("(b) tracking error and orientation angle", fontsize=10)
    ax1.grid(alpha=0.3)
    ax2 = fig.add_subplot(2, 2, 4, sharex=ax1)
    ax2.plot(res.t_s, np.rad2deg(np.unwrap(res.true_yaw)), color="C0", lw=0.9)
    ax2.set_ylabel("yaw θ (deg)")
    ax2.set_xlabel("time (s)")
    ax2.grid(alpha=0.3)
    fig.tight_layout()
    return _save(fig, path)


def step_response(plant_name: str, step_counts: int = 1500, hold_ms: int = 150) -> dict[str, Any]:
    """Wheel 1's PID answering a set-point step of ``step_counts`` and back, per Ts: the
    set-point, the gear output (encoder / gear) and the wheel after the backlash, in counts."""
    from firmware_model import ctrl_fixed
    from firmware_model.ctrl_layout import CS_SIZE, CS_SP
    from firmware_model.params import fixed_params
    from firmware_model.plant import (
        FP_COUNTS_PER_RAD,
        PS_TH,
        new_plant_state,
        plant_params,
        wheel_angle,
    )
    from firmware_model.plant_profile import load_plant
    from firmware_model.profile import DEFAULT_PROFILE as P

    fp = plant_params(P, load_plant(plant_name), 0)
    ps = new_plant_state(0)
    ip = fixed_params(P)
    cs = np.zeros(CS_SIZE, dtype=np.int64)
    ctrl_fixed.freeze(cs, ps, fp)
    scratch = np.zeros((1, 3))
    per_rad = fp[FP_COUNTS_PER_RAD] * P.gear_ratio  # counts per wheel radian
    base = int(cs[CS_SP])
    t, sp, gear, wheel = [], [], [], []
    for k in range(3 * hold_ms):
        cs[CS_SP] = base + (step_counts if hold_ms <= k < 2 * hold_ms else 0)
        ctrl_fixed.servo_run(1, cs, ip, ps, fp, scratch, 0, 0.0)
        t.append(k + 1.0)
        sp.append(float(cs[CS_SP] - base))
        gear.append(ps[PS_TH] / P.gear_ratio * per_rad - base)
        wheel.append(wheel_angle(ps, fp, 0) * per_rad - base)
    return {"t_ms": np.array(t), "setpoint": np.array(sp), "gear": np.array(gear),
            "wheel": np.array(wheel), "counts_per_mm": per_rad / P.r_mm}  # fmt: skip


def plot_step(path: Path) -> Path:
    """A set-point step and back on the realistic plant (and the ideal one, faint): the
    dead zone leaves the motor short of the set-point until the integrator breaks it free,
    and on the way back the wheel waits for the gearbox's dead band."""
    fig = Figure(figsize=(9.0, 4.2))
    ax = fig.add_subplot(1, 1, 1)
    real, ideal = step_response("realistic"), step_response("ideal")
    k = 1.0 / real["counts_per_mm"]  # counts -> mm of wheel travel
    ax.plot(real["t_ms"], real["setpoint"] * k, color="0.5", lw=1.0, ls="--", label="set-point")
    ax.plot(ideal["t_ms"], ideal["gear"] * k, color="C0", lw=0.8, alpha=0.4, label="ideal plant")
    ax.plot(
        real["t_ms"], real["gear"] * k, color="C1", lw=1.2, label="realistic: gear output (encoder)"
    )
    ax.plot(
        real["t_ms"],
        real["wheel"] * k,
        color="C3",
        lw=1.2,
        label="realistic: wheel (after backlash)",
    )
    ax.set_xlabel("time (ms)")
    ax.set_ylabel("wheel travel (mm at the tyre)")
    ax.set_title(
        "Wheel 1 PID: set-point step and back, realistic plant (1° backlash, 3 % dead zone)",
        fontsize=10,
    )
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return _save(fig, path)


# ---- the map outline (Figs. 9 and 10) -----------------------------------------------------------


def island_outline(
    n_points: int = 1105, *, seed: int = 2017, width_mm: float = 160.0, height_mm: float = 80.0
) -> FloatArray:
    """A seeded wobbly closed outline, ``(n_points, 2)`` with the last point equal to the first.

    A star-shaped radius ``1 + Σ_k a_k cos(kφ + ψ_k)`` (k = 2..48, amplitudes falling as
    k^-1.3, so coastline-like detail at every scale), scaled to ``width × height`` mm with its
    bounding box's lower-left corner at (0, 0), resampled uniformly in arc length as a digitised
    outline would be.
    """
    if n_points < 8:
        raise ValueError("an outline needs at least 8 points")
    rng = np.random.default_rng(seed)
    k = np.arange(2, 49)
    amp = 0.45 * k**-1.2 * rng.uniform(0.5, 1.0, len(k))
    phase = rng.uniform(0.0, 2.0 * np.pi, len(k))
    phi = np.linspace(0.0, 2.0 * np.pi, 20_000, endpoint=False)
    radius = 1.0 + (amp[:, None] * np.cos(k[:, None] * phi + phase[:, None])).sum(axis=0)
    if radius.min() <= 0.2:
        raise ValueError("outline self-intersects; choose another seed")
    xy = np.stack([radius * np.cos(phi), radius * np.sin(phi)], axis=1)
    xy = np.vstack([xy, xy[:1]])
    lo, hi = xy.min(axis=0), xy.max(axis=0)
    xy = (xy - lo) / (hi - lo) * np.array([width_mm, height_mm])
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))])
    u = np.linspace(0.0, s[-1], n_points)
    out = np.stack([np.interp(u, s, xy[:, 0]), np.interp(u, s, xy[:, 1])], axis=1)
    out[-1] = out[0]
    return out


@dataclass(frozen=True)
class MapRun:
    """The map-outline experiment: outline, knots, both splines, and the two simulations."""

    outline: FloatArray
    knots: NDArray[np.int64]
    cubic_ctrl: FloatArray
    linear_ref: FloatArray  # (K + 1, 2) per-Tc reference of the DP polyline (eq. 19)
    cubic_ref: FloatArray  # (K + 1, 2) per-Tc reference of the cubic B-spline (eqs. 17-25)
    linear: Any  # firmware_model.sim.SimResult
    cubic: Any
    summary: dict[str, Any]


def map_experiment(
    *,
    points: int = 1105,
    seed: int = 2017,
    epsilon_mm: float = 1.5,
    drawing_time_s: float = 10.0,
    D_mm: float = 50.0,
    theta0_deg: float = 0.0,
    plant: str = "ideal",
) -> MapRun:
    """Simplify and smooth the island outline, then draw both curves on the fixed-point model.

    As in the paper's section 4, the spline parameter is the point index; the drawing time
    fixes how many Tc ticks the index range is spread over (the paper drew its map in 10 s).
    """
    from scipy.spatial import cKDTree

    from firmware_model.plant_profile import load_plant
    from firmware_model.reference import Reference
    from firmware_model.sim import simulate
    from host.commands.sim import robot_profile
    from host.planner.bspline import eval_bspline, fit_bspline
    from host.planner.simplify import douglas_peucker

    profile = robot_profile(D_mm)
    tc = profile.tc_ms / 1000.0
    outline = island_outline(points, seed=seed)
    knots = douglas_peucker(outline, epsilon_mm)
    ctrl = fit_bspline(outline, knots, 3)
    ticks = math.ceil(drawing_time_s / tc - 1e-9)
    u = np.arange(ticks + 1) * (len(outline) - 1) / ticks
    cubic_ref = eval_bspline(ctrl, knots, 3, u)
    linear_ref = np.stack(
        [np.interp(u, knots, outline[knots, 0]), np.interp(u, knots, outline[knots, 1])], axis=1
    )
    dense = eval_bspline(ctrl, knots, 3, np.linspace(0.0, len(outline) - 1, 40 * len(outline)))
    fit_err = cKDTree(dense).query(outline)[0]
    runs = {}
    for name, ref in (("linear", linear_ref), ("cubic", cubic_ref)):
        runs[name] = simulate(
            Reference.from_xy(ref),
            profile,
            theta0=math.radians(theta0_deg),
            plant=load_plant(plant),
        )
    lo, hi = outline.min(axis=0), outline.max(axis=0)
    summary: dict[str, Any] = {
        "outline_points": len(outline),
        "seed": seed,
        "epsilon_mm": epsilon_mm,
        "width_mm": float(hi[0] - lo[0]),
        "height_mm": float(hi[1] - lo[1]),
        "outline_length_mm": float(np.hypot(*np.diff(outline, axis=0).T).sum()),
        "dp_knots": len(knots),
        "linear_control_points": len(knots),
        "cubic_control_points": len(ctrl),
        "cubic_fit_max_error_mm": float(fit_err.max()),
        "reference_ticks": ticks + 1,
        "D_mm": D_mm,
        "theta0_deg": theta0_deg,
        "plant": plant,
    }
    for name, res in runs.items():
        if not res.done:
            raise RuntimeError(f"the {name} map run did not finish")
        summary[f"{name}_max_error_mm"] = res.ek_max_mm  # the paper's e(k)
        summary[f"{name}_hausdorff_mm"] = res.max_error_mm
        summary[f"{name}_rms_error_mm"] = res.rms_error_mm
        summary[f"{name}_path_deviation_mm"] = res.path_deviation_mm()
        summary[f"{name}_drawing_time_s"] = float(res.t_s[-1] - res.t_s[0])
        summary[f"{name}_overflow_flags"] = res.overflow_flags
    return MapRun(
        outline, knots, ctrl, linear_ref, cubic_ref, runs["linear"], runs["cubic"], summary
    )


def plot_map(run: MapRun, path: Path) -> Path:
    """Fig. 9: (a) outline, (b) DP polyline, (c) cubic B-spline, (d)/(e) drawn paths."""
    fig = Figure(figsize=(11.0, 6.6))
    panels = [
        (f"(a) outline, {len(run.outline)} points", run.outline, None),
        (
            f"(b) line simplification, {len(run.knots)} knots",
            run.outline[run.knots],
            run.outline[run.knots],
        ),
        (
            f"(c) cubic B-spline, {len(run.cubic_ctrl)} control points",
            run.cubic_ref,
            run.cubic_ctrl,
        ),
        ("(d) drawn from (b), true pen", run.linear.path_xy, None),
        ("(e) drawn from (c), true pen", run.cubic.path_xy, None),
    ]
    desired = {3: run.linear_ref, 4: run.cubic_ref}
    for i, (title, xy, marks) in enumerate(panels):
        ax = fig.add_subplot(2, 3, i + 1)
        if i in desired:
            ax.plot(desired[i][:, 0], desired[i][:, 1], lw=2.5, color="0.75")
        ax.plot(xy[:, 0], xy[:, 1], lw=0.8, color="C3" if i >= 3 else "C0")
        if marks is not None:
            ax.plot(marks[:, 0], marks[:, 1], "o", ms=2.5, color="k")
        ax.set_aspect("equal")
        ax.set_title(title, fontsize=9)
        ax.tick_params(labelsize=7)
    ax = fig.add_subplot(2, 3, 6)
    for name, res in (("from (b)", run.linear), ("from (c)", run.cubic)):
        ok = np.isfinite(res.error_mm)
        ax.plot(res.t_s[ok], res.error_mm[ok] * 1000.0, lw=0.8, label=name)
    ax.set_xlabel("time (s)", fontsize=8)
    ax.set_ylabel("tracking error (µm)", fontsize=8)
    ax.set_title("Fig. 10: tracking errors", fontsize=9)
    ax.tick_params(labelsize=7)
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return _save(fig, path)


# ---- the results table --------------------------------------------------------------------------


@dataclass(frozen=True)
class Row:
    """One line of the results table: ``key`` of the JSON printed by ``command``."""

    experiment: str
    key: str
    paper: str
    command: str
    decimals: int
    slow: bool = False


def run_command(command: str) -> dict[str, Any]:
    """Run a table command in-process and return the JSON object it prints."""
    argv = shlex.split(command)
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        if argv[0] == "omnipen":
            from host.cli import main as omnipen_main

            code = omnipen_main(argv[1:])
        elif argv[:2] == shlex.split(TOOL):
            code = main(argv[2:])
        else:
            raise ValueError(f"not a table command: {command}")
    if code != 0:
        raise RuntimeError(f"{command!r} exited with {code}")
    result: dict[str, Any] = json.loads(out.getvalue())
    return result


def format_value(value: Any, decimals: int) -> str:
    """How the table shows a value: fixed decimals, ``yes``/``no``, or ``a → b`` for pairs."""
    if isinstance(value, bool):
        return "yes" if value else "no"
    if value is None:
        return "none"
    if isinstance(value, list):
        return " → ".join(format_value(v, decimals) for v in value)
    return f"{float(value):.{decimals}f}"


def lookup(obj: dict[str, Any], key: str) -> Any:
    """``obj[key]``, where ``key`` may index a list: ``theta_max_rad[2]``."""
    if key.endswith("]"):
        name, index = key[:-1].split("[")
        return obj[name][int(index)]
    return obj[key]


TABLE_START = "<!-- results-table:start -->"
TABLE_END = "<!-- results-table:end -->"


def render_table(rows: Sequence[Row], values: Sequence[str]) -> str:
    """The Markdown table between the markers the test parses."""
    lines = [
        TABLE_START,
        "| experiment | quantity | paper | omnipen | command |",
        "| --- | --- | --- | --- | --- |",
    ]
    for row, value in zip(rows, values, strict=True):
        cells = (row.experiment, f"`{row.key}`", row.paper, value, f"`{row.command}`")
        lines.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
    lines.append(TABLE_END)
    return "\n".join(lines)


def parse_table(markdown: str) -> list[dict[str, str]]:
    """Rows of the table written by :func:`render_table`: experiment, key, paper, omnipen,
    command (the test uses this to re-run every command)."""
    body = markdown.split(TABLE_START, 1)[1].split(TABLE_END, 1)[0]
    rows = []
    for line in body.strip().splitlines()[2:]:
        inner = line.strip().removeprefix("|").removesuffix("|")
        cells = [c.strip().replace("\\|", "|") for c in re.split(r"(?<!\\)\|", inner)]
        experiment, key, paper, value, command = cells
        rows.append(
            {
                "experiment": experiment,
                "key": key.strip("`"),
                "paper": paper,
                "omnipen": value,
                "command": command.strip("`"),
            }
        )
    return rows


# ---- command line -------------------------------------------------------------------------------


def _cmd_sweep(args: argparse.Namespace) -> int:
    D = parse_d_list(args.D) if args.D else list(FIG_D_MM)
    sw = sweep(args.path, D, args.step_deg, dt=args.dt_ms / 1000.0)
    summary = sw.summary()
    if args.json:
        print(json.dumps(summary, sort_keys=True))
    else:
        for key, value in summary.items():
            print(f"{key}: {value}")
    return 0


def _cmd_map(args: argparse.Namespace) -> int:
    run = map_experiment(
        points=args.points,
        seed=args.seed,
        epsilon_mm=args.epsilon_mm,
        drawing_time_s=args.drawing_time_s,
        plant=args.plant,
    )
    if args.json:
        print(json.dumps(run.summary, sort_keys=True))
    else:
        for key, value in run.summary.items():
            print(f"{key}: {value}")
    return 0


#: The traction coefficient the cause breakdown runs the traction limit at (rubber on paper).
TRACTION_MU = 0.7


def cause_key(cause: str) -> str:
    """The JSON key of one cause of error: ``wheel radii`` -> ``wheel_radii_mm``."""
    return re.sub(r"[^a-z]+", "_", cause.lower()).strip("_") + "_mm"


def causes(path_name: str) -> dict[str, Any]:
    """Hausdorff error of ``omnipen sim PATH --D 50 --speed-mm-s 50`` on the ideal plant with
    each imperfection group of the realistic plant alone, and with all of them."""
    from firmware_model.plant_profile import CAUSES, load_plant
    from firmware_model.sim import simulate
    from host.commands.sim import load_path, reference_of, robot_profile

    profile = robot_profile(50.0)
    ref = reference_of(load_path(path_name, 50.0, profile.tc_ms / 1000.0))
    realistic = load_plant("realistic")
    out: dict[str, Any] = {"path": path_name}
    for cause, names in CAUSES.items():
        plant = realistic.only(*names)
        if "traction_mu" in names:  # off in realistic: run it at rubber on paper's mu
            plant = dataclasses.replace(plant, traction_mu=TRACTION_MU)
        res = simulate(ref, profile, plant=plant)
        out[cause_key(cause)] = res.max_error_mm if res.done else None
    out["all_mm"] = simulate(ref, profile, plant=realistic).max_error_mm
    return out


def _cmd_causes(args: argparse.Namespace) -> int:
    summary = causes(args.path)
    if args.json:
        print(json.dumps(summary, sort_keys=True))
    else:
        for key, value in summary.items():
            print(f"{key}: {value}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog=TOOL, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    sub = parser.add_subparsers(dest="cmd")
    p = sub.add_parser("all", help="figures and RESULTS.md (the default)")
    _add_all_options(p)
    p = sub.add_parser("sweep", help="Θ(D, θ0) of the continuous law, with the Fig. 5/6 checks")
    p.add_argument("--path", choices=("circle", "square"), required=True)
    p.add_argument("--D", help="comma list or START:STOP:STEP (mm); default: the figure's D")
    p.add_argument("--step-deg", type=float, default=5.0, help="θ0 grid step (default 5)")
    p.add_argument("--dt-ms", type=float, default=1.0, help="RK4 step (default 1 ms)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_cmd_sweep)
    p = sub.add_parser("map", help="the map-outline experiment (Figs. 9 and 10)")
    p.add_argument("--points", type=int, default=1105, help="outline points (default 1105)")
    p.add_argument("--seed", type=int, default=2017, help="outline seed (default 2017)")
    p.add_argument("--epsilon-mm", type=float, default=1.5, help="DP tolerance (default 1.5)")
    p.add_argument("--drawing-time-s", type=float, default=10.0, help="default 10 s")
    p.add_argument("--plant", default="ideal", help="ideal (default), realistic or FILE.toml")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_cmd_map)
    p = sub.add_parser("causes", help="the realistic plant's error, one imperfection at a time")
    p.add_argument("--path", choices=("circle", "square"), default="circle")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_cmd_causes)
    return parser


def _add_all_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--fast", action="store_true", help="coarse figures, skip slow rows")
    p.add_argument("--out", type=Path, help="output folder (default docs/, fast: build/...)")
    p.set_defaults(func=_cmd_all)


def table_rows() -> list[Row]:
    """Every row of the results table, in order."""
    rows: list[Row] = []
    for fig, name in (("5", "circle"), ("6", "square")):
        iso = continuous.isotropic_displacement_rad(make_path(name).length)
        for th in ISOTROPY_THETA0_DEG:
            rows.append(
                Row(
                    f"Fig. {fig}, {name}: Θ at D = L, θ0 = {th}°",
                    "joint_displacement_rad",
                    f"√2·S/r = {iso:.4f}",
                    f"omnipen sim {name} --law continuous --D 12.25 --theta0 {th} --json",
                    4,
                )
            )
    for fig, name in (("5", "circle"), ("6", "square")):
        cmd = f"{TOOL} sweep --path {name} --step-deg 1 --json"
        rows.append(
            Row(
                f"Fig. {fig}, {name}: Θ falls with D (ρ = ¼, ½, 1, 2), every θ0",
                "monotone_in_D",
                "yes",
                cmd,
                0,
            )
        )
        rows.append(
            Row(
                f"Fig. {fig}, {name}: smallest fall of Θ between adjacent D (rad)",
                "min_drop_rad",
                "> 0",
                cmd,
                4,
            )
        )
        rows.append(
            Row(
                f"Fig. {fig}, {name}: largest |Θ/(√2·S/r) − 1| at D = L, 360 θ0",
                "max_rel_dev_at_L",
                "0",
                cmd,
                6,
            )
        )
    for fig, name in (("7", "circle"), ("8", "square")):
        cmd = f"omnipen sim {name} --plant ideal --D 50 --speed-mm-s 50 --json"
        rows.append(
            Row(
                f"Fig. {fig}, {name}: discrete law, ideal plant, D = 50 mm, 50 mm/s, max e(k) (mm)",
                "ek_max_error_mm",
                "≤ 3.0 (hardware)",
                cmd,
                3,
            )
        )
        rows.append(Row(f"Fig. {fig}, {name}: same, RMS e(k) (mm)", "rms_error_mm", "—", cmd, 3))
        rows.append(
            Row(f"Fig. {fig}, {name}: same, Hausdorff ink ↔ path (mm)", "max_error_mm", "—", cmd, 3)
        )
        rows.append(
            Row(
                f"Fig. {fig}, {name}: same, float reference controller, max e(k) (mm)",
                "ek_max_error_mm",
                "—",
                cmd.replace(" --json", " --float --json"),
                3,
            )
        )
    for fig, name in (("7", "circle"), ("8", "square")):
        cmd = f"omnipen sim {name} --plant realistic --D 50 --speed-mm-s 50 --json"
        rows.append(
            Row(
                f"Fig. {fig}, {name}: realistic plant (unit 0), Hausdorff ink ↔ path (mm)",
                "max_error_mm",
                "≤ 3.0 (hardware)",
                cmd,
                3,
            )
        )
        rows.append(
            Row(
                f"Fig. {fig}, {name}: same, max e(k) (mm)",
                "ek_max_error_mm",
                "≤ 3.0 (hardware)",
                cmd,
                3,
            )
        )
        rows.append(
            Row(
                f"Fig. {fig}, {name}: same, odometry calibrated by `omnipen calibrate`, "
                "Hausdorff (mm)",
                "max_error_mm",
                "—",
                cmd.replace(" --json", f" --robot {CALIBRATED} --json"),
                3,
            )
        )
    cmd = f"omnipen calibrate --port emu --plant realistic --auto --json --out {CALIBRATED}"
    for key, what in (("before_mm", "before"), ("after_mm", "after")):
        rows.append(
            Row(
                f"calibration: UMBmark E_max,syst {what} the correction, 100 mm squares (mm)",
                key,
                "— (Borenstein & Feng: ≥ 10× smaller after)",
                cmd,
                3,
                slow=True,
            )
        )
    cmd = f"{TOOL} causes --path circle --json"
    from firmware_model.plant_profile import CAUSES

    for cause in CAUSES:
        extra = f" (μ = {TRACTION_MU}; off in realistic)" if "traction" in cause else ""
        rows.append(
            Row(
                f"realistic plant, circle: {cause} alone{extra}, Hausdorff (mm)",
                cause_key(cause),
                "—",
                cmd,
                3,
                slow=True,
            )
        )
    cmd = f"{TOOL} map --json"
    for key, paper, what, dec in (
        ("outline_points", "1105", "outline points", 0),
        ("dp_knots", "42", "Douglas–Peucker control points", 0),
        ("cubic_control_points", "44", "cubic B-spline control points", 0),
        ("width_mm", "160", "drawing width (mm)", 1),
        ("height_mm", "80", "drawing height (mm)", 1),
        ("cubic_drawing_time_s", "10", "drawing time, cubic (s)", 2),
        ("linear_max_error_mm", "≤ 1.0 (hardware)", "max tracking error, DP polyline (mm)", 3),
        ("cubic_max_error_mm", "≤ 1.0 (hardware)", "max tracking error, cubic (mm)", 3),
        ("cubic_path_deviation_mm", "—", "ink (1 ms path) to cubic reference, max (mm)", 3),
    ):
        rows.append(Row(f"Figs. 9–10, map outline: {what}", key, paper, cmd, dec))
    cmd = f"{TOOL} map --plant realistic --json"
    for key, paper, what in (
        ("linear_max_error_mm", "≤ 1.0 (hardware)", "max e(k), DP polyline (mm)"),
        ("cubic_max_error_mm", "≤ 1.0 (hardware)", "max e(k), cubic (mm)"),
        ("cubic_hausdorff_mm", "—", "Hausdorff ink ↔ cubic reference (mm)"),
    ):
        rows.append(Row(f"Figs. 9–10, map outline, realistic plant: {what}", key, paper, cmd, 3))
    for name in ("circle", "square"):
        for delta in (2, 5):
            bound = continuous.iss_error_bound_mm(math.radians(delta), 50.0, continuous.PAPER_K)
            rows.append(
                Row(
                    f"§3.1, {name}: continuous law, δ = {delta}°, max |e1| (mm)",
                    "max_abs_e1_mm",
                    f"≈ δm/k1 = {bound:.4f}",
                    f"omnipen sim {name} --law continuous --D 50 --delta-deg {delta} --json",
                    4,
                )
            )
    for delta in (2, 5):
        chord = 2.0 * math.sin(math.radians(delta) / 2.0) * 100.0
        rows.append(
            Row(
                f"beyond §3.1, circle: discrete law with odometry yaw off by δ = {delta}°, "
                "max error (mm)",
                "ek_max_error_mm",
                f"— (rotation about the start: 2 sin(δ/2)·2R = {chord:.3f})",
                f"omnipen sim circle --plant ideal --D 50 --delta-deg {delta} --json",
                3,
            )
        )
    for name in ("circle", "square"):
        cmd = f"omnipen sim {name} --plant ideal --D 30 --theta0 60 --json"
        rows.append(
            Row(
                f"beyond: {name}, D = 30 mm, θ0 = 60°: Θ of the discrete law (rad)",
                "joint_displacement_rad",
                "—",
                cmd,
                4,
            )
        )
        rows.append(
            Row(
                f"beyond: {name}, same: Θ of the continuous law (rad)",
                "joint_displacement_rad",
                "—",
                cmd.replace(" --json", " --law continuous --json"),
                4,
            )
        )
    settled = 90.0 + 180.0 - math.degrees(math.asin(25.0 / 50.0))
    rows.append(
        Row(
            "beyond: circle, D = 25 mm, θ0 = 0°: settled heading θ at the end (deg)",
            "final_yaw_deg",
            f"— (90° + 180° − asin(D/R) = {settled:.1f}°)",
            "omnipen sim circle --law continuous --D 25 --json",
            1,
        )
    )
    rho = 50.0 / continuous.PAPER_L_MM
    spin = continuous.isotropic_displacement_rad(make_path("circle").length) / rho
    rows.append(
        Row(
            "beyond: circle, D = R = 50 mm, θ0 = 180°: base on the centre, spins in place",
            "joint_displacement_rad",
            f"— (√2·S/(ρr) = {spin:.4f})",
            "omnipen sim circle --law continuous --D 50 --theta0 180 --json",
            4,
        )
    )
    for name in ("circle", "square"):
        cmd = f"{TOOL} sweep --path {name} --D {WIDE_D} --step-deg 5 --json"
        rows.append(
            Row(
                f"beyond: {name}, D = 2…100 mm: Θ falls with D for every θ0",
                "monotone_in_D",
                "(implied: yes)",
                cmd,
                0,
                slow=True,
            )
        )
        rows.append(
            Row(
                f"beyond: {name}, first adjacent D pair (mm) where some θ0 has Θ rising",
                "first_rise_D_mm",
                "—",
                cmd,
                1,
                slow=True,
            )
        )
        rows.append(
            Row(
                f"beyond: {name}, worst case over θ0 falls with D",
                "worst_case_monotone_in_D",
                "—",
                cmd,
                0,
                slow=True,
            )
        )
        rows.append(
            Row(
                f"beyond: {name}, D (mm) with the smallest mean Θ over θ0",
                "argmin_mean_D_mm",
                "—",
                cmd,
                0,
                slow=True,
            )
        )
    return rows


#: The robot TOML `omnipen calibrate` wrote for the realistic plant's unit 0 (its table row).
CALIBRATED = "examples/robot-calibrated-realistic.toml"

#: The wide D grid of the "beyond the paper" sweep (mm).
WIDE_D = "2:100:2"


def _falls(yes: bool) -> str:
    return "falls" if yes else "does not fall"


def render_results(
    rows: Sequence[Row],
    values: Sequence[str],
    sweeps: dict[str, Sweep],
    notes: dict[str, Any],
    *,
    fast: bool,
) -> str:
    """The whole of docs/RESULTS.md."""
    from firmware_model.profile import DEFAULT_PROFILE as P

    c, q = sweeps["circle"].summary(), sweeps["square"].summary()
    m = notes["map"]
    circ, sq = notes["circle"], notes["square"]
    from firmware_model.plant_profile import load_plant

    unit = load_plant("realistic").unit(0)
    cr_res, sr_res = notes["circle_realistic"], notes["square_realistic"]
    rr1, rr2 = (unit.r1_scale - 1) * 100, (unit.r2_scale - 1) * 100
    rl, rd = (unit.l_scale - 1) * 100, unit.d_offset_mm
    cr, cre = cr_res.max_error_mm, cr_res.ek_max_mm
    sr, sre = sr_res.max_error_mm, sr_res.ek_max_mm
    ci, si = circ.ek_max_mm, sq.ek_max_mm
    mode = (
        "\n> **Fast mode**: coarse θ0 grids in the figures, slow rows left out. "
        "Run without `--fast` for the published page.\n"
        if fast
        else ""
    )
    wide = ""
    if "wide" in notes:
        wc, ws = notes["wide"]
        wide = f"""
### Beyond the paper: Θ against D over every θ0

![Θ against D](figures/beyond_theta_vs_D.png)

The paper's "Θ decreases as D increases" holds for each θ0 only over a limited range.  On a
2 mm grid of D from 2 to 100 mm (θ0 every 5°), the first adjacent pair where some θ0 has Θ
*rising* is {format_value(wc["first_rise_D_mm"], 0)} mm on the circle and
{format_value(ws["first_rise_D_mm"], 0)} mm on the square.  The cause is the yaw transient: the
robot turns towards its stable heading either way round, and the θ0 at which it switches
(a separatrix) moves with D, so Θ(θ0) has a jump that sweeps across fixed θ0 values.  The
worst case over θ0 {_falls(wc["worst_case_monotone_in_D"])} with D over the whole grid on the
circle and {_falls(ws["worst_case_monotone_in_D"])} on the square.  The mean over θ0 is smallest
at D = {wc["argmin_mean_D_mm"]:.0f} mm (circle) and {ws["argmin_mean_D_mm"]:.0f} mm (square) and
grows again beyond.  With ρ > 1, sideways pen motion is the cheap direction.  On the circle
the settled heading has sin φ = D/R (φ: heading relative to the pen's velocity), so the motion
becomes more sideways as D grows to R; for D > R no settled heading exists, the yaw slips
round relative to the velocity and part of each slip is spent moving along the heading, the
expensive direction.  On the square the heading settles along each side (the wheel axle
trails the pen like a towed trailer) and the cheap sideways phase is the transient after each
corner, which lasts a path length of order D; our reading is that once D is comparable with
the side the yaw no longer settles between corners.  At
D = R = 50 mm on the
circle, θ0 = 180° puts the wheel axle's midpoint on the circle's centre: the robot spins in
place, the pen moves purely sideways and Θ = √2·S/(ρr) (row "base on the centre" above).
"""
    return f"""# Reproducing Shih & Lin (2017), section 6

*Generated by `{TOOL}{" --fast" if fast else ""}`; do not edit by hand.*
{mode}
omnipen's numbers are simulations: the float continuous law of eq. 8
(`firmware_model/continuous.py`, an analysis model outside the firmware datapath) and the
fixed-point device model with its float64 plant (`firmware_model.sim.simulate`, eqs. 10–16,
PID wheel servos, quantised encoders).  The paper's tracking errors were measured on the real
robot.  The theory rows run the ideal plant (`--plant ideal`: the robot exactly as the firmware
believes it), whose errors are far smaller and are not a claim about hardware; the
"realistic plant" rows run a plant with manufacturing spread, backlash, friction and drag
(below), which errs by the paper's order of magnitude.

## Set-up

* Robot (paper section 6, `firmware_model/profile.py`): r = {P.r_mm} mm, L = {P.l_mm} mm,
  Tc = {P.tc_ms} ms, Ts = {P.ts_ms} ms, {P.encoder_counts_per_motor_rev} counts per motor
  revolution, gear {P.gear_ratio}:1, d_max = {P.d_max_mm} mm.
* Paths: the circle R = 50 mm, (R cos ωt, R sin ωt) from (R, 0) counter-clockwise (the paper
  prints y_r = R cos ωt, a typo: that is a line, not a circle of length 100π mm); the square of
  side 100 mm from the origin corner, counter-clockwise.  Pen speed 50 mm/s unless stated.
* Continuous law (Figs. 5, 6, section 3.1): eq. 8 with k1 = k2 = 20, classical RK4 with a
  fixed 1 ms step, each smooth piece of the path (each side of the square) integrated on its
  own so no step straddles a corner; Θ = ∫‖(θ̇1, θ̇2)‖dt is integrated as a state.  The pen
  starts on the path and δ = 0 unless stated.
* Discrete law (Figs. 7–10): eqs. 10–13 on the fixed-point device model, one reference point
  per Tc, the pen starting on the first point with θ0 = 0.  The error is the paper's e(k)
  (key `ek_max_error_mm`): the true pen at tick k against the point commanded at tick k − 1,
  unless a row says Hausdorff (key `max_error_mm`: the larger of the two directed distances
  between ink and path).  Θ of the discrete law is
  the sum over ticks of ‖(Δθ1, Δθ2)‖ of the true wheel angles.

## Results

Each omnipen number is printed by the command beside it (the JSON key is in the second
column); `tests/results/test_results_table.py` re-runs the commands and checks every number
(the wide D sweeps only with `OMNIPEN_RESULTS_FULL=1`, they take a minute).  Rows whose
experiment starts with "beyond" go past what the paper reports.  To regenerate this page and
its figures: `{TOOL}`; `{TOOL} --fast` writes a quicker, coarser copy to build/results-fast/.

{render_table(rows, values)}

## Figures 5 and 6: joint displacement against initial yaw

![Fig. 5](figures/fig5_circle_theta.png)
![Fig. 6](figures/fig6_square_theta.png)

At D = L (ρ = 1) J(θ) is isotropic: (√2/r)·J(θ) is orthogonal for every yaw, so
‖θ̇‖ = √2‖u‖/r.  With the pen starting on the path and δ = 0 the error stays zero, u = ṗ_r,
and Θ = √2·S/r whatever θ0 is: {c["isotropic_rad"]:.4f} rad on the circle and
{q["isotropic_rad"]:.4f} rad on the square; the largest relative deviation over the θ0 grid is
{c["max_rel_dev_at_L"]:.1e} and {q["max_rel_dev_at_L"]:.1e}.  For other D the yaw matters: the
pen's velocity splits into a part along the heading (cost √2/r per mm) and a sideways part
(cost √2/(ρr) per mm), and the yaw itself follows dθ/ds = (sideways speed)/(D·speed), so the
robot turns towards a settled heading: on a straight side the wheel axle trails the pen like a
towed trailer; on the circle the heading φ relative to the pen's velocity settles at
sin φ = D/R (row "settled heading").  With the pen on the
path Θ is therefore purely geometric: it depends on D, θ0 and the path, not on the speed or
the gains.  Over ρ = ¼, ½, 1, 2 Θ falls with D for every θ0 (smallest fall
{c["min_drop_rad"]:.4f} rad on the circle, {q["min_drop_rad"]:.4f} rad on the square).
{wide}
## Figures 7 and 8: tracking a circle and a square (discrete law, D = 50 mm)

![Fig. 7](figures/fig7_circle_tracking.png)
![Fig. 8](figures/fig8_square_tracking.png)

On the ideal plant the largest error e(k) is {circ.ek_max_mm:.3f} mm on the circle and
{sq.ek_max_mm:.3f} mm on the square (the paper: within 3.0 mm on hardware).  The inked 1 ms
path strays at most {circ.path_deviation_mm():.3f} mm and {sq.path_deviation_mm():.3f} mm from
the reference polyline, between the Tc ticks.

## The realistic plant: a robot that errs like a real one

![Fig. 7, realistic plant](figures/fig7_circle_tracking_realistic.png)
![Fig. 8, realistic plant](figures/fig8_square_tracking_realistic.png)

The rows above marked "realistic plant" run the same firmware on a plant with the
imperfections of `firmware_model/plants/realistic.toml` (meanings, units, ranges and sources
in `firmware_model/plant_profile.py`): unit 0's wheel radii are {rr1:+.2f} % and {rr2:+.2f} % off
the believed r, its L {rl:+.2f} %, its pen offset {rd:+.2f} mm; 1° of gearbox backlash at the
wheel, Coulomb and static friction of 2 % and 3 % of the stall torque, an 11.1 V battery,
0.5 kg with 4.2e-4 kg m² of yaw inertia reflected to the motors, pen drag (0.3 N × 0.3 at D)
and caster drag.  Two measures are given: the paper's e(k), the true pen at tick k against the
point commanded at tick k − 1, and the Hausdorff distance between the ink and the path (the
larger of the ink's distance from the path and the path's distance from the ink, so a skipped
or shortened stroke counts); `max_error_mm` in `omnipen sim --json` and report.json is the
latter.  On the circle the realistic plant gives {cr:.3f} mm (Hausdorff) and {cre:.3f} mm
(e(k)), on the square {sr:.3f} and {sre:.3f} mm, the order of the paper's hardware figure
(within 3.0 mm); the ideal plant's e(k) is {ci:.3f} and {si:.3f} mm.

The cause rows run each group of imperfections alone on the ideal plant (circle,
Hausdorff): the wheel radii, the wheel base and the pen offset dominate, all three fixed
points of the odometry that `omnipen calibrate` corrects; backlash comes next.  The traction
limit is the exception: rubber on paper (μ ≈ 0.7) carries about 1.7 m/s² for this body, but
the firmware steps each wheel's set-point once per Tc and its PID (ωn ≈ 230 rad/s) drives the
wheels at up to ~50 m/s² (measured on the plant's contact speeds), so with the limit on, the
wheels slip on every step and the drawing fails.  `realistic` therefore ships with
`traction_mu = 0`: the limit is modelled and measured here, and would need the set-points
ramped over Tc (a firmware change) before a real robot of this size could draw with it.

![Set-point step](figures/realistic_step.png)

A set-point step of wheel 1 and back on the realistic plant: the dead zone leaves the gear
output a few counts short of the set-point (the integrator frees it only slowly), and the
wheel follows the gear output through the gearbox's dead band, so it starts late and stops
short by the band (0.98 mm at the tyre) after the reversal while the encoder, on the motor
shaft, sees nothing of it.

`omnipen calibrate` (UMBmark, Borenstein & Feng 1996, adapted to the pen: host/client/
calibration.py) draws 100 mm squares clockwise and counter-clockwise on the emulator and
reads the return errors from the true ink; its E_max,syst before and after the correction are
the "calibration" rows, and the circle and square drawn with the robot TOML it wrote
({CALIBRATED}) are the "calibrated" rows.

## Figures 9 and 10: a map outline

![Figs. 9 and 10](figures/fig9_10_map.png)

The paper's Taiwan map is not available, so the outline is a seeded synthetic island
(`island_outline`, seed {m["seed"]}): {m["outline_points"]} points, {m["width_mm"]:.1f} ×
{m["height_mm"]:.1f} mm, {m["outline_length_mm"]:.0f} mm long.  Douglas–Peucker with
ε = {m["epsilon_mm"]} mm keeps {m["dp_knots"]} points (the paper: 42); the cubic B-spline on
those knots has {m["cubic_control_points"]} control points (the paper: 44; always knots + 2)
and stays within {m["cubic_fit_max_error_mm"]:.2f} mm of the outline.  Spread over 10 s as the
paper drew it, the largest tracking error is {m["linear_max_error_mm"]:.3f} mm for the polyline
and {m["cubic_max_error_mm"]:.3f} mm for the cubic (the paper: within 1.0 mm on hardware).

## Section 3.1: the error bound with an orientation error δ

With θ̂ = θ + δ the error dynamics are eq. 9 whatever the yaw does; their steady state for a
constant reference velocity has |e| = 2 sin(δ/2)·‖ṗ_r‖/k, which the paper approximates as
|e_i| ≤ δm/k_i.  The "§3.1" rows compare the largest |e1| of the continuous law with δm/k1
(m = 50 mm/s): the bound holds to within the small excess from the circle's turning velocity
and the square's corners.

That analysis assumes the position in the feedback is measured, with only the Jacobian using
the wrong yaw.  On the robot the position comes from odometry (eqs. 14–16), which integrates
each wheel step along the same wrong heading, so the estimated path is the true one rotated by
δ about the start, and the controller draws the reference rotated by −δ.  The error then grows
with the distance from the start, 2 sin(δ/2) times that distance, instead of staying at δm/k:
the "beyond §3.1" rows show the discrete law on the circle reaching 2 sin(δ/2)·2R at the point
opposite the start.
"""


def _cmd_all(args: argparse.Namespace) -> int:
    out: Path = args.out or (ROOT / ("build/results-fast" if args.fast else "docs"))
    figs = out / "figures"
    t_start = time.perf_counter()
    step = 15.0 if args.fast else 1.0
    notes: dict[str, Any] = {}
    sweeps = {}
    for fig, name in (("5", "circle"), ("6", "square")):
        sw = sweep(name, FIG_D_MM, step)
        sweeps[name] = sw
        title = f"Fig. {fig}: {name}, continuous law, k1 = k2 = 20"
        plot_sweep(sw, figs / f"fig{fig}_{name}_theta.png", title)
        print(f"fig {fig}: {name} sweep done ({time.perf_counter() - t_start:.0f} s)")
    if not args.fast:
        wide = [sweep(name, parse_d_list(WIDE_D), 5.0) for name in ("circle", "square")]
        plot_wide_d(wide, figs / "beyond_theta_vs_D.png")
        notes["wide"] = [w.summary() for w in wide]
    from firmware_model.plant_profile import load_plant
    from firmware_model.sim import simulate
    from host.commands.sim import load_path, reference_of, robot_profile

    profile = robot_profile(50.0)
    for fig, name in (("7", "circle"), ("8", "square")):
        target = load_path(name, 50.0, profile.tc_ms / 1000.0)
        res = simulate(reference_of(target), profile, theta0=0.0)
        title = f"{name}, discrete law, D = 50 mm, 50 mm/s"
        plot_tracking(res, figs / f"fig{fig}_{name}_tracking.png", title)
        notes[name] = res
        real = simulate(reference_of(target), profile, theta0=0.0, plant=load_plant("realistic"))
        plot_tracking(real, figs / f"fig{fig}_{name}_tracking_realistic.png", f"{title}, realistic")
        notes[f"{name}_realistic"] = real
    plot_step(figs / "realistic_step.png")
    run = map_experiment()
    plot_map(run, figs / "fig9_10_map.png")
    notes["map"] = run.summary
    rows = [r for r in table_rows() if not (args.fast and r.slow)]
    cache: dict[str, dict[str, Any]] = {}
    values = []
    for row in rows:
        if row.command not in cache:
            cache[row.command] = run_command(row.command)
        values.append(format_value(lookup(cache[row.command], row.key), row.decimals))
    print(f"table: {len(rows)} rows, {len(cache)} commands ({time.perf_counter() - t_start:.0f} s)")
    text = render_results(rows, values, sweeps, notes, fast=args.fast)
    out.mkdir(parents=True, exist_ok=True)
    (out / "RESULTS.md").write_text(text, encoding="utf-8")
    print(f"wrote {out / 'RESULTS.md'} and {figs}/ ({time.perf_counter() - t_start:.0f} s)")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; returns the exit code."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or (argv[0].startswith("-") and argv[0] not in ("-h", "--help")):
        argv = ["all", *argv]
    args = build_parser().parse_args(argv)
    func: Callable[[argparse.Namespace], int] = args.func
    return func(args)


if __name__ == "__main__":
    sys.exit(main())
