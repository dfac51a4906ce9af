"""Hypothesis strategies producing every protocol message with fields over their full range."""

from __future__ import annotations

from hypothesis import strategies as st

from protocol import messages as m

u8 = st.integers(0, 0xFF)
u16 = st.integers(0, 0xFFFF)
u32 = st.integers(0, 0xFFFF_FFFF)
i32 = st.integers(-(2**31), 2**31 - 1)

points = st.builds(m.Point, x_um=i32, y_um=i32, pen_down=st.booleans())

MESSAGES: dict[m.MsgType, st.SearchStrategy[m.Message]] = {
    m.MsgType.HELLO: st.builds(m.Hello, host_nonce=u32),
    m.MsgType.HELLO_REPLY: st.builds(
        m.HelloReply,
        proto_major=u8,
        proto_minor=u8,
        host_nonce=u32,
        firmware_id=st.text(st.characters(max_codepoint=127), max_size=32),
        boot_epoch=u32,
        capabilities=u32.map(m.Capability),
        buffer_capacity=u16,
        tc_us=u32,
        r_um=u32,
        l_um=u32,
        d_um=u32,
        counts_per_rev=u32,
    ),
    m.MsgType.VERSION_REJECT: st.builds(
        m.VersionReject, major=u8, minor=u8, peer_major=u8, peer_minor=u8
    ),
    m.MsgType.CONFIGURE: st.builds(
        m.Configure,
        limits=st.builds(m.Limits, d_max_um=u32, wheel_step_max=u32),
        gains=st.builds(m.Gains, k1_q16=u32, k2_q16=u32, kp_q16=u32, ki_q16=u32, kd_q16=u32),
        watchdog_ms=u16,
    ),
    m.MsgType.SET_POSE: st.builds(m.SetPose, x_um=i32, y_um=i32, theta_bam=u32),
    m.MsgType.TRAJECTORY_BATCH: st.builds(
        m.TrajectoryBatch,
        first_index=u32,
        points=st.lists(points, max_size=m.MAX_BATCH_POINTS).map(tuple),
        end_of_job=st.booleans(),
    ),
    m.MsgType.PAUSE: st.just(m.Pause()),
    m.MsgType.RESUME: st.just(m.Resume()),
    m.MsgType.ESTOP: st.just(m.Estop()),
    m.MsgType.STATUS_REQUEST: st.just(m.StatusRequest()),
    m.MsgType.SIM_REPORT_REQUEST: st.just(m.SimReportRequest()),
    m.MsgType.ACK: st.builds(
        m.Ack, last_seq=u8, last_prio_seq=u8, executing_index=i32, free_slots=u16
    ),
    m.MsgType.NAK: st.builds(m.Nak, reason=st.sampled_from(m.NakReason), msg_type=u8, seq=u8),
    m.MsgType.STATUS: st.builds(
        m.Status,
        tick=u32,
        state=st.sampled_from(m.DeviceState),
        pen_down=st.booleans(),
        x_um=i32,
        y_um=i32,
        theta_bam=u32,
        wheel1=i32,
        wheel2=i32,
        buffer_level=u16,
        executing_index=i32,
        crc_errors=u32,
        frame_errors=u32,
        duplicates=u32,
        retransmits=u32,
    ),
    m.MsgType.EVENT: st.builds(
        m.Event, kind=st.sampled_from(m.EventKind), reason=u16, index=i32, tick=u32
    ),
    m.MsgType.SIM_REPORT: st.builds(
        m.SimReport,
        ink_sha256=st.binary(min_size=32, max_size=32),
        ink_length_um=u32,
        max_error_um=u32,
        rms_error_um=u32,
        samples=u32,
    ),
}

any_message = st.one_of(*MESSAGES.values())


@st.composite
def framed(draw: st.DrawFn) -> tuple[m.Message, int, int, m.Lane]:
    """A message with a lane it may use, a seq valid there and random RETX flag."""
    message = draw(any_message)
    lane = draw(st.sampled_from(sorted(type(message).LANES, key=lambda lane: lane.value)))
    seq = 0 if lane is m.Lane.CONTROL else draw(u8)
    flags = draw(st.sampled_from([0, int(m.Flag.RETX)]))
    return message, seq, flags, lane
