"""The device core's jitted tick loop (firmware_model.fastrun) against the per-tick Python loop.

``DeviceCore(fast=False)`` steps every Tc tick in Python, the reference; the default runs a
RUNNING device's ticks in one kernel call.  Both are driven through the same command script at
cycles that are not tick-aligned (partial ticks, reads inside the trajectory unit's latency),
through pen lifts with and without a settle time, an underrun, PAUSE/RESUME, an ESTOP and a
watchdog trip, and must agree bit for bit on every per-tick row, the 1 ms path, the ink, the
tracking error, STATUS and the events.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

from firmware_model.device import DeviceCore, telemetry_of
from firmware_model.plant_profile import load_plant
from firmware_model.profile import DEFAULT_PROFILE

TC = DEFAULT_PROFILE.tc_cycles


def _points(n: int) -> list[tuple[int, int, bool]]:
    """A wandering path with a pen lift every 40 points (two pen-up points each)."""
    k = np.arange(n)
    x = np.round(30_000 * np.sin(k / 37.0) + 300.0 * k).astype(int)
    y = np.round(20_000 * np.cos(k / 23.0)).astype(int)
    return [(int(a), int(b), bool(i % 40 >= 2)) for i, (a, b) in enumerate(zip(x, y, strict=True))]


def _run(script: Callable[[DeviceCore, list[Any]], None], fast: bool, **kw: Any) -> list[Any]:
    core = DeviceCore(record=True, fast=fast, **kw)
    log: list[Any] = []
    script(core, log)
    rows = core.tick_records()
    cycles, path = core.true_path()
    # The kernel runs partial ticks (checkpoints end mid-tick) and stopped devices too; only
    # underrun ticks, the end of a job and a watchdog trip go tick by tick: it ran 93-100 %
    # of all ticks (472 of 509, 140 of 140, 472 of 509).
    ticks = core.cycle // TC
    log.append(core.fast_ticks > 0.9 * ticks if fast else core.fast_ticks == 0)
    log += [
        np.nan_to_num(rows, nan=-9e99).tobytes(),
        cycles.tobytes(),
        path.tobytes(),
        core.ink_digest(),
        core.tracking_error(),
        core.status(),
        core._cs.tobytes(),
        core._ps.tobytes(),
    ]
    return log


def _checkpoint(core: DeviceCore, log: list[Any], cycle: int) -> None:
    core.run_until(cycle)
    st = core.status()
    # telemetry() (the emulator's STATUS) is status()'s projection, read the cheap way.
    assert core.telemetry() == telemetry_of(st)
    log.append((st, core.pop_events(), core.ink_length_um()))


def _event_kinds(log: list[Any]) -> set[str]:
    return {ev.kind.name for entry in log if isinstance(entry, tuple) for ev in entry[1]}


def _drawing(core: DeviceCore, log: list[Any]) -> None:
    """Refills at odd cycles, one underrun, a pause, reads inside L_TRAJ windows, DONE."""
    pts = _points(230)
    rng = np.random.default_rng(4)
    core.push_points(0, pts[:30], False)
    sent = 30
    cycle = 0
    for step in range(60):
        cycle += int(rng.integers(1, 9 * TC))
        _checkpoint(core, log, cycle)
        core.kick_watchdog()
        if step == 30:
            core.pause()
        if step == 33:
            core.resume()
        if sent < len(pts) and step >= 12:  # the first 30 points run out before: underrun
            take = min(core.free_slots, 12, len(pts) - sent)
            core.push_points(sent, pts[sent : sent + take], sent + take == len(pts))
            sent += take
    for _ in range(5):
        cycle += 40 * TC
        _checkpoint(core, log, cycle)
        core.kick_watchdog()


def _estop_and_watchdog(core: DeviceCore, log: list[Any]) -> None:
    """An ESTOP mid-stroke, a new job, then a host that goes silent (watchdog trip)."""
    pts = _points(120)
    core.push_points(0, pts[:100], False)
    _checkpoint(core, log, 31 * TC + 12_345)
    core.estop()
    _checkpoint(core, log, 40 * TC + 7)
    core.clear_fault()
    core.push_points(0, pts, True)
    _checkpoint(core, log, 50 * TC + 999_999)
    _checkpoint(core, log, 140 * TC)  # 90 ticks without a kick: the watchdog trips


@pytest.mark.parametrize("plant", ["ideal", "realistic"])
def test_fast_loop_matches_per_tick_loop(plant: str) -> None:
    p = load_plant(plant)
    for script in (_drawing, _estop_and_watchdog):
        fast, slow = _run(script, True, plant=p, seed=2), _run(script, False, plant=p, seed=2)
        assert len(fast) == len(slow)
        for a, b in zip(fast, slow, strict=True):
            assert a == b
        kinds = _event_kinds(fast)
        assert kinds == ({"UNDERRUN", "DONE"} if script is _drawing else {"FAULT", "WATCHDOG"})


def test_fast_loop_without_settle_time() -> None:
    """Zero pen-settle: the contact changes at the tick of the pen command."""
    profile = DEFAULT_PROFILE.replace(pen_settle_ms=0)
    fast = _run(_drawing, True, profile=profile)
    assert fast == _run(_drawing, False, profile=profile)
    assert _event_kinds(fast) == {"UNDERRUN", "DONE"}


def _unrecorded(core: DeviceCore) -> list[Any]:
    log: list[Any] = []
    _drawing(core, log)
    strokes = core.ink_strokes(all_jobs=True)
    ink = [s.tobytes() for s in strokes]
    state = [core._cs.tobytes(), core._ps.tobytes()]
    return [*log, len(strokes), *ink, core.ink_digest(), core.tracking_error(), *state]


@pytest.mark.parametrize("small", [False, True])
def test_fast_loop_without_recording(small: bool) -> None:
    """Not recording, the kernel writes the pen samples into blocks the ink keeps views of;
    the strokes must be the per-tick loop's (which copies them).  ``small``: kernel calls of
    at most 64 strobes into blocks of 71 rows, so that calls stop at that bound mid-tick and
    most of them start a new block."""
    core = DeviceCore(fast=True, seed=2)
    if small:
        core._fast_max = 64
        core._kblock = np.empty((71, 3))
    fast = _unrecorded(core)
    assert fast == _unrecorded(DeviceCore(fast=False, seed=2))
    assert core.fast_ticks > 450  # measured 472 of 509 ticks, as recording
