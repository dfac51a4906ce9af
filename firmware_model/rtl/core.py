"""The controller core in RTL: both PIDs and the trajectory unit around the architectural registers.

:class:`ControllerCore` holds every register of ``ctrl_layout.ARCH_REGISTERS`` (the PID's
inside :class:`~firmware_model.rtl.pid.PidUnit`, the trajectory side here) and runs, on the
strobes of the time base:

* ``ts`` (cycle c): the PIDs latch the counters ``enc`` and the committed set-points; new
  duties and PID registers at c + L_PID (:mod:`firmware_model.latency`);
* ``tc`` (always with ``ts``): the core latches the counters and its registers; the target
  (``tx``, ``ty``, ``control``) is latched when ``law_valid`` pulses (in the strobe cycle or up
  to :data:`MAX_SELECT` cycles later: the job state machine selects the point), which starts
  :class:`~firmware_model.rtl.traj.TrajUnit` one cycle later; its results commit at
  c + ``commit_latency`` (L_TRAJ = 1024 in the design; the
  co-simulation may build the core with the smallest latency the unit allows, which changes
  no value, only when it lands: tests/rtl/test_core.py checks the L_TRAJ timing itself).

``freeze`` (ESTOP, watchdog) sets the set-points and the encoder registers to the counters,
clears the PID integrators and speeds and cancels a pending trajectory commit, as
``DeviceCore`` does.  ``load`` (verification, SET_POSE by a soft CPU) writes every register
from ``load_regs`` and cancels a pending commit too.
"""

from __future__ import annotations

from amaranth import Cat, Elaboratable, Module, Mux, Signal, signed, unsigned

from firmware_model.ctrl_layout import ARCH_REGISTERS, FLAG_PID
from firmware_model.latency import L_TRAJ
from firmware_model.qformats import COUNT_BITS, GAIN, INTEG, INV_D, K_DS, K_DT, K_SC, K_WC
from firmware_model.rtl.pid import PidUnit
from firmware_model.rtl.traj import TrajUnit
from firmware_model.rtl.traj_ucode import TOTAL_CYCLES

#: Core register -> trajectory unit result (traj.RESULTS), for the registers it commits.
TRAJ_RESULT = {
    "setpoint1": "sp0",
    "setpoint2": "sp1",
    "odo_prev1": "odo0",
    "odo_prev2": "odo1",
    "x_b": "xb",
    "y_b": "yb",
    "theta": "th",
    "pen_x": "px",
    "pen_y": "py",
    "step_dx": "dx",
    "step_dy": "dy",
    "domega": "domega",
    "dS": "ds_law",
    "dtheta1": "dt0",
    "dtheta2": "dt1",
    "n_dmax": "n_dmax",
    "n_clamp": "n_clamp",
}
#: Registers the trajectory unit writes only when the law ran.
LAW_ONLY = ("step_dx", "step_dy", "domega", "dS", "dtheta1", "dtheta2")
#: Registers held in the PID unit: core name -> (PidUnit attribute, wheel).
PID_REG = {
    "pid_prev1": ("prev", 0),
    "pid_prev2": ("prev", 1),
    "integ1": ("integ", 0),
    "integ2": ("integ", 1),
    "pwm1": ("pwm", 0),
    "pwm2": ("pwm", 1),
    "speed1": ("speed", 0),
    "speed2": ("speed", 1),
}
#: Latest ``law_valid`` after the Tc strobe (rtl/jobfsm.py: SEL_LATENCY = 2).
MAX_SELECT = 2
#: Smallest commit latency with ``law_valid`` in the strobe cycle: latch, unit, commit edge.
MIN_COMMIT_LATENCY = TOTAL_CYCLES + 2
#: Configuration inputs: name -> (shape) (params.fixed_params entries).
PARAMS = {
    "kp": unsigned(GAIN.bits),
    "ki": unsigned(GAIN.bits),
    "kd": unsigned(GAIN.bits),
    "pwm_max": unsigned(11),
    "integ_max": unsigned(INTEG.bits - 5),
    "dshift": unsigned(4),
    "k_ds": unsigned(K_DS.bits),
    "k_dt": unsigned(K_DT.bits),
    "k_sc": unsigned(K_SC.bits),
    "k_wc": unsigned(K_WC.bits),
    "inv_d": unsigned(INV_D.bits),
    "d_pos": signed(32),
    "dmax": signed(26),
    "wstep": signed(24),
    "midpoint": unsigned(1),
    "k_ds2": unsigned(K_DS.bits),  # wheel 2's constants (per-wheel radii)
    "k_dt2": unsigned(K_DT.bits),
    "k_sc2": unsigned(K_SC.bits),
    "k_wc2": unsigned(K_WC.bits),
}


