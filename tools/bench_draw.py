"""The whole-process cost of ``omnipen draw INPUT --speed max``, phase by phase.

Runs ``python -m host draw INPUT --speed max --no-progress`` (from ``--repo``, default this
checkout) as a child process, ``--runs`` times per input, and prints per run the wall time,
the CPU time of the whole process tree (host, emulator and figure children) and where the
host's wall time went:

* ``plan``: ``load_input`` (the planner's imports, numba's cache loads, the planning);
* ``emu wait``: waiting for the emulator child's pty (the child starts before planning on
  a checkout that starts it early, so this is what planning did not hide);
* ``stream``: the drawing job (handshake, streaming, DONE);
* ``stop``: stopping the emulator (it writes its trace);
* ``outputs``: report and figures (``write_outputs``);
* ``other``: the rest of the command (the CLI's imports, argument parsing, printing);
* ``start/end``: the interpreter's start and the process's end (teardown, if any).

``--cold`` deletes the checkout's numba cache files before the first run of each input, so
run 1 is a first run after an install and the next ones are what users usually see.
``--repo`` gives another checkout (e.g. an unpacked ``git archive main``) for a before/after
table; phases a checkout does not have are left out.  Wall times depend on the machine's
load: say so when you quote them.

    python tools/bench_draw.py --runs 3 --cold
    python tools/bench_draw.py --repo /tmp/main-copy --runs 3 --cold
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

#: Runs the CLI in the child with timers around the phases' functions (names that exist on
#: older checkouts too); writes {phase: wall s} as JSON to $BENCH_DRAW_TIMES when the command
#: returns, then ends the process as that checkout's ``python -m host`` does.
WRAPPER = r"""
import functools, json, os, sys, time
T0 = time.perf_counter()
times = {}

def timed(owner, name, phase, first_only=False):
    fn = getattr(owner, name, None)
    if fn is None:
        return
    @functools.wraps(fn)
    def inner(*a, **k):
        t = time.perf_counter()
        try:
            return fn(*a, **k)
        finally:
            if not (first_only and phase in times):
                times[phase] = times.get(phase, 0.0) + time.perf_counter() - t
    setattr(owner, name, inner)

import host.commands.draw as d
import host.client.drawing as dr
import host.client.job as job
import importlib
sp = importlib.import_module("firmware_model.emulator.spawn")
timed(d, "load_input", "plan")
timed(sp, "spawn", "emu wait")
if hasattr(sp, "StartingEmulator"):
    timed(sp.StartingEmulator, "ready", "emu wait", first_only=True)
timed(job.DrawJob, "run", "stream")
timed(sp.EmulatorProcess, "stop", "stop", first_only=True)
timed(dr, "write_outputs", "outputs")

import host.cli
code = host.cli.main(sys.argv[1:])
times["host"] = time.perf_counter() - T0
with open(os.environ["BENCH_DRAW_TIMES"], "w") as f:
    json.dump(times, f)
exit_now = getattr(host.cli, "exit_now", None)  # as the checkout's python -m host ends
if exit_now is not None:
    exit_now(code)
sys.exit(code)
"""

PHASES = ("plan", "emu wait", "stream", "stop", "outputs")


def clear_numba_cache(repo: Path) -> int:
    """Delete the numba cache files under ``repo``'s packages; returns how many."""
    n = 0
    for pkg in ("host", "firmware_model", "protocol"):
        for pattern in ("*.nbi", "*.nbc"):
            for path in (repo / pkg).rglob(pattern):
                path.unlink()
                n += 1
    return n


def photo_input(tmp: Path) -> Path:
    """A 315 x 213 px photo-like picture (tools/emulator_realtime.py's natural scene)."""
    import cv2

    from host.planner.samples import natural_scene

    path = tmp / "photo_315x213.png"
    cv2.imwrite(str(path), natural_scene(315, 213))
    return path


def run_once(repo: Path, picture: Path, out: Path) -> dict[str, float]:
    """One whole ``draw``: wall, CPU of the process tree and the phases, seconds."""
    times_file = out.with_suffix(".times.json")
    env = dict(os.environ, PYTHONPATH=str(repo), BENCH_DRAW_TIMES=str(times_file))
    cmd = [sys.executable, "-c", WRAPPER, "draw", str(picture), "--speed", "max"]
    cmd += ["--no-progress", "--out", str(out)]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    done = subprocess.run(cmd, cwd=repo, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode != 0:
        lines = done.stderr.strip().splitlines() or ["no output"]
        print(f"  draw failed after {wall:.1f} s wall (exit {done.returncode}): {lines[-1]}")
        return {"wall": wall}
    row: dict[str, float] = json.loads(times_file.read_text())
    row["wall"] = wall
    row["cpu"] = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    host = row.pop("host")
    row["other"] = host - sum(row.get(p, 0.0) for p in PHASES)
    row["start/end"] = wall - host
    return row


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repo", type=Path, default=ROOT, help="checkout to run (default: this)")
    parser.add_argument("--runs", type=int, default=3, help="runs per input (default 3)")
    parser.add_argument("--cold", action="store_true", help="clear numba's cache before run 1")
    parser.add_argument(
        "--input", action="append", help="house, photo or a picture path (default both)"
    )
    args = parser.parse_args(argv)
    repo = args.repo.resolve()
    cols = ("wall", "cpu", *PHASES, "other", "start/end")
    print(f"checkout {repo}; load average {os.getloadavg()[0]:.2f} at start")
    print(f"{'input':<10} {'run':<9}" + "".join(f"{c:>9}" for c in cols))
    with tempfile.TemporaryDirectory(prefix="bench-draw-") as tmp:
        for name in args.input or ("house", "photo"):
            if name == "house":
                picture = ROOT / "examples" / "house.png"
            elif name == "photo":
                picture = photo_input(Path(tmp))
            else:
                picture = Path(name).resolve()
            if args.cold:
                clear_numba_cache(repo)
            for i in range(args.runs):
                row = run_once(repo, picture, Path(tmp) / f"{picture.stem}-{i}")
                label = f"{i + 1}" + (" cold" if args.cold and i == 0 else "")
                cells = "".join(f"{row[c]:9.2f}" if c in row else f"{'-':>9}" for c in cols)
                print(f"{picture.stem:<10} {label:<9}{cells}", flush=True)
    print(f"load average {os.getloadavg()[0]:.2f} at end (2 cores; wall times are noisy)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
