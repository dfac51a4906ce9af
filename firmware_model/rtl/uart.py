"""UART receiver and transmitter, 8N1, integer bit divisor (434 at 50 MHz and 115200 baud).

:class:`UartRx` is the receiver :class:`firmware_model.uart.SamplingReceiver` describes: in
idle it waits for a falling edge of the (synchronised) line, samples the start bit in its
middle (``divisor // 2`` cycles later; high = a glitch, back to idle), then every data bit
and the stop bit one ``divisor`` apart.  A high stop bit delivers the byte (``valid`` for one
cycle with ``data``); a low one is a framing error (``frame_error`` for one cycle, byte
dropped), after which the line must go high and fall again before the next start.  Latency:
``valid`` rises :data:`RX_LATENCY` cycles after the model's ready cycle (the stop-bit sample,
``start + divisor // 2 + 9 · divisor``): two synchroniser flops and the output register.

:class:`UartTx` takes a byte with a valid/ready handshake and drives start bit, eight data
bits LSB first and stop bit, ``divisor`` cycles each.  ``ready`` is high in idle and in the
last cycle of a stop bit, so queued bytes go out back to back as
:class:`firmware_model.uart.UartTx` schedules them; a byte accepted in cycle t starts on the
line at t + :data:`TX_LATENCY` and departs (its stop bit ends) 10 · divisor cycles later.
"""

from __future__ import annotations

from amaranth import Cat, Const, Elaboratable, Module, Signal
from amaranth.lib.cdc import FFSynchronizer

#: Cycles from the model's stop-bit sample to ``UartRx.valid``.
RX_LATENCY = 3
#: Cycles from acceptance of a byte to its start bit on the line.
TX_LATENCY = 1
DIVISOR = 434


class UartRx(Elaboratable):
    """``rx`` pin in; ``valid``/``data`` and ``frame_error`` strobes out."""

    def __init__(self, divisor: int = DIVISOR) -> None:
        if divisor < 4:
            raise ValueError("divisor must be >= 4")
        self.divisor = divisor
        self.rx = Signal(init=1)
        self.valid = Signal()
        self.data = Signal(8)
        self.frame_error = Signal()

    def elaborate(self, platform: object) -> Module:
        m = Module()
        div = self.divisor
        line = Signal(init=1)
        prev = Signal(init=1)
        m.submodules.sync = FFSynchronizer(self.rx, line, init=1)
        m.d.sync += prev.eq(line)
        timer = Signal(range(div))
        bit = Signal(range(10))  # 0 start, 1..8 data, 9 stop
        shift = Signal(8)
        m.d.sync += [self.valid.eq(0), self.frame_error.eq(0)]
        with m.FSM():
            with m.State("IDLE"), m.If(prev & ~line):
                m.d.sync += [timer.eq(div // 2 - 1), bit.eq(0)]
                m.next = "BIT"
            with m.State("BIT"):
                with m.If(timer != 0):
                    m.d.sync += timer.eq(timer - 1)
                with m.Else():
                    m.d.sync += [timer.eq(div - 1), bit.eq(bit + 1)]
                    with m.If((bit == 0) & line):  # start bit gone by its middle: a glitch
                        m.next = "IDLE"
                    with m.Elif(bit == 0):
                        pass
                    with m.Elif(bit == 9):
                        m.d.sync += [self.valid.eq(line), self.frame_error.eq(~line)]
                        m.d.sync += self.data.eq(shift)
                        m.next = "IDLE"
                    with m.Else():
                        m.d.sync += shift.eq(Cat(shift[1:], line))
        return m


class UartTx(Elaboratable):
    """``valid``/``data``/``ready`` in; ``tx`` pin out."""

    def __init__(self, divisor: int = DIVISOR) -> None:
        if divisor < 2:
            raise ValueError("divisor must be >= 2")
        self.divisor = divisor
        self.valid = Signal()
        self.data = Signal(8)
        self.ready = Signal()
        self.tx = Signal(init=1)
        self.busy = Signal()

    def elaborate(self, platform: object) -> Module:
        m = Module()
        div = self.divisor
        shift = Signal(10, init=0x3FF)  # stop, data, start: bit 0 is on the line
        left = Signal(range(11))  # bits still to send, including the one on the line
        timer = Signal(range(div))
        last = (left == 1) & (timer == 0)
        m.d.comb += [
            self.ready.eq((left == 0) | last),
            self.tx.eq(shift[0]),
            self.busy.eq(left != 0),
        ]
        with m.If(self.valid & self.ready):
            m.d.sync += [
                shift.eq(Cat(Const(0, 1), self.data, Const(1, 1))),
                left.eq(10),
                timer.eq(div - 1),
            ]
        with m.Elif(left != 0):
            with m.If(timer != 0):
                m.d.sync += timer.eq(timer - 1)
            with m.Else():
                m.d.sync += [
                    shift.eq(Cat(shift[1:], Const(1, 1))),
                    left.eq(left - 1),
                    timer.eq(div - 1),
                ]
        return m
