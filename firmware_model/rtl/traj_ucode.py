"""The trajectory tick's micro-program: micro-op encoding, the program (eqs. 14-16, 3, 10-13) and
its static schedule.

Pure Python (no HDL): :mod:`firmware_model.rtl.traj_seq` holds the encoded words in its
micro-program ROM and :mod:`firmware_model.rtl.traj` executes them.  Every micro-op takes a
fixed number of cycles whether or not its predicate holds (a false predicate only suppresses
the write-back), so the tick always takes :data:`TOTAL_CYCLES` cycles.

A micro-op computes a wide value X from operands A and B (register file entries, unit inputs
or constants) and writes ``post(X)`` to register ``dst``, where ``post`` is, in this order: an
optional check to the ACC format, a round-half-up shift right by ``rnd``, an optional wrap
(s32, u32) and an optional check (s24, s26, s32, s33; a failed check saturates and sets the
micro-op's overflow flag) or the UNIT saturation to ±2^22, exactly the helpers of
:mod:`firmware_model.fixedpoint` that ``ctrl_fixed.traj_tick`` applies.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum

from firmware_model.ctrl_layout import FLAG_LAW, FLAG_ODOMETRY, FLAG_POSE, FLAG_TARGET
from firmware_model.qformats import (
    ANGLE,
    COUNT,
    DCOUNT,
    DPOS,
    INV_D,
    K_DS,
    K_DT,
    K_SC,
    K_WC,
    POS,
    QFormat,
)

#: The step counters n_dmax, n_clamp: u32, wrapping.
COUNTER = QFormat("COUNTER", False, 32, 0, "steps", "wrap", "d_max / clamp step counters")


class Op(IntEnum):
    """Micro-op codes (4 bits)."""

    END = 0
    MOV = 1  # X = A
    ADD = 2  # X = A + B
    SUB = 3  # X = A - B
    ADDH = 4  # X = A + (B >>> 1)
    MAX = 5  # X = max(|A|, |B|)
    CMPGT = 6  # predicate bit[dst] = A > B (no register write)
    MUL = 7  # X = ACC = A * B
    MAC = 8  # X = ACC = ACC + A * B
    MSU = 9  # X = ACC = ACC - A * B
    SIN = 10  # X = interpolated sine ROM at A (ANGLE), 2^12 scaled
    COS = 11  # as SIN at A + 2^30
    ASIN = 12  # X = interpolated arcsine ROM at A (UNIT), 2^12 scaled
    DIV = 13  # X = ACC / B truncated toward zero


MUL_OPS = frozenset({Op.MUL, Op.MAC, Op.MSU})
LUT_OPS = frozenset({Op.SIN, Op.COS, Op.ASIN})

#: Quotient bits of the iterative divider: both divisions have |quotient| <= d_max or ΔΘmax,
#: which are < 2^25 (DPOS s26 and DCOUNT s24 positive constants).
DIV_QBITS = 25
#: Operand B of a multiply is taken in 17-bit digits, two of them: |B| < 2^34 (the program keeps
#: the narrow operand in B; the widest is ΔΩ, |ΔΩ| <= 2^30).
MUL_DIGIT = 17
MUL_DIGITS = 2


#: Pipeline of one micro-op (cycles after its first, phase 0; docs/RTL.md "Pipeline"): the
#: operands are registered at phase 0; the wide result X is registered at :func:`x_phase`;
#: the write-back stage takes :data:`POST_STAGES` more cycles (check to ACC and rounding add;
#: shift, arcsine override and negation; wrap, check and the register-file write).
POST_STAGES = 3
#: Multiplies: operand magnitudes registered at phase 1, the first digit product at
#: :data:`MUL_GO`; the product is complete MUL_DIGITS + 1 cycles later.
MUL_GO = 2
#: Look-ups: table address registered at phase 1, table words at phase 2 (read at 3), their
#: difference at phase 3, the multiplier's first digit at :data:`LUT_GO`.
LUT_GO = 5
#: Division: the divider loads at phase 1, takes one quotient bit a cycle from phase 2.
DIV_LOAD = 1


def x_phase(op: Op) -> int:
    """Phase at whose end the micro-op's exact result X is registered."""
    if op in MUL_OPS:
        return MUL_GO + MUL_DIGITS + 1
    if op in LUT_OPS:
        return LUT_GO + MUL_DIGITS + 1
    if op == Op.DIV:
        return DIV_LOAD + DIV_QBITS + 1
    return 1


