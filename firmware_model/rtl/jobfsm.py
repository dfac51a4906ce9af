"""Job control: the device state machine of :class:`firmware_model.device.DeviceCore` with its
trajectory buffer and watchdog.

States are the protocol's :class:`~protocol.messages.DeviceState` codes (UNDERRUN is the
``underrun`` bit while RUNNING, as ``status_state`` reports it).  Per Tc strobe in RUNNING,
as ``DeviceCore._select_point``: a pen-settle hold gives no point; else the latched target,
or the buffer head (popped in the strobe cycle, in hand one cycle later), or, on an empty
buffer, DONE (after lifting the pen and its settle) or one UNDERRUN event per episode.  A
point whose pen flag differs from the servo command changes the command and holds for
``settle`` cycles (counted from the strobe).  ``law_valid`` pulses :data:`SEL_LATENCY` cycles
after every Tc strobe with ``law_control`` (the law runs with ``law_x``, ``law_y``) or not
(odometry only); the trajectory unit reads them then and answers ``reached`` before the next
strobe, which drops the target.

Commands (one per cycle, never while ``busy``, i.e. in the strobe cycle and the one after;
the soft CPU waits, and the model's command then acts at that same cycle): ``batch`` with
``batch_first`` (TRAJECTORY_BATCH: ``batch_ok`` says whether its points may be pushed;
index 0 in IDLE or DONE starts a job), ``pause``, ``resume``, ``estop``, ``clear_fault``
(``cmd_error`` is high in that cycle where the model raises DeviceStateError; nothing
happens), ``kick`` (a valid frame, any cycle).  ESTOP and a watchdog trip (checked at Ts
strobes, after the Tc selection of the same cycle) lift the pen, pulse ``freeze`` (set-points
to the encoder counts), flush the buffer and stop.  Events: ``tick_event`` (DONE, UNDERRUN)
and ``fault_event`` (FAULT/ESTOP, WATCHDOG) with kind, reason and the executing index; both
can fire in one cycle.

A watchdog trip on a Tc strobe that pops a point follows the model's order too: the point
still becomes the executing index and, if its pen flag needs no settle hold, the law runs one
step with it (``law_control``) before the freeze; it is not kept as the target.
"""

from __future__ import annotations

from amaranth import Elaboratable, Module, Mux, Signal, signed

from firmware_model.qformats import POS
from firmware_model.rtl.buffer import INDEX_BITS, TrajectoryBuffer
from firmware_model.rtl.watchdog import WIDTH as WD_WIDTH
from firmware_model.rtl.watchdog import Watchdog
from protocol.messages import DeviceState, EventKind, FaultReason

#: Cycles from a Tc strobe to ``law_valid``.
SEL_LATENCY = 2
S = DeviceState


