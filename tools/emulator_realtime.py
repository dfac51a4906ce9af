"""Benchmark the emulator's time base against the headless model (prints figures; not a test).

1. ``--speed max``, side by side in one run, each with its realtime factor (virtual or robot
   seconds per wall second, and per CPU second) and its ratio to the headless firmware model
   on the same drawing:

   * the headless model (:func:`firmware_model.sim.simulate`, after a warm-up);
   * the emulator over its pty: a drawing of about 60 s of robot time streamed by the
     scripted link-core host, timed by the host from HELLO to DONE;
   * a whole ``omnipen draw PICTURE --speed max`` (a child process) of ``examples/house.png``
     and of a 315 x 213 px photo (``tools/make_test_pictures.py``'s natural scene), in two
     rows: *streaming only*, the wall time the command reports (``report.json``'s
     ``wall_s``: from the first batch to DONE, after connecting, planning and the job
     set-up; its CPU time is not measured apart), and the *whole process* (Python start-up,
     planning, the emulator's start, streaming and the output files), wall and CPU with its
     children (the emulator and the figure renderer);
   * once more the house with ``--faults`` (streaming only, one run): what a noisy link
     costs in wall time.

   Each row but the faulted one is the least time of ``--runs`` runs (default 3): the
   machine's other load only ever adds to a time.

2. ``--speed 1``: the device's tick count (from STATUS) against the host's wall clock over
   ``--wall`` seconds (default 10), idle and while drawing.

Usage: ``python tools/emulator_realtime.py [--drawing-s 60] [--wall 10] [--skip-speed1]
[--plant ideal|realistic] [--runs 3] [--faults SPEC]`` (plant: default realistic, as
``omnipen draw``; the headless model runs the same plant).
The machine's other load (2 shared cores) makes these figures pessimistic.
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np
import serial

from firmware_model.emulator import spawn
from firmware_model.emulator.scripted_host import ScriptedHost
from firmware_model.plant_profile import load_plant
from firmware_model.reference import Reference
from firmware_model.sim import simulate
from host.planner import load_plan
from host.planner.samples import natural_scene
from protocol import messages as m
from protocol.events import Connected
from protocol.link import Link, Role

ROOT = Path(__file__).resolve().parents[1]
TC_S = 0.02


def drawing(seconds: float, speed_mm_s: float = 20.0) -> list[m.Point]:
    """A zigzag of 40 mm legs, 5 mm apart, with one point per Tc, ``seconds`` long."""
    n = round(seconds / TC_S)
    step = speed_mm_s * TC_S
    legs_len = 40.0 + 5.0
    pts = [m.Point(0, 0, False)]
    s = np.arange(1, n) * step
    leg = (s // legs_len).astype(int)
    u = s - leg * legs_len
    along = np.minimum(u, 40.0)
    x = np.where(leg % 2 == 0, along, 40.0 - along)
    y = leg * 5.0 + np.maximum(u - 40.0, 0.0)
    pts += [m.Point(round(a * 1000), round(b * 1000), True) for a, b in zip(x, y, strict=True)]
    pts.append(m.Point(pts[-1].x_um, pts[-1].y_um, False))
    return pts


def over_pty(pts: list[m.Point], plant: str) -> tuple[float, float, float]:
    """(virtual s, wall s, CPU s of emulator and host) of ``pts`` streamed over the
    emulator's pty at --speed max."""
    with spawn(speed="max", plant=plant) as emu:
        port = serial.Serial(emu.port, timeout=0.005)
        host = ScriptedHost(pts)
        t0, c0 = time.monotonic(), time.process_time()
        ok = host.run_over(port, timeout_s=600)
        wall = time.monotonic() - t0
        host_cpu = time.process_time() - c0
        port.close()
        s = emu.stop()
    done = [e for e in host.log.events if e.kind is m.EventKind.DONE]
    virtual = done[0].tick * TC_S if done else float("nan")
    print(
        f"  emulator: {s['virtual_s']:.2f} s virtual in {s['wall_s']:.2f} s wall "
        f"({s['realtime_factor']:.1f}x incl. idle pacing), done={ok}, holds {s['hold']['holds']}, "
        f"held {s['hold']['hold_wall_s']:.2f} s wall, underrun/watchdog events "
        f"{sum(e['kind'] in ('underrun', 'watchdog') for e in s['events'])}; CPU: emulator "
        f"{s['cpu_s']:.2f} s (whole run), host {host_cpu:.2f} s; {s['runner_steps']} polls of "
        f"the pty ({s['answer_waits']} of them waits for the host's answer, "
        f"{s['answer_timeouts']} in vain), {s['device_steps']} device steps, "
        f"{s['link']['frames_sent']} frames sent ({s['link']['retransmits']} retransmitted) "
        f"and {s['link']['frames_received']} received by the device"
    )
    return virtual, wall, s["cpu_s"] + host_cpu


