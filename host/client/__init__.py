"""The omnipen robot client: opens a serial port, handshakes, streams a plan, reports.

The same code drives real hardware (``/dev/rfcomm0``) and the emulator (its pty); only the port
name differs.  Entry points::

    draw(DrawRequest(plan, port="emu", out_dir=...)) -> DrawOutcome     # drawing.py
    Session(url).open() -> DeviceInfo; DrawJob(session, xy, pen, tc_s).run() -> JobResult
    probe(url) -> DeviceInfo | str; scan(extra_ports) -> list[PortInfo]  # probe.py

Modules, one concept each: ``port`` (opening), ``linkio`` (port <-> link core), ``session``
(handshake, version check, reconnect), ``backoff`` (reconnect policy), ``stream`` (batches
under credit), ``job`` (one drawing: prepare, stream, recover, ESTOP), ``telemetry``
(STATUS/EVENT, odometry error), ``robot`` (CONFIGURE settings), ``progress`` (the bar),
``report`` (report.json), ``figures`` (drawn.png, error.png), ``outputs`` (the four files),
``drawing`` (the whole main job, emulator included), ``probe`` (``omnipen ports``).
"""

from __future__ import annotations
