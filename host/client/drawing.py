"""``draw(request)``: the whole main job, from a Plan to the four output files.

With ``port == "emu"`` an emulator child process is started on a pty (through
:func:`firmware_model.emulator.spawn.spawn`) and stopped afterwards; its ``--trace`` archive
gives the true ink for drawn.png and error.png and is kept as ``trace.npz``.  Any other port
is opened as it is: the same :class:`~host.client.session.Session` and
:class:`~host.client.job.DrawJob` drive a robot and an emulator alike.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import os
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any

import numpy as np

from host.client.figure_process import render_here
from host.client.job import DrawJob, JobOptions, JobResult
from host.client.journal import FILENAME as JOURNAL
from host.client.journal import Journal, plan_digest, read_journal
from host.client.keyboard import Keyboard
from host.client.outputs import write_outputs
from host.client.report import Report
from host.client.robot import RobotSettings
from host.client.session import Session
from protocol.errors import ConfigError
from protocol.events import LinkConfig

if TYPE_CHECKING:
    from firmware_model.emulator.spawn import StartingEmulator
    from host.client.figure_process import FigureProcess

EMU = "emu"

#: Link settings for an emulator we run faster than real time at a numeric ``--speed``.  Its
#: serial line is paced in *virtual* time, so a round trip takes a few ms of wall time, not the
#: tens of ms of a 115200 baud Bluetooth link the link core's defaults (200 ms, window 4) are
#: chosen for; waiting 200 ms per lost frame would make a noisy emulated link needlessly slow.
#: Window 1 because while the emulator holds virtual time for us, every frame we retransmit
#: queues on its virtual line: with window 4 and the faults flip=0.01, drop=0.005, dup=0.001 a
#: run of lost rounds can stall the drawing until the emulator's watchdog stops it (seen with
#: some seeds), with window 1 it has not.  One batch per round trip is still far more than the
#: 50 points/s a drawing consumes.
FAST_EMU_LINK = LinkConfig(rto_us=50_000, window=1)
#: The same on a clean emulated line (no ``faults``): window 4, as the link core's default.
#: At ``--speed max`` one batch per round trip made the round trips, not the emulator, set
#: the pace (``python tools/profile_client.py``: the client's streaming is mostly waiting in
#: ``select`` for the emulator's ACKs).
FAST_CLEAN_EMU_LINK = LinkConfig(rto_us=50_000)
#: At ``--speed max`` the timeout follows the measured round trip (RFC 6298, LinkConfig's
#: ``rto_min_us``): a fixed 50 ms per lost frame was most of a faulted drawing's wall time,
#: while a round trip takes a millisecond or two (``python tools/emulator_rtt.py`` prints
#: the samples; ``python tools/emulator_fault_budget.py`` compares the settings).  Under
#: flip=0.01 most 160-byte batch frames are damaged (1 - 0.99^160 = 80 %), at random, not
#: by congestion, so a backed-off timeout is mostly time lost: the ceiling (20 ms) bounds
#: it, and bounds how often we retransmit into an emulator that stalls.  The floor (10 ms):
#: a frame to an idle emulator is paced at 1x (a full batch is 13.9 ms of line time; the
#: initial 20 ms and the backoff cover it), and on this loaded 2-core machine the samples'
#: p99 was 5-12 ms, single ones up to 27 ms (RTTVAR follows them, but a quiet stretch
#: shrinks it), so a floor near the usual estimate keeps spurious retransmissions rare;
#: they are harmless (the device drops duplicates) but queue on the emulator's virtual
#: line.  Window 4, not FAST_EMU_LINK's 1: with the short timeout ``tools/emulator_rtt.py``
#: drew the house with faults (realistic plant) in 3.8-5.3 s of wall time (seeds 0-13),
#: window 1 in 6.4-8.6 s (seeds 1-5 and 7), both with the clean run's ink and no underrun,
#: and the fault budget's zigzag (ideal plant) took 7.1 s of simulated wall time against
#: 8.3 s (``--seeds 10``: all identical, no underrun or grace expiry), for about twice the
#: frames.
#: Under Karn's rule a go-back-N window leaves the estimator few samples on such a line (a
#: loss resends every frame in flight): the timeout mostly stays near the floor.
MAX_EMU_LINK = LinkConfig(rto_us=20_000, rto_min_us=10_000, rto_max_us=20_000)
#: The same on a clean line at ``--speed max``, where a timeout only ever fires spuriously
#: (or after a hang-up): never a longer one than FAST_CLEAN_EMU_LINK's 50 ms.
MAX_CLEAN_EMU_LINK = LinkConfig(rto_us=50_000, rto_min_us=10_000, rto_max_us=50_000)
#: firmware_model.emulator.device.FREE_RUN_STATUS_HZ (not imported: it would load the
#: firmware model into the host; a test checks the two agree).
EMULATOR_FREE_RUN_STATUS_HZ = 2.0


def link_config(request: DrawRequest) -> LinkConfig:
    """The link settings: ``request.link`` if given, else the default for the port."""
    if request.link is not None:
        return request.link
    if request.port == EMU and request.speed != "1":
        noisy = request.faults or any(a.startswith("--faults") for a in request.emulator_args)
        if request.speed == "max":
            return MAX_EMU_LINK if noisy else MAX_CLEAN_EMU_LINK
        return FAST_EMU_LINK if noisy else FAST_CLEAN_EMU_LINK
    return LinkConfig()


@dataclass(frozen=True)
class DrawRequest:
    """Everything ``omnipen draw`` needs after parsing its options."""

    plan: Any  # host.planner.Plan
    port: str = EMU
    out_dir: Path = Path("omnipen-out")
    input_name: str = "plan"
    speed: str = "1"  # emulator only
    faults: str = ""  # emulator only
    seed: int = 0  # emulator only: fault seed
    plant: str = "realistic"  # emulator only: ideal, realistic or a plant FILE.toml
    plant_seed: int = 0  # emulator only
    emulator_args: tuple[str, ...] = ()  # emulator only: extra command-line options
    theta0_deg: float = 0.0
    restart_on_reboot: bool = False
    progress: bool = True
    progress_file: IO[str] | None = None
    link: LinkConfig | None = None  # None: :func:`link_config` chooses
    robot: RobotSettings | None = None  # None: no CONFIGURE (the device keeps its own)
    on_progress: Callable[[int], None] | None = None  # executed points, every I/O round
    keyboard: bool = False  # space/p pause and resume, q stops (when stdin is a terminal)
    resume: bool = False  # continue the job of the journal in out_dir (a new host process)
    figures: bool = True  # write drawn.png and error.png


@dataclass
class DrawOutcome:
    """The report, the files written and the raw job result."""

    report: Report
    paths: dict[str, Path]
    result: JobResult
    emulator_summary: dict[str, Any] = field(default_factory=dict)


def free_run_status_hz(watchdog_ms: int) -> float | None:
    """The emulator's STATUS rate at ``--speed max`` for a robot whose watchdog is set to
    ``watchdog_ms`` (0 = off), or None for the emulator's own (2 Hz).  Its STATUS answers
    are what feeds the watchdog of a host with nothing else to send, so a STATUS must come
    before the hold rule's watchdog margin begins (at 2 Hz a 600 ms watchdog was held again
    and again: tests/emulator/test_emu_free_run.py); the period here is at most 0.8 of the
    time left, and at least 100 ms."""
    from firmware_model.emulator.cli import HOLD_WATCHDOG_MARGIN_MS

    if watchdog_ms <= 0:
        return None
    room_ms = 0.8 * (watchdog_ms - HOLD_WATCHDOG_MARGIN_MS)
    if room_ms <= 100:
        return 10.0
    hz = 1000.0 / room_ms
    return None if hz <= EMULATOR_FREE_RUN_STATUS_HZ else math.ceil(hz * 10) / 10


def start_emulator(request: DrawRequest, trace: Path) -> StartingEmulator:
    """Start the emulator child for ``request`` (``port == "emu"``) without waiting for it,
    so that it imports and compiles while this process goes on (plans the picture)."""
    from firmware_model.emulator.spawn import start

    status_hz = None
    own = any(a.startswith("--status-hz") for a in request.emulator_args)
    if request.speed == "max" and request.robot is not None and not own:
        status_hz = free_run_status_hz(request.robot.watchdog_ms)
    return start(
        status_hz=status_hz,
        speed=request.speed,
        faults=request.faults,
        seed=request.seed,
        trace=trace,
        plant=request.plant,
        plant_seed=request.plant_seed,
        extra_args=request.emulator_args,
    )


@contextlib.contextmanager
def emulator_port(
    request: DrawRequest, trace: Path, starting: StartingEmulator | None = None
) -> Iterator[tuple[str, Callable[[], dict[str, Any]]]]:
    """The port to open, and a function that stops the emulator (if we started one).

    ``starting``: the emulator :func:`start_emulator` started for this request, if any.
    """
    if request.port != EMU:
        yield request.port, dict
        return
    with starting or start_emulator(request, trace) as child:
        emu = child.ready()
        yield emu.port, emu.stop


def _journal_to_resume(request: DrawRequest, path: Path) -> Journal:
    """The journal of the job to resume; one-line errors before any port is opened."""
    from host.client.stream import to_wire_points

    if request.port == EMU:
        raise ConfigError(
            "--resume needs the port of the device that was drawing (a new emulator "
            "knows nothing of the job)"
        )
    journal = read_journal(path)
    plan = request.plan
    if journal.plan_sha256 != plan_digest(to_wire_points(plan.points_mm, plan.pen_down), plan.tc_s):
        raise ConfigError(f"{path} is the journal of another plan: cannot resume this one")
    if journal.completed:
        raise ConfigError(f"{path}: that job was completed: nothing to resume")
    return journal


def make_out_dir(path: str | Path) -> Path:
    """Create the output folder (and its parents) if need be; a one-line ConfigError if it
    cannot be created or written, so a drawing never ends in a failed write."""
    out = Path(path)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise ConfigError(f"{out}: cannot create the output folder ({err.strerror})") from err
    if not os.access(out, os.W_OK | os.X_OK):
        raise ConfigError(f"{out}: the output folder is not writable")
    return out


def trace_file(request: DrawRequest) -> Path:
    """Where the emulator we start for ``request`` writes its trace archive."""
    return Path(request.out_dir) / "trace.npz"


def draw(
    request: DrawRequest,
    *,
    say: Callable[[str], None] = print,
    emulator: StartingEmulator | None = None,
    figures: FigureProcess | None = None,
) -> DrawOutcome:
    """Draw ``request.plan`` and write plan.svg, drawn.png, error.png and report.json.

    ``emulator``: the child :func:`start_emulator` started for ``request`` (so it could start
    while the picture was planned); by default ``port == "emu"`` starts one here.
    ``figures``: a child process that renders drawn.png and error.png (default: this one).
    """
    out = Path(request.out_dir)
    plan = request.plan
    resume = None
    if request.resume:
        resume = _journal_to_resume(request, out / JOURNAL)
    make_out_dir(out)
    trace_path = trace_file(request)
    trace_path.unlink(missing_ok=True)  # an emulator started early writes it only at exit
    options = JobOptions(
        theta0_rad=math.radians(request.theta0_deg),
        restart_on_reboot=request.restart_on_reboot,
        progress=request.progress,
        progress_file=request.progress_file,
        robot=request.robot,
        on_progress=request.on_progress,
        journal=out / JOURNAL,
        resume=resume,
    )
    summary: dict[str, Any] = {}
    with emulator_port(request, trace_path, emulator) as (port, stop), Keyboard() as keys:
        if request.keyboard and keys.active:
            options = dataclasses.replace(options, read_keys=keys.keys)
            say("keys: space or p pauses and resumes, q stops")
        session = Session(port, link_config=link_config(request))
        job = DrawJob(session, plan.points_mm, plan.pen_down, plan.tc_s, options, say=say)
        result = job.run()
        summary = stop()
    trace = None
    if trace_path.exists():
        with np.load(trace_path) as npz:
            trace = {k: npz[k] for k in npz.files}
    report, paths = write_outputs(
        out,
        plan,
        result,
        input_name=request.input_name,
        port=request.port,
        trace=trace,
        figures=request.figures,
        render=figures.render if figures is not None else render_here,
    )
    if trace is not None:
        paths["trace"] = trace_path
    return DrawOutcome(report, paths, result, summary)
