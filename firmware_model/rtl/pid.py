"""Both wheels' position PIDs in RTL, bit-exact with ``ctrl_fixed.pid_step``, PWM at strobe + L_PID.

:class:`PidUnit` holds the PID's architectural registers per wheel (previous count, filtered
speed, integrator, PWM duty: ctrl_layout.ARCH_REGISTERS ``pid_prev``, ``speed``, ``integ``,
``pwm``) and the sticky PID overflow flag, all in the model's Q formats (qformats).

Timing.  ``strobe`` is high for one cycle c (the Ts strobe); at its clock edge the unit latches
both encoder counters and set-points.  It then computes for 15 cycles, at most one carry chain
or one multiplier array a cycle (50 MHz on ECP5), with one shared multiplier (25 x 40 bits,
operands and product registered: kp·e and ki·e of wheel 1, then of wheel 2, while the speed
filter runs, then kd·y of both; products wrapped to their declared widths, qformats.PRODUCTS;
the schedule is in docs/RTL.md) and commits every register at the edge that ends cycle
c + L_PID - 1: the new duties are on ``pwm[w]`` from cycle c + L_PID = c + 16 on.

``freeze`` (ESTOP, watchdog, reset; one cycle) sets the previous counts to the present
counters and clears integrators and speeds, as ``ctrl_fixed.freeze`` does; with ``strobe`` in
the same cycle the strobe's update starts from the frozen state and the set-points equal the
counters (the set-point accumulators freeze in that cycle too).  ``load`` (verification and
co-simulation only) writes the registers from ``load_*``.
"""

from __future__ import annotations

from amaranth import Elaboratable, Module, Mux, Signal, Value, signed, unsigned
from amaranth.hdl import ValueCastable

from firmware_model.latency import L_PID
from firmware_model.qformats import (
    COUNT_BITS,
    DCOUNT_BITS,
    GAIN,
    GAIN_FRAC,
    INTEG_BITS,
    P_PID_KD,
    P_PID_KI,
    P_PID_KP,
    PID_ACC_BITS,
    PWM_BITS,
    SPEED_BITS,
)

#: Multiplier schedule: cycle after the strobe at which the first product's operands are
#: registered (docs/RTL.md, "The PIDs' schedule").
_MUL_START = 2


def wrap(x: Value | ValueCastable, bits: int) -> Value:
    """The low ``bits`` bits of ``x`` as a signed value (``fixedpoint.wrap_s``)."""
    return Value.cast(x)[:bits].as_signed()


def sat(x: Value, bits: int) -> Value:
    """``x`` clamped to a signed ``bits``-bit range (``fixedpoint.sat_s``)."""
    hi = (1 << (bits - 1)) - 1
    lo = -(1 << (bits - 1))
    return Mux(x > hi, hi, Mux(x < lo, lo, x))


def sat_sym(x: Value, limit: Value) -> Value:
    """``x`` clamped to ``[-limit, limit]`` (``fixedpoint.sat_sym``)."""
    return Mux(x > limit, limit, Mux(x < -limit, -limit, x))


def round_shift(x: Value, n: int) -> Value:
    """``(x + 2^(n-1)) >>> n``: the datapath's round half up (``fixedpoint.rshift_round``)."""
    return (x + (1 << (n - 1))) >> n


