"""Benchmark the device model: simulated seconds per wall-clock second for a 90 s drawing.

The drawing is synthetic and deterministic: 4500 Tc points (90 s at Tc = 20 ms) in 30 strokes
of a wandering Lissajous curve at up to ~70 mm/s, with pen lifts (and their 150 ms servo
settles) between strokes, about the size and pace of the paper's building picture (section 6:
2702 points, ~90 s).  Each run is a full :func:`firmware_model.sim.simulate` (fixed-point
device, plant and recording; the trace and ink digests, computed on first use, are timed
apart).  Prints the median of 5 runs after one warm-up run
(JIT compile or cache load, timed separately), for the fixed-point device on the ideal and
the realistic plant (firmware_model/plants) and for the float reference.  Wall time depends
on machine load: on a shared 2-core machine the figures are pessimistic; the CPU-time figure
(``time.process_time``) is less so.  The digests (ink: what SIM_REPORT reports; trace:
every per-tick row and 1 ms sample) show that a speed-up moved no bit.

``--breakdown`` prints, per plant, where a 1 ms step (one Ts) of the fixed-point device goes:
the plant alone, then with the pen position, then with the controller (PID every Ts, law and
odometry every Tc), each replayed in a jitted loop from one recorded run of the drawing (its
register trace: the duties and the law's targets; the replay must reproduce that run's 1 ms
path and registers bit for bit, or the tool stops), then the device kernel as
:func:`~firmware_model.sim.simulate` calls it and the whole of ``simulate``.  The levels
are timed in turn, round after round (the machine's speed drifts); a part's own cost is the
median over the rounds of the step from the level above (its marginal cost: what overlaps
with the rest is not counted twice).  It also prints the latency floor of the
realistic plant: the serial chain of dependent operations through one of its sub-steps
(``_CHAIN``, read off :func:`firmware_model.plant._real_step`), each operation's latency
measured on this machine, times the realistic plant's ``substeps``.

Usage: ``python tools/bench_firmware.py [--runs N] [--breakdown]``.
"""

from __future__ import annotations

import argparse
import math
import mmap
import resource
import statistics
import time
from collections.abc import Callable
from typing import Any

import numpy as np
from numba import njit
from numpy.typing import NDArray

from firmware_model import fastrun
from firmware_model.ctrl_fixed import tick_run
from firmware_model.ctrl_layout import ARCH_INDEX, ARCH_REGISTERS, CS_PWM
from firmware_model.device import DeviceCore
from firmware_model.params import fixed_params
from firmware_model.plant import (
    PS_CONTACT,
    new_plant_state,
    pen_position,
    place,
    plant_params,
    plant_step_latched,
)
from firmware_model.plant_profile import PlantProfile, load_plant
from firmware_model.profile import DEFAULT_PROFILE
from firmware_model.reference import Reference
from firmware_model.sim import drive, simulate


def drawing(n: int = 4500, strokes: int = 30) -> Reference:
    """The benchmark drawing: ``n`` points, ``strokes`` pen-down strokes."""
    t = np.arange(n) * 0.02
    x = 60.0 * np.sin(2 * np.pi * t / 17.0) + 20.0 * np.sin(2 * np.pi * t / 3.1)
    y = 40.0 * np.sin(2 * np.pi * t / 11.0) + 10.0 * np.cos(2 * np.pi * t / 2.3)
    per = n // strokes
    pen = (np.arange(n) % per) >= 5  # five pen-up travel points at each stroke's start
    return Reference(x, y, pen)


def bench(ref: Reference, runs: int, label: str, **kw: Any) -> None:
    """Print the median realtime factor of ``runs`` simulations after a warm-up, by wall
    clock and by this process's CPU time (less sensitive to other load on the machine), and
    the time of the run's trace and ink digests (computed on demand, so not part of
    simulate)."""
    t0 = time.perf_counter()
    first = simulate(ref, **kw)
    warm = time.perf_counter() - t0
    sim_s = float(first.t_s[-1])
    walls, cpus, digests = [], [], []
    for _ in range(runs):
        t0, c0 = time.perf_counter(), time.process_time()
        res = simulate(ref, **kw)
        walls.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
        c0 = time.process_time()
        assert res.trace_digest == first.trace_digest and res.ink_digest == first.ink_digest
        digests.append(time.process_time() - c0)
    wall = statistics.median(walls)
    cpu = statistics.median(cpus)
    dig = statistics.median(digests)
    print(
        f"{label}: {len(ref)} points, {sim_s:.2f} s simulated (done={first.done}), "
        f"warm-up {warm:.2f} s, median of {runs} runs {wall:.3f} s wall / {cpu:.3f} s CPU "
        f"-> {sim_s / wall:.0f}x real time (wall), {sim_s / cpu:.0f}x (CPU); "
        f"its trace and ink digests {dig * 1e3:.0f} ms CPU ({sim_s / (cpu + dig):.0f}x CPU with "
        f"them); ink digest {first.ink_digest}, trace digest {first.trace_digest}"
    )


