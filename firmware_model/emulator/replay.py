"""Replay a record file headless: the same received bytes at the same cycles, a fresh device.

The record holds the device configuration (profile, telemetry rate, boot epoch, link
settings) and every byte the device's UART received with its arrival cycle.  A replay
builds a device from that configuration, injects the bytes straight into its receive
line (no faults: they are already in the recorded bytes), runs to the recorded end cycle
and compares its run digest (every transmitted byte with its cycle, plus the ink digest)
and ink digest with the ones the live run ended with.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from firmware_model.emulator.device import DeviceConfig, EmulatedDevice
from firmware_model.emulator.record import load_recording
from protocol.errors import ReplayError


@dataclass(frozen=True)
class ReplayResult:
    run_digest: str
    ink_sha256: str
    recorded_run_digest: str
    recorded_ink_sha256: str
    end_cycle: int
    bytes_replayed: int
    device: EmulatedDevice

    @property
    def identical(self) -> bool:
        return (
            self.run_digest == self.recorded_run_digest
            and self.ink_sha256 == self.recorded_ink_sha256
        )


def replay(path: str | Path) -> ReplayResult:
    """Re-run a record file; raises ReplayError if it cannot be read."""
    rec = load_recording(path)
    try:
        config = DeviceConfig.from_json(rec.meta["device"])
        end = int(rec.result["end_cycle"])
        want_run = str(rec.result["run_digest"])
        want_ink = str(rec.result["ink_sha256"])
    except (KeyError, TypeError, ValueError) as err:
        raise ReplayError(f"{path}: record metadata incomplete ({err})") from err
    device = EmulatedDevice(config)
    device.inject_arrivals(rec.cycles, rec.data)
    device.run_until(end)
    summary = device.summary()
    return ReplayResult(
        run_digest=summary["run_digest"],
        ink_sha256=summary["ink_sha256"],
        recorded_run_digest=want_run,
        recorded_ink_sha256=want_ink,
        end_cycle=end,
        bytes_replayed=len(rec.data),
        device=device,
    )