class PidUnit(Elaboratable):
    """Two wheel PIDs sharing one multiplier; see the module docstring."""

    def __init__(self) -> None:
        self.strobe = Signal()
        self.freeze = Signal()
        self.enc = [Signal(signed(COUNT_BITS), name=f"enc{w + 1}") for w in range(2)]
        self.sp = [Signal(signed(COUNT_BITS), name=f"sp{w + 1}") for w in range(2)]
        # Configuration (params.fixed_params): gains Q16.16, limits, speed filter shift.
        self.kp = Signal(unsigned(GAIN.bits))
        self.ki = Signal(unsigned(GAIN.bits))
        self.kd = Signal(unsigned(GAIN.bits))
        self.pwm_max = Signal(unsigned(PWM_BITS - 1))
        self.integ_max = Signal(unsigned(PWM_BITS - 1 + GAIN_FRAC))
        self.dshift = Signal(range(9))
        # Architectural registers.
        self.prev = [Signal(signed(COUNT_BITS), name=f"prev{w + 1}") for w in range(2)]
        self.speed = [Signal(signed(SPEED_BITS), name=f"speed{w + 1}") for w in range(2)]
        self.integ = [Signal(signed(INTEG_BITS), name=f"integ{w + 1}") for w in range(2)]
        self.pwm = [Signal(signed(PWM_BITS), name=f"pwm{w + 1}") for w in range(2)]
        self.flag = Signal()  # sticky: a checked PID register overflowed (FLAG_PID)
        self.busy = Signal()
        # In cycle strobe + L_PID - 1: ``commit`` is high and ``pwm_next`` holds the duties
        # that ``pwm`` shows from the next cycle (a PWM generator loads them at that edge).
        self.commit = Signal()
        self.pwm_next = [Signal(signed(PWM_BITS), name=f"pwm_next{w + 1}") for w in range(2)]
        # Verification load port.
        self.load = Signal()
        self.load_prev = [Signal(signed(COUNT_BITS), name=f"load_prev{w + 1}") for w in range(2)]
        self.load_speed = [Signal(signed(SPEED_BITS), name=f"load_speed{w + 1}") for w in range(2)]
        self.load_integ = [Signal(signed(INTEG_BITS), name=f"load_integ{w + 1}") for w in range(2)]
        self.load_pwm = [Signal(signed(PWM_BITS), name=f"load_pwm{w + 1}") for w in range(2)]
        self.load_flag = Signal()

    def ports(self) -> list[Signal]:
        """Top-level ports, for Verilog generation."""
        return [
            self.strobe,
            self.freeze,
            *self.enc,
            *self.sp,
            self.kp,
            self.ki,
            self.kd,
            self.pwm_max,
            self.integ_max,
            self.dshift,
            *self.prev,
            *self.speed,
            *self.integ,
            *self.pwm,
            self.flag,
            self.busy,
            self.commit,
            *self.pwm_next,
        ]

    def elaborate(self, platform: object) -> Module:
        m = Module()
        t = Signal(range(L_PID), name="t")  # cycles since the strobe while busy
        enc_s = [Signal(signed(COUNT_BITS), name=f"enc_s{w + 1}") for w in range(2)]
        sp_s = [Signal(signed(COUNT_BITS), name=f"sp_s{w + 1}") for w in range(2)]
        e = [Signal(signed(DCOUNT_BITS), name=f"e{w + 1}") for w in range(2)]
        dm = [Signal(signed(DCOUNT_BITS), name=f"dmeas{w + 1}") for w in range(2)]
        y = [Signal(signed(SPEED_BITS), name=f"y{w + 1}") for w in range(2)]
        p_kd = [Signal(signed(P_PID_KD), name=f"p_kd{w + 1}") for w in range(2)]
        p_kp = [Signal(signed(P_PID_KP), name=f"p_kp{w + 1}") for w in range(2)]
        p_ki = [Signal(signed(P_PID_KI), name=f"p_ki{w + 1}") for w in range(2)]
        pwm_n = [Signal(signed(PWM_BITS), name=f"pwm_n{w + 1}") for w in range(2)]
        integ_n = [Signal(signed(INTEG_BITS), name=f"integ_n{w + 1}") for w in range(2)]
        ovf = Signal()
        prod = Signal(signed(64))

        m.d.comb += self.busy.eq(t != 0)
        with m.If(self.strobe):
            m.d.sync += t.eq(1)
        with m.Elif(t != 0):
            m.d.sync += t.eq(Mux(t == L_PID - 1, 0, t + 1))

        # Strobe edge: the snapshot (with freeze in the same cycle: from the frozen state).
        with m.If(self.strobe):
            for w in range(2):
                m.d.sync += [
                    enc_s[w].eq(self.enc[w]),
                    sp_s[w].eq(Mux(self.freeze, self.enc[w], self.sp[w])),
                ]
            m.d.sync += ovf.eq(0)

        # t = 1: position error and measured increment (wrapped 32-bit differences, saturated).
        with m.If(t == 1):
            for w in range(2):
                m.d.sync += [
                    e[w].eq(sat(wrap(sp_s[w] - enc_s[w], COUNT_BITS), DCOUNT_BITS)),
                    dm[w].eq(sat(wrap(enc_s[w] - self.prev[w], COUNT_BITS), DCOUNT_BITS)),
                ]
        # t = 2 .. 4: measured speed y (Q16) through y += round((x - y) / 2^shift), checked
        # s40, one carry chain a cycle: difference, rounding shift, sum and check.
        speed_s = [Signal(signed(SPEED_BITS), name=f"speed_s{w + 1}") for w in range(2)]
        diff = [Signal(signed(SPEED_BITS + 1), name=f"fdiff{w + 1}") for w in range(2)]
        fstep = [Signal(signed(SPEED_BITS + 1), name=f"fstep{w + 1}") for w in range(2)]
        with m.If(t == 2):
            for w in range(2):
                m.d.sync += [
                    speed_s[w].eq(self.speed[w]),
                    diff[w].eq((dm[w] << GAIN_FRAC) - self.speed[w]),
                ]
        with m.If(t == 3):
            m.d.sync += [fstep[w].eq(self._var_round_shift(m, diff[w], w)) for w in range(2)]
        with m.If(t == 4):
            for w in range(2):
                nxt = Mux(self.dshift == 0, dm[w] << GAIN_FRAC, speed_s[w] + fstep[w])
                big = (nxt > (1 << (SPEED_BITS - 1)) - 1) | (nxt < -(1 << (SPEED_BITS - 1)))
                m.d.sync += y[w].eq(sat(nxt, SPEED_BITS))
                with m.If(big):
                    m.d.sync += ovf.eq(1)
        # The shared multiplier, pipelined: operands registered at t = 2 .. 7 (kp·e, ki·e of
        # both wheels while the speed filter runs, then kd·y), product one cycle later,
        # collected at t = 4 .. 9.
        a_in = Signal(signed(GAIN.bits + 1))
        b_in = Signal(signed(SPEED_BITS))
        a_r = Signal(signed(GAIN.bits + 1))
        b_r = Signal(signed(SPEED_BITS))
        gains = {"kp": self.kp, "ki": self.ki, "kd": self.kd}
        order = [("kp", e, p_kp), ("ki", e, p_ki)]
        ops = [(gains[g], src[w], dst[w]) for w in range(2) for g, src, dst in order]
        ops += [(self.kd, y[w], p_kd[w]) for w in range(2)]
        for i, (ga, bv, _) in enumerate(ops):
            with m.If(t == _MUL_START + i):
                m.d.comb += [a_in.eq(ga), b_in.eq(bv)]
        m.d.sync += [a_r.eq(a_in), b_r.eq(b_in), prod.eq(wrap(a_r * b_r, 64))]
        for i, (_, _, dst) in enumerate(ops):
            with m.If(t == _MUL_START + 2 + i):
                m.d.sync += dst.eq(wrap(prod, len(dst)))
        # t = 10 .. 13: accumulator, output and conditional integration of both wheels.
        fin = _MUL_START + 2 + len(ops)
        # Exact widths of kp·e + integ - round(kd·y) and of integ + ki·e (no wrap).
        raw_bits = max(P_PID_KP, INTEG_BITS, P_PID_KD - GAIN_FRAC + 1) + 2
        acc_raw = [Signal(signed(raw_bits), name=f"acc_raw{w + 1}") for w in range(2)]
        isum = [
            Signal(signed(max(INTEG_BITS, P_PID_KI) + 1), name=f"isum{w + 1}") for w in range(2)
        ]
        integ_s = [Signal(signed(INTEG_BITS), name=f"integ_s{w + 1}") for w in range(2)]
        acc = [Signal(signed(PID_ACC_BITS), name=f"acc{w + 1}") for w in range(2)]
        u = [Signal(signed(PID_ACC_BITS - GAIN_FRAC + 1), name=f"u{w + 1}") for w in range(2)]
        lim = (1 << (PID_ACC_BITS - 1)) - 1
        for w in range(2):
            with m.If(t == fin):
                m.d.sync += [
                    acc_raw[w].eq(p_kp[w] + self.integ[w] - round_shift(p_kd[w], GAIN_FRAC)),
                    isum[w].eq(self.integ[w] + p_ki[w]),
                    integ_s[w].eq(self.integ[w]),
                ]
            with m.If(t == fin + 1):
                m.d.sync += acc[w].eq(sat(acc_raw[w], PID_ACC_BITS))
                with m.If((acc_raw[w] > lim) | (acc_raw[w] < -lim - 1)):
                    m.d.sync += ovf.eq(1)
            with m.If(t == fin + 2):
                m.d.sync += u[w].eq(round_shift(acc[w], GAIN_FRAC))
            with m.If(t == fin + 3):
                pmax, imax = self.pwm_max, self.integ_max
                windup = ((u[w] > pmax) & (e[w] > 0)) | ((u[w] < -pmax) & (e[w] < 0))
                m.d.sync += [
                    pwm_n[w].eq(sat_sym(u[w], pmax)),
                    integ_n[w].eq(Mux(windup, integ_s[w], sat_sym(isum[w], imax))),
                ]
        assert fin + 3 < L_PID - 1

        # Commit at the edge ending cycle strobe + L_PID - 1.  A freeze while busy wins over the
        # pending prev/speed/integ (the model freezes after the strobe's update); the duty and
        # the flag still commit.  Later assignments override earlier ones: freeze, then load.
        hold = Signal()
        with m.If(self.strobe):
            m.d.sync += hold.eq(0)
        with m.Elif(self.freeze & self.busy):
            m.d.sync += hold.eq(1)
        m.d.comb += self.commit.eq(t == L_PID - 1)
        m.d.comb += [self.pwm_next[w].eq(pwm_n[w]) for w in range(2)]
        with m.If(t == L_PID - 1):
            for w in range(2):
                m.d.sync += self.pwm[w].eq(pwm_n[w])
                with m.If(~hold):
                    m.d.sync += [
                        self.prev[w].eq(enc_s[w]),
                        self.speed[w].eq(y[w]),
                        self.integ[w].eq(integ_n[w]),
                    ]
            with m.If(ovf):
                m.d.sync += self.flag.eq(1)
        with m.If(self.freeze):
            for w in range(2):
                m.d.sync += [
                    self.prev[w].eq(self.enc[w]),
                    self.speed[w].eq(0),
                    self.integ[w].eq(0),
                ]
        with m.If(self.load):
            for w in range(2):
                m.d.sync += [
                    self.prev[w].eq(self.load_prev[w]),
                    self.speed[w].eq(self.load_speed[w]),
                    self.integ[w].eq(self.load_integ[w]),
                    self.pwm[w].eq(self.load_pwm[w]),
                ]
            m.d.sync += self.flag.eq(self.load_flag)
        return m

    def _var_round_shift(self, m: Module, x: Value, w: int) -> Value:
        """``rshift_round(x, dshift)`` for dshift = 1 .. 8 (a small mux of constant shifts)."""
        out = Signal(signed(len(x)), name=f"filt_step{w + 1}")
        with m.Switch(self.dshift):
            for n in range(1, 9):
                with m.Case(n):
                    m.d.comb += out.eq(round_shift(x, n))
            with m.Default():
                m.d.comb += out.eq(0)
        return out