def headless(pts: list[m.Point], plant: str, runs: int = 3) -> tuple[float, float, float]:
    """(simulated s, least wall s, least CPU s of ``runs``) of the headless model on the same
    points."""
    xy = np.array([(p.x_um, p.y_um) for p in pts], dtype=np.float64) / 1000.0
    ref = Reference(xy[:, 0], xy[:, 1], np.array([p.pen_down for p in pts]))
    robot = load_plant(plant)
    first = simulate(ref, plant=robot)
    walls, cpus = [], []
    for _ in range(runs):
        t0, c0 = time.perf_counter(), time.process_time()
        simulate(ref, plant=robot)
        walls.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
    return float(first.t_s[-1]), min(walls), min(cpus)


def whole_draw(
    picture: Path, work: Path, plant: str, *extra: str
) -> tuple[list[m.Point], float, float, float, float]:
    """``omnipen draw PICTURE --speed max [EXTRA...]`` as a child process: (plan points,
    robot s, reported wall s, process wall s, process CPU s with its children).  The plan is
    also written, for the headless run."""
    py = [sys.executable, "-m", "host"]
    plan_file = work / f"{picture.stem}.plan.json"
    subprocess.run(
        [*py, "plan", str(picture), "-o", str(plan_file)], check=True, cwd=ROOT, capture_output=True
    )
    plan = load_plan(plan_file)
    pts = [
        m.Point(round(x * 1000), round(y * 1000), bool(pen))
        for (x, y), pen in zip(plan.points_mm, plan.pen_down, strict=True)
    ]
    out = work / picture.stem
    t0 = time.monotonic()
    ru0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    subprocess.run(
        [
            *py,
            "draw",
            str(picture),
            "--speed=max",
            f"--plant={plant}",
            "--no-progress",
            f"--out={out}",
            *extra,
        ],
        check=True,
        cwd=ROOT,
        capture_output=True,
    )
    total = time.monotonic() - t0
    ru1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = ru1.ru_utime + ru1.ru_stime - ru0.ru_utime - ru0.ru_stime
    rep = json.loads((out / "report.json").read_text(encoding="utf-8"))
    return pts, float(rep["duration_s"]), float(rep["wall_s"]), total, cpu


def best_draw(
    picture: Path, work: Path, plant: str, runs: int, *extra: str
) -> tuple[list[m.Point], float, float, float, float]:
    """:func:`whole_draw` ``runs`` times: the least reported wall s, process wall s and
    process CPU s (each on its own: the machine's other load only ever adds)."""
    results = [whole_draw(picture, work, plant, *extra) for _ in range(runs)]
    pts, robot_s = results[0][0], results[0][1]
    return (
        pts,
        robot_s,
        min(r[2] for r in results),
        min(r[3] for r in results),
        min(r[4] for r in results),
    )


def speed_max(seconds: float, plant: str, runs: int, faults: str) -> None:
    # what, virtual s, wall s, CPU s (None: not measured), the headless model's factors by
    # wall and by CPU
    rows: list[tuple[str, float, float, float | None, float, float]] = []

    zig = drawing(seconds)
    h_virtual, h_wall, h_cpu = headless(zig, plant, runs)
    base = (h_virtual / h_wall, h_virtual / h_cpu)
    rows.append((f"headless model, zigzag {len(zig)} points", h_virtual, h_wall, h_cpu, *base))
    virtual, wall, cpu = min((over_pty(zig, plant) for _ in range(runs)), key=lambda r: r[1])
    rows.append(("emulator over its pty, same zigzag (CPU: both sides)", virtual, wall, cpu, *base))
    with tempfile.TemporaryDirectory(prefix="omnipen-rt-") as tmp:
        work = Path(tmp)
        photo = work / "photo_315x213.png"
        cv2.imwrite(str(photo), natural_scene(315, 213))
        house = ROOT / "examples" / "house.png"
        for picture in (house, photo):
            pts, robot_s, wall_s, total, cpu = best_draw(picture, work, plant, runs)
            h_virtual, h_wall, h_cpu = headless(pts, plant, runs)
            base = (h_virtual / h_wall, h_virtual / h_cpu)
            what = f"headless model, {picture.name} plan ({len(pts)} points)"
            rows.append((what, h_virtual, h_wall, h_cpu, *base))
            rows.append(
                (f"omnipen draw {picture.name}: streaming only", robot_s, wall_s, None, *base)
            )
            what = f"omnipen draw {picture.name}: whole process (CPU: with children)"
            rows.append((what, robot_s, total, cpu, *base))
            if faults and picture == house:
                faulted = best_draw(picture, work, plant, 1, "--faults", faults)
                robot_s, wall_s = faulted[1], faulted[2]
                what = f"omnipen draw {picture.name} --faults: streaming only"
                rows.append((what, robot_s, wall_s, None, *base))
    print(f"speed max, {plant} plant, side by side (realtime factor = virtual s / wall s, and")
    print("  / CPU s: less sensitive to the machine's other load; a whole process's CPU s")
    print("  includes its start-up, planning and outputs; /headless: the ratio to the headless")
    print("  model on the same points, in the row above it):")
    if faults:
        print(f"  (--faults {faults})")
    print(
        f"  {'what':62s} {'virtual s':>9s} {'wall s':>7s} {'factor':>7s} {'/headless':>9s}"
        f" {'CPU s':>7s} {'factor':>7s} {'/headless':>9s}"
    )
    for what, row_virtual, row_wall, row_cpu, b_wall, b_cpu in rows:
        f = row_virtual / row_wall
        by_cpu = "-".rjust(7) + " " + "-".rjust(7) + " " + "-".rjust(9)
        if row_cpu is not None:
            fc = row_virtual / row_cpu
            by_cpu = f"{row_cpu:7.3f} {fc:6.0f}x {fc / b_cpu:9.2f}"
        print(
            f"  {what:62s} {row_virtual:9.2f} {row_wall:7.3f} {f:6.0f}x {f / b_wall:9.2f} {by_cpu}"
        )


