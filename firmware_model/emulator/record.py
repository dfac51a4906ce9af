"""Record files: every host byte with the virtual cycle it arrived at the device's UART.

``--record FILE`` stores what the device *received*, after the line and its faults, so a
replay needs neither the fault generator nor the host: it feeds the same bytes at the same
cycles into a fresh device built from the same configuration and must end in the same
state, bit for bit (see :mod:`firmware_model.emulator.replay`).

The file is a NumPy ``.npz`` archive (written at exit, compressed):

=========== ========= ==========================================================
array       dtype     meaning
=========== ========= ==========================================================
``cycle``   uint64    arrival cycle of each received byte, non-decreasing
``data``    uint8     the byte
``meta``    str       JSON: format version, the omnipen and protocol versions that
                      wrote it (``written_by``), :class:`DeviceConfig` fields, options
``result``  str       JSON: end cycle and the digests the live run ended with
=========== ========= ==========================================================
"""

from __future__ import annotations

import json
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from protocol.errors import ReplayError
from protocol.provenance import provenance

FORMAT = "omnipen-record/1"
#: The arrays of a record file.
ARRAYS = ("cycle", "data", "meta", "result")


@dataclass
class Recorder:
    """Collects received bytes in memory; :meth:`save` writes the archive."""

    _cycles: list[NDArray[np.int64]] = field(default_factory=list)
    _data: list[bytes] = field(default_factory=list)
    count: int = 0

    def add(self, cycles: NDArray[np.int64], data: bytes) -> None:
        if len(data):
            self._cycles.append(np.asarray(cycles, dtype=np.int64))
            self._data.append(bytes(data))
            self.count += len(data)

    def arrays(self) -> tuple[NDArray[np.int64], bytes]:
        """Every byte recorded so far with its arrival cycle."""
        cyc = np.concatenate(self._cycles) if self._cycles else np.zeros(0, np.int64)
        return cyc, b"".join(self._data)

    def save(self, path: str | Path, meta: dict[str, Any], result: dict[str, Any]) -> Path:
        cycles, raw = self.arrays()
        cyc = cycles.astype(np.uint64)
        data = np.frombuffer(raw, dtype=np.uint8)
        p = Path(path)
        with p.open("wb") as fh:
            np.savez_compressed(
                fh,
                cycle=cyc,
                data=data,
                meta=np.array(
                    json.dumps(
                        {"format": FORMAT, "written_by": provenance(), **meta}, sort_keys=True
                    )
                ),
                result=np.array(json.dumps(result, sort_keys=True)),
            )
        return p


@dataclass(frozen=True)
class Recording:
    """A loaded record file."""

    cycles: NDArray[np.int64]
    data: bytes
    meta: dict[str, Any]
    result: dict[str, Any]

    @property
    def written_by(self) -> dict[str, str] | None:
        """The omnipen and protocol versions that wrote it (None: a file from before they were
        recorded)."""
        prov = self.meta.get("written_by")
        return prov if isinstance(prov, dict) else None


def load_recording(path: str | Path) -> Recording:
    """Read a record file; raises :class:`ReplayError` if it is missing or not one."""
    p = Path(path)
    try:
        archive = np.load(p, allow_pickle=False)
    except FileNotFoundError as err:
        raise ReplayError(f"{p}: no such file") from err
    except (OSError, ValueError, zipfile.BadZipFile) as err:
        # numpy's own text for a file that is no .npz suggests loading pickles: not said here.
        raise ReplayError(f"{p}: not an omnipen record file (not a NumPy .npz archive)") from err
    if not isinstance(archive, np.lib.npyio.NpzFile):  # a lone .npy array
        raise ReplayError(f"{p}: not an omnipen record file (not a NumPy .npz archive)")
    with archive as z:
        missing = [name for name in ARRAYS if name not in z.files]
        if missing:
            raise ReplayError(f"{p}: not an omnipen record file (no {', '.join(missing)} array)")
        try:
            cycles = z["cycle"].astype(np.int64)
            data = z["data"].astype(np.uint8).tobytes()
            meta = json.loads(str(z["meta"]))
            result = json.loads(str(z["result"]))
        except (OSError, ValueError, zipfile.BadZipFile) as err:
            raise ReplayError(f"{p}: corrupt record ({type(err).__name__})") from err
    if meta.get("format") != FORMAT:
        raise ReplayError(f"{p}: unsupported record format {meta.get('format')!r}")
    if len(cycles) != len(data) or (len(cycles) and np.any(np.diff(cycles) < 0)):
        raise ReplayError(f"{p}: corrupt record (cycles and bytes disagree)")
    return Recording(cycles, data, meta, result)
