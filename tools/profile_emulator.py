"""Profile the emulator's loop at --speed max without a pty (prints figures; not a test).

The real :class:`~firmware_model.emulator.runner.Runner` and the scripted link-core host
run as two processes on one simulated wall clock (:mod:`firmware_model.emulator.wallsim`),
so the figures are CPU time of this process only, split into the runner's step (device,
link core, line), the firmware model inside it (``DeviceCore.run_until``) and the host,
then cProfile's top entries of one more run.  The drawing is
``tools/emulator_realtime.py``'s zigzag; the headless model on the same points is the
yardstick.

Usage: ``python tools/profile_emulator.py [--drawing-s 60] [--plant realistic|ideal]
[--top 20] [--runs 3] [--traffic free-run|default]``.  The machine's other load makes the
CPU figures noisy; the minimum of ``--runs`` is printed.
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

from emulator_realtime import drawing, headless

import firmware_model.device as core_mod
from firmware_model.emulator.device import DeviceConfig, EmulatedDevice
from firmware_model.emulator.runner import Runner
from firmware_model.emulator.scripted_host import ScriptedHost
from firmware_model.emulator.wallsim import WallRun, run_two_clocks
from firmware_model.plant_profile import load_plant
from protocol import messages as m

_spent = {"runner": 0.0, "core": 0.0}


def _timed(key: str, fn: Callable[..., Any]) -> Callable[..., Any]:
    def wrapper(*args: Any, **kw: Any) -> Any:
        t = time.process_time()
        try:
            return fn(*args, **kw)
        finally:
            _spent[key] += time.process_time() - t

    return wrapper


def add_traffic_option(ap: argparse.ArgumentParser) -> None:
    """``--traffic free-run|default``: the device's periodic traffic (see the help)."""
    ap.add_argument(
        "--traffic",
        choices=("free-run", "default"),
        default="free-run",
        help="the device's periodic traffic: as the emulator sends it at --speed max "
        "(free-run, default) or at finite speeds (STATUS 10 Hz, 100 ms keepalive)",
    )


def _pair(pts: list[m.Point], plant: str, traffic: str) -> tuple[EmulatedDevice, ScriptedHost]:
    config = DeviceConfig(plant=load_plant(plant))
    if traffic == "free-run":
        config = config.free_run()
    return EmulatedDevice(config), ScriptedHost(pts)


def _run(pair: tuple[EmulatedDevice, ScriptedHost]) -> WallRun:
    return run_two_clocks(*pair, rate=1000.0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--drawing-s", type=float, default=60.0)
    ap.add_argument("--plant", default="realistic", help="ideal or realistic (default)")
    ap.add_argument("--top", type=int, default=20, help="cProfile entries to print")
    ap.add_argument("--runs", type=int, default=3)
    add_traffic_option(ap)
    args = ap.parse_args()
    pts = drawing(args.drawing_s)
    virtual, _, cpu = headless(pts, args.plant)
    print(f"headless model: {virtual:.2f} s in {cpu:.3f} s of CPU ({virtual / cpu:.0f}x)")
    _run(_pair(pts, args.plant, args.traffic))  # warm-up: numba's compiled kernels are loaded
    step, core_run = Runner.step, core_mod.DeviceCore.run_until
    Runner.step = _timed("runner", step)  # type: ignore[method-assign]
    core_mod.DeviceCore.run_until = _timed("core", core_run)  # type: ignore[method-assign]
    best: tuple[float, float, float, WallRun] | None = None
    try:
        for _ in range(args.runs):
            pair = _pair(pts, args.plant, args.traffic)
            _spent.update(runner=0.0, core=0.0)
            t0 = time.process_time()
            run = _run(pair)
            total = time.process_time() - t0
            if best is None or total < best[0]:
                best = (total, _spent["runner"], _spent["core"], run)
    finally:
        Runner.step = step  # type: ignore[method-assign]
        core_mod.DeviceCore.run_until = core_run  # type: ignore[method-assign]
    assert best is not None
    total, runner, core, run = best
    dev = run.device
    v = dev.now / dev.timing.clock_hz
    print(
        f"emulator loop, {v:.2f} s virtual, CPU (min of {args.runs}): {total:.3f} s "
        f"({v / total:.0f}x): runner steps {runner:.3f} s, of which the firmware model "
        f"{core:.3f} s; host and the simulated pty {total - runner:.3f} s"
    )
    s = run.runner.stats
    print(
        f"  {s.steps} runner steps, {dev.steps} device steps "
        f"({(runner - core) / dev.steps * 1e6:.0f} us of CPU each outside the firmware "
        f"model), {dev.link.stats.frames_sent} frames sent, "
        f"{dev.link.stats.frames_received} received, {s.answer_waits} answer waits"
    )
    pair = _pair(pts, args.plant, args.traffic)
    prof = cProfile.Profile()
    prof.enable()
    _run(pair)
    prof.disable()
    print(f"cProfile of one more run, top {args.top} by own time (the profiler slows it):")
    pstats.Stats(prof).sort_stats("tottime").print_stats(args.top)


if __name__ == "__main__":
    main()