def _status(link: Link, port: serial.Serial) -> tuple[int, float]:
    link.send(m.StatusRequest(), round(time.monotonic() * 1e6))
    port.write(link.data_to_send())
    end = time.monotonic() + 2.0
    while time.monotonic() < end:
        data = port.read(max(1, port.in_waiting))
        now = time.monotonic()
        for ev in link.receive(data, round(now * 1e6)):
            msg = getattr(ev, "message", None)
            if isinstance(msg, m.Status):
                return msg.tick, now
        port.write(link.data_to_send())
    raise RuntimeError("no STATUS answer")


def speed_one(wall_s: float) -> None:
    with spawn(speed=1, status_hz=0) as emu:
        port = serial.Serial(emu.port, timeout=0.005)
        link = Link(Role.HOST)
        link.connect(round(time.monotonic() * 1e6), 99)
        port.write(link.data_to_send())
        while not any(
            isinstance(e, Connected)
            for e in link.receive(port.read(64), round(time.monotonic() * 1e6))
        ):
            pass
        k0, t0 = _status(link, port)
        time.sleep(wall_s)
        k1, t1 = _status(link, port)
        port.close()
        emu.stop()
    ticks = k1 - k0
    dt = t1 - t0
    print(f"speed 1 (idle): {ticks} ticks = {ticks * TC_S:.3f} s virtual over {dt:.3f} s wall")
    print(f"  deviation {(ticks * TC_S - dt) / dt * 100:+.3f} %")
    pts = drawing(wall_s + 2.0)
    with spawn(speed=1, status_hz=50) as emu:
        port = serial.Serial(emu.port, timeout=0.005)
        host = ScriptedHost(pts, ask_report=False)
        samples: list[tuple[int, float]] = []
        t_start = time.monotonic()

        def sample(h: ScriptedHost) -> bool:
            if h.log.statuses and (not samples or samples[-1][0] != h.log.statuses[-1].tick):
                samples.append((h.log.statuses[-1].tick, time.monotonic()))
            return time.monotonic() - t_start > wall_s + 1.0

        host.run_over(port, timeout_s=wall_s + 5, until=sample)
        port.close()
        emu.stop()
    (ka, ta), (kb, tb) = samples[2], samples[-1]
    print(
        f"speed 1 (drawing): {kb - ka} ticks = {(kb - ka) * TC_S:.3f} s virtual over "
        f"{tb - ta:.3f} s wall, deviation {((kb - ka) * TC_S - (tb - ta)) / (tb - ta) * 100:+.3f} %"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--drawing-s", type=float, default=60.0)
    ap.add_argument("--wall", type=float, default=10.0)
    ap.add_argument("--skip-speed1", action="store_true")
    ap.add_argument("--plant", default="realistic", help="ideal or realistic (default, as draw)")
    ap.add_argument(
        "--runs", type=int, default=3, help="runs of each --speed max row; the least time is shown"
    )
    ap.add_argument(
        "--faults",
        default="flip=0.01,drop=0.005,dup=0.001",
        help="link faults of one more house drawing, streaming only ('' for none; "
        "default: the e2e tests' faults)",
    )
    args = ap.parse_args()
    if args.runs < 1:
        ap.error("--runs must be at least 1")
    speed_max(args.drawing_s, args.plant, args.runs, args.faults)
    if not args.skip_speed1:
        speed_one(args.wall)


if __name__ == "__main__":
    main()
