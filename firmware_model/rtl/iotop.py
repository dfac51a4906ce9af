"""The I/O subsystem on a soft CPU's register bus: what tools/rtl.py builds until Top exists.

It wires the blocks of this package that face the outside world: the time base, two
quadrature counters, two motor PWMs, the pen servo, UART RX → frame checker, UART TX and the
trajectory buffer, and exposes their registers on a simple synchronous bus (``addr``,
``wdata``, ``we`` in; ``rdata`` out one cycle after ``addr``), the way a soft CPU that builds
replies would see them.  Every block output reaches a pin or the bus, so synthesis keeps it.

Read map (word addresses): 0 STATUS (sticky ts/tc/frame/rx-error/pop bits, verdict, body
length, TX ready), 1 receive-buffer byte, 2/3 encoder snapshots, 4/5 live counters, 6 buffer
level | free slots << 16, 7 next index, 8 popped index, 9/10 popped x/y, 11 popped pen |
job complete << 1 | end mark << 2 | empty << 3.  Write map: 0 clear sticky bits (write 1),
1 receive-buffer address, 2 TX byte, 3/4 PWM duties, 5 pen command, 6/7 staged x/y, 8 push
at index wdata (pen = bit 0 of register 9), 9 staged pen, 10 end mark at index wdata,
11 control (bit 0 pop, bit 1 clear, bit 2 flush).
"""

from __future__ import annotations

from amaranth import Array, Cat, Elaboratable, Module, Signal, Value

from firmware_model.profile import DEFAULT_PROFILE, RobotProfile
from firmware_model.rtl.buffer import TrajectoryBuffer
from firmware_model.rtl.framecheck import FrameChecker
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
    "TrajectoryBuffer",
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
        m.submodules.buffer = buf = TrajectoryBuffer(p.buffer_capacity)
        m.d.comb += [
            rx.rx.eq(self.uart_rx),
            self.uart_tx.eq(tx.tx),
            self.servo.eq(servo.pulse),
            chk.in_valid.eq(rx.valid),
            chk.in_data.eq(rx.data),
        ]
        sticky = Signal(5)  # ts, tc, frame done, rx framing error, pop ok
        events = Cat(tb.ts, tb.tc, chk.done, rx.frame_error, buf.pop_ok)
        write = Signal(12)
        m.d.comb += write.eq(self.we << self.addr)
        clear = Signal(5)
        m.d.comb += clear.eq(Array([self.wdata[:5], 0])[~write[0]])
        m.d.sync += sticky.eq((sticky & ~clear) | events)
        staged_pen = Signal()
        pen_down = Signal()
        rd_addr = Signal(8)
        m.d.comb += [
            chk.rd_addr.eq(rd_addr),
            tx.data.eq(self.wdata[:8]),
            tx.valid.eq(write[2]),
            servo.pen_down.eq(pen_down),
            buf.push.eq(write[8]),
            buf.push_index.eq(self.wdata),
            buf.push_pen.eq(staged_pen),
            buf.mark.eq(write[10]),
            buf.mark_index.eq(self.wdata),
            buf.pop.eq(write[11] & self.wdata[0]),
            buf.clear.eq(write[11] & self.wdata[1]),
            buf.flush.eq(write[11] & self.wdata[2]),
        ]
        for w in range(2):
            m.d.comb += [pwms[w].duty.eq(self.wdata[:12]), pwms[w].load.eq(write[3 + w])]
        with m.If(write[1]):
            m.d.sync += rd_addr.eq(self.wdata[:8])
        with m.If(write[5]):
            m.d.sync += pen_down.eq(self.wdata[0])
        with m.If(write[6]):
            m.d.sync += buf.push_x.eq(self.wdata)
        with m.If(write[7]):
            m.d.sync += buf.push_y.eq(self.wdata)
        with m.If(write[9]):
            m.d.sync += staged_pen.eq(self.wdata[0])
        status = Cat(sticky, chk.accept, chk.error, Signal(1), chk.body_len, tx.ready)
        regs: list[Value] = [
            status,
            chk.rd_data,
            quads[0].snapshot,
            quads[1].snapshot,
            quads[0].count,
            quads[1].count,
            Cat(buf.level, Signal(16 - len(buf.level)), buf.free_slots),
            buf.next_index,
            buf.pop_index,
            buf.pop_x,
            buf.pop_y,
            Cat(buf.pop_pen, buf.job_complete, buf.end_valid, buf.empty),
        ]
        m.d.sync += self.rdata.eq(Array(regs)[self.addr])
        return m
