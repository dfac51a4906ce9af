"""Reference CRC-32 and COBS written from docs/PROTOCOL.md, sharing no code with protocol/."""

from __future__ import annotations


def ref_crc32(data: bytes) -> int:
    c = 0xFFFFFFFF
    for byte in data:
        c ^= byte
        for _ in range(8):
            c = (c >> 1) ^ (0xEDB88320 if c & 1 else 0)
    return c ^ 0xFFFFFFFF


def ref_cobs(data: bytes) -> bytes:
    out, block = bytearray(), bytearray()
    full = False  # the last block was a 254-byte run (code 0xFF, no implied zero)
    for byte in data:
        full = False
        if byte == 0:
            out += bytes([len(block) + 1]) + block
            block.clear()
        else:
            block.append(byte)
            if len(block) == 254:
                out += b"\xff" + block
                block.clear()
                full = True
    if full:
        return bytes(out)
    return bytes(out + bytes([len(block) + 1]) + block)


def ref_cobs_decode(data: bytes) -> bytes:
    """COBS-decode one chunk; ValueError on a zero inside or a code pointing past the end."""
    out = bytearray()
    i = 0
    while i < len(data):
        code = data[i]
        block = data[i + 1 : i + code]
        if code == 0 or i + code > len(data) or 0 in block:
            raise ValueError(f"bad COBS code {code} at {i}")
        out += block
        i += code
        if code != 0xFF and i < len(data):
            out.append(0)
    return bytes(out)
