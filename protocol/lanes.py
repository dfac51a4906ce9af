"""The two halves of one reliable lane: a go-back-N sender and an in-order receiver.

Sequence numbers are 8 bits and compared with serial arithmetic: with at most ``window``
(≤ 127) frames unacked, a received seq ``s`` is new if ``s == expected``, a duplicate if
``(s - expected) mod 256 >= 128`` and ahead of a gap otherwise.  Times are integer µs.

A sender's retransmission timeout is fixed, or follows the measured round trip
(:class:`RttEstimator`, RFC 6298 with Karn's algorithm and exponential backoff).
"""

from __future__ import annotations

import enum
from collections import deque
from dataclasses import dataclass
from itertools import islice

from protocol import messages as m


def seq_add(seq: int, n: int) -> int:
    """``seq + n`` modulo 256."""
    return (seq + n) & 0xFF


@dataclass(slots=True)
class Outgoing:
    """One message of a sender lane, with its sequence number."""

    seq: int
    message: m.Message
    points: int  # trajectory points it carries (for flow control)
    sent_at: int | None = None  # first or latest transmission; None while outside the window
    retransmitted: bool = False  # Karn: its ACK gives no round-trip sample


#: RFC 6298's clock granularity G: the link's clock counts microseconds.
CLOCK_GRANULARITY_US = 1


class RttEstimator:
    """RFC 6298 retransmission timeout from round-trip samples (integer µs).

    Before the first sample :attr:`rto` is ``initial_us`` (RFC 6298 2.1).  The first sample
    R sets SRTT = R, RTTVAR = R/2 (2.2); each later one RTTVAR = 3/4 RTTVAR + 1/4 |SRTT - R|,
    then SRTT = 7/8 SRTT + 1/8 R (2.3); RTO = SRTT + max(G, 4 RTTVAR), clamped to
    ``[min_us, max_us]`` (2.4, 2.5).  SRTT and RTTVAR are kept scaled by 8 and 4, as in
    Linux's tcp_rtt_estimator, so the updates are exact integer arithmetic down to 1/8 µs.
    The sender takes samples only from frames sent once (Karn) and backs off (5.5).
    """

    __slots__ = ("max_us", "min_us", "rto", "rttvar4", "srtt8")

    rttvar4: int  # 4 * RTTVAR, set by the first sample

    def __init__(self, initial_us: int, min_us: int, max_us: int) -> None:
        self.min_us = min_us
        self.max_us = max_us
        self.rto = initial_us
        self.srtt8: int | None = None  # 8 * SRTT; None before the first sample

    @property
    def srtt_us(self) -> float | None:
        return None if self.srtt8 is None else self.srtt8 / 8

    @property
    def rttvar_us(self) -> float | None:
        return None if self.srtt8 is None else self.rttvar4 / 4

    def sample(self, rtt_us: int) -> None:
        """Take one round-trip measurement and update :attr:`rto`."""
        srtt8 = self.srtt8
        if srtt8 is None:
            srtt8 = rtt_us << 3
            self.rttvar4 = rtt_us << 1
        else:
            delta = rtt_us - (srtt8 >> 3)  # R - SRTT, with the SRTT before this sample
            srtt8 += delta
            self.rttvar4 += abs(delta) - (self.rttvar4 >> 2)
        self.srtt8 = srtt8
        rto = (srtt8 >> 3) + max(CLOCK_GRANULARITY_US, self.rttvar4)
        self.rto = min(self.max_us, max(self.min_us, rto))

    def backed_off(self, timeout_us: int) -> int:
        """The timeout after one more expiry of ``timeout_us``: doubled (RFC 6298 5.5), at
        most ``max_us``."""
        return min(self.max_us, timeout_us << 1)