def op_cycles(op: Op) -> int:
    """Cycles a micro-op occupies (the last one writes back)."""
    if op == Op.END:
        return 1
    return x_phase(op) + 1 + POST_STAGES


#: Round-half-up shifts the post-unit offers (3-bit code = index).
ROUND_SHIFTS = (0, 12, 16, 20, 28, 40)
#: Wraps: none, to s32, to u32.
WRAPS = (None, "s32", "u32")
#: Checks: none, checked s24/s26/s32/s33 (saturate and flag), UNIT saturation to ±2^22.
CHECKS = (None, "s24", "s26", "s32", "s33", "unit")
#: Overflow flag the micro-op's checks set (2-bit code = index).
FLAGS = (FLAG_ODOMETRY, FLAG_POSE, FLAG_TARGET, FLAG_LAW)
#: Predicates (3-bit code = index): always, control, d_max rule active, ΔΘmax clamp active,
#: mid-step heading selected.
PREDICATES = ("always", "control", "dmax", "clamp", "midpoint")
#: Predicate bits CMPGT sets (by ``dst``).
PRED_BITS = ("dmax", "clamp")

#: Unit inputs (name, bits, signed) in operand-source order (sources 35...).
_FORMATS: tuple[tuple[str, QFormat], ...] = (
    ("enc0", COUNT),
    ("enc1", COUNT),
    ("odo0", COUNT),
    ("odo1", COUNT),
    ("xb", POS),
    ("yb", POS),
    ("th", ANGLE),
    ("sp0", COUNT),
    ("sp1", COUNT),
    ("tx", POS),
    ("ty", POS),
    ("n_dmax", COUNTER),
    ("n_clamp", COUNTER),
    ("k_ds", K_DS),
    ("k_dt", K_DT),
    ("k_sc", K_SC),
    ("k_wc", K_WC),
    ("inv_d", INV_D),
    ("d_pos", POS),
    ("dmax", DPOS),
    ("wstep", DCOUNT),
    # Wheel 2's constants (per-wheel radii, protocol 1.1 geometry; equal to wheel 1's for
    # equal radii).
    ("k_ds2", K_DS),
    ("k_dt2", K_DT),
    ("k_sc2", K_SC),
    ("k_wc2", K_WC),
)
INPUTS: tuple[tuple[str, int, bool], ...] = tuple((n, f.bits, f.signed) for n, f in _FORMATS)
#: Register file entries (signed, this wide): enough for every value the program stores
#: (K_SC u40 is the widest operand, read straight from the input).
RF_WIDTH = 42
RF_DEPTH = 32
#: Width of the accumulator and of X (products are < 2^76).
ACC_WIDTH = 80


@dataclass(frozen=True)
class MicroOp:
    """One micro-op in symbolic form (register names, not yet allocated)."""

    op: Op
    dst: str | None = None
    a: str | None = None
    b: str | None = None
    rnd: int = 0
    preacc: bool = False
    wrap: str | None = None
    chk: str | None = None
    flag: int | None = None
    pred: str = "always"
    comment: str = ""


_U = MicroOp
_ODO, _POSE, _TGT, _LAW = FLAG_ODOMETRY, FLAG_POSE, FLAG_TARGET, FLAG_LAW

