"""The controller top: pins and a soft CPU's side around the time base, I/O and controller core.

Wiring (every block is checked on its own against firmware_model; this module only connects):

* :class:`~firmware_model.rtl.timebase.TimeBase` gives the Ts and Tc strobes to the quadrature
  counters, the job state machine and the :class:`~firmware_model.rtl.core.ControllerCore`;
* two :class:`~firmware_model.rtl.quadrature.QuadratureCounter` (pins ``enc_a``, ``enc_b``)
  give the live counts that the core samples at a strobe;
* :class:`~firmware_model.rtl.jobfsm.JobControl` (trajectory buffer, watchdog, states) selects
  the point and gives the core ``law_valid``, the target, ``control`` and ``freeze``; the core
  answers ``reached`` at its commit;
* the core's PIDs load the two :class:`~firmware_model.rtl.pwm.PwmGenerator` duties at their
  commit edge (on the H-bridge pins ``bridge`` from strobe + L_PID);
* :class:`~firmware_model.rtl.servo.PenServo` follows the job's pen command (pin ``servo``);
* :class:`~firmware_model.rtl.uart.UartRx` feeds the streaming
  :class:`~firmware_model.rtl.framecheck.FrameChecker`; :class:`~firmware_model.rtl.uart.UartTx`
  sends what the soft CPU writes.

The soft CPU (decoding accepted frames, building replies, CONFIGURE) drives the job's command
inputs (``job.batch``, ``job.pause``, ... and the buffer's push port ``job.buffer.push*``), the
core's configuration ``core.params`` (from ``params.fixed_params``), ``job.settle`` and
``job.wd_timeout``, reads the frame checker and writes ``tx``; :meth:`Top.ports` lists them.
"""

from __future__ import annotations

from amaranth import Cat, Elaboratable, Module, Signal

from firmware_model.profile import DEFAULT_PROFILE, RobotProfile
from firmware_model.rtl.core import ControllerCore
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
    "ControllerCore (PidUnit, TrajUnit)",
    "JobControl (TrajectoryBuffer, Watchdog)",
    "PwmGenerator x2",
    "PenServo",
    "UartRx",
    "FrameChecker",
    "UartTx",
)


class Top(Elaboratable):
    """The whole controller for ``profile`` (clock, Ts, Tc, baud, PWM period, buffer depth)."""

    def __init__(self, profile: RobotProfile = DEFAULT_PROFILE) -> None:
        self.profile = profile
        # Pins.
        self.uart_rx = Signal(init=1)
        self.uart_tx = Signal()
        self.enc_a = Signal(2)
        self.enc_b = Signal(2)
        self.bridge = Signal(4)  # wheel 1 in1, in2, wheel 2 in1, in2
        self.servo = Signal()
        # Blocks the soft CPU talks to.
        self.timebase = TimeBase(profile.ts_cycles, profile.tc_cycles)
        self.quad = [QuadratureCounter() for _ in range(2)]
        self.core = ControllerCore()
        self.job = JobControl(profile.buffer_capacity)
        self.pwm = [PwmGenerator(profile.pwm_max) for _ in range(2)]
        self.pen = PenServo(
            period_cycles=profile.cycles(20),
            up_cycles=profile.clock_hz // 1000,
            down_cycles=profile.clock_hz // 500,
        )
        self.rx = UartRx(profile.baud_divisor)
        self.check = FrameChecker()
        self.tx = UartTx(profile.baud_divisor)

    def ports(self) -> list[Signal]:
        """Pins and the soft CPU's side, for Verilog generation."""
        job, buf, chk = self.job, self.job.buffer, self.check
        cpu = [
            *self.core.params.values(),
            job.settle,
            job.wd_timeout,
            job.batch,
            job.batch_first,
            job.batch_ok,
            job.pause,
            job.resume,
            job.estop,
            job.clear_fault,
            job.cmd_error,
            job.kick,
            job.busy,
            job.state,
            job.fault,
            job.underrun,
            job.underruns,
            job.executing,
            job.tick_event,
            job.tick_kind,
            job.fault_event,
            job.fault_kind,
            job.fault_reason,
            job.event_index,
            buf.push,
            buf.push_index,
            buf.push_x,
            buf.push_y,
            buf.push_pen,
            buf.push_taken,
            buf.mark,
            buf.mark_index,
            buf.level,
            buf.free_slots,
            buf.next_index,
            chk.done,
            chk.accept,
            chk.error,
            chk.body_len,
            chk.rd_addr,
            chk.rd_data,
            self.tx.valid,
            self.tx.data,
            self.tx.ready,
        ]
        regs = [self.core.regs[name] for name in ("x_b", "y_b", "theta", "pen_x", "pen_y")]
        regs += [self.core.regs[name] for name in ("setpoint1", "setpoint2", "flags")]
        pins = [self.uart_rx, self.uart_tx, self.enc_a, self.enc_b, self.bridge, self.servo]
        return pins + cpu + regs + [q.count for q in self.quad]

    def elaborate(self, platform: object) -> Module:
        m = Module()
        m.submodules.timebase = tb = self.timebase
        m.submodules.core = core = self.core
        m.submodules.job = job = self.job
        m.submodules.pen = pen = self.pen
        m.submodules.rx = rx = self.rx
        m.submodules.check = chk = self.check
        m.submodules.tx = tx = self.tx
        for w in range(2):
            m.submodules[f"quad{w}"] = q = self.quad[w]
            m.submodules[f"pwm{w}"] = pwm = self.pwm[w]
            m.d.comb += [
                q.a.eq(self.enc_a[w]),
                q.b.eq(self.enc_b[w]),
                q.ts.eq(tb.ts),
                core.enc[w].eq(q.count),
                pwm.duty.eq(core.pid.pwm_next[w]),
                pwm.load.eq(core.pid.commit),
            ]
        m.d.comb += [
            core.ts.eq(tb.ts),
            core.tc.eq(tb.tc),
            job.ts.eq(tb.ts),
            job.tc.eq(tb.tc),
            core.law_valid.eq(job.law_valid),
            core.tx.eq(job.law_x),
            core.ty.eq(job.law_y),
            core.control.eq(job.law_control),
            core.freeze.eq(job.freeze),
            job.reached.eq(core.reached_pulse),
            pen.pen_down.eq(job.pen_cmd),
            self.servo.eq(pen.pulse),
            self.bridge.eq(Cat(self.pwm[0].in1, self.pwm[0].in2, self.pwm[1].in1, self.pwm[1].in2)),
            rx.rx.eq(self.uart_rx),
            chk.in_valid.eq(rx.valid),
            chk.in_data.eq(rx.data),
            self.uart_tx.eq(tx.tx),
        ]
        return m
