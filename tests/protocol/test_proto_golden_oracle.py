"""docs/PROTOCOL.md's golden vectors, checked by a decoder written here from the document alone.

tests/protocol/test_proto_golden_doc.py checks the vectors with protocol/'s own encoder and
decoder (which generated them).  This file shares no code with protocol/: the bitwise CRC-32
and COBS of proto_reference.py, the header layout, the receive rules of section 2 ("Receiving")
and the catalogue table (type codes, fixed payload sizes) are all read from the document.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from proto_reference import ref_cobs, ref_cobs_decode, ref_crc32

DOC = (Path(__file__).resolve().parents[2] / "docs" / "PROTOCOL.md").read_text(encoding="utf-8")
VECTORS = [
    dict(line.split(": ", 1) for line in block.strip().splitlines())
    for block in re.findall(r"```golden\n(.*?)```", DOC, flags=re.DOTALL)
]
#: The catalogue: name -> (type code, allowed payload sizes or None when variable); a size
#: column may list the layouts of several minors ("30 or 46 bytes").
CATALOGUE = {
    name: (
        int(code, 16),
        None if size == "variable" else {int(n) for n in re.findall(r"\d+", size)},
    )
    for code, name, size in re.findall(
        r"^\| (0x[0-9a-f]{2}) \| (\w+) \(`\w+`\) \|[^|]+\|[^|]+\| ([^|]+?) \|$", DOC, re.M
    )
}
#: The document's own version byte ("this document: 0x10 = 1.0").
DOC_VERSION = int(re.search(r"this document: 0x([0-9a-f]{2})", DOC).group(1), 16)  # type: ignore[union-attr]
OWN_MAJOR = DOC_VERSION >> 4
MAX_ENCODED, MIN_BODY, HEADER = 255, 8, 4


def receive(chunk: bytes) -> tuple[str, bytes]:
    """One chunk (bytes between delimiters) through rules 2-7: (error name or "Frame", body)."""
    if len(chunk) > MAX_ENCODED:
        return "FrameSizeError", b""
    try:
        body = ref_cobs_decode(chunk)
    except ValueError:
        return "CobsError", b""
    if len(body) < MIN_BODY:
        return "FrameSizeError", b""
    if ref_crc32(body[:-4]) != int.from_bytes(body[-4:], "little"):
        return "CrcError", b""
    if body[0] >> 4 != OWN_MAJOR and body[1] != 0x7F:
        return "VersionError", b""
    sizes = {code: size for code, size in CATALOGUE.values()}
    if body[1] not in sizes or (body[3] & 3) == 2:  # unknown type, or PRIO without SEQ
        return "PayloadError", b""
    size = sizes[body[1]]
    if size is not None and len(body) - HEADER - 4 not in size:
        return "PayloadError", b""
    return "Frame", body


def test_the_catalogue_and_the_vectors_were_read() -> None:
    assert len(CATALOGUE) >= 16 and CATALOGUE["HELLO"] == (0x01, {4}) and OWN_MAJOR == 1
    assert sorted(v["name"] for v in VECTORS) == sorted(CATALOGUE)


@pytest.mark.parametrize("v", VECTORS, ids=[v["name"] for v in VECTORS])
def test_clean_vector_decodes_to_its_header_and_is_canonical(v: dict[str, str]) -> None:
    wire = bytes.fromhex(v["clean"])
    assert wire.endswith(b"\x00") and b"\x00" not in wire[:-1]
    verdict, body = receive(wire[:-1])
    assert verdict == "Frame"
    assert body[0] == DOC_VERSION
    assert body[1] == CATALOGUE[v["name"]][0]
    assert body[2] == int(v["seq"]) and body[3] == int(v["flags"], 16)
    assert ref_cobs(body) + b"\x00" == wire  # the shortest stuffing, as every encoder makes


@pytest.mark.parametrize("v", VECTORS, ids=[v["name"] for v in VECTORS])
def test_damaged_vectors_give_the_documented_error(v: dict[str, str]) -> None:
    clean = bytes.fromhex(v["clean"])
    changed, truncated = bytes.fromhex(v["changed"]), bytes.fromhex(v["truncated"])
    assert sum(a != b for a, b in zip(clean, changed, strict=True)) == 1
    assert truncated.endswith(b"\x00") and clean.startswith(truncated[:-1])
    assert receive(changed[:-1])[0] == v["changed_error"]
    assert receive(truncated[:-1])[0] == v["truncated_error"]
