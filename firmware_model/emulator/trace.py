"""``--trace OUT.npz``: the run's machine-readable trace, for drawn/error figures on the host.

Arrays (NumPy ``.npz``, lengths per tick unless stated):

* whatever the firmware model's per-tick trace holds (:meth:`CoreLike.trace`), e.g.
  ``t_s``, the reference, the true pen path, the odometry estimate, the tracking error
  (see :mod:`firmware_model.emulator.bridge` for the exact keys);
* ``ink_xy_mm`` (N, 2) and ``ink_stroke`` (N,): the true pen-down path as drawn on the
  virtual paper, with a stroke number per vertex;
* ``meta``: JSON with the ink digest, the summary's key figures and the event list.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from firmware_model.emulator.device import EmulatedDevice


def write_trace(path: str | Path, device: EmulatedDevice) -> Path:
    """Write the trace archive of ``device``'s run so far."""
    strokes = device.core.ink_strokes()
    pts = [s for s in strokes if len(s)]
    ink = np.concatenate(pts) if pts else np.zeros((0, 2))
    ids = (
        np.concatenate([np.full(len(s), i, dtype=np.int32) for i, s in enumerate(pts)])
        if pts
        else np.zeros(0, np.int32)
    )
    summary = device.summary()
    meta = {
        k: summary[k]
        for k in (
            "ink_sha256",
            "ink_length_mm",
            "max_error_mm",
            "rms_error_mm",
            "points_executed",
            "virtual_s",
            "events",
        )
    }
    arrays: dict[str, Any] = dict(device.core.trace())
    arrays.update(ink_xy_mm=ink, ink_stroke=ids, meta=np.array(json.dumps(meta)))
    p = Path(path)
    with p.open("wb") as fh:
        np.savez_compressed(fh, **arrays)
    return p
