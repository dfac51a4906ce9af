"""Plain records the device core hands out: status snapshots, events and tracking statistics.

States, event kinds and fault reasons are the protocol's own enums
(:mod:`protocol.messages`), so the emulator forwards them unchanged.
"""

from __future__ import annotations

from dataclasses import dataclass

from protocol.messages import DeviceState, EventKind, FaultReason


@dataclass(frozen=True)
class DeviceEvent:
    """Something the host must hear about (sent as an EVENT)."""

    kind: EventKind
    reason: FaultReason
    index: int  # point being executed, -1 if none
    tick: int  # Tc ticks since reset
    cycle: int  # clock cycle it happened at


@dataclass(frozen=True)
class DeviceStatus:
    """A snapshot of the device registers (what STATUS reports, and more)."""

    cycle: int
    tick: int  # Tc ticks since reset
    state: DeviceState
    fault_reason: FaultReason
    pen_down: bool  # pen servo command
    pen_contact: bool  # true pen on paper (emulator knowledge)
    x_um: int  # odometry pen tip estimate
    y_um: int
    theta_bam: int
    wheel1: int  # encoder counters
    wheel2: int
    setpoint1: int  # wheel set-points (rounded in the float reference)
    setpoint2: int
    buffer_level: int
    free_slots: int
    next_index: int  # next point index the buffer expects
    executing_index: int  # -1 if none
    underruns: int  # underrun episodes in this job
    overflow_flags: int  # sticky register-overflow flags (ctrl_layout.FLAG_*); 0 = none
    dmax_steps: int  # law steps shortened by the d_max rule
    clamp_steps: int  # law steps scaled by the ΔΘmax clamp


@dataclass(frozen=True)
class TrackingStats:
    """True tracking error: pen position at tick k+1 against the point reached at tick k."""

    max_um: int
    rms_um: int
    samples: int