class TxLane:
    """Sender half: queue, window, cumulative ACK, retransmission timer.

    Messages beyond the window wait in the same queue (their seq is already assigned; it is
    at most ``window - 1`` ahead of the oldest unacked one by the time it is sent).  The
    transmitted entries are always a prefix of the queue (sent in order, acked from the
    front, retransmitted together), so the lane counts them (:attr:`in_flight`) instead of scanning.

    With ``rtt`` the timeout adapts (:class:`RttEstimator`): an ACK of new frames samples
    the round trip of the newest one it acknowledges unless that was retransmitted (Karn),
    and sets the timeout to the estimate; each expiry doubles it.  Without, it is ``rto_us``.
    """

    def __init__(self, window: int, rto_us: int, rtt: RttEstimator | None = None) -> None:
        self.window = window
        self.rto_us = rto_us
        #: The adaptive timeout's estimator (kept across sessions: it measures the line).
        self.rtt = rtt
        self.reset()

    def reset(self) -> None:
        """Forget everything (new session)."""
        self.next_seq = 0
        self.last_acked = 0xFF
        self.queue: deque[Outgoing] = deque()
        self.timer_start: int | None = None
        self.retries = 0
        #: The current retransmission timeout (``rto_us``, or the estimate backed off).
        self.timeout = self.rto_us if self.rtt is None else self.rtt.rto
        #: Transmitted, not yet acknowledged: the queue's first ``in_flight`` entries.
        self.in_flight = 0
        self._points = 0  # trajectory points in the queue

    def push(self, message: m.Message) -> Outgoing:
        points = len(message.points) if isinstance(message, m.TrajectoryBatch) else 0
        item = Outgoing(self.next_seq, message, points)
        self.next_seq = (self.next_seq + 1) & 0xFF
        self.queue.append(item)
        self._points += points
        return item

    def due(self, now_us: int) -> list[Outgoing]:
        """Queue entries that the window now admits for their first transmission."""
        end = min(self.window, len(self.queue))
        if self.in_flight >= end:
            return []
        out = list(islice(self.queue, self.in_flight, end))
        for item in out:
            item.sent_at = now_us
        self.in_flight = end
        if self.timer_start is None:
            self.timer_start = now_us
        return out

    def ack(self, last_seq: int, now_us: int) -> list[Outgoing] | None:
        """Apply a cumulative ACK.  Returns the entries it acknowledges (possibly none), or
        None if ``last_seq`` is neither the current ack point nor inside the sent window
        (a stale or foreign ACK, to be ignored entirely)."""
        n = (last_seq - self.last_acked) & 0xFF
        if n == 0:
            return []
        if n > self.in_flight:
            return None
        pop = self.queue.popleft
        done = [pop() for _ in range(n)]
        self.in_flight -= n
        self._points -= sum(item.points for item in done)
        self.last_acked = last_seq
        self.retries = 0
        self.timer_start = now_us if self.in_flight else None
        rtt = self.rtt
        if rtt is not None:
            newest = done[-1]
            if not newest.retransmitted:
                assert newest.sent_at is not None
                rtt.sample(now_us - newest.sent_at)
            self.timeout = rtt.rto
        return done

    def deadline(self) -> int | None:
        return None if self.timer_start is None else self.timer_start + self.timeout

    def expire(self, now_us: int) -> list[Outgoing]:
        """If the timer ran out, the entries to retransmit (go-back-N: every unacked one)."""
        deadline = self.deadline()
        if deadline is None or now_us < deadline:
            return []
        items = list(islice(self.queue, self.in_flight))
        for item in items:
            item.sent_at = now_us
            item.retransmitted = True
        self.timer_start = now_us
        self.retries += 1
        if self.rtt is not None:
            self.timeout = self.rtt.backed_off(self.timeout)
        return items

    @property
    def queued_points(self) -> int:
        """Trajectory points in every message not yet acknowledged (sent or waiting)."""
        return self._points


class Arrival(enum.Enum):
    """How a received sequence number relates to the receiver's expectation."""

    NEW = "new"
    DUPLICATE = "duplicate"
    AHEAD = "ahead"  # a frame before it was lost; discarded, the sender goes back


# As module constants: EnumType.__getattr__ makes ``Arrival.NEW`` a slow lookup.
_NEW, _DUPLICATE, _AHEAD = Arrival.NEW, Arrival.DUPLICATE, Arrival.AHEAD


class RxLane:
    """Receiver half: accepts exactly the next sequence number (go-back-N receiver)."""

    def __init__(self) -> None:
        self.reset()

    def reset(self) -> None:
        self.expected = 0

    @property
    def last_seq(self) -> int:
        """The last in-order sequence number received (255 before the first)."""
        return seq_add(self.expected, -1)

    def classify(self, seq: int) -> Arrival:
        d = (seq - self.expected) & 0xFF
        if d == 0:
            return _NEW
        return _DUPLICATE if d >= 128 else _AHEAD

    def accept(self, seq: int) -> Arrival:
        """Classify ``seq`` and, if it is the next one, consume it."""
        arrival = self.classify(seq)
        if arrival is _NEW:
            self.expected = (self.expected + 1) & 0xFF
        return arrival
