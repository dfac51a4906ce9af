"""Smaller versions of the link soak and the resync-cost tool, asserting their verdicts."""

from __future__ import annotations

import pytest

from protocol import messages as m
from protocol.resync import measure_resync
from protocol.simchannel import Faults
from protocol.soak import ISSUE_FAULTS, run_soak


def test_soak_delivers_exactly_once_in_order_through_the_issue_channel() -> None:
    r = run_soak(1500, 1500, faults=ISSUE_FAULTS, seed=7)
    assert r.completed and r.overflows == 0
    assert r.device_received == r.host_sent  # per lane: exactly once, in order
    assert r.host_received == r.device_sent
    assert sum(map(len, r.host_sent.values())) == 1500
    assert r.host_sent[m.Lane.PRIO] and r.host_sent[m.Lane.BULK]
    # The channel really was faulty and the link really recovered.
    for counts in (r.faults_h2d, r.faults_d2h):
        assert counts.flips > 0 and counts.drops > 0 and counts.dups > 0
    assert r.host_retransmits > 0 and r.device_retransmits > 0
    assert r.extra["device_duplicates"] > 0


def test_soak_survives_per_byte_faults_with_small_frames() -> None:
    faults = Faults(flip=0.02, drop=0.01, dup=0.005, per="byte")
    r = run_soak(150, 150, faults=faults, seed=3, max_points=2)
    assert r.ok


def test_soak_verdict_catches_an_incomplete_run() -> None:
    r = run_soak(200, 200, faults=ISSUE_FAULTS, seed=7, max_virtual_us=200_000)
    assert not r.completed and not r.ok


def test_soak_is_deterministic() -> None:
    a = run_soak(100, 100, seed=11)
    b = run_soak(100, 100, seed=11)
    assert (a.host_retransmits, a.device_retransmits, a.virtual_us) == (
        b.host_retransmits,
        b.device_retransmits,
        b.virtual_us,
    )


def test_resync_cost_is_at_most_1_1_frames_per_fault() -> None:
    r = measure_resync(2000, 100, seed=0)
    assert (r.frames, r.faults, r.drops + r.flips) == (2000, 100, 100)
    assert r.unsent == 0
    assert 1.0 <= r.lost_per_fault <= 1.1
    assert sum(r.errors.values()) >= r.faults


def test_resync_rejects_bad_arguments() -> None:
    with pytest.raises(ValueError):
        measure_resync(10, 11)
