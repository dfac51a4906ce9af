"""UART timing at 8N1 with an integer baud divisor, on the 50 MHz cycle time base.

One frame is a start bit (0), eight data bits LSB first and a stop bit (1): ten bit times of
``divisor`` cycles each (``round(50e6 / 115200) = 434`` cycles, 4340 per byte; the true rate is
115 207 baud, 0.006 % fast, well inside a receiver's tolerance).

* :class:`UartTx` (device → host): bytes queued at a cycle go out back to back; a byte has
  *departed* when its stop bit ends, ``start + 10 * divisor``.
* :class:`UartRx` (host → device): a byte whose start bit begins at cycle ``s`` is *received*
  when the receiver samples the middle of its stop bit, ``s + divisor // 2 + 9 * divisor``;
  bytes sent back to back start every ``10 * divisor`` cycles.
* :func:`line_levels` and :class:`SamplingReceiver` model the wire bit by bit (a receiver that
  detects the start edge and samples each bit in its middle); tests check the byte-level
  classes against them.

Both queues are pure: they never look at a clock; the caller passes cycles.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

BITS_PER_FRAME = 10  # 8N1


@dataclass(frozen=True)
class UartTiming:
    """Bit and frame lengths in clock cycles."""

    divisor: int

    @classmethod
    def from_rates(cls, clock_hz: int, baud: int) -> UartTiming:
        """Divisor ``round(clock_hz / baud)``."""
        return cls((2 * clock_hz + baud) // (2 * baud))

    @property
    def frame_cycles(self) -> int:
        """Cycles one byte occupies the line."""
        return BITS_PER_FRAME * self.divisor

    @property
    def rx_ready_offset(self) -> int:
        """Cycles from a frame's start edge to its stop-bit sample."""
        return self.divisor // 2 + (BITS_PER_FRAME - 1) * self.divisor


class _Line:
    def __init__(self, timing: UartTiming, done_offset: int) -> None:
        self.timing = timing
        self._done_offset = done_offset
        self._free_at = 0  # cycle the line is idle again
        self._queue: deque[tuple[int, int]] = deque()  # (done cycle, byte)

    def _enqueue(self, data: bytes, cycle: int) -> int:
        start = max(cycle, self._free_at)
        frame = self.timing.frame_cycles
        for byte in data:
            self._queue.append((start + self._done_offset, byte))
            start += frame
        self._free_at = start
        return start

    @property
    def busy_until(self) -> int:
        """Cycle at which the line is idle again."""
        return self._free_at

    def next_cycle(self) -> int | None:
        """Cycle of the next byte completion, or None."""
        return self._queue[0][0] if self._queue else None

    def _pop(self, until: int) -> list[tuple[int, int]]:
        out = []
        while self._queue and self._queue[0][0] <= until:
            out.append(self._queue.popleft())
        return out

    def pending(self) -> int:
        """Bytes not yet completed."""
        return len(self._queue)


class UartTx(_Line):
    """Device transmitter: :meth:`send` queues bytes, :meth:`pop_departed` yields them."""

    def __init__(self, timing: UartTiming) -> None:
        super().__init__(timing, timing.frame_cycles)

    def send(self, data: bytes, cycle: int) -> int:
        """Queue ``data`` at ``cycle``; returns the cycle the last byte's stop bit ends."""
        return self._enqueue(data, cycle)

    def pop_departed(self, until: int) -> list[tuple[int, int]]:
        """``(cycle, byte)`` for every byte fully sent by ``until``."""
        return self._pop(until)


class UartRx(_Line):
    """Device receiver: :meth:`feed` puts host bytes on the line, :meth:`pop_received` reads."""

    def __init__(self, timing: UartTiming) -> None:
        super().__init__(timing, timing.rx_ready_offset)

    def feed(self, data: bytes, cycle: int) -> int:
        """The host starts sending ``data`` at ``cycle`` (after any bytes still on the line);
        returns the cycle the line is idle again."""
        return self._enqueue(data, cycle)

    def pop_received(self, until: int) -> list[tuple[int, int]]:
        """``(cycle, byte)`` for every byte the receiver has completed by ``until``."""
        return self._pop(until)


def frame_bits(byte: int) -> tuple[int, ...]:
    """The ten line levels of one 8N1 frame."""
    if not 0 <= byte <= 255:
        raise ValueError("byte out of range")
    return (0, *((byte >> i) & 1 for i in range(8)), 1)


def line_levels(data: bytes, start: int, timing: UartTiming) -> list[tuple[int, int]]:
    """Level changes ``(cycle, level)`` of ``data`` sent back to back from ``start``;
    the line idles high before and after."""
    changes: list[tuple[int, int]] = []
    level = 1
    cycle = start
    for byte in data:
        for bit in frame_bits(byte):
            if bit != level:
                changes.append((cycle, bit))
                level = bit
            cycle += timing.divisor
    return changes


class SamplingReceiver:
    """Bit-level receiver: start-edge detect, then one sample in the middle of each bit."""

    def __init__(self, timing: UartTiming) -> None:
        self.timing = timing

    def decode(self, changes: list[tuple[int, int]], end: int) -> list[tuple[int, int]]:
        """``(ready cycle, byte)`` for each frame found in the level ``changes`` up to ``end``."""

        def level_at(cycle: int) -> int:
            lv = 1
            for c, v in changes:
                if c > cycle:
                    break
                lv = v
            return lv

        out: list[tuple[int, int]] = []
        div = self.timing.divisor
        t = 0
        falling = [c for c, v in changes if v == 0]
        while True:
            edge = next((c for c in falling if c >= t), None)
            if edge is None or edge + self.timing.rx_ready_offset > end:
                return out
            if level_at(edge + div // 2) != 0:  # glitch, not a start bit
                t = edge + 1
                continue
            byte = 0
            for i in range(8):
                byte |= level_at(edge + div // 2 + (1 + i) * div) << i
            stop_at = edge + self.timing.rx_ready_offset
            if level_at(stop_at) == 1:
                out.append((stop_at, byte))
            t = stop_at + 1
