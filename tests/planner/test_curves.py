"""The paper's three-phase curve search on hand-made pixel fixtures, one per rule.

Fixtures are drawn with ``#`` = edge pixel; coordinates in the expectations are (row, col).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from numpy.typing import NDArray

from host.planner.curves import CurveSearch, phase1_masks, search_curves
from host.planner.image import detect_edges
from host.planner.samples import natural_scene


def grid(text: str) -> NDArray[np.bool_]:
    rows = [line.strip() for line in text.strip().splitlines()]
    return np.array([[ch == "#" for ch in row] for row in rows])


def curves(result: CurveSearch) -> list[list[tuple[int, int]]]:
    return [[(int(r), int(c)) for r, c in result.curve(i)] for i in range(result.count)]


def check_partition(edges: NDArray[np.bool_], result: CurveSearch) -> None:
    """Every kept pixel is in exactly one curve; counts add up; curves are 8-connected."""
    flat = result.rows.astype(np.int64) * edges.shape[1] + result.cols
    assert len(np.unique(flat)) == len(flat), "a pixel was assigned twice"
    assert edges[result.rows, result.cols].all()
    lengths = np.diff(result.offsets)
    assert (lengths >= 2).all()
    assert result.edge_pixels == int(edges.sum())
    assert (
        result.salt_phase1 + result.branch_phase1 + result.salt_phase3 + lengths.sum()
        == result.edge_pixels
    )
    salt, branch = phase1_masks(edges)
    assert not (salt | branch)[result.rows, result.cols].any()
    for i in range(result.count):
        steps = np.abs(np.diff(result.curve(i), axis=0))
        assert (steps.max(axis=1) == 1).all(), "consecutive curve pixels must be 8-neighbours"


# ---- phase 1 -------------------------------------------------------------------------------


def test_salt_point_is_removed_in_phase1() -> None:
    edges = grid("""
        .....
        .#...
        .....
        ...##
    """)
    result = search_curves(edges)
    assert result.salt_phase1 == 1
    assert curves(result) == [[(3, 3), (3, 4)]]
    check_partition(edges, result)


def test_branch_point_is_4connect_above_2() -> None:
    # the centre of the T, (1,3), has 4-connect 3: removed in phase 1.  The walk from (1,1)
    # then steps diagonally (P6) from (1,2) into the stem; the right arm is a curve of its own
    edges = grid("""
        .......
        .#####.
        ...#...
        ...#...
    """)
    result = search_curves(edges)
    assert result.branch_phase1 == 1
    assert curves(result) == [[(1, 1), (1, 2), (2, 3), (3, 3)], [(1, 4), (1, 5)]]
    check_partition(edges, result)


def test_staircase_corner_is_not_a_branch() -> None:
    # (1,2) has 8-connect 3 but 4-connect 2: a naive "more than two neighbours" rule would
    # delete it; the paper's 4-connect rule keeps the staircase whole
    edges = grid("""
        ......
        .##...
        ..##..
        ...##.
    """)
    _, branch = phase1_masks(edges)
    assert not branch.any()
    result = search_curves(edges)
    assert curves(result) == [[(1, 1), (1, 2), (2, 2), (2, 3), (3, 3), (3, 4)]]


def test_plus_centre_goes_and_its_arms_form_a_diamond_loop() -> None:
    # the centre (4-connect 4) goes in phase 1; the arm pixels are diagonal neighbours of
    # each other, so no start point is left and phase 3 walks them as a loop
    edges = grid("""
        ...
        .#.
        ###
        .#.
    """)
    result = search_curves(edges)
    assert (result.branch_phase1, result.salt_phase3) == (1, 0)
    assert curves(result) == [[(1, 1), (2, 2), (3, 1), (2, 0)]]
    assert result.phase.tolist() == [3]
    check_partition(edges, result)


# ---- phase 2 -------------------------------------------------------------------------------


def test_start_point_4connect_1_walks_to_end_point() -> None:
    edges = grid("""
        ......
        .####.
    """)
    result = search_curves(edges)
    # raster scan meets (1,1) first: 4-connect 1 -> start; walk P2 (right) to the end point
    assert curves(result) == [[(1, 1), (1, 2), (1, 3), (1, 4)]]
    assert result.phase.tolist() == [2]
    assert not result.closed.any()


def test_start_point_4connect_0_8connect_1() -> None:
    edges = grid("""
        ....
        ...#
        ..#.
        .#..
    """)
    result = search_curves(edges)
    # (1,3): 4-connect 0, 8-connect 1 -> start; next via P7 (down-left) each time
    assert curves(result) == [[(1, 3), (2, 2), (3, 1)]]


def test_mid_point_prefers_p1_to_p8_order() -> None:
    # from (1,2) both P2 (1,3) and P6 (2,3) are present: P2 comes first in the paper's order
    edges = grid("""
        .....
        .###.
        ...#.
    """)
    result = search_curves(edges)
    assert curves(result) == [[(1, 1), (1, 2), (1, 3), (2, 3)]]


def test_mid_point_takes_p3_before_p4() -> None:
    # (1,3) is the first start point (4-connect 0, 8-connect 1); at (2,2) both P3 (3,2) and
    # P4 (2,1) are present and P3 wins; (2,1) is then reached from (3,2) by P8
    edges = grid("""
        ......
        ...#..
        .##...
        ..#...
    """)
    result = search_curves(edges)
    assert curves(result) == [[(1, 3), (2, 2), (3, 2), (2, 1)]]


def test_end_point_and_a_second_scan() -> None:
    # no salt or branch points.  Scan 1: (0,1), (1,0) have 4-connect 0 and 8-connect 2 and
    # (1,2) has 4-connect 2, so the first start point is (1,3); its walk P4, P3, P4, P7 ends
    # at (3,0) (8-connect 0).  Only then does (0,1) have 8-connect 1: scan 2 finds it
    edges = grid("""
        .#..
        #.##
        .##.
        #...
    """)
    result = search_curves(edges)
    assert curves(result) == [[(1, 3), (1, 2), (2, 2), (2, 1), (3, 0)], [(0, 1), (1, 0)]]
    assert result.phase.tolist() == [2, 2]
    check_partition(edges, result)


def test_pixel_stranded_by_a_walk_is_phase3_salt() -> None:
    # (0,5) is phase-1 salt.  The walk from (0,0) takes (1,1), the only neighbour of (2,0),
    # which is then left with 8-connect 0: removed as salt in phase 3
    edges = grid("""
        ##...#
        .##...
        #.....
    """)
    result = search_curves(edges)
    assert (result.salt_phase1, result.branch_phase1, result.salt_phase3) == (1, 0, 1)
    assert curves(result) == [[(0, 0), (0, 1), (1, 1), (1, 2)]]
    check_partition(edges, result)


# ---- phase 3 -------------------------------------------------------------------------------


def test_ring_is_a_closed_loop_from_phase3() -> None:
    edges = grid("""
        .....
        .###.
        .#.#.
        .###.
    """)
    result = search_curves(edges)
    assert result.phase.tolist() == [3]
    assert result.closed.tolist() == [True]
    assert curves(result) == [[(1, 1), (1, 2), (1, 3), (2, 3), (3, 3), (3, 2), (3, 1), (2, 1)]]


def test_diamond_loop_has_no_4_neighbours() -> None:
    edges = grid("""
        .....
        ..#..
        .#.#.
        ..#..
    """)
    result = search_curves(edges)
    # every pixel has 4-connect 0 and 8-connect 2: no start point, phase 3 walks the loop
    assert result.phase.tolist() == [3]
    assert result.closed.tolist() == [True]
    assert len(curves(result)[0]) == 4


def test_open_curve_whose_ends_touch_is_closed() -> None:
    # a square traced from a start-point corner ends next to where it began
    edges = grid("""
        ......
        .##...
        .#.#..
        .###..
    """)
    result = search_curves(edges)
    check_partition(edges, result)
    assert result.closed.tolist() == [True]


# ---- a slow transcription of the paper's rules, to compare the fast kernel with -----------

_P = [(-1, 0), (0, 1), (1, 0), (0, -1), (-1, 1), (1, 1), (1, -1), (-1, -1)]  # P1..P8


def _reference(edges: NDArray[np.bool_]) -> tuple[list[list[tuple[int, int]]], list[int], int]:
    h, w = edges.shape
    img = {(r, c) for r in range(h) for c in range(w) if edges[r, c]}

    def c48(p: tuple[int, int]) -> tuple[int, int]:
        present = [(p[0] + dr, p[1] + dc) in img for dr, dc in _P]
        return sum(present[:4]), sum(present)

    removed = {p for p in img if c48(p)[1] == 0 or c48(p)[0] > 2}
    img -= removed
    raster = sorted(img)
    out: list[list[tuple[int, int]]] = []
    phases: list[int] = []

    def walk(p: tuple[int, int]) -> list[tuple[int, int]]:
        path = [p]
        img.discard(p)
        while True:
            r, c = path[-1]
            nxt = [(r + dr, c + dc) for dr, dc in _P if (r + dr, c + dc) in img]
            if not nxt:
                return path
            img.discard(nxt[0])
            path.append(nxt[0])

    def is_start(p: tuple[int, int]) -> bool:
        c4, c8 = c48(p)
        return c4 == 1 or (c4 == 0 and c8 == 1)

    found = True
    while found:
        found = False
        for p in raster:
            if p in img and is_start(p):
                out.append(walk(p))
                phases.append(2)
                found = True
    salt3 = 0
    for p in raster:
        if p in img:
            if c48(p)[1] == 0:
                img.discard(p)
                salt3 += 1
            else:
                phases.append(2 if is_start(p) else 3)
                out.append(walk(p))
    return out, phases, salt3


@given(st.integers(0, 2**32 - 1), st.integers(2, 14), st.integers(2, 14), st.floats(0.1, 0.7))
def test_kernel_matches_a_transcription_of_the_paper(
    seed: int, h: int, w: int, density: float
) -> None:
    edges = np.random.default_rng(seed).random((h, w)) < density
    result = search_curves(edges)
    want, phases, salt3 = _reference(edges)
    assert curves(result) == want
    assert result.phase.tolist() == phases
    assert result.salt_phase3 == salt3


# ---- invariants ----------------------------------------------------------------------------


@given(
    st.integers(0, 2**32 - 1),
    st.integers(3, 40),
    st.integers(3, 40),
    st.floats(0.05, 0.6),
)
def test_random_maps_partition_exactly(seed: int, h: int, w: int, density: float) -> None:
    edges = np.random.default_rng(seed).random((h, w)) < density
    check_partition(edges, search_curves(edges))


def test_canny_of_a_natural_picture_partitions_and_loses_little() -> None:
    edges = detect_edges(natural_scene(315, 213)).mask
    result = search_curves(edges)
    check_partition(edges, result)
    removed = result.salt_phase1 + result.branch_phase1 + result.salt_phase3
    assert removed < 0.1 * result.edge_pixels
    # a naive rule (8-connect > 2) would delete far more of Canny's staircases
    e = np.pad(edges, 1).astype(int)
    c8 = sum(np.roll(np.roll(e, dy, 0), dx, 1) for dy in (-1, 0, 1) for dx in (-1, 0, 1)) - e
    naive = int((e.astype(bool) & (c8 > 2)).sum())
    assert naive > 3 * result.branch_phase1


def test_rejects_non_2d() -> None:
    with pytest.raises(ValueError, match="2-D"):
        search_curves(np.zeros((2, 2, 2), bool))
