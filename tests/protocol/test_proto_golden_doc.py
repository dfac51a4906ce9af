"""docs/PROTOCOL.md and the code cannot drift: its golden vectors are re-checked here."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from protocol import framing, spec
from protocol import messages as m
from protocol.framing import Frame, FrameDecoder, decode, encode

DOC = Path(__file__).resolve().parents[2] / "docs" / "PROTOCOL.md"
TEXT = DOC.read_text(encoding="utf-8")
BLOCKS = re.findall(r"```golden\n(.*?)```", TEXT, flags=re.DOTALL)
NAMESPACE = {**{k: v for k, v in vars(m).items() if not k.startswith("_")}, "bytes": bytes}


def _vectors() -> list[dict[str, str]]:
    out = []
    for block in BLOCKS:
        fields = dict(line.split(": ", 1) for line in block.strip().splitlines())
        out.append(fields)
    return out


VECTORS = _vectors()


def test_generated_block_is_current() -> None:
    assert spec.update(TEXT) == TEXT, "run: python tools/gen_protocol_doc.py"


def test_every_message_type_has_a_vector() -> None:
    assert sorted(v["name"] for v in VECTORS) == sorted(t.name for t in m.MsgType)


@pytest.mark.parametrize("v", VECTORS, ids=[v["name"] for v in VECTORS])
def test_clean_frame(v: dict[str, str]) -> None:
    message = eval(v["message"], {"__builtins__": {}}, NAMESPACE)
    assert message.TYPE.name == v["name"]
    clean = bytes.fromhex(v["clean"])
    seq, flags = int(v["seq"]), int(v["flags"], 16)
    assert encode(message, seq) == clean
    assert decode(clean) == Frame(message, seq, m.Flag(flags))


@pytest.mark.parametrize("v", VECTORS, ids=[v["name"] for v in VECTORS])
def test_one_byte_changed_is_rejected(v: dict[str, str]) -> None:
    clean, changed = bytes.fromhex(v["clean"]), bytes.fromhex(v["changed"])
    assert len(clean) == len(changed)
    assert sum(a != b for a, b in zip(clean, changed, strict=True)) == 1
    [result] = FrameDecoder().feed(changed)
    assert type(result).__name__ == v["changed_error"]


@pytest.mark.parametrize("v", VECTORS, ids=[v["name"] for v in VECTORS])
def test_truncated_stream_is_rejected_then_resyncs(v: dict[str, str]) -> None:
    clean, truncated = bytes.fromhex(v["clean"]), bytes.fromhex(v["truncated"])
    assert truncated.endswith(b"\x00") and clean.startswith(truncated[:-1])
    decoder = FrameDecoder()
    assert decoder.feed(truncated[:-1]) == []  # incomplete: nothing yet
    [error] = decoder.feed(b"\x00")
    assert type(error).__name__ == v["truncated_error"]
    [frame] = decoder.feed(clean)
    assert isinstance(frame, Frame) and frame.message == decode(clean).message


def test_document_states_the_figures_the_code_has() -> None:
    assert f"| {framing.MAX_WIRE_FRAME} |" in TEXT
    assert f"| **{framing.FRAME_OVERHEAD}** |" in TEXT
    assert "0xCBF43926" in TEXT
