"""protocol/lanes.py directly: the go-back-N sender's window edges and the receiver's serial
arithmetic, checked against absolute (unwrapped) counters kept by the tests; the adaptive
retransmission timeout (RFC 6298, Karn, backoff) against RFC 6298 section 2 worked by hand
(values in the comments), not the code's own arithmetic."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from protocol import messages as m
from protocol.lanes import CLOCK_GRANULARITY_US, Arrival, RttEstimator, RxLane, TxLane, seq_add

RTO = 1000


def pose(i: int) -> m.SetPose:
    return m.SetPose(i, -i, i)


def batch(k: int) -> m.TrajectoryBatch:
    return m.TrajectoryBatch(k, tuple(m.Point(k, j, True) for j in range(k % 3)))


def sender(window: int, pushed: int, start_seq: int = 0) -> TxLane:
    """A lane whose first pushed message gets ``start_seq`` (as after ``start_seq`` acked
    messages), with ``pushed`` messages queued and the window's worth sent at t=0."""
    lane = TxLane(window, RTO)
    for i in range(start_seq):  # walk the lane to start_seq through its own API
        lane.push(pose(-1 - i))
        lane.due(0)
        assert lane.ack(i, 0) is not None
    for i in range(pushed):
        lane.push(pose(i))
    lane.due(0)
    return lane


@pytest.mark.parametrize("start", [0, 1, 120, 250, 252, 255])
def test_ack_of_exactly_the_frames_in_flight_takes_them_all(start: int) -> None:
    lane = sender(window=5, pushed=7, start_seq=start)
    assert lane.in_flight == 5
    done = lane.ack(seq_add(start, 4), 7)
    assert done is not None
    assert [d.seq for d in done] == [seq_add(start, k) for k in range(5)]
    assert [d.message for d in done] == [pose(k) for k in range(5)]
    assert lane.in_flight == 0 and len(lane.queue) == 2
    assert lane.deadline() is None  # nothing transmitted is outstanding
    assert [o.seq for o in lane.due(9)] == [seq_add(start, 5), seq_add(start, 6)]


@pytest.mark.parametrize("start", [0, 1, 120, 250, 252, 255])
@pytest.mark.parametrize("pushed", [5, 7])
def test_ack_one_past_the_frames_in_flight_is_refused_and_changes_nothing(
    start: int, pushed: int
) -> None:
    # With 7 pushed, seq start+5 exists in the queue but was never sent: it must not be acked.
    lane = sender(window=5, pushed=pushed, start_seq=start)
    queue_before = [(o.seq, o.sent_at) for o in lane.queue]
    deadline = lane.deadline()
    assert lane.ack(seq_add(start, 5), 50) is None
    assert [(o.seq, o.sent_at) for o in lane.queue] == queue_before
    assert lane.in_flight == 5 and lane.deadline() == deadline
    assert lane.last_acked == seq_add(start, -1)
    # The lane still accepts the true ACK afterwards.
    done = lane.ack(seq_add(start, 4), 60)
    assert done is not None and len(done) == 5


@pytest.mark.parametrize("start", [0, 200, 254])
@pytest.mark.parametrize("behind", [1, 2, 5, 127, 128, 250])
def test_stale_ack_just_behind_the_ack_point_is_refused(start: int, behind: int) -> None:
    lane = sender(window=5, pushed=5, start_seq=start)
    assert lane.ack(seq_add(start, 1), 10) is not None  # ack point now start + 1
    snapshot = ([o.seq for o in lane.queue], lane.last_acked, lane.deadline())
    assert lane.ack(seq_add(start, 1 - behind), 20) is None
    assert ([o.seq for o in lane.queue], lane.last_acked, lane.deadline()) == snapshot


def test_repeated_ack_acknowledges_nothing_and_does_not_restart_the_timer() -> None:
    lane = sender(window=4, pushed=4)
    assert lane.expire(RTO) != []  # one retransmission round: retries 1, timer restarted
    deadline = lane.deadline()
    assert lane.ack(0xFF, RTO + 10) == []  # the current ack point again (keepalive ACK)
    assert lane.retries == 1 and lane.deadline() == deadline
    assert lane.in_flight == 4


