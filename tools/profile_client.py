"""Profile the real client's streaming at --speed max (prints figures; not a test).

Runs ``omnipen draw PICTURE --speed max`` in this process (the emulator is its usual child
process on a pty) and measures only the streaming phase, :meth:`host.client.job.DrawJob._stream`
(from the first batch to EVENT done, what ``report.json``'s ``wall_s`` times): its wall time,
the CPU time of this process (the client alone: the emulator's CPU is the child's), the
frames both ways and the client's CPU per frame; then cProfile's top entries of the
streaming phase of one more run.  The pictures are ``examples/house.png`` and the 315 x 213 px
photo of ``tools/emulator_realtime.py`` (``tools/make_test_pictures.py``'s natural scene).

Usage: ``python tools/profile_client.py [--runs 3] [--top 25] [--progress] [--only house|photo]``.
``--progress`` draws the progress bar (to /dev/null) as an interactive ``omnipen draw`` does;
without it the bar is disabled as in tools/emulator_realtime.py.  The machine's other load
makes the figures noisy; the minimum CPU of ``--runs`` is printed.
"""

from __future__ import annotations

import argparse
import contextlib
import cProfile
import io
import os
import pstats
import tempfile
import time
from pathlib import Path
from typing import Any

import cv2

from host.cli import main as omnipen
from host.client.job import DrawJob
from host.planner.samples import natural_scene

ROOT = Path(__file__).resolve().parents[1]


class _Phase:
    """Wraps ``DrawJob._stream``: wall and CPU time of the streaming, optionally profiled."""

    def __init__(self, profile: cProfile.Profile | None) -> None:
        self.profile = profile
        self.wall = self.cpu = 0.0
        self.frames = (0, 0)
        self._stream = DrawJob._stream

    def __enter__(self) -> _Phase:
        phase = self

        def stream(job: DrawJob) -> None:
            stats = job.session.link.stats
            sent, got = stats.frames_sent, stats.frames_received
            t0, c0 = time.perf_counter(), time.process_time()
            if phase.profile is not None:
                phase.profile.enable()
            try:
                phase._stream(job)
            finally:
                if phase.profile is not None:
                    phase.profile.disable()
                phase.cpu = time.process_time() - c0
                phase.wall = time.perf_counter() - t0
                phase.frames = (stats.frames_sent - sent, stats.frames_received - got)

        DrawJob._stream = stream  # type: ignore[method-assign,assignment]
        return self

    def __exit__(self, *exc: Any) -> None:
        DrawJob._stream = self._stream  # type: ignore[method-assign]


def draw(picture: Path, out: Path, progress: bool, profile: cProfile.Profile | None) -> _Phase:
    argv = ["draw", str(picture), "--speed=max", f"--out={out}"]
    if not progress:
        argv.append("--no-progress")
    with (
        _Phase(profile) as phase,
        open(os.devnull, "w") as null,
        contextlib.redirect_stdout(io.StringIO()),
        contextlib.redirect_stderr(null),
    ):
        code = omnipen(argv)
    if code != 0:
        raise SystemExit(f"omnipen draw {picture.name} failed with exit code {code}")
    return phase


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--top", type=int, default=25, help="cProfile entries to print")
    ap.add_argument("--progress", action="store_true", help="draw the progress bar")
    ap.add_argument("--only", choices=("house", "photo"), help="one picture only")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="omnipen-prof-") as tmp:
        work = Path(tmp)
        photo = work / "photo_315x213.png"
        cv2.imwrite(str(photo), natural_scene(315, 213))
        pictures = {"house": ROOT / "examples" / "house.png", "photo": photo}
        if args.only:
            pictures = {args.only: pictures[args.only]}
        for name, picture in pictures.items():
            draw(picture, work / f"{name}-warm", args.progress, None)  # warm-up (imports, JIT)
            runs = [
                draw(picture, work / f"{name}-{k}", args.progress, None) for k in range(args.runs)
            ]
            best = min(runs, key=lambda p: p.cpu)
            sent, got = best.frames
            print(
                f"{picture.name}: streaming {best.wall:.3f} s wall, client CPU {best.cpu:.3f} s "
                f"(min of {args.runs}; all: {', '.join(f'{p.cpu:.3f}' for p in runs)}), "
                f"{sent} frames sent, {got} received, "
                f"{1e6 * best.cpu / max(1, sent + got):.0f} us of client CPU per frame"
            )
            prof = cProfile.Profile()
            draw(picture, work / f"{name}-prof", args.progress, prof)
            print(f"cProfile of the streaming of one more run, top {args.top} by own time:")
            pstats.Stats(prof).sort_stats("tottime").print_stats(args.top)


if __name__ == "__main__":
    main()
