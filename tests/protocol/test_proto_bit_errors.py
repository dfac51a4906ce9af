"""Exhaustive 1-, 2- and 3-bit error detection on a sample frame, through the real decoder.

Sample: the golden ACK frame, 18 bytes on the wire, followed by a PAUSE frame (10 bytes).
Every pattern of 1, 2 or 3 flipped bits among the ACK frame's 144 bits (its 0x00 delimiter
included) is split at 0x00 and fed through :func:`protocol.framing.decode_frame`, exactly as
:class:`~protocol.framing.FrameDecoder` would.  No chunk may decode to a frame (a flipped
delimiter merges the ACK with the PAUSE, so that merged chunk is checked too).
C(144,1) + C(144,2) + C(144,3) = 144 + 10,296 + 487,344 = 497,784 corrupted streams.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from protocol import framing
from protocol import messages as m
from protocol.errors import CrcError
from protocol.spec import SAMPLES

ACK = framing.encode(SAMPLES[m.MsgType.ACK])
PAUSE = framing.encode(m.Pause(), 5)
NBITS = 8 * len(ACK)


def _masks(k: int) -> np.ndarray:
    """All k-bit error masks over the ACK frame, one row (uint8 bytes) per pattern."""
    combos = np.array(list(itertools.combinations(range(NBITS), k)), dtype=np.int64)
    masks = np.zeros((len(combos), len(ACK)), dtype=np.uint8)
    rows = np.arange(len(combos))
    for col in range(k):
        np.bitwise_xor.at(masks, (rows, combos[:, col] // 8), 1 << (combos[:, col] % 8))
    return masks


@pytest.mark.parametrize("k", [1, 2, 3])
def test_every_k_bit_error_is_detected(k: int) -> None:
    masks = _masks(k)
    assert len(masks) == math.comb(NBITS, k)
    corrupted = np.frombuffer(ACK, dtype=np.uint8) ^ masks
    accepted = 0
    for row in corrupted:
        data = row.tobytes()
        # Delimiter intact: the PAUSE chunk after it is untouched, decoding it proves nothing.
        # Delimiter hit: the ACK bytes run into the PAUSE frame, so decode the merged chunk.
        stream = data[:-1] if row[-1] == 0 else data + PAUSE[:-1]
        for chunk in stream.split(b"\x00"):
            if chunk and isinstance(framing.decode_frame(chunk), framing.Frame):
                accepted += 1
    assert accepted == 0


def test_pause_after_a_broken_delimiter_is_lost_not_misread() -> None:
    broken = ACK[:-1] + b"\x01"
    [merged] = framing.FrameDecoder().feed(broken + PAUSE)
    assert isinstance(merged, CrcError)
    assert [type(r) for r in framing.FrameDecoder().feed(ACK + PAUSE)] == [framing.Frame] * 2


def test_sample_frame_is_valid() -> None:
    assert len(ACK) == 18 and framing.decode(ACK).message == SAMPLES[m.MsgType.ACK]
