"""Profile a whole ``omnipen draw PICTURE --speed max`` process (prints figures; not a test).

For ``examples/house.png`` and the 315 x 213 px photo of ``tools/emulator_realtime.py``
(:func:`host.planner.samples.natural_scene`), ``--runs`` times each:

* the whole process tree: wall time (launch to exit) and CPU time, split per process: the
  host, the emulator child (started at the beginning by ``host/commands/draw.py``) and the
  figure child (``host/client/figure_process.py``, with its forked renderer).  A child's CPU
  is the host's ``RUSAGE_CHILDREN`` growth across the call that reaps it
  (``EmulatorProcess.stop``, ``FigureProcess.render``);
* the host's timeline: Python start-up, imports before planning, planning (and the imports it
  triggers), waiting for the emulator child to be ready, the job (handshake and streaming;
  ``report.json``'s ``wall_s`` is the streaming alone), stopping the emulator, the outputs
  (of which ``two_sided`` and waiting for the figure child), and the exit.

The host runs as ``python tools/profile_draw.py --child ...``: this module, which installs an
import hook that times the imports (outermost ones, main thread) and wraps the functions
above when their modules load, then runs :func:`host.cli.main` as ``python -m host`` does.

The figures printed are those of the fastest run (the smallest whole-process wall time: the
machine is shared and noisy), so that the timeline is one run's; the CPU times' minima over
all runs are printed below it.

Usage: ``python tools/profile_draw.py [--runs 3] [--only house|photo] [--plant realistic]``.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
_LAUNCH_ENV = "OMNIPEN_PROFILE_LAUNCH"

#: module: {qualified name: event label} of the functions the child wraps.
WRAP: dict[str, dict[str, str]] = {
    "host.commands.draw": {"load_input": "planning", "execute": "execute"},
    "firmware_model.emulator.spawn": {
        "start": "emulator start",
        "StartingEmulator.ready": "waiting for the emulator",
        "EmulatorProcess.stop": "emulator stop",
    },
    "host.client.job": {"DrawJob.run": "job"},
    "host.client.outputs": {"write_outputs": "outputs", "set_two_sided": "two_sided"},
    "host.client.figure_process": {
        "FigureProcess.__init__": "figure start",
        "FigureProcess.render": "waiting for figures",
    },
}


def _children_cpu() -> float:
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return ru.ru_utime + ru.ru_stime


class _Recorder:
    """The child's events: (label, start, end, children's CPU reaped meanwhile) and the
    import time per phase (the phase: the outermost wrapped call running, else "top")."""

    def __init__(self) -> None:
        self.events: list[tuple[str, float, float, float]] = []
        self.imports: dict[str, float] = {}
        self.slow_imports: list[tuple[float, str, str]] = []
        self.phase: list[str] = []
        self.depth = 0
        self.main = threading.get_ident()

    def wrap(self, fn: Callable[..., Any], label: str) -> Callable[..., Any]:
        def timed(*args: Any, **kwargs: Any) -> Any:
            t0, c0 = time.monotonic(), _children_cpu()
            self.phase.append(label)
            try:
                return fn(*args, **kwargs)
            finally:
                self.phase.pop()
                self.events.append((label, t0, time.monotonic(), _children_cpu() - c0))

        return timed

    def exec_module(self, name: str, exec_module: Callable[[Any], None]) -> Callable[[Any], None]:
        def timed(module: Any) -> None:
            outer = self.depth == 0 and threading.get_ident() == self.main
            self.depth += outer
            t0 = time.monotonic()
            try:
                exec_module(module)
            finally:
                self.depth -= outer
                if outer:
                    dt = time.monotonic() - t0
                    phase = self.phase[0] if self.phase else "before planning"
                    self.imports[phase] = self.imports.get(phase, 0.0) + dt
                    self.slow_imports.append((dt, phase, name))
            for qual, label in WRAP.get(name, {}).items():
                owner: Any = module
                *path, attr = qual.split(".")
                for part in path:
                    owner = getattr(owner, part)
                setattr(owner, attr, self.wrap(getattr(owner, attr), label))

        return timed


class _Finder:
    """A meta-path finder that finds nothing itself: it times the loaders the others find."""

    def __init__(self, rec: _Recorder) -> None:
        self.rec = rec

    def find_spec(self, name: str, path: Any, target: Any = None) -> Any:
        for finder in sys.meta_path:
            if finder is self or not hasattr(finder, "find_spec"):
                continue
            spec = finder.find_spec(name, path, target)
            if spec is None:
                continue
            loader: Any = spec.loader
            # per-module loader objects only (not the class-level built-in/frozen ones)
            if not isinstance(loader, type) and hasattr(loader, "exec_module"):
                loader.exec_module = self.rec.exec_module(name, loader.exec_module)
            return spec
        return None


def child(report: Path, argv: list[str]) -> None:
    """Run ``omnipen ARGV`` in this process with the hooks; write the events to ``report``."""
    t_main = time.monotonic()
    rec = _Recorder()
    sys.meta_path.insert(0, _Finder(rec))
    from host.cli import exit_now, main

    code = main(argv)
    t_end = time.monotonic()
    ru = resource.getrusage(resource.RUSAGE_SELF)
    data = {
        "launch": float(os.environ.get(_LAUNCH_ENV, t_main)),
        "main": t_main,
        "end": t_end,
        "host_cpu": ru.ru_utime + ru.ru_stime,
        "events": rec.events,
        "imports": rec.imports,
        "slow_imports": sorted(rec.slow_imports, reverse=True)[:6],
    }
    report.write_text(json.dumps(data), encoding="utf-8")
    exit_now(code)


CPU_KEYS = (
    "whole process CPU (3 processes)",
    "host CPU",
    "emulator child CPU",
    "figure child CPU (incl. its fork)",
)


def one_run(picture: Path, work: Path, plant: str) -> dict[str, float]:
    """One profiled ``omnipen draw PICTURE --speed max``: its figures by name (seconds)."""
    out, report = work / picture.stem, work / "profile.json"
    cmd = [sys.executable, __file__, "--child", str(report), "--", "draw", str(picture)]
    cmd += ["--speed=max", f"--plant={plant}", "--no-progress", f"--out={out}"]
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    c0 = _children_cpu()
    t0 = time.monotonic()
    env[_LAUNCH_ENV] = repr(t0)
    subprocess.run(cmd, check=True, cwd=ROOT, env=env, stdout=subprocess.DEVNULL)
    wall = time.monotonic() - t0
    cpu = _children_cpu() - c0
    d = json.loads(report.read_text(encoding="utf-8"))
    ev: dict[str, tuple[float, float, float]] = {}
    for label, a, b, reaped in d["events"]:
        ev.setdefault(label, (a, b, reaped))  # the first call of each
    rep = json.loads((out / "report.json").read_text(encoding="utf-8"))

    def span(label: str) -> float:
        a, b, _ = ev.get(label, (0.0, 0.0, 0.0))
        return b - a

    emu_cpu = ev.get("emulator stop", (0, 0, 0.0))[2]
    fig_cpu = ev.get("waiting for figures", (0, 0, 0.0))[2]
    emu0 = ev.get("emulator start", (0.0, 0.0, 0.0))[0]
    fig0 = ev.get("figure start", (0.0, 0.0, 0.0))[0]
    imports = d["imports"]
    fig: dict[str, float] = {
        "whole process wall": wall,
        "whole process CPU (3 processes)": cpu,
        "host CPU": d["host_cpu"],
        "emulator child CPU": emu_cpu,
        "figure child CPU (incl. its fork)": fig_cpu,
        "emulator child wall (start to exit)": ev["emulator stop"][1] - emu0,
        "figure child wall (start to answer)": ev["waiting for figures"][1] - fig0,
        "t Python start-up (launch to main)": d["main"] - d["launch"],
        "t imports before planning": imports.get("before planning", 0.0),
        "t main to planning (incl. those)": ev["planning"][0] - d["main"],
        "t planning (load_input)": span("planning"),
        "t   of which imports": imports.get("planning", 0.0),
        "t planning end to job": ev["execute"][0] - ev["planning"][1],
        "t waiting for the emulator": span("waiting for the emulator"),
        "t job: handshake + streaming": span("job"),
        "t   of which streaming (wall_s)": float(rep["wall_s"]),
        "t stopping the emulator": span("emulator stop"),
        "t outputs (write_outputs)": span("outputs"),
        "t   of which two_sided": span("two_sided"),
        "t   of which waiting for figures": span("waiting for figures"),
        "t after outputs to exit": wall - (ev["outputs"][1] - d["launch"]),
    }
    other = sum(v for k, v in imports.items() if k not in ("before planning", "planning"))
    fig["t imports elsewhere (job, outputs)"] = other
    fig["emulator ready at (from launch)"] = ev["waiting for the emulator"][1] - d["launch"]
    slow = ", ".join(f"{n} {t:.2f} ({p})" for t, p, n in d["slow_imports"][:4])
    print(f"    run: {wall:.2f} s wall, {cpu:.2f} s CPU; slowest imports: {slow}", flush=True)
    return fig


def profile(runs: int, only: str | None, plant: str) -> None:
    import cv2

    from host.planner.samples import natural_scene

    with tempfile.TemporaryDirectory(prefix="omnipen-profile-") as tmp:
        work = Path(tmp)
        photo = work / "photo_315x213.png"
        cv2.imwrite(str(photo), natural_scene(315, 213))
        pictures = {"house": ROOT / "examples" / "house.png", "photo": photo}
        columns: dict[str, dict[str, float]] = {}
        for name, picture in pictures.items():
            if only and name != only:
                continue
            print(f"  {name}: {runs} runs of omnipen draw {picture.name} --speed max", flush=True)
            results = [one_run(picture, work, plant) for _ in range(runs)]
            columns[name] = min(results, key=lambda r: r["whole process wall"])
            for key in CPU_KEYS:
                columns[name][f"min over runs: {key}"] = min(r[key] for r in results)
    names = list(columns)
    print(f"\nthe fastest of {runs} runs, seconds ({plant} plant; 't': the host's timeline):")
    print(f"  {'':42s}" + "".join(f"{n:>9s}" for n in names))
    for key in columns[names[0]]:
        print(f"  {key:42s}" + "".join(f"{columns[n][key]:9.3f}" for n in names))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=3, help="runs per picture (default 3)")
    ap.add_argument("--only", choices=("house", "photo"), help="one picture only")
    ap.add_argument("--plant", default="realistic", help="ideal or realistic (default, as draw)")
    ap.add_argument("--child", type=Path, help=argparse.SUPPRESS)
    ap.add_argument("argv", nargs="*", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child is not None:
        child(args.child, args.argv)
    profile(args.runs, args.only, args.plant)


if __name__ == "__main__":
    main()
