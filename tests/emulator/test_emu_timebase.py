"""Pacing against a fake wall clock, and the hold rule's decisions."""

from __future__ import annotations

import pytest

from firmware_model.emulator.hold import HoldGate, HoldPolicy
from firmware_model.emulator.pacing import Pacer

CLOCK = 50_000_000


class FakeWall:
    def __init__(self) -> None:
        self.t = 100.0

    def __call__(self) -> float:
        return self.t


def test_pacer_targets_are_absolute_so_jitter_does_not_accumulate() -> None:
    wall = FakeWall()
    p = Pacer(2.0, CLOCK, wall=wall)
    p.anchor(1000)
    elapsed = 0.0
    for dt in (0.013, 0.0005, 0.2, 0.0071) * 50:
        wall.t += dt
        elapsed += dt
        assert p.target(10**15) == 1000 + round((wall.t - 100.0) * CLOCK * 2)
    assert p.target(10**15) == pytest.approx(1000 + elapsed * CLOCK * 2, abs=2)
    assert p.wall_at(1000 + CLOCK) == pytest.approx(100.5)


def test_pacer_slips_instead_of_bursting_after_a_long_stall() -> None:
    wall = FakeWall()
    p = Pacer(1.0, CLOCK, wall=wall, max_lag_s=0.5)
    p.anchor(0)
    wall.t += 0.4
    assert p.target(0) == round(0.4 * CLOCK) and p.slips == 0
    wall.t += 5.0
    assert p.target(123) == 123 and p.slips == 1
    wall.t += 0.1
    assert p.target(123) == 123 + round(0.1 * CLOCK)


def test_max_speed_has_no_target() -> None:
    p = Pacer(None, CLOCK)
    assert p.unbounded and p.target(5) is None
    with pytest.raises(ValueError):
        Pacer(0.0, CLOCK)


def test_hold_runs_free_until_margin_then_delivers_host_bytes_then_waits() -> None:
    wall = FakeWall()
    g = HoldGate(HoldPolicy(True, margin_cycles=1000, grace_s=2.0), wall=wall)
    assert g.gate(0, (None, None), None).limit is None
    gate = g.gate(0, (5000, None), None)
    assert gate.limit == 4000 and not gate.held
    # Inside the margin with host bytes in flight: they arrive at the next cycle, however
    # far their line time reaches (even past the deadline: the host has answered).
    gate = g.gate(4200, (5000, None), 4800)
    assert gate.limit == 4201 and gate.hurry and gate.held and not gate.waiting
    gate = g.gate(4200, (5000, None), 9000)
    assert gate.limit == 4201 and gate.hurry and g.holds == 0
    gate = g.gate(4800, (5000, None), None)
    assert gate.waiting and gate.held and gate.limit == 4800 and g.holds == 1
    wall.t += 1.5
    assert g.gate(4800, (5000, None), None).waiting and g.remaining() == pytest.approx(0.5)
    # Host bytes that make no progress (time cannot move) do not restart the grace period.
    g.host_wrote()
    wall.t += 0.6
    gate = g.gate(4800, (5000, None), None)
    assert not gate.waiting and gate.limit is None and g.silent and g.expired == 1
    # Silent host: no more holds until it writes again.
    assert g.gate(4800, (7000, None), None).limit is None
    g.host_wrote()
    assert g.gate(6500, (7000, None), None).waiting


def test_grace_restarts_when_virtual_time_moved_for_a_host_frame() -> None:
    wall = FakeWall()
    g = HoldGate(HoldPolicy(True, margin_cycles=1000, grace_s=1.0), wall=wall)
    assert g.gate(4500, (5000, None), None).waiting
    wall.t += 0.9
    g.host_wrote()
    assert g.gate(4600, (5000, None), None).waiting  # delivered: a fresh grace period
    wall.t += 0.9
    assert g.gate(4600, (5000, None), None).waiting and g.holds == 2
    wall.t += 0.2
    assert not g.gate(4600, (5000, None), None).waiting and g.silent


