"""Time the firmware model's calls as the emulator makes them, per CoreLike method (prints
figures; not a test).

One run of ``tools/profile_emulator.py``'s drawing (the real Runner and scripted host on the
simulated wall clock) is recorded at the :class:`~firmware_model.emulator.bridge.CoreLike`
boundary: every call the emulated device makes on its :class:`CoreBridge`, with its
arguments and result.  The calls are then replayed on fresh bridges, nothing else running in
between, and timed per method (the minimum over ``--runs`` replays, wall clock: the
machine's other load shows in the figures).  The first replay must give every recorded
result back, equal (the STATUS messages, events, credits and, at the end, the ink digest
and SIM_REPORT), or the tool stops: a speed-up of the model moved no bit.

Usage: ``python tools/bench_core_calls.py [--drawing-s 60] [--plant realistic|ideal]
[--runs 15] [--traffic free-run|default]`` (the device's periodic traffic, as in
``tools/profile_emulator.py``).
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

from emulator_realtime import drawing
from profile_emulator import add_traffic_option

from firmware_model.emulator.bridge import CoreBridge
from firmware_model.emulator.device import DeviceConfig, EmulatedDevice
from firmware_model.emulator.scripted_host import ScriptedHost
from firmware_model.emulator.wallsim import run_two_clocks
from firmware_model.plant_profile import load_plant

#: One recorded call: method or property name, positional and keyword arguments (None for a
#: property read) and the result.
Call = tuple[str, tuple[Any, ...] | None, dict[str, Any], Any]


class _Recorder:
    """Stands in for the device's CoreBridge and logs every call made on it."""

    def __init__(self, bridge: CoreBridge, log: list[Call]) -> None:
        self._bridge = bridge
        self._log = log

    def __getattr__(self, name: str) -> Any:
        bridge, log = self._bridge, self._log
        if isinstance(getattr(type(bridge), name, None), property):
            value = getattr(bridge, name)
            log.append((name, None, {}, value))
            return value
        fn: Callable[..., Any] = getattr(bridge, name)

        def call(*args: Any, **kw: Any) -> Any:
            result = fn(*args, **kw)
            log.append((name, args, kw, result))
            return result

        return call


def record(seconds: float, plant: str, traffic: str) -> tuple[DeviceConfig, list[Call]]:
    """The CoreLike calls of one emulated drawing, then its ink digest and SIM_REPORT."""
    config = DeviceConfig(plant=load_plant(plant))
    dev = EmulatedDevice(config.free_run() if traffic == "free-run" else config)
    bridge = dev.core
    assert isinstance(bridge, CoreBridge)
    log: list[Call] = []
    dev.core = _Recorder(bridge, log)
    run_two_clocks(dev, ScriptedHost(drawing(seconds)), rate=1000.0)
    log.append(("ink_digest", (), {}, bridge.ink_digest()))
    log.append(("sim_report", (), {}, bridge.sim_report()))
    return dev.config, log


def replay(cfg: DeviceConfig, log: list[Call], *, check: bool) -> dict[str, float]:
    """Seconds spent in each method over one replay on a fresh bridge."""
    bridge = CoreBridge(cfg.profile, seed=cfg.plant_seed, plant=cfg.plant)
    spent: dict[str, float] = {}
    clock = time.perf_counter
    for name, args, kw, result in log:
        t0 = clock()
        got = getattr(bridge, name) if args is None else getattr(bridge, name)(*args, **kw)
        spent[name] = spent.get(name, 0.0) + clock() - t0
        if check and got != result:
            raise SystemExit(f"replay differs at {name}{args}: {got!r} != {result!r}")
    return spent


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--drawing-s", type=float, default=60.0)
    ap.add_argument("--plant", default="realistic", help="ideal or realistic (default)")
    ap.add_argument("--runs", type=int, default=15)
    add_traffic_option(ap)
    args = ap.parse_args()
    cfg, log = record(args.drawing_s, args.plant, args.traffic)
    replay(cfg, log, check=True)  # also the warm-up
    runs = [replay(cfg, log, check=False) for _ in range(args.runs)]
    counts: dict[str, int] = {}
    for name, *_ in log:
        counts[name] = counts.get(name, 0) + 1
    best = {name: min(r[name] for r in runs) for name in counts}
    total = min(sum(r.values()) for r in runs)
    print(
        f"{len(log)} CoreLike calls of a {args.drawing_s:.0f} s drawing ({args.plant} plant, "
        f"{args.traffic} traffic) "
        f"replayed, every result as recorded; {total * 1e3:.1f} ms in all (min of {args.runs})"
    )
    print("method            calls   ms (min)   us per call")
    for name in sorted(best, key=lambda n: -best[n]):
        ms = best[name] * 1e3
        print(f"{name:16s} {counts[name]:6d} {ms:10.1f} {ms * 1e3 / counts[name]:13.1f}")


if __name__ == "__main__":
    main()