#: The program.  Upper-case operands are unit inputs or constants, lower-case ones register
#: file entries; a MUL-class op without ``dst`` only updates ACC; CMPGT's ``dst`` names the
#: predicate bit.  Each line mirrors one statement of ``ctrl_fixed.traj_tick``.
PROGRAM: tuple[MicroOp, ...] = (
    # Eq. (14): wheel increments, wrapped counter differences checked into DCOUNT.
    _U(Op.MOV, "odo0", "ENC0", comment="odometry baseline := encoder snapshot"),
    _U(Op.MOV, "odo1", "ENC1"),
    _U(Op.SUB, "t", "ENC0", "ODO0", wrap="s32"),
    _U(Op.MOV, "d1", "t", chk="s24", flag=_ODO, comment="d1 (eq. 14)"),
    _U(Op.SUB, "t", "ENC1", "ODO1", wrap="s32"),
    _U(Op.MOV, "d2", "t", chk="s24", flag=_ODO, comment="d2 (eq. 14)"),
    # Per-wheel radii: d1 K1 ± d2 K2, exact in ACC, one rounding.
    _U(Op.MUL, None, "K_DS", "d1"),
    _U(Op.MAC, "ds", "K_DS2", "d2", rnd=16, chk="s26", flag=_ODO, comment="Δs (eq. 14)"),
    _U(Op.MUL, None, "K_DT", "d1"),
    _U(Op.MSU, "dth", "K_DT2", "d2", rnd=16, wrap="s32", comment="Δθ (eq. 14)"),
    # Eq. (15) at θ(k-1) or at the mid-step heading.
    _U(Op.MOV, "h", "TH"),
    _U(Op.ADDH, "h", "TH", "dth", wrap="u32", pred="midpoint", comment="h = θ + Δθ/2"),
    _U(Op.COS, "t", "h"),
    _U(Op.MUL, "t", "ds", "t", rnd=20),
    _U(Op.ADD, "xb", "XB", "t", chk="s32", flag=_POSE, comment="x_b += Δs cos h (eq. 15)"),
    _U(Op.SIN, "t", "h"),
    _U(Op.MUL, "t", "ds", "t", rnd=20),
    _U(Op.ADD, "yb", "YB", "t", chk="s32", flag=_POSE, comment="y_b += Δs sin h (eq. 15)"),
    # Eq. (16) and the pen estimate, eq. (3).
    _U(Op.ADD, "th", "TH", "dth", wrap="u32", comment="θ += Δθ (eq. 16)"),
    _U(Op.COS, "c", "th"),
    _U(Op.SIN, "s", "th"),
    _U(Op.MUL, "t", "D_POS", "c", rnd=20),
    _U(Op.SUB, "px", "xb", "t", chk="s32", flag=_POSE, comment="pen x (eq. 3)"),
    _U(Op.MUL, "t", "D_POS", "s", rnd=20),
    _U(Op.SUB, "py", "yb", "t", chk="s32", flag=_POSE, comment="pen y (eq. 3)"),
    # d_max rule (section 3.2).
    _U(Op.SUB, "dx", "TX", "px", chk="s33", flag=_TGT, pred="control"),
    _U(Op.SUB, "dy", "TY", "py", chk="s33", flag=_TGT, pred="control"),
    _U(Op.MAX, "m", "dx", "dy", pred="control", comment="m = max(|Δx|, |Δy|)"),
    _U(Op.CMPGT, "dmax", "m", "DMAX", pred="control", comment="d_max rule active?"),
    _U(Op.MUL, None, "dx", "DMAX", pred="dmax"),
    _U(Op.DIV, "dx", None, "m", pred="dmax", comment="Δx = Δx d_max / m"),
    _U(Op.MUL, None, "dy", "DMAX", pred="dmax"),
    _U(Op.DIV, "dy", None, "m", pred="dmax", comment="Δy = Δy d_max / m"),
    _U(Op.ADD, "n_dmax", "N_DMAX", "PDMAX", wrap="u32"),
    # Eq. (11): ΔΩ = asin((Δx sin θ - Δy cos θ) / D).
    _U(Op.MUL, None, "dx", "s", pred="control"),
    _U(Op.MSU, "t", "dy", "c", preacc=True, rnd=16, flag=_LAW, pred="control", comment="num"),
    _U(Op.MUL, "t", "INV_D", "t", rnd=28, chk="unit", pred="control", comment="u = num / D"),
    _U(Op.ASIN, "domega", "t", pred="control", comment="ΔΩ (eq. 11)"),
    # Eq. (12): ΔS = Δx cos θ + Δy sin θ - 2 D sin²(ΔΩ/2).
    _U(Op.ADDH, "t", "ZERO", "domega", pred="control"),
    _U(Op.SIN, "t", "t", pred="control", comment="sin(ΔΩ/2)"),
    _U(Op.MUL, "t", "t", "t", rnd=20, pred="control", comment="sin²(ΔΩ/2)"),
    _U(Op.ADD, "d2x", "D_POS", "D_POS", pred="control"),
    _U(Op.MUL, None, "dx", "c", pred="control"),
    _U(Op.MAC, None, "dy", "s", pred="control"),
    _U(
        Op.MSU,
        "ds_law",
        "d2x",
        "t",
        preacc=True,
        rnd=20,
        chk="s26",
        flag=_LAW,
        pred="control",
        comment="ΔS (eq. 12)",
    ),
    # Eq. (13) in counts: ΔΘ1 = (ΔS K_SC + ΔΩ K_WC) / 2^40, ΔΘ2 = (ΔS K_SC2 - ΔΩ K_WC2) / 2^40.
    _U(Op.MUL, None, "K_SC", "ds_law", pred="control"),
    _U(Op.MAC, "dt0", "K_WC", "domega", rnd=40, chk="s24", flag=_LAW, pred="control"),
    _U(Op.MUL, None, "K_SC2", "ds_law", pred="control"),
    _U(Op.MSU, "dt1", "K_WC2", "domega", rnd=40, chk="s24", flag=_LAW, pred="control"),
    # ΔΘmax clamp.
    _U(Op.MAX, "m", "dt0", "dt1", pred="control"),
    _U(Op.CMPGT, "clamp", "m", "WSTEP", pred="control", comment="ΔΘmax clamp active?"),
    _U(Op.MUL, None, "dt0", "WSTEP", pred="clamp"),
    _U(Op.DIV, "dt0", None, "m", pred="clamp"),
    _U(Op.MUL, None, "dt1", "WSTEP", pred="clamp"),
    _U(Op.DIV, "dt1", None, "m", pred="clamp"),
    _U(Op.ADD, "n_clamp", "N_CLAMP", "PCLAMP", wrap="u32"),
    # Set-point accumulators.
    _U(Op.MOV, "sp0", "SP0"),
    _U(Op.ADD, "sp0", "SP0", "dt0", wrap="s32", pred="control"),
    _U(Op.MOV, "sp1", "SP1"),
    _U(Op.ADD, "sp1", "SP1", "dt1", wrap="s32", pred="control"),
    _U(Op.END),
)

