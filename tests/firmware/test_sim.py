"""The headless API: shapes and meaning of SimResult arrays, inputs, the ink digest format."""

from __future__ import annotations

import hashlib
import math

import numpy as np
import pytest

from firmware_model.ink import Ink
from firmware_model.reference import Reference, circle, square
from firmware_model.rowlog import RowLog
from firmware_model.sim import simulate
from protocol.errors import ConfigError


def test_result_arrays_are_consistent() -> None:
    ref = circle(20.0, 50.0)
    res = simulate(ref, theta0=0.4)
    n, m = len(res.t_s), len(res.path_t_s)
    for arr in (res.ref_xy, res.true_xy, res.est_xy, res.wheel_counts, res.setpoints, res.dtheta):
        assert arr.shape == (n, 2)
    assert res.path_xy.shape == (m, 2) and m == 20 * n  # 20 Ts per Tc
    assert np.allclose(np.diff(res.t_s), 0.02) and np.allclose(np.diff(res.path_t_s), 0.001)
    assert res.done and res.index[-1] == len(ref) - 1
    # Every point is executed once, in order, one per tick once drawing has begun.
    executed = res.index[res.reached]
    assert executed.tolist() == list(range(len(ref)))
    # e(k) is defined exactly on the ticks after a step that completed its point.
    assert np.array_equal(np.isfinite(res.error_mm[1:]), res.reached[:-1])
    assert math.isclose(res.ek_max_mm, float(np.nanmax(res.error_mm)))
    # The first tick's estimate is the start pose; true and estimated yaw agree at delta 0.
    assert np.allclose(res.est_xy[0], ref.xy[0], atol=1e-3)
    assert abs(res.est_yaw[0] - 0.4) < 1e-6 and abs(res.true_yaw[0] - 0.4) < 1e-9
    assert sum(len(s) for s in res.ink) == int(res.path_contact.sum())


def test_increments_accumulate_into_setpoints() -> None:
    res = simulate(square(40.0, 50.0))
    cpr = res.profile.counts_per_wheel_rev
    counts_from_angle = res.wheel_rad * cpr / (2 * math.pi)
    assert np.abs(counts_from_angle - res.wheel_counts).max() <= 1.0  # encoder = floor + phase
    step = np.diff(res.setpoints, axis=0)
    moved = res.control[1:]
    assert np.array_equal(step[moved], res.dtheta[1:][moved])  # sp(k) = sp(k-1) + ΔΘ(k)
    assert not step[~moved].any()  # held on the other ticks


def test_reference_validation() -> None:
    with pytest.raises(ConfigError):
        Reference.from_xy(np.zeros((0, 2)))
    with pytest.raises(ConfigError):
        Reference.from_xy([[0.0, math.nan]])
    with pytest.raises(ConfigError):
        circle(-1.0)
    with pytest.raises(ConfigError):
        simulate(circle(), theta0=math.inf)


def test_ink_digest_format() -> None:
    ink = Ink()
    a = np.array([[0.0, 0.0], [0.0014, -0.0015]])
    ink.add(a, True)
    ink.add(np.array([[5.0, 5.0]]), False)
    ink.add(np.array([[1.0, 2.0]]), True)
    h = hashlib.sha256()
    h.update(b"S" + (2).to_bytes(4, "little") + np.array([0, 0, 1, -1], "<i4").tobytes())
    h.update(b"S" + (1).to_bytes(4, "little") + np.array([1000, 2000], "<i4").tobytes())
    assert ink.digest() == h.digest()
    assert len(ink.strokes()) == 2
    ink.start_job()
    assert ink.strokes() == [] and len(ink.strokes(all_jobs=True)) == 2


def test_ink_rows_join_as_copies_do() -> None:
    # Runs of one log that continue each other make one stroke (a view); a gap, another
    # log or a pen-up splits them, exactly as the same samples added as copies would.
    rng = np.random.default_rng(3)
    log_a, log_b = rng.normal(size=(40, 3)), rng.normal(size=(10, 3))
    runs = [(log_a, 0, 5, True), (log_a, 5, 12, True), (log_a, 12, 13, False)]
    runs += [(log_a, 13, 20, True), (log_a, 21, 30, True), (log_b, 0, 4, True)]
    runs += [(log_b, 4, 4, True), (log_b, 4, 10, True)]
    by_rows, by_copies = Ink(), Ink()
    for log, a, b, contact in runs:
        by_rows.add_rows(log, a, b, contact)
        by_copies.add(log[a:b, :2], contact)
    strokes = by_rows.strokes()
    assert [len(s) for s in strokes] == [12, 26]
    assert by_rows.digest() == by_copies.digest()
    assert np.shares_memory(strokes[0], log_a)


def test_rowlog_keeps_rows_across_growth() -> None:
    log = RowLog(3, 2)
    log.append(np.ones((2, 3)))
    view = log.reserve(5)
    view[:] = 2.0
    log.commit(4)  # the fifth reserved row stays free
    log.append(np.full((1, 3), 3.0))
    rows = log.rows()
    assert rows.tolist() == [[1.0] * 3] * 2 + [[2.0] * 3] * 4 + [[3.0] * 3]
    assert not rows.flags.writeable