def test_host_bytes_that_end_no_frame_do_not_restart_the_grace() -> None:
    # Noise, the start of a frame: delivered (virtual time moves a cycle each) but no
    # answer.  Before, each restarted the grace and a host writing a byte a second held
    # virtual time for good.
    wall = FakeWall()
    g = HoldGate(HoldPolicy(True, margin_cycles=1000, grace_s=1.0), wall=wall)
    assert g.gate(4500, (5000, None), 4600).hurry  # the grace starts with the hold window
    wall.t += 0.5
    assert g.gate(4501, (5000, None), None).waiting and g.remaining() == pytest.approx(0.5)
    assert g.gate(4501, (5000, None), 4700).hurry
    wall.t += 0.4
    assert g.gate(4502, (5000, None), None).waiting and g.holds == 2
    wall.t += 0.1
    assert not g.gate(4502, (5000, None), None).waiting and g.silent and g.expired == 1
    g.host_wrote()  # it speaks again: a new grace
    assert g.gate(4502, (5000, None), None).waiting and g.remaining() == pytest.approx(1.0)


def test_a_new_hold_window_starts_a_new_grace() -> None:
    wall = FakeWall()
    g = HoldGate(HoldPolicy(True, margin_cycles=1000, grace_s=1.0), wall=wall)
    assert g.remaining() == 1.0  # not holding
    assert g.gate(4500, (5000, None), None).waiting
    wall.t += 0.9
    assert g.gate(4500, (5000, None), None, 4800).limit == 4800  # no credit: out of it
    assert g.gate(4800, (5000, None), None).waiting and g.remaining() == pytest.approx(1.0)
    wall.t += 0.9
    assert g.gate(4800, (None, None), None).limit is None  # e.g. paused
    assert g.gate(4800, (5000, None), None).waiting and g.remaining() == pytest.approx(1.0)


def test_watchdog_deadline_has_its_own_margin() -> None:
    g = HoldGate(HoldPolicy(True, margin_cycles=1000, watchdog_margin_cycles=100, grace_s=1.0))
    assert g.gate(0, (5000, 4500), None).limit == 4000  # underrun margin starts first
    assert g.gate(0, (None, 4500), None).limit == 4400
    gate = g.gate(4200, (5000, 4500), 4800)
    assert gate.limit == 4201 and gate.hurry
    assert g.gate(4499, (5000, 4500), 4800).waiting  # never reach the (watchdog) deadline


def test_watchdog_margin_longer_than_the_period_still_lets_time_run() -> None:
    # A 2000-cycle margin on a 1000-cycle watchdog: the hold starts half-way from the feed
    # (else it would start before the feed and virtual time would only creep).
    g = HoldGate(HoldPolicy(True, watchdog_margin_cycles=2000, grace_s=1.0))
    assert g.gate(0, (None, 1000), None).limit == 500
    assert g.gate(500, (None, 1000), None).waiting
    assert g.gate(501, (None, 1501), None).limit == 1001  # fed at 501


def test_no_underrun_hold_before_the_host_can_send_a_point() -> None:
    # The host hears of a free slot at cycle 4600 at the earliest: the hold starts there,
    # not at the margin (4000); with credit now (None) or earlier, at the margin.
    g = HoldGate(HoldPolicy(True, margin_cycles=1000, watchdog_margin_cycles=100))
    assert g.gate(0, (5000, None), None, 4600).limit == 4600
    assert g.gate(0, (5000, None), None, 3000).limit == 4000
    assert g.gate(0, (5000, None), None, None).limit == 4000
    assert g.gate(4600, (5000, None), None, 4700).limit == 4700  # still none: run on
    assert g.gate(4700, (5000, None), None, None).waiting
    # the watchdog's hold does not wait for credit
    assert g.gate(0, (5000, 4500), None, 4600).limit == 4400


def test_disabled_hold_never_limits() -> None:
    g = HoldGate(HoldPolicy(enabled=False))
    assert g.gate(10, (11, 11), None).limit is None