def test_partial_ack_restarts_the_timer_and_clears_retries() -> None:
    lane = sender(window=4, pushed=6)
    lane.expire(RTO)
    assert lane.retries == 1
    done = lane.ack(1, RTO + 7)
    assert done is not None and [d.seq for d in done] == [0, 1]
    assert lane.retries == 0 and lane.deadline() == RTO + 7 + RTO
    assert lane.in_flight == 2
    assert [o.seq for o in lane.due(RTO + 8)] == [4, 5]  # the window slid by two
    assert lane.deadline() == RTO + 7 + RTO  # a running timer is not restarted by new sends


def test_window_admits_exactly_window_frames() -> None:
    lane = TxLane(3, RTO)
    for i in range(5):
        lane.push(pose(i))
    assert [o.seq for o in lane.due(4)] == [0, 1, 2]
    assert lane.due(5) == []
    assert lane.in_flight == 3 and lane.deadline() == 4 + RTO
    assert [o.sent_at for o in lane.queue] == [4, 4, 4, None, None]


def test_timer_expires_exactly_at_the_deadline_and_resends_only_sent_frames() -> None:
    lane = TxLane(2, RTO)
    for i in range(3):
        lane.push(pose(i))
    lane.due(100)
    assert lane.expire(100 + RTO - 1) == []
    resent = lane.expire(100 + RTO)
    assert [o.seq for o in resent] == [0, 1] and lane.retries == 1
    assert [o.sent_at for o in lane.queue] == [100 + RTO, 100 + RTO, None]
    assert lane.deadline() == 100 + 2 * RTO
    assert TxLane(2, RTO).expire(10**9) == []  # no timer running


def test_queued_points_counts_sent_and_waiting_batches() -> None:
    lane = TxLane(1, RTO)
    batch = m.TrajectoryBatch(0, tuple(m.Point(k, k, True) for k in range(3)))
    lane.push(batch)
    lane.push(m.TrajectoryBatch(3, (m.Point(0, 0, False),)))
    lane.push(pose(0))
    lane.due(0)
    assert lane.queued_points == 4
    lane.ack(0, 1)
    assert lane.queued_points == 1


def test_reset_forgets_the_session() -> None:
    lane = sender(window=3, pushed=4, start_seq=9)
    lane.expire(RTO)
    lane.reset()
    assert (lane.next_seq, lane.last_acked, lane.retries, lane.in_flight) == (0, 0xFF, 0, 0)
    assert lane.deadline() is None and not lane.queue
    assert lane.push(pose(0)).seq == 0


@pytest.mark.parametrize("expected", [0, 1, 127, 128, 200, 255])
def test_receiver_serial_arithmetic_at_its_edges(expected: int) -> None:
    rx = RxLane()
    rx.expected = expected
    e = expected
    assert rx.classify(e) is Arrival.NEW
    assert rx.classify(seq_add(e, 1)) is Arrival.AHEAD
    assert rx.classify(seq_add(e, 127)) is Arrival.AHEAD
    assert rx.classify(seq_add(e, 128)) is Arrival.DUPLICATE
    assert rx.classify(seq_add(e, -1)) is Arrival.DUPLICATE
    assert rx.last_seq == seq_add(e, -1)
    assert rx.accept(seq_add(e, 1)) is Arrival.AHEAD and rx.expected == e
    assert rx.accept(seq_add(e, -1)) is Arrival.DUPLICATE and rx.expected == e
    assert rx.accept(e) is Arrival.NEW and rx.expected == seq_add(e, 1)
    rx.reset()
    assert rx.expected == 0 and rx.last_seq == 0xFF


def test_receiver_accepts_a_wrapping_run_in_order() -> None:
    rx = RxLane()
    for k in range(600):
        assert rx.accept(k & 0xFF) is Arrival.NEW
    assert rx.expected == 600 & 0xFF


_OPS = st.lists(
    st.one_of(
        st.tuples(st.just("push"), st.integers(1, 4)),
        st.tuples(st.just("due"), st.just(0)),
        st.tuples(st.just("ack"), st.integers(-3, 9)),  # relative to the oracle's ack point
        st.tuples(st.just("expire"), st.just(0)),
    ),
    max_size=80,
)


