"""The trajectory tick in RTL: odometry (eqs. 14-16, 3), the d_max rule, the law (eqs. 10-13),
the ΔΘmax clamp and the set-point accumulators, bit-exact with ``ctrl_fixed.traj_tick``.

:class:`TrajUnit` wires one shared arithmetic engine (a register file, a 42 x 17-bit digit
multiplier, an iterative divider, the write-back :class:`~firmware_model.rtl.traj_post.PostUnit`)
and the sine and arcsine ROMs to the :class:`~firmware_model.rtl.traj_seq.Sequencer`, which runs
the micro-program of :mod:`firmware_model.rtl.traj_ucode`.

Interface.  Pulse ``start`` for one cycle with the inputs (``inputs[name]``, named as
:data:`~firmware_model.rtl.traj_ucode.INPUTS`; ``control``, ``midpoint``, ``flags_in``) valid;
hold them until ``done``, which rises :data:`~firmware_model.rtl.traj_ucode.TOTAL_CYCLES` cycles
after the strobe.  The results (``outputs[name]``, :data:`RESULTS`; ``flags``, ``reached``,
``law``) then stay put until the next ``start``; the top level commits them at the strobe +
L_TRAJ.  The law registers (dx, dy, domega, ds_law, dt0, dt1) are results only when ``law``
(= ``control``) is 1: otherwise the model leaves them unchanged and so must the top level.
"""

from __future__ import annotations

from amaranth import Array, Const, Elaboratable, Module, Mux, Signal, Value, signed

from firmware_model.luts import QUARTER_TURN
from firmware_model.qformats import ANGLE, COUNT, DANGLE, DCOUNT, DPOS, PHASE_BITS, POS, UNIT_FRAC
from firmware_model.rtl.traj_div import Divider
from firmware_model.rtl.traj_mul import DigitMultiplier, magnitude
from firmware_model.rtl.traj_post import PostUnit
from firmware_model.rtl.traj_rom import asin_rom, sine_rom
from firmware_model.rtl.traj_seq import Sequencer
from firmware_model.rtl.traj_ucode import (
    A_SOURCES,
    ACC_WIDTH,
    B_SOURCES,
    COUNTER,
    DIV_LOAD,
    DIV_QBITS,
    FLAGS,
    INPUTS,
    LUT_GO,
    LUT_OPS,
    MUL_DIGIT,
    MUL_DIGITS,
    MUL_GO,
    MUL_OPS,
    PREDICATES,
    REGS,
    RESULT_REGS,
    RF_WIDTH,
    Op,
)

#: Result registers: (name, bits, signed).
_RESULT_FORMATS = (COUNT, COUNT, POS, POS, ANGLE, POS, POS, DPOS, DPOS, DANGLE, DPOS, DCOUNT,
                   DCOUNT, COUNT, COUNT, COUNTER, COUNTER)  # fmt: skip
RESULTS: tuple[tuple[str, int, bool], ...] = tuple(
    (name, f.bits, f.signed) for name, f in zip(RESULT_REGS, _RESULT_FORMATS, strict=True)
)
#: Sticky overflow flag bits (ctrl_layout.FLAG_*).
FLAG_BITS = 5

_INTERP = PHASE_BITS - 12  # sine interpolation bits (luts.SIN_INTERP_BITS)
_ASIN_INTERP = UNIT_FRAC - 10  # arcsine interpolation bits (luts.ASIN_INTERP_BITS)


def _op_in(op: Value, ops: frozenset[Op]) -> Value:
    hit: Value = Const(0)
    for o in ops:
        hit = hit | (op == o)
    return hit