#: Register-file entries the unit exposes as results, in output order.
RESULT_REGS = (
    "odo0", "odo1", "xb", "yb", "th", "px", "py", "dx", "dy", "domega", "ds_law", "dt0", "dt1",
    "sp0", "sp1", "n_dmax", "n_clamp",
)  # fmt: skip


def allocate(program: tuple[MicroOp, ...] = PROGRAM) -> dict[str, int]:
    """Register file index of every lower-case name, results first, then by first use."""
    names: dict[str, int] = {name: k for k, name in enumerate(RESULT_REGS)}
    for u in program:
        operands = (u.a, u.b) if u.op == Op.CMPGT else (u.dst, u.a, u.b)
        for name in operands:
            if name is not None and name.islower():
                names.setdefault(name, len(names))
    if len(names) > RF_DEPTH:
        raise ValueError(f"micro-program needs {len(names)} registers > {RF_DEPTH}")
    return names


REGS = allocate()


def _sources(field: str) -> tuple[str, ...]:
    names = ["ZERO"]
    for u in PROGRAM:
        name = getattr(u, field)
        if name is not None and name not in names:
            names.append(name)
    return tuple(names)


#: What each operand multiplexer selects from (the ``a``/``b`` field is an index here): only
#: the sources the program uses for that operand.  Lower case: register file entries; ZERO,
#: PDMAX, PCLAMP: constants and predicate bits; the rest: unit inputs.
A_SOURCES = _sources("a")
B_SOURCES = _sources("b")


