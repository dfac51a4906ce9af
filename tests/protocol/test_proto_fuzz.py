"""The streaming decoder under garbage and damage: only documented errors, no invented frames."""

from __future__ import annotations

from hypothesis import given
from hypothesis import strategies as st
from proto_strategies import framed

from protocol import framing
from protocol import messages as m
from protocol.errors import CobsError, CrcError, FrameSizeError, PayloadError, VersionError
from protocol.framing import Frame, FrameDecoder, encode

DOCUMENTED = (Frame, CobsError, CrcError, FrameSizeError, PayloadError, VersionError)


def _feed_all(decoder: FrameDecoder, chunks: list[bytes]) -> list[framing.DecodeResult]:
    out: list[framing.DecodeResult] = []
    for chunk in chunks:
        out += decoder.feed(chunk)
    return out


@given(st.lists(st.binary(max_size=400), max_size=12))
def test_arbitrary_bytes_give_only_documented_errors(chunks: list[bytes]) -> None:
    decoder = FrameDecoder()
    out = _feed_all(decoder, chunks)
    assert all(type(r) in DOCUMENTED for r in out)
    assert not any(isinstance(r, Frame) for r in out)  # nothing was sent
    data = b"".join(chunks)
    assert decoder.pending == len(data) - (data.rfind(b"\x00") + 1)  # the unfinished frame
    assert len(decoder._buf) <= framing.MAX_ENCODED + 1  # bounded memory


@given(
    st.lists(
        st.one_of(
            st.binary(max_size=40),
            framed().map(lambda f: encode(f[0], f[1], f[2], lane=f[3])[:-1]),
            st.just(b"\x00"),
        ),
        max_size=10,
    )
)
def test_fragments_of_real_frames_give_only_documented_results(parts: list[bytes]) -> None:
    out = FrameDecoder().feed(b"".join(parts))
    assert all(type(r) in DOCUMENTED for r in out)


Mutation = tuple[str, int, int]  # (kind, position, value)


def _mutate(stream: bytes, mutations: list[Mutation]) -> tuple[bytes, set[int], set[int]]:
    """Apply mutations at original positions; return the result, the byte positions hit by
    drops/flips, and the positions that got an insertion before them."""
    data = bytearray(stream)
    hit: set[int] = set()
    inserted_before: set[int] = set()
    seen: set[int] = set()
    for kind, pos, value in sorted(mutations, key=lambda t: -t[1]):
        if pos in seen:
            continue
        seen.add(pos)
        if kind == "insert":
            data.insert(pos, value)
            inserted_before.add(pos)
        elif pos < len(stream):
            if kind == "drop":
                del data[pos]
            else:
                data[pos] ^= value
            hit.add(pos)
    return bytes(data), hit, inserted_before


@given(
    items=st.lists(framed(), min_size=1, max_size=10),
    mutations=st.lists(
        st.tuples(
            st.sampled_from(["drop", "flip", "insert"]), st.integers(0, 2000), st.integers(1, 255)
        ),
        max_size=6,
    ),
    cuts=st.lists(st.integers(1, 64), max_size=20),
)
def test_damaged_stream_never_yields_a_frame_that_was_not_sent(
    items: list[tuple[m.Message, int, int, m.Lane]], mutations: list[Mutation], cuts: list[int]
) -> None:
    wires = [encode(msg, seq, flags, lane=lane) for msg, seq, flags, lane in items]
    stream = b"".join(wires)
    mutations = [(k, p % (len(stream) + 1), v) for k, p, v in mutations]
    damaged, hit, inserted = _mutate(stream, mutations)
    chunks, pos = [], 0
    for cut in cuts:
        chunks.append(damaged[pos : pos + cut])
        pos += cut
    chunks.append(damaged[pos:])
    out = _feed_all(FrameDecoder(), chunks)
    assert all(type(r) in DOCUMENTED for r in out)
    decoded = [(r.message, r.seq, int(r.flags)) for r in out if isinstance(r, Frame)]
    sent = []
    intact = []
    start = 0
    for (msg, seq, flags, lane), wire in zip(items, wires, strict=True):
        key = (msg, seq, int(flags) | int(framing.lane_flags(lane)))
        sent.append(key)
        end = start + len(wire) - 1  # its delimiter
        span = set(range(start - 1, end + 1))  # damage to the previous delimiter counts too
        if not (span & hit) and not (set(range(start, end + 1)) & inserted):
            intact.append(key)
        start = end + 1
    # Decoded frames are a subsequence of the sent ones and include every intact one.
    it = iter(sent)
    assert all(any(d == s for s in it) for d in decoded)
    it = iter(decoded)
    assert all(any(i == d for d in it) for i in intact)