class TrajUnit(Elaboratable):
    """One trajectory tick per ``start``; see the module docstring for the interface."""

    def __init__(self) -> None:
        self.start = Signal()
        self.busy = Signal()
        self.done = Signal()
        self.control = Signal()
        self.midpoint = Signal()
        self.flags_in = Signal(FLAG_BITS)
        self.inputs = {
            name: Signal(signed(bits) if sgn else bits, name=f"in_{name}")
            for name, bits, sgn in INPUTS
        }
        self.outputs = {
            name: Signal(signed(bits) if sgn else bits, name=f"out_{name}")
            for name, bits, sgn in RESULTS
        }
        self.flags = Signal(FLAG_BITS)
        self.reached = Signal()
        self.law = Signal()

    def ports(self) -> list[Signal]:
        """Every port signal (for ``rtlil.convert`` / ``verilog.convert``)."""
        ins = [self.start, self.control, self.midpoint, self.flags_in, *self.inputs.values()]
        outs = [self.busy, self.done, self.flags, self.reached, self.law]
        return ins + outs + list(self.outputs.values())

    def elaborate(self, platform: object) -> Module:
        m = Module()
        m.submodules.seq = seq = Sequencer()
        m.submodules.mul = mul = DigitMultiplier(RF_WIDTH, MUL_DIGIT, MUL_DIGITS)
        m.submodules.div = div = Divider(ACC_WIDTH, RF_WIDTH, DIV_QBITS)
        m.submodules.post = post = PostUnit()
        m.submodules.sin_rom = srom = sine_rom()
        m.submodules.asin_rom = arom = asin_rom()
        f = seq.fields
        op, phase = f["op"], seq.phase
        m.d.comb += seq.start.eq(self.start), self.busy.eq(seq.busy), self.done.eq(seq.done)

        rf = [Signal(signed(RF_WIDTH), name=f"rf_{name}") for name in REGS]
        acc = Signal(signed(ACC_WIDTH))
        p_dmax, p_clamp = Signal(), Signal()
        sticky = Signal(FLAG_BITS)

        # Phase 0: the operand multiplexers (each over the sources the program uses for it)
        # into the operand registers, valid from phase 1 to the micro-op's end.
        def source(name: str) -> Value:
            if name.islower():
                return rf[REGS[name]]
            consts: dict[str, Value] = {"ZERO": Const(0), "PDMAX": p_dmax, "PCLAMP": p_clamp}
            return consts[name] if name in consts else self.inputs[name.lower()]

        opa, opb = Signal(signed(RF_WIDTH)), Signal(signed(RF_WIDTH))
        for operand, names, field in ((opa, A_SOURCES, "a"), (opb, B_SOURCES, "b")):
            values = [source(n) for n in names]
            values += [Const(0)] * ((1 << len(f[field])) - len(values))
            with m.If(phase == 0):
                m.d.sync += operand.eq(Array(values)[f[field]])

        # Table look-ups: address registered at phase 1, words at phase 2 (synchronous read),
        # their difference and the interpolation fraction at phase 3.
        is_lut, is_asin = _op_in(op, LUT_OPS), op == Op.ASIN
        angle = Signal(32)
        m.d.sync += angle.eq(
            opa + Mux(op == Op.COS, QUARTER_TURN, 0) + (1 << (32 - PHASE_BITS - 1))
        )
        ph = angle[32 - PHASE_BITS :]  # rshift_round(θ, 8) mod 2^24
        umag = Signal(UNIT_FRAC + 1)
        m.d.sync += umag.eq(magnitude(opa)[: UNIT_FRAC + 1])
        ai = umag[_ASIN_INTERP:UNIT_FRAC]
        m.d.comb += [
            srom.addr_a.eq(ph[_INTERP:]),
            srom.addr_b.eq(ph[_INTERP:] + 1),
            arom.addr_a.eq(ai),
            arom.addr_b.eq(ai + 1),
        ]
        rom_a = Signal(signed(RF_WIDTH))
        rom_d = Signal(signed(RF_WIDTH))
        frac = Signal(max(_INTERP, _ASIN_INTERP))
        m.d.sync += [
            rom_a.eq(Mux(is_asin, arom.data_a, srom.data_a)),
            rom_d.eq(Mux(is_asin, arom.data_b - arom.data_a, srom.data_b - srom.data_a)),
            frac.eq(Mux(is_asin, umag[:_ASIN_INTERP], ph[:_INTERP])),
        ]

        # Multiplier: MUL/MAC/MSU on the operands, look-ups on (word difference, fraction);
        # magnitudes registered every cycle, the first digit product at MUL_GO / LUT_GO.
        is_mul = _op_in(op, MUL_OPS)
        m.d.comb += [
            mul.a.eq(Mux(is_lut, rom_d, opa)),
            mul.b.eq(Mux(is_lut, frac, opb)),
            mul.go.eq((is_mul & (phase == MUL_GO)) | (is_lut & (phase == LUT_GO))),
            div.n.eq(acc),
            div.d.eq(opb),
            div.load.eq((op == Op.DIV) & (phase == DIV_LOAD)),
            div.step.eq((op == Op.DIV) & (phase > DIV_LOAD) & (phase <= DIV_LOAD + DIV_QBITS)),
        ]
        # base ± |product|: MUL from 0, MAC/MSU from ACC, look-ups from the table word.
        base = Signal(signed(ACC_WIDTH))
        m.d.comb += base.eq(Mux(is_lut, rom_a << _INTERP, Mux(op == Op.MUL, 0, acc)))
        minus = mul.neg ^ (op == Op.MSU)
        prod = Signal(signed(ACC_WIDTH))
        m.d.comb += prod.eq(Mux(minus, base - mul.mag, base + mul.mag))

        # X: the micro-op's exact result, registered every cycle (valid from x_phase + 1).
        x = Signal(signed(ACC_WIDTH))
        with m.Switch(op):
            with m.Case(Op.MOV):
                m.d.sync += x.eq(opa)
            with m.Case(Op.ADD):
                m.d.sync += x.eq(opa + opb)
            with m.Case(Op.SUB):
                m.d.sync += x.eq(opa - opb)
            with m.Case(Op.ADDH):
                m.d.sync += x.eq(opa + (opb >> 1))
            with m.Case(Op.MAX):
                ma, mb = magnitude(opa), magnitude(opb)
                m.d.sync += x.eq(Mux(ma > mb, ma, mb))
            with m.Case(Op.MUL, Op.MAC, Op.MSU, Op.SIN, Op.COS, Op.ASIN):
                m.d.sync += x.eq(prod)
            with m.Case(Op.DIV):
                m.d.sync += x.eq(div.q)
        m.d.comb += [
            post.x.eq(x),
            post.rnd.eq(f["rnd"]),
            post.preacc.eq(f["preacc"]),
            post.wrap.eq(f["wrap"]),
            post.chk.eq(f["chk"]),
            post.asin_sat.eq(is_asin & umag[UNIT_FRAC]),
            post.asin_neg.eq(is_asin & (opa < 0)),
        ]

        # Predicate and write-back (the micro-op's last cycle).
        en = Signal()
        with m.Switch(f["pred"]):
            for code, name in enumerate(PREDICATES):
                with m.Case(code):
                    bit = {
                        "always": Const(1),
                        "control": self.control,
                        "dmax": p_dmax,
                        "clamp": p_clamp,
                        "midpoint": self.midpoint,
                    }[name]
                    m.d.comb += en.eq(bit)
        with m.If(self.start & ~seq.busy):
            m.d.sync += [p_dmax.eq(0), p_clamp.eq(0), sticky.eq(0)]
        with m.If(seq.last & en):
            with m.If(f["wr"]), m.Switch(f["dst"]):
                for k, reg in enumerate(rf):
                    with m.Case(k):
                        m.d.sync += reg.eq(post.y)
            with m.If(is_mul):
                m.d.sync += acc.eq(x)
            with m.If(op == Op.CMPGT):
                with m.If(f["dst"][0]):
                    m.d.sync += p_clamp.eq(opa > opb)
                with m.Else():
                    m.d.sync += p_dmax.eq(opa > opb)
            with m.If(post.ovf), m.Switch(f["flag"]):
                for code, flag in enumerate(FLAGS):
                    with m.Case(code):
                        m.d.sync += sticky.eq(sticky | flag)

        for name, bits, _ in RESULTS:
            m.d.comb += self.outputs[name].eq(rf[REGS[name]][:bits])
        m.d.comb += [
            self.flags.eq(self.flags_in | sticky),
            self.law.eq(self.control),
            self.reached.eq(self.control & ~p_dmax & ~p_clamp),
        ]
        return m
