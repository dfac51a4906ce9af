"""The I/O subsystem on a soft CPU's register bus: what tools/rtl.py builds until Top exists.

It wires the blocks of this package that face the outside world: the time base, two
quadrature counters, two motor PWMs, the pen servo (driven by the job's pen command), UART
RX → frame checker, UART TX, and job control (state machine, trajectory buffer, watchdog),
and exposes their registers on a simple synchronous bus (``addr``, ``wdata``, ``we`` in;
``rdata`` out one cycle after ``addr``), the way a soft CPU that builds replies would see
them.  Every block output reaches a pin or the bus, so synthesis keeps it.  The trajectory
unit and PIDs (``Top``) would take ``law_*``/``freeze`` and give ``reached`` and the duties;
here the bus stands in for them.

Read map (word addresses): 0 STATUS (sticky ts, tc, frame done, rx framing error, tick
event, fault event, law valid, freeze, batch ok, command error; then verdict, body length,
TX ready), 1 receive-buffer byte, 2/3 encoder snapshots, 4/5 live counters, 6 buffer level |
free slots << 16, 7 next index, 8 executing index, 9/10 law x/y, 11 flags (pen, law
control, executing valid, underrun, job complete, state << 8, fault << 16), 12 underruns,
13 event (tick kind, fault kind << 2, reason << 8), 14 event index.  Write map: 0 clear
sticky bits (write 1), 1 receive-buffer address, 2 TX byte, 3/4 PWM duties, 5 control
(bit 0 pause, 1 resume, 2 estop, 3 clear fault, 4 kick, 5 reached), 6/7 staged x/y, 8 push
at index wdata (pen = register 9), 9 staged pen, 10 end mark at index wdata, 11 batch at
first index wdata, 12 pen-settle cycles, 13 watchdog cycles.
"""

from __future__ import annotations

from amaranth import Array, Cat, Const, Elaboratable, Module, Mux, Signal, Value

from firmware_model.profile import DEFAULT_PROFILE, RobotProfile
from firmware_model.rtl.framecheck import FrameChecker
from firmware_model.rtl.jobfsm import JobControl
from firmware_model.rtl.pwm import PwmGenerator
from firmware_model.rtl.quadrature import QuadratureCounter
from firmware_model.rtl.servo import PenServo
from firmware_model.rtl.timebase import TimeBase
from firmware_model.rtl.uart import UartRx, UartTx

#: The blocks this top contains (tools/rtl.py reports them).
BLOCKS = (
    "TimeBase",
    "QuadratureCounter x2",
    "PwmGenerator x2",
    "PenServo",
    "UartRx",
    "FrameChecker",
    "UartTx",
    "JobControl (state machine, TrajectoryBuffer, Watchdog)",
)


