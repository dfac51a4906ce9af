"""Replay a record file headless: the same received bytes at the same cycles, a fresh device.

The record holds the device configuration (profile, telemetry rate, boot epoch, link
settings) and every byte the device's UART received with its arrival cycle.  A replay
builds a device from that configuration, injects the bytes straight into its receive
line (no faults: they are already in the recorded bytes), runs to the recorded end cycle
and compares its run digest (every transmitted byte with its cycle, plus the ink digest)
and ink digest with the ones the live run ended with.  The record also names the omnipen
that wrote it, so a replay that differs can say whether another version's model made it.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from firmware_model.emulator.device import DeviceConfig, EmulatedDevice
from firmware_model.emulator.record import load_recording
from protocol.errors import ReplayError
from protocol.provenance import describe, provenance


@dataclass(frozen=True)
class ReplayResult:
    run_digest: str
    ink_sha256: str
    recorded_run_digest: str
    recorded_ink_sha256: str
    end_cycle: int
    bytes_replayed: int
    device: EmulatedDevice
    recorded_by: dict[str, str] | None
    replayed_by: dict[str, str]

    @property
    def identical(self) -> bool:
        return (
            self.run_digest == self.recorded_run_digest
            and self.ink_sha256 == self.recorded_ink_sha256
        )

    def difference(self) -> str:
        """One line on how the replay differs, naming both omnipens if they are not the same."""
        text = (
            f"replay differs from the recording: run digest {self.run_digest[:16]} "
            f"vs {self.recorded_run_digest[:16]}, ink {self.ink_sha256[:16]} "
            f"vs {self.recorded_ink_sha256[:16]}"
        )
        if self.recorded_by != self.replayed_by:
            text += (
                f" (recorded by {describe(self.recorded_by)}, "
                f"replayed by {describe(self.replayed_by)})"
            )
        return text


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
        recorded_by=rec.written_by,
        replayed_by=provenance(),
    )
