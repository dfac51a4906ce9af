"""The drawing report: what one ``omnipen draw`` run did, as ``report.json``.

Robot time (``duration_s``) is the device's own clock; ``wall_s`` is the host's.
``max_error_mm`` is the Hausdorff distance between the ink and the plan (the larger of
``ink_to_plan_mm`` and ``plan_to_ink_mm``); ``ek_max_error_mm`` and ``rms_error_mm`` are the
paper's e(k).  A resumed job's odometry sees only what was drawn after the client re-attached:
its ``plan_to_ink_mm`` covers the plan from ``error_from_point`` on (``coverage`` still counts
the whole picture).  On an emulator the ink is its true pen path and e(k) and ``ink_trace_sha256``
come from its SIM_REPORT; on real hardware both come from odometry telemetry and the digest
is null.
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

#: Bumped when a key is removed or changes meaning (adding keys keeps the version).
REPORT_SCHEMA = 2  # 2: max_error_mm became the two-sided (Hausdorff) distance


@dataclass
class Report:
    """Figures of one drawing run; ``to_json`` gives the report.json object."""

    input: str = ""
    port: str = ""
    completed: bool = False
    stopped_by: str | None = None  # None, "ctrl-c" or an error message
    duration_s: float = 0.0
    wall_s: float = 0.0
    estimated_duration_s: float = 0.0
    points: int = 0
    points_executed: int = 0
    ink_length_mm: float = 0.0
    travel_length_mm: float = 0.0
    max_error_mm: float | None = None  # Hausdorff distance ink <-> plan
    ink_to_plan_mm: float | None = None
    plan_to_ink_mm: float | None = None
    error_from_point: int = 0  # plan_to_ink_mm covers plan points from here on (resumed job)
    ek_max_error_mm: float | None = None  # the paper's e(k)
    rms_error_mm: float | None = None  # e(k)
    error_source: str = "odometry"  # "sim" (true pen path) or "odometry"
    coverage: float | None = None  # of the picture's edge pixels by the ink (plan with picture)
    excess: float | None = None  # ink farther than 1.5 px from every edge pixel
    frames_sent: int = 0
    frames_retransmitted: int = 0
    frames_received: int = 0
    crc_errors: int = 0
    device_crc_errors: int = 0
    naks: int = 0
    underruns: int = 0
    reconnects: int = 0
    ink_trace_sha256: str | None = None
    device: dict[str, Any] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        """A JSON-ready dict, floats rounded to the µm/µs they are meaningful to."""
        out: dict[str, Any] = {"schema": REPORT_SCHEMA}
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            out[f.name] = round(value, 6) if isinstance(value, float) else value
        return out


def write_report(report: Report, path: str | Path) -> Path:
    """Write ``report`` as indented JSON to ``path`` and return the path."""
    p = Path(path)
    p.write_text(json.dumps(report.to_json(), indent=2, sort_keys=False) + "\n")
    return p
