"""The adaptive retransmission timeout (RFC 6298, Karn, backoff) and that the default fixed
timeout behaves, and puts on the wire, exactly what it did before the option existed.

The estimator's oracle is RFC 6298 section 2 worked by hand (values in the comments), not
the code's own arithmetic.  Virtual time only.
"""

from __future__ import annotations

import hashlib

import pytest

from protocol import messages as m
from protocol import soak
from protocol.errors import ConfigError
from protocol.events import LinkConfig, LinkStalled
from protocol.lanes import CLOCK_GRANULARITY_US, RttEstimator, TxLane
from protocol.link import Link, Role
from protocol.simchannel import LossyChannel

NO_CLAMP = (0, 10**9)  # floor and ceiling that never bind


def pose(i: int) -> m.SetPose:
    return m.SetPose(i, -i, i)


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
    assert zero.rto == CLOCK_GRANULARITY_US == 1


def test_backoff_doubles_up_to_the_ceiling() -> None:
    rtt = RttEstimator(10_000, 1_000, 70_000)
    assert [rtt.backed_off(k) for k in range(5)] == [10_000, 20_000, 40_000, 70_000, 70_000]
    assert rtt.backed_off(10_000) == 70_000  # however long the outage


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


ADAPTIVE = LinkConfig(rto_us=50_000, rto_min_us=10_000, rto_max_us=120_000)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"rto_min_us": -1}, "rto_min_us"),
        ({"rto_us": 5_000, "rto_min_us": 10_000}, "rto_min_us <= rto_us"),
        ({"rto_us": 50_000, "rto_min_us": 1_000, "rto_max_us": 40_000}, "rto_us <= rto_max_us"),
    ],
)
def test_inconsistent_adaptive_bounds_are_refused(kwargs: dict[str, int], match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        LinkConfig(**kwargs)


def test_the_default_config_is_the_fixed_timeout() -> None:
    link = Link(Role.HOST, LinkConfig())
    assert all(tx.rtt is None for tx in link._tx.values())
    assert all(tx.rtt is not None for tx in Link(Role.HOST, ADAPTIVE)._tx.values())


def test_link_backs_off_reports_the_stall_once_and_recovers() -> None:
    """A lane whose frames all vanish: timeouts at 50, 100, 120, 120 ... ms (ceiling)."""
    host = Link(Role.HOST, ADAPTIVE)
    device = Link(Role.DEVICE, ADAPTIVE, identity=soak.DEVICE_IDENTITY)
    host.connect(0, nonce=9)
    device.receive(host.data_to_send(), 0)
    host.receive(device.data_to_send(), 0)
    host.send(pose(1), 0)
    host.data_to_send()  # lost
    now, gaps, events = 0, [], []
    for _ in range(ADAPTIVE.stall_retries + 2):
        deadline = host.retransmit_deadline()
        assert deadline is not None
        gaps.append(deadline - now)
        now = deadline
        events += host.tick(now)
        host.data_to_send()  # lost too
    assert gaps == [50_000, 100_000] + [120_000] * (ADAPTIVE.stall_retries)
    assert [e for e in events if isinstance(e, LinkStalled)] == [
        LinkStalled(m.Lane.BULK, ADAPTIVE.stall_retries)
    ]
    # The next copy gets through: progress, and the timeout is the estimate again (no
    # sample: every copy was a retransmission).
    now = host.retransmit_deadline() or 0
    host.tick(now)
    device.receive(host.data_to_send(), now)
    host.receive(device.data_to_send(), now + 2000)
    host.send(pose(2), now + 2000)
    assert host.retransmit_deadline() == now + 2000 + 50_000


def _wire_digest(monkeypatch: pytest.MonkeyPatch, config: LinkConfig | None) -> tuple[str, bool]:
    h = hashlib.sha256()

    class Recording(LossyChannel):
        def send(self, data: bytes, now_us: int) -> None:
            h.update(now_us.to_bytes(8, "little") + data)
            super().send(data, now_us)

    monkeypatch.setattr(soak, "LossyChannel", Recording)
    r = soak.run_soak(400, 400, faults=soak.ISSUE_FAULTS, seed=5, config=config)
    return h.hexdigest(), r.ok


def test_default_config_puts_the_same_bytes_on_the_wire_as_before(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    # Oracle: this digest of every byte both links wrote, with its time, through the soak's
    # lossy channels, was computed on main 0a1e4bb, before the adaptive timeout existed.
    digest, ok = _wire_digest(monkeypatch, None)
    assert ok
    assert digest == PRE_ADAPTIVE_WIRE_SHA256


def test_adaptive_link_delivers_exactly_once_through_the_soak_channel(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    digest, ok = _wire_digest(monkeypatch, LinkConfig(rto_min_us=20_000))
    assert ok and digest != PRE_ADAPTIVE_WIRE_SHA256  # it really took other decisions


PRE_ADAPTIVE_WIRE_SHA256 = "3145c01f847c1f958b6267d178ccaf05a7ea2f16f6036ffefa29bbbbb45f2f1d"
