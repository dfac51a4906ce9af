"""Planner benchmark and figures: end-to-end time, scaling, ordering travel, pixel loss, fit.

Prints (never asserts):

1. end-to-end ``plan_image`` wall time, median of 5 (after one warm-up run that loads the
   numba cache), for the synthetic natural scene at 1024x768 and 315x213, with the median
   time of each stage;
2. a scaling table of the same scene from 0.1 to 4 megapixels;
3. pen-up travel of the paper's greedy order and of the improved order, for the bundled
   example and the synthetic test pictures;
4. pixels removed per curve-search rule, and what a naive branch rule (8-connect > 2) would
   remove instead of the paper's (4-connect > 2);
5. fit error for epsilon = 1 px, with and without knot refinement, degree 1 and 3;
6. the curve search (phases 2-3) compiled by numba against the same code run as plain Python.

Usage: ``python tools/bench_planner.py [--quick]`` (``--quick``: 3 runs, smaller table).
Times depend on the machine and its load; the figures of sections 3-5 are deterministic.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from collections.abc import Callable
from pathlib import Path

import cv2
import numpy as np
from numpy.typing import NDArray

from host.planner.config import PlanConfig
from host.planner.curves import phase1_masks, search_curves
from host.planner.image import detect_edges
from host.planner.pipeline import plan_image, plan_stages
from host.planner.samples import line_drawing, natural_scene, portrait

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "house.png"


def _median_time(fn: Callable[[], object], runs: int) -> float:
    times = []
    for _ in range(runs):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def end_to_end(runs: int) -> None:
    print(
        f"1. end to end, plan_image, median of {runs} (load average {os.getloadavg()[0]:.1f},"
        f" {os.cpu_count()} CPUs)"
    )
    for w, h, target in ((1024, 768, 1.0), (315, 213, 0.15)):
        img = natural_scene(w, h)
        t0 = time.perf_counter()
        plan_image(img)
        warm = time.perf_counter() - t0
        stages: dict[str, list[float]] = {}
        totals = []
        for _ in range(runs):
            t = time.perf_counter()
            st = plan_stages(img)
            totals.append(time.perf_counter() - t)
            for k, v in st.seconds.items():
                stages.setdefault(k, []).append(v)
        med = statistics.median(totals)
        s = st.plan.stats
        print(
            f"   natural scene {w}x{h}: {med:.3f} s (target <= {target} s; first run "
            f"{warm:.3f} s)  edge px {s.edge_pixels}, curves {s.curves}, "
            f"samples {s.samples}"
        )
        print(
            "     stages: "
            + ", ".join(f"{k} {1000 * statistics.median(v):.1f} ms" for k, v in stages.items())
        )


def scaling(runs: int, sizes: list[float]) -> None:
    print(f"2. scaling, natural scene 4:3, median of {runs}")
    print(
        f"   {'MP':>5} {'size':>11} {'edge px':>8} {'curves':>7} {'samples':>8} "
        f"{'time s':>7} {'s/MP':>6}"
    )
    for mp in sizes:
        w = round((mp * 1e6 * 4 / 3) ** 0.5)
        h = round(w * 3 / 4)
        img = natural_scene(w, h)
        plan_image(img)
        t = _median_time(lambda img=img: plan_image(img), runs)
        s = plan_image(img).stats
        print(
            f"   {w * h / 1e6:5.2f} {f'{w}x{h}':>11} {s.edge_pixels:8d} {s.curves:7d} "
            f"{s.samples:8d} {t:7.3f} {t / (w * h / 1e6):6.3f}"
        )


def _pictures() -> dict[str, NDArray[np.uint8]]:
    example = cv2.imread(str(EXAMPLE), cv2.IMREAD_GRAYSCALE)
    pics = {}
    if example is not None:
        pics["bundled example examples/house.png"] = example
    pics.update(
        {
            "natural scene 1024x768": natural_scene(1024, 768),
            "natural scene 315x213": natural_scene(315, 213),
            "portrait 280x210": portrait(280, 210),
            "line drawing 640x480": line_drawing(640, 480),
        }
    )
    return pics


def ordering() -> None:
    print("3. pen-up travel (mm, pen start at (0, 0), 150x120 mm sheet)")
    print(
        f"   {'picture':<36} {'curves':>6} {'closed':>6} {'greedy':>9} {'improved':>9} {'ratio':>6}"
    )
    for name, img in _pictures().items():
        s = plan_image(img).stats
        print(
            f"   {name:<36} {s.curves:6d} {s.closed_curves:6d} {s.travel_greedy_mm:9.1f} "
            f"{s.travel_improved_mm:9.1f} {s.travel_improved_mm / s.travel_greedy_mm:6.3f}"
        )


def pixel_loss() -> None:
    print("4. curve search: pixels removed per rule (share of Canny's edge pixels)")
    print(
        f"   {'picture':<36} {'edge px':>8} {'salt1':>6} {'branch1':>7} {'salt3':>6} "
        f"{'in curves':>9} {'naive 8c>2':>10}"
    )
    for name, img in _pictures().items():
        cfg = PlanConfig()
        edges = detect_edges(img, blur_ksize=cfg.blur_ksize, sigma=cfg.canny_sigma).mask
        r = search_curves(edges)
        e = edges.astype(np.uint8)
        c8 = cv2.filter2D(e, -1, np.ones((3, 3), np.float32), borderType=cv2.BORDER_CONSTANT) - e
        naive = int((edges & (c8 > 2)).sum())
        salt, branch = phase1_masks(edges)
        assert int(branch.sum()) == r.branch_phase1 and int(salt.sum()) == r.salt_phase1
        n = r.edge_pixels
        kept = int(np.diff(r.offsets).sum())
        print(
            f"   {name:<36} {n:8d} {r.salt_phase1:6d} {r.branch_phase1:7d} {r.salt_phase3:6d} "
            f"{kept:9d} {naive:10d}"
        )
        print(
            f"   {'':<36} {'':>8} {r.salt_phase1 / n:6.1%} {r.branch_phase1 / n:7.1%} "
            f"{r.salt_phase3 / n:6.1%} {kept / n:9.1%} {naive / n:10.1%}"
        )


def fit_error() -> None:
    print("5. fit error, epsilon = 1 px (max / RMS distance, traced pixels -> fitted curve)")
    img = natural_scene(1024, 768)
    for degree in (3, 1):
        for tol in (1.0, 0.0):
            s = plan_image(img, PlanConfig(degree=degree, fit_tolerance_px=tol)).stats
            label = f"refined to {tol:g} px" if tol else "DP knots only (paper)"
            print(
                f"   natural scene 1024x768, degree {degree}, {label:<22}: max "
                f"{s.fit_max_error_px:.3f} px, RMS {s.fit_rms_error_px:.3f} px, "
                f"control points {s.control_points} (DP knots {s.knots}, added "
                f"{s.knots_added})"
            )


def curve_search_python_vs_numba(runs: int) -> None:
    import host.planner.curves as curves_mod

    print("6. curve search phases 2-3 on the 1024x768 scene: numba vs the same code as Python")
    edges = detect_edges(natural_scene(1024, 768)).mask
    salt, branch = phase1_masks(edges)
    img = np.pad(edges & ~salt & ~branch, 1).astype(np.uint8).ravel()
    stride = edges.shape[1] + 2
    kernel = curves_mod._phases23
    kernel(img.copy(), stride)
    t_numba = _median_time(lambda: kernel(img.copy(), stride), runs)
    helpers = {n: getattr(curves_mod, n) for n in ("_neighbours", "_counts", "_walk")}
    try:
        for name, fn in helpers.items():
            setattr(curves_mod, name, fn.py_func)
        t_py = _median_time(lambda: kernel.py_func(img.copy(), stride), max(1, runs // 2))
        same = np.array_equal(kernel.py_func(img.copy(), stride)[0], kernel(img.copy(), stride)[0])
    finally:
        for name, fn in helpers.items():
            setattr(curves_mod, name, fn)
    print(
        f"   {int(edges.sum())} edge pixels: numba {1000 * t_numba:.1f} ms, Python "
        f"{1000 * t_py:.0f} ms, identical curves: {same}"
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="3 runs and a shorter table")
    args = parser.parse_args(argv)
    runs = 3 if args.quick else 5
    sizes = [0.1, 0.5, 1.0] if args.quick else [0.1, 0.25, 0.5, 1.0, 2.0, 4.0]
    end_to_end(runs)
    scaling(runs, sizes)
    ordering()
    pixel_loss()
    fit_error()
    curve_search_python_vs_numba(runs)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
