"""The omnipen robot client: opens a serial port, handshakes, streams a plan, reports.

The same code drives real hardware (``/dev/rfcomm0``) and the emulator (its pty); only the port
name differs.  Modules: ``port`` (opening), ``backoff`` (reconnect policy), ``progress`` (bar),
``report`` (report.json), ``figures`` (drawn.png, error.png).
"""

from __future__ import annotations
