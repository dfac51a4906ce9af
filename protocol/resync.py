"""Resync cost: how many frames a single-byte fault (drop or flip) destroys.

:func:`measure_resync` encodes a seeded stream of frames, applies single-byte faults to
distinct frames at uniformly chosen positions (the 0x00 delimiter included), feeds the
result to a :class:`~protocol.framing.FrameDecoder` in random chunk sizes and counts the
frames recovered.  A fault inside a frame loses that frame; one that hits a delimiter merges
two frames and loses both, so the expected cost is about 1 + 1/(mean frame length).
"""

from __future__ import annotations

import random
from dataclasses import dataclass

from protocol import framing
from protocol import messages as m
from protocol.soak import device_workload, host_workload


@dataclass(frozen=True)
class ResyncResult:
    frames: int
    faults: int
    drops: int
    flips: int
    delimiter_hits: int
    lost: int  # frames sent but not decoded
    unsent: int  # decoded frames that were never sent (must be 0)
    errors: dict[str, int]  # typed errors the decoder reported, by class name
    mean_frame_len: float

    @property
    def lost_per_fault(self) -> float:
        return self.lost / self.faults if self.faults else 0.0


def _frames(n: int, rng: random.Random) -> list[tuple[m.Message, int, bytes]]:
    msgs = host_workload(n - n // 3, rng) + device_workload(n // 3, rng)
    rng.shuffle(msgs)
    out = []
    for i, msg in enumerate(msgs):
        seq = 0 if m.default_lane(msg) is m.Lane.CONTROL else i & 0xFF
        out.append((msg, seq, framing.encode(msg, seq)))
    return out


def measure_resync(n_frames: int = 2000, n_faults: int = 100, seed: int = 0) -> ResyncResult:
    """Apply ``n_faults`` single-byte faults to distinct frames among ``n_frames``."""
    if not 0 < n_faults <= n_frames:
        raise ValueError("need 0 < n_faults <= n_frames")
    rng = random.Random(seed)
    frames = _frames(n_frames, rng)
    faulty = set(rng.sample(range(n_frames), n_faults))
    stream = bytearray()
    drops = flips = delimiter_hits = 0
    for i, (_msg, _seq, wire) in enumerate(frames):
        data = bytearray(wire)
        if i in faulty:
            pos = rng.randrange(len(data))
            delimiter_hits += pos == len(data) - 1
            if rng.random() < 0.5:
                del data[pos]
                drops += 1
            else:
                data[pos] ^= rng.randrange(1, 256)
                flips += 1
        stream += data
    decoder = framing.FrameDecoder()
    results: list[framing.DecodeResult] = []
    pos = 0
    while pos < len(stream):
        step = rng.randint(1, 300)
        results += decoder.feed(bytes(stream[pos : pos + step]))
        pos += step
    results += decoder.feed(framing.DELIMITER)
    errors: dict[str, int] = {}
    matched = unsent = 0
    cursor = 0
    for result in results:
        if not isinstance(result, framing.Frame):
            errors[type(result).__name__] = errors.get(type(result).__name__, 0) + 1
            continue
        key = (result.message, result.seq)
        for j in range(cursor, n_frames):
            if (frames[j][0], frames[j][1]) == key:
                matched += 1
                cursor = j + 1
                break
        else:
            unsent += 1
    return ResyncResult(
        frames=n_frames,
        faults=n_faults,
        drops=drops,
        flips=flips,
        delimiter_hits=delimiter_hits,
        lost=n_frames - matched,
        unsent=unsent,
        errors=dict(sorted(errors.items())),
        mean_frame_len=sum(len(f[2]) for f in frames) / n_frames,
    )
