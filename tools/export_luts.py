"""Write the device's lookup-table ROMs as ``$readmemh`` files.

``sin_rom.hex``: 4096 words of TRIG (s22, two's complement, 6 hex digits), one full turn.
``asin_rom.hex``: 1025 words of DANGLE (s32, 8 hex digits), asin(i/1024) for i = 0..1024.
Formats and addressing: docs/FIXED_POINT.md.  The tables are generated deterministically by
``firmware_model.luts``, so the files are byte-identical on every run; the script prints each
file's SHA-256.

Usage: ``python tools/export_luts.py [OUT_DIR]`` (default ``build/luts``).
"""

from __future__ import annotations

import argparse
import hashlib
import sys
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from firmware_model.luts import asin_table, sin_table
from firmware_model.qformats import DANGLE, TRIG, QFormat


def readmemh(words: NDArray[np.int64], fmt: QFormat, name: str) -> str:
    """``$readmemh`` text: a comment header, then one masked hex word per line."""
    digits = (fmt.bits + 3) // 4
    mask = (1 << fmt.bits) - 1
    lines = [f"// {name}: {len(words)} words, {fmt.name} ({fmt.spec}, LSB 2^-{fmt.frac})"]
    lines += [f"{int(w) & mask:0{digits}x}" for w in words]
    return "\n".join(lines) + "\n"


def export(out_dir: Path) -> dict[str, str]:
    """Write both ROM files into ``out_dir``; returns ``{file name: sha256}``."""
    out_dir.mkdir(parents=True, exist_ok=True)
    files = {
        "sin_rom.hex": readmemh(sin_table(), TRIG, "sine ROM, one turn"),
        "asin_rom.hex": readmemh(asin_table(), DANGLE, "arcsine ROM, x = i/1024"),
    }
    digests = {}
    for name, text in files.items():
        data = text.encode()
        (out_dir / name).write_bytes(data)
        digests[name] = hashlib.sha256(data).hexdigest()
    return digests


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("out_dir", nargs="?", type=Path, default=Path("build/luts"))
    out = parser.parse_args(argv).out_dir
    for name, digest in export(out).items():
        print(f"{out / name}  sha256 {digest}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