@given(window=st.integers(1, 8), ops=_OPS, start=st.integers(0, 255))
def test_sender_matches_an_unwrapped_counter_oracle(
    window: int, ops: list[tuple[str, int]], start: int
) -> None:
    """Against absolute counters: ``acked`` <= ``sent`` <= ``pushed`` (never wrapped); an ACK
    naming absolute frame ``a`` acks ``a + 1 - acked`` frames iff ``acked <= a + 1 <= sent``.
    Absolute frame ``k`` is a batch of ``k % 3`` points (flow control counts them)."""
    lane = sender(window, 0, start_seq=start)
    acked = sent = pushed = start
    for now, (op, arg) in enumerate(ops, start=1):
        if op == "push":
            for _ in range(arg):
                assert lane.push(batch(pushed)).seq == pushed & 0xFF
                pushed += 1
        elif op == "due":
            out = lane.due(now)
            admit = min(pushed, acked + window)
            assert [o.seq for o in out] == [k & 0xFF for k in range(sent, admit)]
            sent = max(sent, admit)
        elif op == "ack":
            a = acked - 1 + arg  # absolute index of the frame the ACK names
            done = lane.ack(a & 0xFF, now)
            if a + 1 == acked:
                assert done == []
            elif acked < a + 1 <= sent:
                assert done is not None
                assert [d.seq for d in done] == [k & 0xFF for k in range(acked, a + 1)]
                acked = a + 1
            else:
                assert done is None
        else:
            lane.deadline()
            lane.expire(now + RTO)
        assert lane.in_flight == sent - acked
        assert len(lane.queue) == pushed - acked
        assert lane.last_acked == (acked - 1) & 0xFF
        assert lane.queued_points == sum(k % 3 for k in range(acked, pushed))
        transmitted = [o.sent_at is not None for o in lane.queue]
        assert transmitted == [True] * (sent - acked) + [False] * (pushed - sent)


# ----------------------------------------------------------------- adaptive timeout

NO_CLAMP = (0, 10**9)  # floor and ceiling that never bind


def test_estimator_follows_rfc6298_worked_by_hand() -> None:
    rtt = RttEstimator(77_000, *NO_CLAMP)
    assert rtt.rto == 77_000 and rtt.srtt_us is None  # 2.1: the initial RTO until a sample
    # (R, SRTT, RTTVAR, RTO) with K = 4, alpha = 1/8, beta = 1/4:
    # R1 = 8000: 2.2  SRTT = 8000, RTTVAR = 4000, RTO = 8000 + 4*4000 = 24000
    # R2 = 16000: 2.3 RTTVAR = 3/4*4000 + 1/4*|8000-16000| = 5000, SRTT = 7/8*8000 + 2000
    #             = 9000, RTO = 9000 + 20000 = 29000
    # R3 = 9000:  RTTVAR = 3/4*5000 + 0 = 3750, SRTT = 9000, RTO = 9000 + 15000 = 24000
    # R4 = 1000:  RTTVAR = 3/4*3750 + 1/4*8000 = 4812.5, SRTT = 7875 + 125 = 8000,
    #             RTO = 8000 + 19250 = 27250
    expected = [
        (8000, 8000, 4000, 24000),
        (16000, 9000, 5000, 29000),
        (9000, 9000, 3750, 24000),
        (1000, 8000, 4812.5, 27250),
    ]
    for r, srtt, rttvar, rto in expected:
        rtt.sample(r)
        assert (rtt.srtt_us, rtt.rttvar_us, rtt.rto) == (srtt, rttvar, rto)


