"""Regenerate (or check) the generated block of docs/PROTOCOL.md from the code.

Usage: python tools/gen_protocol_doc.py [--check]
"""

from __future__ import annotations

import argparse
from pathlib import Path

from protocol import spec

DOC = Path(__file__).resolve().parent.parent / "docs" / "PROTOCOL.md"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="exit 1 if the doc is stale")
    args = parser.parse_args()
    text = DOC.read_text(encoding="utf-8")
    new = spec.update(text)
    if args.check:
        print("up to date" if new == text else "docs/PROTOCOL.md is stale")
        return 0 if new == text else 1
    DOC.write_text(new, encoding="utf-8")
    print(f"wrote {DOC}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