def _shape(bits: int, is_signed: bool) -> object:
    return signed(bits) if is_signed else unsigned(bits)


class ControllerCore(Elaboratable):
    """PIDs + trajectory unit + architectural registers; see the module docstring."""

    def __init__(self, commit_latency: int = L_TRAJ) -> None:
        if commit_latency < MIN_COMMIT_LATENCY or L_TRAJ < MIN_COMMIT_LATENCY + MAX_SELECT:
            raise ValueError(f"commit latency must be >= {MIN_COMMIT_LATENCY} cycles")
        self.commit_latency = commit_latency
        self.ts = Signal()
        self.tc = Signal()
        self.freeze = Signal()
        self.enc = [Signal(signed(COUNT_BITS), name=f"enc_in{w + 1}") for w in range(2)]
        self.tx = Signal(signed(32))
        self.ty = Signal(signed(32))
        self.control = Signal()
        self.law_valid = Signal()  # tx, ty, control valid: start the trajectory unit
        self.reached_pulse = Signal()  # one cycle at the commit of a step that reached its point
        self.params = {name: Signal(shape, name=f"p_{name}") for name, shape in PARAMS.items()}
        self.load = Signal()
        self.load_regs = {
            r.name: Signal(_shape(r.bits, r.signed), name=f"load_{r.name}") for r in ARCH_REGISTERS
        }
        self.pid = PidUnit()
        self.traj = TrajUnit()
        own = {r.name: r for r in ARCH_REGISTERS if r.name not in PID_REG and r.name != "flags"}
        self._own = {n: Signal(_shape(r.bits, r.signed), name=f"r_{n}") for n, r in own.items()}
        self._traj_flags = Signal(4)
        #: Every architectural register by name (ctrl_layout.ARCH_REGISTERS), for reading.
        self.regs: dict[str, Signal] = {}
        for r in ARCH_REGISTERS:
            if r.name in PID_REG:
                attr, w = PID_REG[r.name]
                self.regs[r.name] = getattr(self.pid, attr)[w]
            elif r.name == "flags":
                self.regs[r.name] = Signal(5, name="flags")
            else:
                self.regs[r.name] = self._own[r.name]
        self.traj_busy = Signal()
        self.pending = Signal()

    def elaborate(self, platform: object) -> Module:
        m = Module()
        m.submodules.pid = pid = self.pid
        m.submodules.traj = traj = self.traj
        p = self.params
        own = self._own

        # PIDs: strobe, counters, committed set-points, configuration.
        m.d.comb += [pid.strobe.eq(self.ts), pid.freeze.eq(self.freeze)]
        for w in range(2):
            m.d.comb += [
                pid.enc[w].eq(self.enc[w]),
                pid.sp[w].eq(own[f"setpoint{w + 1}"]),
            ]
        for name in ("kp", "ki", "kd", "pwm_max", "integ_max", "dshift"):
            m.d.comb += getattr(pid, name).eq(p[name])
        m.d.comb += self.regs["flags"].eq(Cat(self._traj_flags, pid.flag))

        # Trajectory unit: inputs latched at the Tc strobe, start one cycle later.
        latch = {
            "enc0": self.enc[0],
            "enc1": self.enc[1],
            "odo0": own["odo_prev1"],
            "odo1": own["odo_prev2"],
            "xb": own["x_b"],
            "yb": own["y_b"],
            "th": own["theta"],
            # A freeze in the strobe's cycle comes first, as the model's watchdog trip does.
            "sp0": Mux(self.freeze, self.enc[0], own["setpoint1"]),
            "sp1": Mux(self.freeze, self.enc[1], own["setpoint2"]),
            "tx": self.tx,
            "ty": self.ty,
            "n_dmax": own["n_dmax"],
            "n_clamp": own["n_clamp"],
        }
        held = {}
        for name, src in latch.items():
            held[name] = Signal(traj.inputs[name].shape(), name=f"held_{name}")
            with m.If(self.law_valid if name in ("tx", "ty") else self.tc):
                m.d.sync += held[name].eq(src)
            m.d.comb += traj.inputs[name].eq(held[name])
        consts = ("k_ds", "k_dt", "k_sc", "k_wc", "inv_d", "d_pos", "dmax", "wstep")
        for name in (*consts, "k_ds2", "k_dt2", "k_sc2", "k_wc2"):
            m.d.comb += traj.inputs[name].eq(p[name])
        control = Signal()
        enc_held = [Signal(signed(COUNT_BITS), name=f"enc_held{w + 1}") for w in range(2)]
        flags_held = Signal(4)
        start = Signal()
        m.d.sync += start.eq(self.law_valid)
        with m.If(self.law_valid):
            m.d.sync += control.eq(self.control)
        with m.If(self.tc):
            m.d.sync += flags_held.eq(self._traj_flags)
            m.d.sync += [enc_held[w].eq(self.enc[w]) for w in range(2)]
        m.d.comb += [
            traj.start.eq(start),
            traj.control.eq(control),
            traj.midpoint.eq(p["midpoint"]),
            traj.flags_in.eq(flags_held),
            self.traj_busy.eq(traj.busy),
        ]

        # Commit at the edge ending cycle c + commit_latency - 1.
        cnt = Signal(range(self.commit_latency + 1))
        commit = Signal()
        m.d.comb += commit.eq(self.pending & (cnt == self.commit_latency - 1))
        with m.If(self.tc):
            m.d.sync += [cnt.eq(1), self.pending.eq(1)]
        with m.Elif(self.pending):
            m.d.sync += cnt.eq(cnt + 1)
        m.d.comb += self.reached_pulse.eq(commit & traj.law & traj.reached)
        with m.If(commit):
            m.d.sync += self.pending.eq(0)
            for name, res in TRAJ_RESULT.items():
                value = traj.outputs[res]
                if name in LAW_ONLY:
                    with m.If(traj.law):
                        m.d.sync += own[name].eq(value)
                else:
                    m.d.sync += own[name].eq(value)
            m.d.sync += [
                own["enc1"].eq(enc_held[0]),
                own["enc2"].eq(enc_held[1]),
                own["reached"].eq(Mux(traj.law, traj.reached, 0)),
                self._traj_flags.eq(traj.flags[:4]),
            ]
        # Freeze, then load, override the commit (and cancel a pending one).
        with m.If(self.freeze):
            with m.If(~self.tc):
                m.d.sync += self.pending.eq(0)
            for w in range(2):
                m.d.sync += [
                    own[f"setpoint{w + 1}"].eq(self.enc[w]),
                    own[f"enc{w + 1}"].eq(self.enc[w]),
                ]
        m.d.comb += pid.load.eq(self.load)
        for name, (attr, w) in PID_REG.items():
            m.d.comb += getattr(pid, f"load_{attr}")[w].eq(self.load_regs[name])
        m.d.comb += pid.load_flag.eq(self.load_regs["flags"][FLAG_PID.bit_length() - 1])
        with m.If(self.load):
            m.d.sync += self.pending.eq(0)
            for name, sig in own.items():
                m.d.sync += sig.eq(self.load_regs[name])
            m.d.sync += self._traj_flags.eq(self.load_regs["flags"][:4])
        return m
