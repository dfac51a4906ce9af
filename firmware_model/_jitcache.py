"""Keep numba's on-disk cache honest across modules.

numba's ``cache=True`` re-validates a cached kernel against its *own* source file only, so a
kernel that inlines a helper from another module would keep stale machine code after that
helper changes.  :func:`invalidate_if_changed` runs when :mod:`firmware_model` is imported,
before any kernel is compiled: it hashes the package's sources and, if they differ from the
stamp left by the previous run, deletes the package's cached kernels.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

_STAMP = "omnipen-jit-stamp"


def _sources_digest(package_dir: Path) -> str:
    h = hashlib.sha256()
    for path in sorted(package_dir.glob("*.py")):
        h.update(path.name.encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def invalidate_if_changed(package_dir: Path) -> None:
    """Delete ``package_dir/__pycache__``'s numba cache files if any source changed."""
    cache = package_dir / "__pycache__"
    digest = _sources_digest(package_dir)
    stamp = cache / _STAMP
    try:
        if stamp.read_text() == digest:
            return
    except OSError:
        pass
    try:
        cache.mkdir(exist_ok=True)
        for pattern in ("*.nbi", "*.nbc"):
            for path in cache.glob(pattern):
                path.unlink(missing_ok=True)
        stamp.write_text(digest)
    except OSError:  # read-only install: numba falls back to compiling in memory
        pass
