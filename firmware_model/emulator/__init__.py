"""The emulated omnipen robot: the firmware model behind a pseudo-terminal, in virtual time.

Layers (each importable and testable on its own):

* :mod:`.device` — :class:`~.device.EmulatedDevice`, sans I/O: host bytes in at virtual
  cycles, device bytes out at cycles; the 115200 8N1 line both ways (:mod:`.line`), seeded
  faults (:mod:`.faults`), the link core and the message adapter (:mod:`.bridge`).
* :mod:`.runner` — the loop that paces the device against a wall clock (:mod:`.pacing`) and
  holds virtual time for a slow host (:mod:`.hold`); :mod:`.cosim` runs it against a
  scripted host on a simulated clock.
* :mod:`.frontend` — the pty (:mod:`.ptyport`), signals and output files: ``omnipen emulator``.
* :mod:`.record` / :mod:`.replay` — record the bytes the device received, replay headless.
* :mod:`.paper` — the virtual paper (PNG/SVG) and the trace export.
* :mod:`.spawn` — start an emulator as a child process: :func:`spawn` →
  :class:`EmulatorProcess` with ``.port``, ``.drop_link()``, ``.stop()``;
  :mod:`.protocol_emu` — the same as a pyserial URL, ``emu://?speed=max``.

See docs/EMULATOR.md for how virtual time relates to the host's writes.
"""

from __future__ import annotations

from firmware_model.emulator.spawn import EmulatorProcess, spawn

__all__ = ["EmulatorProcess", "spawn"]
