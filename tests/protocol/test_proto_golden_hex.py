"""Hand-written golden frames, checked against an independent CRC-32 and COBS written here.

Each body below is typed byte by byte from docs/PROTOCOL.md (header, then payload fields,
little-endian).  The reference CRC (bitwise, as in the document's C snippet) and COBS
encoder (proto_reference.py) share no code with the implementation.
"""

from __future__ import annotations

import hashlib

import pytest
from cobs import cobs
from proto_reference import ref_cobs, ref_crc32

from protocol import framing
from protocol import messages as m


def wire(body_hex: str) -> bytes:
    body = bytes.fromhex(body_hex)
    return ref_cobs(body + ref_crc32(body).to_bytes(4, "little")) + b"\x00"


def test_reference_crc_check_value() -> None:
    assert ref_crc32(b"123456789") == 0xCBF43926


CASES = [
    pytest.param(
        m.Hello(host_nonce=0x12345678),
        0,
        "10 01 00 00"  # v1.0, HELLO, seq 0, CONTROL
        " 78 56 34 12",  # host_nonce
        id="hello",
    ),
    pytest.param(
        m.Pause(),
        7,
        "10 10 07 03",  # v1.0, PAUSE, seq 7, SEQ|PRIO
        id="pause",
    ),
    pytest.param(
        m.SetPose(x_um=-1, y_um=1000, theta_bam=0x40000000),
        1,
        "10 03 01 01"  # SET_POSE, seq 1, SEQ
        " ff ff ff ff"  # x_um = -1
        " e8 03 00 00"  # y_um = 1000
        " 00 00 00 40",  # theta = quarter turn
        id="set_pose",
    ),
    pytest.param(
        m.TrajectoryBatch(
            first_index=256,
            points=(m.Point(1, -2, True), m.Point(0x01020304, 0, False)),
            end_of_job=True,
        ),
        200,
        "10 04 c8 01"  # TRAJECTORY_BATCH, seq 200, SEQ
        " 00 01 00 00"  # first_index = 256
        " 01"  # end_of_job
        " 02"  # 2 points
        " 01 00 00 00  fe ff ff ff  01"  # (1, -2) pen down
        " 04 03 02 01  00 00 00 00  00",  # (0x01020304, 0) pen up
        id="batch",
    ),
    pytest.param(
        m.Ack(last_seq=255, last_prio_seq=3, executing_index=-1, free_slots=0x0100),
        0,
        "10 7e 00 00"  # ACK, CONTROL
        " ff 03"  # last_seq, last_prio_seq
        " ff ff ff ff"  # executing_index = -1
        " 00 01",  # free_slots = 256
        id="ack",
    ),
    pytest.param(
        m.Nak(reason=m.NakReason.NO_SESSION, msg_type=0x04, seq=9),
        0,
        "10 7d 00 00 03 04 09",  # NAK on CONTROL: NO_SESSION, TRAJECTORY_BATCH, seq 9
        id="nak_control",
    ),
    pytest.param(
        m.Event(kind=m.EventKind.WATCHDOG, reason=2, index=-1, tick=0x00010000),
        4,
        "10 43 04 01"  # EVENT, seq 4, SEQ
        " 02 02 00"  # WATCHDOG, reason 2
        " ff ff ff ff 00 00 01 00",  # index -1, tick 65536
        id="event",
    ),
    pytest.param(
        m.VersionReject(major=1, minor=0, peer_major=3, peer_minor=2),
        0,
        "10 7f 00 00 01 00 03 02",
        id="version_reject",
    ),
    pytest.param(
        m.SimReport(hashlib.sha256(b"").digest(), 1, 2, 3, 4),
        1,
        "10 44 01 01"
        " e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855"
        " 01 00 00 00 02 00 00 00 03 00 00 00 04 00 00 00",
        id="sim_report",
    ),
    pytest.param(  # protocol 1.1: CONFIGURE with the appended geometry
        m.Configure(
            m.Limits(d_max_um=2000, wheel_step_max=900),
            m.Gains(20 << 16, 20 << 16, 1 << 16, 65, 6 << 16),
            watchdog_ms=1000,
            geometry=m.Geometry(r1_nm=56_250_000, r2_nm=56_312_500, l_nm=12_250_000, d_nm=1),
        ),
        3,
        "11 02 03 01"  # v1.1, CONFIGURE, seq 3, SEQ
        " d0 07 00 00  84 03 00 00"  # d_max_um = 2000, wheel_step_max = 900
        " 00 00 14 00  00 00 14 00  00 00 01 00  41 00 00 00  00 00 06 00"  # k1 k2 kp ki kd
        " e8 03"  # watchdog_ms = 1000
        " 90 4e 5a 03  b4 42 5b 03  90 eb ba 00  01 00 00 00",  # r1, r2, L, D in nm
        id="configure_1_1",
    ),
    pytest.param(  # protocol 1.2: periodic STATUS as unsequenced telemetry
        m.Status(
            tick=500,
            state=m.DeviceState.RUNNING,
            pen_down=True,
            x_um=-2,
            y_um=0x01020304,
            theta_bam=0x80000000,
            wheel1=1000,
            wheel2=-1000,
            buffer_level=256,
            executing_index=-1,
            crc_errors=1,
            frame_errors=2,
            duplicates=3,
            retransmits=4,
        ),
        0,
        "12 42 00 00"  # v1.2, STATUS, seq 0, CONTROL (no SEQ flag)
        " f4 01 00 00"  # tick = 500
        " 01 01"  # RUNNING, pen down
        " fe ff ff ff  04 03 02 01  00 00 00 80"  # x = -2, y, theta = half turn
        " e8 03 00 00  18 fc ff ff"  # wheel1 = 1000, wheel2 = -1000
        " 00 01"  # buffer_level = 256
        " ff ff ff ff"  # executing_index = -1
        " 01 00 00 00  02 00 00 00  03 00 00 00  04 00 00 00",  # error counters
        id="status_control_1_2",
    ),
]


@pytest.mark.parametrize(("message", "seq", "body_hex"), CASES)
def test_hand_written_frames(message: m.Message, seq: int, body_hex: str) -> None:
    expected = wire(body_hex)
    head = bytes.fromhex(body_hex)[0]  # the frame's own version: 1.0 vectors stay 1.0
    version = (head >> 4, head & 0x0F)
    assert framing.encode(message, seq, lane=_lane(body_hex), version=version) == expected
    assert framing.decode(expected).message == message


def _lane(body_hex: str) -> m.Lane:
    return framing.lane_of_flags(bytes.fromhex(body_hex)[3])


def test_fully_literal_frames() -> None:
    # Typed out completely, COBS and CRC included.
    assert framing.encode(m.Pause(), 7, version=(1, 0)) == bytes.fromhex(
        "09 10 10 07 03 8e ec 33 bb 00"
    )
    assert framing.encode(m.Hello(0x12345678), version=(1, 0)) == bytes.fromhex(
        "03 10 01 01 09 78 56 34 12 38 bd c7 31 00"
    )


def test_reference_cobs_matches_on_long_runs() -> None:
    for body in (b"\x01" * 254, b"\x01" * 300, b"\x00" * 10, b"\x05" * 253 + b"\x00", b""):
        assert ref_cobs(body) == cobs.encode(body)