def _bits(sources: tuple[str, ...]) -> int:
    return max(1, (len(sources) - 1).bit_length())


# Field layout of an encoded micro-op word, LSB first: (name, bits).
FIELDS: tuple[tuple[str, int], ...] = (
    ("op", 4),
    ("pred", 3),
    ("wr", 1),
    ("dst", 5),
    ("a", _bits(A_SOURCES)),
    ("b", _bits(B_SOURCES)),
    ("rnd", 3),
    ("preacc", 1),
    ("wrap", 2),
    ("chk", 3),
    ("flag", 2),
)
WORD_BITS = sum(bits for _, bits in FIELDS)


def encode(u: MicroOp) -> int:
    """The micro-op as a :data:`WORD_BITS`-bit word (fields as :data:`FIELDS`)."""
    rnd = 12 if u.op in LUT_OPS else u.rnd
    if u.op == Op.CMPGT:
        dst, wr = PRED_BITS.index(u.dst or ""), 0
    elif u.dst is None:
        dst, wr = 0, 0
    else:
        dst, wr = REGS[u.dst], 1
    values = {
        "op": int(u.op),
        "pred": PREDICATES.index(u.pred),
        "wr": wr,
        "dst": dst,
        "a": A_SOURCES.index(u.a or "ZERO"),
        "b": B_SOURCES.index(u.b or "ZERO"),
        "rnd": ROUND_SHIFTS.index(rnd),
        "preacc": int(u.preacc),
        "wrap": WRAPS.index(u.wrap),
        "chk": CHECKS.index(u.chk),
        "flag": FLAGS.index(u.flag) if u.flag is not None else 0,
    }
    word, shift = 0, 0
    for name, bits in FIELDS:
        v = values[name]
        if not 0 <= v < (1 << bits):
            raise ValueError(f"{u}: field {name} = {v} does not fit {bits} bits")
        word |= v << shift
        shift += bits
    return word


WORDS: tuple[int, ...] = tuple(encode(u) for u in PROGRAM)


@dataclass(frozen=True)
class Slot:
    """One line of the schedule: the micro-op at ``pc`` runs cycles ``first`` .. ``last``."""

    pc: int
    first: int
    last: int
    text: str


def _text(u: MicroOp) -> str:
    args = ", ".join(x for x in (u.a, u.b) if x is not None)
    post = [f"rnd {u.rnd}"] if u.rnd else []
    post += ["chk ACC"] if u.preacc else []
    post += [f"wrap {u.wrap}"] if u.wrap else []
    post += [f"chk {u.chk}"] if u.chk else []
    pred = "" if u.pred == "always" else f" [{u.pred}]"
    dst = f"{u.dst or 'ACC'} <- " if u.op != Op.END else ""
    tail = f"  ({'; '.join(post)})" if post else ""
    note = f"  -- {u.comment}" if u.comment else ""
    return f"{dst}{u.op.name} {args}{tail}{pred}{note}".rstrip()


def schedule() -> list[Slot]:
    """Cycle slots of the program; cycle 0 is the start strobe, the first micro-op runs at 1."""
    slots, cycle = [], 1
    for pc, u in enumerate(PROGRAM):
        n = op_cycles(u.op)
        slots.append(Slot(pc, cycle, cycle + n - 1, _text(u)))
        cycle += n
    return slots


#: Cycles from the start strobe (cycle 0) to the first cycle ``done`` reads 1: the END slot's
#: cycle plus one.
TOTAL_CYCLES = schedule()[-1].first + 1


def schedule_table() -> str:
    """The schedule as a Markdown table (docs/RTL.md)."""
    rows = ["| pc | cycles | micro-op |", "| --- | --- | --- |"]
    for s in schedule():
        span = f"{s.first}" if s.first == s.last else f"{s.first}-{s.last}"
        rows.append(f"| {s.pc} | {span} | `{s.text}` |")
    return "\n".join(rows)
