"""The trajectory unit's sine and arcsine ROMs hold the model's tables, word for word, at every
address (the memory's contents, checked whole), and so match the ``$readmemh`` files
tools/export_luts.py writes; a read through both synchronous ports at the ends and at random
addresses checks the ports (signed words, read latency)."""

from __future__ import annotations

import random
import sys
from pathlib import Path

import pytest
from amaranth.sim import Simulator

from firmware_model.luts import ASIN_ROM, SIN_ROM
from firmware_model.qformats import DANGLE, TRIG, QFormat
from firmware_model.rtl.traj_rom import DualPortRom, asin_rom, sine_rom

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "tools"))
import export_luts


def read(rom: DualPortRom, addrs: list[int]) -> tuple[list[int], list[int]]:
    """The words at ``addrs`` through port a, and at ``addrs`` reversed through port b."""
    got_a: list[int] = []
    got_b: list[int] = []

    async def bench(ctx) -> None:  # type: ignore[no-untyped-def]
        for a, b in zip(addrs, addrs[::-1], strict=True):
            ctx.set(rom.addr_a, a)
            ctx.set(rom.addr_b, b)
            await ctx.tick()  # synchronous read: the data of this address after the edge
            got_a.append(ctx.get(rom.data_a))
            got_b.append(ctx.get(rom.data_b))

    sim = Simulator(rom)
    sim.add_clock(1e-6)
    sim.add_testbench(bench)
    sim.run()
    return got_a, got_b[::-1]


def parse_readmemh(path: Path, fmt: QFormat) -> list[int]:
    words = []
    for line in path.read_text().splitlines():
        if line and not line.startswith("//"):
            v = int(line, 16)
            words.append(v - (1 << fmt.bits) if v >> (fmt.bits - 1) else v)
    return words


@pytest.mark.parametrize(
    ("make", "table", "fmt", "hexfile"),
    [(sine_rom, SIN_ROM, TRIG, "sin_rom.hex"), (asin_rom, ASIN_ROM, DANGLE, "asin_rom.hex")],
    ids=["sine", "arcsine"],
)
def test_rom_matches_model_table_at_every_address(make, table, fmt, hexfile, tmp_path) -> None:  # type: ignore[no-untyped-def]
    rom = make()
    expected = [int(w) for w in table]
    assert list(rom.mem.init) == expected  # every address
    depth = len(expected)
    addrs = [0, 1, depth - 2, depth - 1, *random.Random(depth).sample(range(depth), 60)]
    port_a, port_b = read(rom, addrs)
    assert port_a == port_b == [expected[a] for a in addrs]
    export_luts.export(tmp_path)
    assert parse_readmemh(tmp_path / hexfile, fmt) == expected