@njit(cache=True, **fastrun._NO_NRT)
def _replay_plant(
    ps: NDArray[np.float64],
    fp: NDArray[np.float64],
    duty: NDArray[np.float64],
    contact: NDArray[np.float64],
) -> None:
    """The plant alone over the recorded duties: ``duty[k] = (old1, old2, new1, new2)``."""
    for k in range(duty.shape[0]):
        ps[PS_CONTACT] = contact[k]
        plant_step_latched(ps, fp, duty[k, 0], duty[k, 1], duty[k, 2], duty[k, 3])


@njit(cache=True, **fastrun._NO_NRT)
def _replay_pen(
    ps: NDArray[np.float64],
    fp: NDArray[np.float64],
    duty: NDArray[np.float64],
    contact: NDArray[np.float64],
    path: NDArray[np.float64],
) -> None:
    """:func:`_replay_plant` and the pen sample of each Ts, as the device takes it."""
    for k in range(duty.shape[0]):
        x, y = pen_position(ps, fp)
        path[k, 0] = x
        path[k, 1] = y
        path[k, 2] = contact[k]
        ps[PS_CONTACT] = contact[k]
        plant_step_latched(ps, fp, duty[k, 0], duty[k, 1], duty[k, 2], duty[k, 3])


@njit(cache=True, **fastrun._NO_NRT)
def _replay_device(
    cs: NDArray[np.int64],
    ip: NDArray[np.int64],
    ps: NDArray[np.float64],
    fp: NDArray[np.float64],
    traj: NDArray[np.int64],
    target: NDArray[np.int64],
    contact: NDArray[np.float64],
    path: NDArray[np.float64],
    none: NDArray[np.int64],
) -> None:
    """The controller and plant on the recorded stimulus (the law's strobes and targets):
    :func:`~firmware_model.ctrl_fixed.tick_run` over each run of Ts strobes from a Tc strobe
    or a contact change to the next, as the device kernel calls it."""
    k = 0
    m = traj.shape[0]
    while k < m:
        end = k + 1
        while end < m and traj[end] == 0 and contact[end] == contact[k]:
            end += 1
        ps[PS_CONTACT] = contact[k]
        tx, ty, control = target[k, 0], target[k, 1], target[k, 2]
        tick_run(end - k, cs, ip, ps, fp, path[k:end], contact[k], traj[k], tx, ty, control, none)
        k = end


#: The realistic plant's sub-step as a serial chain, from a contact speed to the next
#: (plant._real_step, wheels side by side): om_b = (u0 - u1)/2L [sub, div]; lat = -D om_b
#: [mul]; mag = sqrt(v² + lat² + vs²) [mul, add, add, sqrt]; torque/mag [div]; /(2L 1e-3)
#: [div]; f_w = 0.5 f_long + that [add]; drive = ... + f_w r 1e-3 / gear [mul, mul, div, add];
#: Karnopp's net = drive - t_c sign [sub]; acc = j00 net0 + j01 net1 [mul, add]; om + h acc
#: [mul, add]; th += h/2 (om + om') [add, mul, add]; th / gear [div]; the backlash band: g -
#: band/2 [sub]; surface = r (psi - psi') / h [sub, mul, div]; the traction clamp [none].
#: The clamps' picks and Karnopp's sign are predicted branches (plant._clamp), not on the
#: chain while predicted; a select (vmaxsd/vminsd) would add its latency, ``minmax`` below.
_CHAIN = {"div": 6, "sqrt": 1, "add": 12, "mul": 8}


@njit(cache=True)
def _lat_add(x: float, c: float, n: int) -> float:
    for _ in range(n):
        x = x + c
    return x