def test_estimator_clamps_to_floor_and_ceiling_and_keeps_the_granularity() -> None:
    low = RttEstimator(50_000, 30_000, 100_000)
    low.sample(8000)  # RTO 24000 < floor
    assert low.rto == 30_000
    high = RttEstimator(50_000, 1_000, 20_000)
    high.sample(8000)  # RTO 24000 > ceiling
    assert high.rto == 20_000
    zero = RttEstimator(50_000, 0, 100_000)
    zero.sample(0)  # SRTT = RTTVAR = 0: RTO = 0 + max(G, 0) = G
    assert (zero.srtt_us, zero.rttvar_us, zero.rto) == (0, 0, CLOCK_GRANULARITY_US)
    assert CLOCK_GRANULARITY_US == 1  # the link's clock counts µs
    # A zero SRTT is a sample like any other: R = 8000 gives RTTVAR = 0 + 1/4*8000 = 2000,
    # SRTT = 0 + 1/8*8000 = 1000, RTO = 1000 + 4*2000 = 9000.
    zero.sample(8000)
    assert (zero.srtt_us, zero.rttvar_us, zero.rto) == (1000, 2000, 9000)


def test_backoff_doubles_up_to_the_ceiling() -> None:
    rtt = RttEstimator(10_000, 1_000, 70_000)
    timeouts = [rtt.rto]
    for _ in range(4):
        timeouts.append(rtt.backed_off(timeouts[-1]))
    assert timeouts == [10_000, 20_000, 40_000, 70_000, 70_000]


def adaptive_lane(window: int = 4, initial: int = 10_000) -> TxLane:
    return TxLane(window, initial, RttEstimator(initial, 1_000, 200_000))


def test_an_ack_samples_the_newest_frame_it_acknowledges() -> None:
    lane = adaptive_lane()
    lane.push(pose(0))
    lane.due(0)
    lane.push(pose(1))
    lane.due(1000)
    assert lane.ack(1, 5000) is not None  # acknowledges both: R = 5000 - 1000
    assert lane.rtt is not None and lane.rtt.srtt_us == 4000
    assert lane.timeout == 4000 + 4 * 2000 == lane.rtt.rto


def test_karn_no_sample_from_a_retransmitted_frame_and_backoff_resets_on_progress() -> None:
    lane = adaptive_lane(initial=10_000)
    assert lane.rtt is not None
    lane.push(pose(0))
    lane.due(0)
    assert lane.deadline() == 10_000
    assert [o.seq for o in lane.expire(10_000)] == [0]  # timeout 1: doubled
    assert lane.deadline() == 10_000 + 20_000
    lane.expire(30_000)  # timeout 2
    assert lane.deadline() == 30_000 + 40_000
    done = lane.ack(0, 30_500)  # an answer to the copy of 0, 10 or 30 ms? ambiguous
    assert done is not None and [o.seq for o in done] == [0]
    assert lane.rtt.srtt_us is None  # Karn: no sample
    assert lane.retries == 0 and lane.timeout == 10_000  # back to the (initial) estimate
    # A frame sent once gives a sample, even behind a retransmitted one in the same ACK.
    lane.push(pose(1))
    lane.due(40_000)
    lane.expire(50_000)
    lane.push(pose(2))
    lane.due(50_100)
    assert lane.ack(2, 52_100) is not None
    assert lane.rtt.srtt_us == 2000  # pose(2)'s round trip, not pose(1)'s
    assert lane.timeout == 2000 + 4 * 1000


def test_the_estimate_survives_a_new_session_but_the_backoff_does_not() -> None:
    lane = adaptive_lane()
    lane.push(pose(0))
    lane.due(0)
    lane.ack(0, 3000)
    lane.push(pose(1))
    lane.due(3000)
    lane.expire(3000 + lane.timeout)
    lane.reset()
    assert lane.retries == 0 and lane.rtt is not None
    assert lane.timeout == lane.rtt.rto == 3000 + 4 * 1500


def test_the_fixed_timeout_neither_adapts_nor_backs_off() -> None:
    lane = TxLane(4, 7000)
    lane.push(pose(0))
    lane.due(0)
    for k in range(1, 5):
        lane.expire(7000 * k)
        assert lane.deadline() == 7000 * (k + 1)
    lane.ack(0, 28_001)
    lane.push(pose(1))
    lane.due(30_000)
    lane.ack(1, 30_010)  # a 10 µs round trip changes nothing
    lane.push(pose(2))
    lane.due(40_000)
    assert lane.rtt is None and lane.deadline() == 47_000
