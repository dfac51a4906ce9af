"""Determinism: identical inputs give identical digests, the jitted kernels match plain Python,
and the ink digest does not depend on when the job started."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from firmware_model.device import DeviceCore
from firmware_model.profile import DEFAULT_PROFILE
from firmware_model.reference import circle
from firmware_model.sim import simulate
from protocol.messages import DeviceState

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = """
from firmware_model.reference import circle
from firmware_model.sim import simulate
for fixed in (True, False):
    r = simulate(circle(8.0, 40.0), fixed=fixed, theta0=0.7, seed=3)
    print(r.trace_digest, r.ink_digest)
"""


def test_two_runs_give_identical_digests() -> None:
    a = simulate(circle(20.0, 50.0), theta0=0.3)
    b = simulate(circle(20.0, 50.0), theta0=0.3)
    assert a.trace_digest == b.trace_digest and a.ink_digest == b.ink_digest
    print(f"\ntrace digest {a.trace_digest}\nink digest   {a.ink_digest}")


def test_seed_changes_the_trace() -> None:
    a = simulate(circle(20.0, 50.0), seed=0)
    b = simulate(circle(20.0, 50.0), seed=1)
    assert a.trace_digest != b.trace_digest


def test_jitted_and_pure_python_kernels_are_bit_identical() -> None:
    def run(disable: bool) -> str:
        env = dict(os.environ, NUMBA_DISABLE_JIT="1" if disable else "0")
        proc = subprocess.run(
            [sys.executable, "-c", SCRIPT],
            cwd=ROOT,
            env=env,
            capture_output=True,
            text=True,
            check=True,
        )
        return proc.stdout

    jitted, plain = run(False), run(True)
    assert jitted == plain and len(jitted.split()) == 4


def _job_digest(idle_cycles: int) -> bytes:
    core = DeviceCore(DEFAULT_PROFILE, seed=5)
    core.run_until(idle_cycles)
    pts = [(x, y, True) for x, y in zip(range(0, 20_000, 700), range(0, 10_000, 350), strict=False)]
    first = core.push_points(0, pts, True)
    assert first == len(pts)
    while core.state is not DeviceState.DONE:
        core.run_until(core.next_traj_tick_cycle())
        core.kick_watchdog()
    return core.ink_digest()


def test_ink_digest_is_relative_to_job_start() -> None:
    base = _job_digest(0)
    assert _job_digest(3_000_000) == base  # started three ticks later
    assert _job_digest(12_345_678) == base  # started between ticks