@njit(cache=True)
def _lat_mul(x: float, c: float, n: int) -> float:
    for _ in range(n):
        x = x * c
    return x


@njit(cache=True)
def _lat_div(x: float, c: float, n: int) -> float:
    for _ in range(n):
        x = c / x
    return x


@njit(cache=True)
def _lat_sqrt_add(x: float, c: float, n: int) -> float:
    for _ in range(n):
        x = math.sqrt(x) + c
    return x


@njit(cache=True)
def _lat_minmax(x: float, c: float, n: int) -> float:
    for _ in range(n):
        x = min(max(x, c), 2.0)  # vmaxsd, vminsd
    return x


def _rounds(fs: list[Callable[[], Any]], runs: int) -> list[list[float]]:
    """Seconds of ``runs`` timed calls of each of ``fs`` (after one untimed call each),
    taken in turn so that each round sees the machine in the same state."""
    ts: list[list[float]] = [[] for _ in fs]
    for f in fs:
        f()
    for _ in range(runs):
        for f, t in zip(fs, ts, strict=True):
            t0 = time.perf_counter()
            f()
            t.append(time.perf_counter() - t0)
    return ts


def chain_floor(runs: int, substeps: int) -> float:
    """Print the latency of each operation of :data:`_CHAIN` and the floor of a Ts of a
    non-ideal plant in ``substeps``; returns the floor, ns per Ts."""
    n = 2_000_000
    rounds = _rounds(
        [
            lambda: _lat_add(1.0, 1e-9, n),
            lambda: _lat_mul(1.3, 1.0, n),
            lambda: _lat_div(1.3, 1.7, n),
            lambda: _lat_sqrt_add(1.3, 0.5, n),
            lambda: _lat_minmax(1.3, 0.5, n),
        ],
        max(runs, 9),
    )
    best = [min(t) / n * 1e9 for t in rounds]
    lat = {"add": best[0], "mul": best[1], "div": best[2]}
    lat["sqrt"] = best[3] - best[0]
    lat["minmax"] = best[4] / 2.0
    sub = sum(_CHAIN[op] * lat[op] for op in _CHAIN)
    ops = ", ".join(f"{_CHAIN[op]} {op} x {lat[op]:.2f} ns" for op in _CHAIN)
    ops += f" (a min or max as a select: {lat['minmax']:.2f} ns)"
    print(
        f"  realistic plant's serial chain per sub-step: {ops} = {sub:.1f} ns; x substeps = "
        f"{substeps}: {sub * substeps:.0f} ns per Ts, at most {1e6 / (sub * substeps):.0f}x real "
        f"time for that chain alone"
    )
    return sub * substeps


