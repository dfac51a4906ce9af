"""The runner, hold rule and adapter against a kinematic stand-in core (fakecore)."""

from __future__ import annotations

from firmware_model.emulator.cosim import cosimulate
from firmware_model.emulator.device import DeviceConfig, EmulatedDevice
from firmware_model.emulator.faults import FaultSpec
from firmware_model.emulator.scripted_host import ScriptedHost
from protocol import messages as m

from .fakecore import FakeCore


def _points(n: int) -> list[m.Point]:
    return [m.Point(1000 * i, 500 * (i % 7), i % 5 != 0) for i in range(n)]


def _device(faults: FaultSpec | None = None, seed: int = 0) -> EmulatedDevice:
    return EmulatedDevice(DeviceConfig(), faults=faults, seed=seed, core=FakeCore())


def test_clean_run_finishes_with_all_points_and_no_underrun() -> None:
    res = cosimulate(_device(), ScriptedHost(_points(300)), speed=None)
    assert res.finished
    core = res.device.core
    assert core.points_executed == 300
    kinds = [e["kind"] for e in res.device.event_log]
    assert kinds == ["done"]