class JobControl(Elaboratable):
    """State machine + trajectory buffer + watchdog."""

    def __init__(self, depth: int = 256) -> None:
        pos = signed(POS.bits)
        self.buffer = TrajectoryBuffer(depth)
        self.watchdog = Watchdog()
        self.tc = Signal()
        self.ts = Signal()
        self.settle = Signal(WD_WIDTH)  # pen settle, cycles
        self.wd_timeout = Signal(WD_WIDTH)  # watchdog, cycles (0 = off)
        # commands
        self.batch = Signal()
        self.batch_first = Signal(INDEX_BITS)
        self.batch_ok = Signal()
        self.pause = Signal()
        self.resume = Signal()
        self.estop = Signal()
        self.clear_fault = Signal()
        self.cmd_error = Signal()
        self.kick = Signal()
        self.reached = Signal()
        self.busy = Signal()
        # state
        self.state = Signal(3, init=S.IDLE)
        self.fault = Signal(8)
        self.underrun = Signal()
        self.underruns = Signal(32)
        self.pen_cmd = Signal()
        self.executing = Signal(INDEX_BITS)
        self.exec_valid = Signal()
        self.target_valid = Signal()
        self.target_x = Signal(pos)
        self.target_y = Signal(pos)
        self.target_pen = Signal()
        self.settle_active = Signal()
        self.settle_since = Signal(WD_WIDTH)
        # to the trajectory unit
        self.law_valid = Signal()
        self.law_control = Signal()
        self.freeze = Signal()
        # events
        self.tick_event = Signal()
        self.tick_kind = Signal(2)
        self.fault_event = Signal()
        self.fault_kind = Signal(2)
        self.fault_reason = Signal(8)
        self.event_index = Signal(INDEX_BITS)  # executing index at the event
        self.event_index_valid = Signal()

    @property
    def law_x(self) -> Signal:
        return self.target_x

    @property
    def law_y(self) -> Signal:
        return self.target_y

    def elaborate(self, platform: object) -> Module:
        m = Module()
        m.submodules.buffer = buf = self.buffer
        m.submodules.watchdog = wd = self.watchdog
        st = self.state
        running = st == S.RUNNING
        stopped = (st == S.IDLE) | (st == S.DONE)
        halted = (st == S.ESTOP) | (st == S.FAULT)
        pending = Signal()  # a pop is in flight (the cycle after the strobe)
        pop_tripped = Signal()  # ... and a trip came with it
        pen_before = Signal()  # the pen command before that trip
        delay = Signal(SEL_LATENCY)
        m.d.sync += delay.eq((delay << 1) | self.tc)
        m.d.comb += [self.law_valid.eq(delay[-1]), self.busy.eq(self.tc | pending)]

        start = Signal()
        m.d.comb += [
            self.batch_ok.eq(self.batch & ~halted & (~stopped | (self.batch_first == 0))),
            start.eq(self.batch & stopped & (self.batch_first == 0)),
            self.cmd_error.eq(
                (self.batch & halted)
                | (self.pause & ~running)
                | (self.resume & (st != S.PAUSED))
                | (self.clear_fault & ~halted)
            ),
        ]
        resume_ok = self.resume & (st == S.PAUSED)
        m.d.comb += [
            wd.ts.eq(self.ts),
            wd.armed.eq(running),
            wd.timeout.eq(self.wd_timeout),
            wd.kick.eq(self.kick | start | resume_ok),
        ]
        trip = Signal()
        m.d.comb += trip.eq(self.estop | wd.trip)

        with m.If(self.settle_since != 2**WD_WIDTH - 1):
            m.d.sync += self.settle_since.eq(self.settle_since + 1)

        def command_pen(down: object, late: bool) -> None:
            """DeviceCore._command_pen at the strobe cycle (``late``: one cycle after it)."""
            m.d.sync += [
                self.pen_cmd.eq(down),
                self.settle_active.eq(self.settle != 0),
                self.settle_since.eq(2 if late else 1),
            ]

        # ---- Tc selection, strobe cycle -----------------------------------------------
        m.d.sync += [self.tick_event.eq(0), self.fault_event.eq(0), pending.eq(0)]
        control = Signal()  # this strobe's law runs with the target (decided now)
        popping = Signal()
        with m.If(self.tc & running):
            hold = self.settle_active & (self.settle_since < self.settle)
            with m.If(hold):
                pass
            with m.Else():
                m.d.sync += self.settle_active.eq(0)
                with m.If(self.target_valid):
                    with m.If(self.target_pen != self.pen_cmd):
                        command_pen(self.target_pen, late=False)
                        m.d.comb += control.eq(self.settle == 0)
                    with m.Else():
                        m.d.comb += control.eq(1)
                with m.Elif(~buf.empty):
                    m.d.comb += popping.eq(1)
                    m.d.sync += pending.eq(1)
                with m.Elif(buf.job_complete):
                    with m.If(self.pen_cmd & (self.settle != 0)):
                        command_pen(0, late=False)
                    with m.Else():
                        m.d.sync += [self.pen_cmd.eq(0), st.eq(S.DONE)]
                        m.d.sync += [self.tick_event.eq(1), self.tick_kind.eq(EventKind.DONE)]
                        m.d.sync += self.event_index.eq(self.executing)
                        m.d.sync += self.event_index_valid.eq(self.exec_valid)
                with m.Elif(~self.underrun):
                    m.d.sync += [self.underrun.eq(1), self.underruns.eq(self.underruns + 1)]
                    m.d.sync += [self.tick_event.eq(1), self.tick_kind.eq(EventKind.UNDERRUN)]
                    m.d.sync += self.event_index.eq(self.executing)
                    m.d.sync += self.event_index_valid.eq(self.exec_valid)
        with m.If(self.tc):
            m.d.sync += self.law_control.eq(control)
        m.d.comb += buf.pop.eq(popping)

        # ---- Tc selection, the cycle after a pop ------------------------------------------
        with m.If(pending & buf.pop_ok):
            m.d.sync += [
                self.underrun.eq(0),
                self.executing.eq(buf.pop_index),
                self.exec_valid.eq(1),
                self.target_x.eq(buf.pop_x),
                self.target_y.eq(buf.pop_y),
                self.target_pen.eq(buf.pop_pen),
            ]
            with m.If(pop_tripped):  # one law step with the point, then the freeze
                m.d.sync += self.law_control.eq((buf.pop_pen == pen_before) | (self.settle == 0))
            with m.Else():
                m.d.sync += self.target_valid.eq(1)
                with m.If(buf.pop_pen != self.pen_cmd):
                    command_pen(buf.pop_pen, late=True)
                    m.d.sync += self.law_control.eq(self.settle == 0)
                with m.Else():
                    m.d.sync += self.law_control.eq(1)
        m.d.sync += [pop_tripped.eq(popping & trip), pen_before.eq(self.pen_cmd)]
        with m.If(self.reached):
            m.d.sync += self.target_valid.eq(0)

        # ---- commands (never while busy, except kick) ---------------------------------------
        with m.If(start):
            m.d.comb += buf.clear.eq(1)
            m.d.sync += [
                st.eq(S.RUNNING),
                self.fault.eq(FaultReason.NONE),
                self.target_valid.eq(0),
                self.exec_valid.eq(0),
                self.underrun.eq(0),
                self.underruns.eq(0),
                self.settle_active.eq(0),
            ]
        with m.If(self.pause & running):
            m.d.sync += st.eq(S.PAUSED)
        with m.If(resume_ok):
            m.d.sync += st.eq(S.RUNNING)
        with m.If(self.clear_fault & halted):
            m.d.sync += [st.eq(S.IDLE), self.fault.eq(FaultReason.NONE)]

        # ---- trips win over everything (ESTOP any cycle, watchdog at a Ts strobe) ----------
        with m.If(trip):
            reason = Mux(self.estop, FaultReason.ESTOP, FaultReason.WATCHDOG)
            m.d.comb += [buf.flush.eq(1), self.freeze.eq(1)]
            m.d.sync += [
                self.pen_cmd.eq(0),
                self.settle_active.eq(0),
                self.target_valid.eq(0),
                self.law_control.eq(0),
                st.eq(Mux(self.estop, S.ESTOP, S.FAULT)),
                self.fault.eq(reason),
                self.fault_event.eq(1),
                self.fault_kind.eq(Mux(self.estop, EventKind.FAULT, EventKind.WATCHDOG)),
                self.fault_reason.eq(reason),
            ]
            with m.If(popping):  # the model took the head before the trip
                m.d.sync += [
                    self.event_index.eq(buf.next_index - buf.level),
                    self.event_index_valid.eq(1),
                ]
            with m.Else():
                m.d.sync += [
                    self.event_index.eq(self.executing),
                    self.event_index_valid.eq(self.exec_valid),
                ]
        return m