def breakdown(ref: Reference, name: str, plant: PlantProfile, runs: int) -> None:
    """Print ns per Ts of each level of the fixed-point device on ``plant`` (module doc)."""
    p = DEFAULT_PROFILE
    core = DeviceCore(p, plant=plant, record=True, record_registers=True)
    fp = plant_params(p, plant, 0)  # the core's seed 0
    x0, y0 = round(ref.x_mm[0] * 1000.0) / 1000.0, round(ref.y_mm[0] * 1000.0) / 1000.0
    ps0 = new_plant_state(0)
    place(ps0, fp, x0, y0, 0.0)  # as drive() places the robot (theta0 = 0)
    drive(core, ref)
    tr = core.register_trace()
    path_rec = core.true_path()[1]
    m = len(tr.regs)
    assert len(path_rec) == m
    pwm = [r.name for r in ARCH_REGISTERS].index("pwm1")
    new = tr.regs[:, pwm : pwm + 2].astype(np.float64)
    old = np.vstack([tr.cs0[CS_PWM : CS_PWM + 2].astype(np.float64), new[:-1]])
    duty = np.ascontiguousarray(np.hstack([old, new]))
    contact = np.ascontiguousarray(path_rec[:, 2])
    ip = fixed_params(core.profile)
    none = np.zeros((0, len(ARCH_INDEX)), dtype=np.int64)
    path = np.zeros((m, 3))
    # The replays must be the recorded run, bit for bit.
    ps = ps0.copy()
    _replay_pen(ps, fp, duty, contact, path)
    assert np.array_equal(path, path_rec), "plant replay differs from the recorded run"
    cs = tr.cs0.copy()
    ps = ps0.copy()
    _replay_device(cs, ip, ps, fp, tr.traj, tr.target, contact, path, none)
    assert np.array_equal(path, path_rec), "device replay differs from the recorded run"
    assert np.array_equal(cs[ARCH_INDEX], tr.regs[-1]), "registers differ from the recording"

    kernel_s = [0.0]
    orig = fastrun.run_ticks

    def timed(*a: Any) -> int:
        t0 = time.perf_counter()
        r = orig(*a)
        kernel_s[0] += time.perf_counter() - t0
        return int(r)

    n_sim = len(simulate(ref, plant=plant).path_t_s)  # the job's Ts (the recording has more)
    kern: list[float] = []
    sims: list[float] = []
    faults: list[int] = []

    def run_sim() -> None:
        kernel_s[0] = 0.0
        fastrun.run_ticks = timed  # device.py calls fastrun.run_ticks
        f0 = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
        t0 = time.perf_counter()
        try:
            simulate(ref, plant=plant)
        finally:
            fastrun.run_ticks = orig
        sims.append(time.perf_counter() - t0)
        kern.append(kernel_s[0])
        faults.append(resource.getrusage(resource.RUSAGE_SELF).ru_minflt - f0)

    replays = _rounds(
        [
            lambda: _replay_plant(ps0.copy(), fp, duty, contact),
            lambda: _replay_pen(ps0.copy(), fp, duty, contact, path),
            lambda: _replay_device(
                tr.cs0.copy(), ip, ps0.copy(), fp, tr.traj, tr.target, contact, path, none
            ),
            run_sim,
        ],
        runs,
    )
    kern, sims = kern[1:], sims[1:]  # the untimed first call
    levels = [
        ("plant alone", np.array(replays[0]) / m),
        ("+ pen position", np.array(replays[1]) / m),
        ("+ PID, law and odometry (ctrl_fixed.tick_run)", np.array(replays[2]) / m),
        ("+ tick bookkeeping and recording (fastrun.run_ticks)", np.array(kern) / n_sim),
        ("+ Python glue (the whole simulate)", np.array(sims) / n_sim),
    ]
    print(
        f"breakdown, {name} plant: ns per 1 ms step, cumulative (min / median of {runs} "
        "rounds), and the part's own (median over the rounds of the step from the level above):"
    )
    prev = np.zeros(runs)
    for label, t in levels:
        ns = t * 1e9
        print(
            f"  {label:<54} {ns.min():7.1f} / {np.median(ns):7.1f}  "
            f"part {np.median(ns - prev):6.1f}"
        )
        prev = ns
    print(f"  -> {1e6 / np.median(prev):.0f}x real time by the median round")
    f = statistics.median(faults[1:])
    us = page_fault_us()
    print(
        f"  of which first touches of fresh memory (the recording; numpy temporaries): "
        f"{f:.0f} page faults per run (median) x {us:.1f} us = {f * us * 1e3 / n_sim:.0f} ns "
        f"per Ts"
    )


def page_fault_us() -> float:
    """Microseconds per first touch of a fresh 4 KiB page (min of 3): an anonymous mapping
    (no huge pages unless asked), one write per page."""
    n = 4096  # pages
    best = math.inf
    for _ in range(3):
        with mmap.mmap(-1, n * 4096) as m:
            a = np.frombuffer(m, dtype=np.uint8)
            f0 = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
            t0 = time.perf_counter()
            a[::4096] = 1
            dt = time.perf_counter() - t0
            touched = resource.getrusage(resource.RUSAGE_SELF).ru_minflt - f0
            del a
        best = min(best, dt / max(1, touched) * 1e6)
    return best


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5, help="timed runs (default 5)")
    ap.add_argument(
        "--breakdown", action="store_true", help="ns per 1 ms step per part (module doc)"
    )
    args = ap.parse_args()
    ref = drawing()
    if args.breakdown:
        for name in ("ideal", "realistic"):
            breakdown(ref, name, load_plant(name), args.runs)
        chain_floor(args.runs, load_plant("realistic").substeps)
        return 0
    for name in ("ideal", "realistic"):
        plant = load_plant(name)
        bench(ref, args.runs, f"fixed-point device, {name} plant", plant=plant)
    bench(ref, args.runs, "float reference, ideal plant", fixed=False)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