class IoTop(Elaboratable):
    """Pins: ``uart_rx``, ``uart_tx``, ``enc_a[2]``, ``enc_b[2]``, ``bridge[4]``, ``servo``;
    bus: ``addr``, ``wdata``, ``we``, ``rdata``."""

    def __init__(self, profile: RobotProfile = DEFAULT_PROFILE) -> None:
        self.profile = profile
        self.uart_rx = Signal(init=1)
        self.uart_tx = Signal()
        self.enc_a = Signal(2)
        self.enc_b = Signal(2)
        self.bridge = Signal(4)
        self.servo = Signal()
        self.addr = Signal(4)
        self.wdata = Signal(32)
        self.we = Signal()
        self.rdata = Signal(32)

    def ports(self) -> list[Signal]:
        return [
            self.uart_rx, self.uart_tx, self.enc_a, self.enc_b, self.bridge, self.servo,
            self.addr, self.wdata, self.we, self.rdata,
        ]  # fmt: skip

    def elaborate(self, platform: object) -> Module:
        m = Module()
        p = self.profile
        m.submodules.timebase = tb = TimeBase(p.ts_cycles, p.tc_cycles)
        quads = [QuadratureCounter() for _ in range(2)]
        pwms = [PwmGenerator(p.pwm_max) for _ in range(2)]
        for w in range(2):
            m.submodules[f"quad{w}"] = quads[w]
            m.submodules[f"pwm{w}"] = pwms[w]
            m.d.comb += [
                quads[w].a.eq(self.enc_a[w]),
                quads[w].b.eq(self.enc_b[w]),
                quads[w].ts.eq(tb.ts),
                self.bridge[2 * w].eq(pwms[w].in1),
                self.bridge[2 * w + 1].eq(pwms[w].in2),
            ]
        m.submodules.servo = servo = PenServo()
        m.submodules.rx = rx = UartRx(p.baud_divisor)
        m.submodules.tx = tx = UartTx(p.baud_divisor)
        m.submodules.check = chk = FrameChecker()
        m.submodules.job = job = JobControl(p.buffer_capacity)
        buf = job.buffer
        m.d.comb += [
            rx.rx.eq(self.uart_rx),
            self.uart_tx.eq(tx.tx),
            self.servo.eq(servo.pulse),
            servo.pen_down.eq(job.pen_cmd),
            chk.in_valid.eq(rx.valid),
            chk.in_data.eq(rx.data),
            job.tc.eq(tb.tc),
            job.ts.eq(tb.ts),
        ]
        write = Signal(14)
        m.d.comb += write.eq(self.we << self.addr)
        events = Cat(
            tb.ts, tb.tc, chk.done, rx.frame_error, job.tick_event, job.fault_event,
            job.law_valid, job.freeze, job.batch_ok, job.cmd_error,
        )  # fmt: skip
        sticky = Signal(len(events))
        clear = Signal(len(events))
        m.d.comb += clear.eq(Mux(write[0], self.wdata, 0))
        m.d.sync += sticky.eq((sticky & ~clear) | events)
        staged_pen = Signal()
        rd_addr = Signal(8)
        ctrl = self.wdata
        m.d.comb += [
            chk.rd_addr.eq(rd_addr),
            tx.data.eq(self.wdata[:8]),
            tx.valid.eq(write[2]),
            job.pause.eq(write[5] & ctrl[0]),
            job.resume.eq(write[5] & ctrl[1]),
            job.estop.eq(write[5] & ctrl[2]),
            job.clear_fault.eq(write[5] & ctrl[3]),
            job.kick.eq(write[5] & ctrl[4]),
            job.reached.eq(write[5] & ctrl[5]),
            buf.push.eq(write[8]),
            buf.push_index.eq(self.wdata),
            buf.push_pen.eq(staged_pen),
            buf.mark.eq(write[10]),
            buf.mark_index.eq(self.wdata),
            job.batch.eq(write[11]),
            job.batch_first.eq(self.wdata),
        ]
        for w in range(2):
            m.d.comb += [pwms[w].duty.eq(self.wdata[:12]), pwms[w].load.eq(write[3 + w])]
        for reg, target in (
            (1, rd_addr), (6, buf.push_x), (7, buf.push_y), (9, staged_pen),
            (12, job.settle), (13, job.wd_timeout),
        ):  # fmt: skip
            with m.If(write[reg]):
                m.d.sync += target.eq(self.wdata)
        status = Cat(
            sticky, Const(0, 16 - len(sticky)), chk.accept, chk.error, chk.body_len, tx.ready
        )
        flags = Cat(
            job.pen_cmd, job.law_control, job.exec_valid, job.underrun, buf.job_complete,
            Const(0, 3), job.state, Const(0, 5), job.fault,
        )  # fmt: skip
        event = Cat(job.tick_kind, job.fault_kind, Const(0, 4), job.fault_reason)
        regs: list[Value] = [
            status,
            chk.rd_data,
            quads[0].snapshot,
            quads[1].snapshot,
            quads[0].count,
            quads[1].count,
            Cat(buf.level, Const(0, 16 - len(buf.level)), buf.free_slots),
            buf.next_index,
            job.executing,
            job.law_x,
            job.law_y,
            flags,
            job.underruns,
            event,
            job.event_index,
        ]
        m.d.sync += self.rdata.eq(Array(regs)[self.addr])
        return m
