"""The exact shortest-path lower bound (bgtui.core.geometry.shortest)."""

from __future__ import annotations

import heapq
import math
from collections import deque
from fractions import Fraction
from itertools import pairwise
from pathlib import Path

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from bgtui.core.model.grid import Grid
from bgtui.core.geometry.shortest import (ShortestPath, conservative_path, lower_bound, run,
                                          shortest_path, tube)
from bgtui.core.geometry.workspace import Workspace

MAPS = Path(__file__).resolve().parents[2] / "maps"


# -- independent references ---------------------------------------------------------------------
def _blocked_cell(occ: np.ndarray, c: int, r: int) -> bool:
    h, w = occ.shape
    return not (0 <= c < w and 0 <= r < h) or bool(occ[r, c])


_QUADRANTS = ((0, 0), (-1, 0), (-1, -1), (0, -1))    # NE, NW, SW, SE cells of a vertex, in turn


def _sides(dx: Fraction, dy: Fraction) -> set[int]:
    """The quadrants next to the direction (dx, dy) leaving a vertex."""
    if dx and dy:
        return {0 if dx > 0 < dy else 1 if dx < 0 < dy else 2 if dx < 0 > dy else 3}
    if dx:
        return {0, 3} if dx > 0 else {1, 2}
    return {0, 1} if dy > 0 else {2, 3}


def ref_visible(occ: np.ndarray, p: tuple[Fraction, Fraction],
                q: tuple[Fraction, Fraction]) -> bool:
    """Visibility in the closure of the free space with pinches cut, by brute force.

    Every piece between consecutive grid-line crossings is tested at its midpoint; at every grid
    vertex passed, the free quadrants touched before and after must be joined around the vertex.
    """
    (px, py), (qx, qy) = p, q
    dx, dy = qx - px, qy - py
    if dx == 0 and dy == 0:
        return True
    ts = {Fraction(0), Fraction(1)}
    for a, d in ((px, dx), (py, dy)):
        if d:
            lo, hi = sorted((a, a + d))
            ts.update((k - a) / d for k in range(math.ceil(lo), math.floor(hi) + 1))
    ts = sorted(ts)
    for a, b in pairwise(ts):
        x, y = px + (a + b) / 2 * dx, py + (a + b) / 2 * dy
        if x.denominator == 1:
            cells = [(x - 1, math.floor(y)), (x, math.floor(y))]
        elif y.denominator == 1:
            cells = [(math.floor(x), y - 1), (math.floor(x), y)]
        else:
            cells = [(math.floor(x), math.floor(y))]
        if all(_blocked_cell(occ, int(c), int(r)) for c, r in cells):
            return False
    for t in ts[1:-1]:
        x, y = px + t * dx, py + t * dy
        if x.denominator == 1 and y.denominator == 1:
            free, comp = _around(occ, int(x), int(y))
            if not any(free[a] and free[b] and comp[a] == comp[b]
                       for a in _sides(-dx, -dy) for b in _sides(dx, dy)):
                return False
    return True


def _around(occ: np.ndarray, x: int, y: int) -> tuple[list[bool], list[int]]:
    """Free flags of a vertex's quadrants and their components (neighbours share an edge)."""
    free = [not _blocked_cell(occ, x + ox, y + oy) for ox, oy in _QUADRANTS]
    comp = list(range(4))
    for _ in range(4):
        for i in range(4):
            j = (i + 1) % 4
            if free[i] and free[j]:
                comp[i] = comp[j] = min(comp[i], comp[j])
    return free, comp


def ref_length(grid: Grid, start: tuple[float, float], goal: tuple[float, float]) -> float:
    """Dijkstra over start, goal and every grid vertex with :func:`ref_visible` (cell size 1).

    Pinch vertices (free quadrants in two components) are left out: a path bending there would
    pass from one side of the pinch to the other, and within one side it is a useless bend.
    """
    occ = grid.occupied
    s = (Fraction(start[0]), Fraction(start[1]))
    t = (Fraction(goal[0]), Fraction(goal[1]))
    for x, y in (s, t):
        cols = [x - 1, x] if x.denominator == 1 else [math.floor(x)]
        rows = [y - 1, y] if y.denominator == 1 else [math.floor(y)]
        if not (0 <= x <= grid.width and 0 <= y <= grid.height) or all(
                _blocked_cell(occ, int(c), int(r)) for c in cols for r in rows):
            return math.inf
    def pinch(x: int, y: int) -> bool:
        free, comp = _around(occ, x, y)
        return len({comp[i] for i in range(4) if free[i]}) > 1

    nodes = [s, t] + [(Fraction(x), Fraction(y)) for x in range(grid.width + 1)
                      for y in range(grid.height + 1) if not pinch(x, y)]
    dist = [math.inf] * len(nodes)
    dist[0] = 0.0
    done = [False] * len(nodes)
    heap = [(0.0, 0)]
    while heap:
        d, u = heapq.heappop(heap)
        if done[u]:
            continue
        done[u] = True
        if u == 1:
            return d
        for v in range(len(nodes)):
            if not done[v] and ref_visible(occ, nodes[u], nodes[v]):
                nd = d + math.hypot(nodes[v][0] - nodes[u][0], nodes[v][1] - nodes[u][1])
                if nd < dist[v]:
                    dist[v] = nd
                    heapq.heappush(heap, (nd, v))
    return math.inf


def bfs_length(grid: Grid, a: tuple[int, int], b: tuple[int, int]) -> float:
    """Length of a 4-connected path through free cell centres (a feasible path), inf if none."""
    steps = {a: 0}
    todo = deque([a])
    while todo:
        c, r = todo.popleft()
        if (c, r) == b:
            return steps[b] * grid.cell_size
        for nb in ((c + 1, r), (c - 1, r), (c, r + 1), (c, r - 1)):
            if nb not in steps and grid.is_free(*nb):
                steps[nb] = steps[(c, r)] + 1
                todo.append(nb)
    return math.inf


def min_clearance(grid: Grid, path: ShortestPath) -> float:
    """Smallest distance from densely sampled points of the path to obstacles or the boundary."""
    cs = grid.cell_size
    pts = []
    for (a, b), centre in zip(pairwise(path.points), path.arcs):
        t = np.linspace(0.0, 1.0, 200)
        if centre is None:
            pts.append(np.outer(1 - t, a) + np.outer(t, b))
        else:
            r = math.dist(centre, a)
            t0 = math.atan2(a[1] - centre[1], a[0] - centre[0])
            t1 = math.atan2(b[1] - centre[1], b[0] - centre[0])
            t1 = t0 + (t1 - t0 + math.pi) % (2 * math.pi) - math.pi
            ang = t0 + t * (t1 - t0)
            pts.append(np.stack([centre[0] + r * np.cos(ang), centre[1] + r * np.sin(ang)], 1))
    p = np.concatenate(pts)
    w, h = grid.extent
    best = np.minimum.reduce([p[:, 0], w - p[:, 0], p[:, 1], h - p[:, 1]])
    for r, c in zip(*np.nonzero(grid.occupied)):
        dx = np.maximum(np.maximum(c * cs - p[:, 0], 0), p[:, 0] - (c + 1) * cs)
        dy = np.maximum(np.maximum(r * cs - p[:, 1], 0), p[:, 1] - (r + 1) * cs)
        best = np.minimum(best, np.hypot(dx, dy))
    return float(best.min())


def piece_lengths(path: ShortestPath) -> float:
    total = 0.0
    for (a, b), centre in zip(pairwise(path.points), path.arcs):
        if centre is None:
            total += math.dist(a, b)
        else:
            # the angle by atan2 of cross and dot: acos of a cosine near 1 loses half the
            # digits (a 1e-4 rad arc came out 3e-8 long off, over the rel 1e-9 checked)
            r = math.dist(centre, a)
            ua = (a[0] - centre[0], a[1] - centre[1])
            ub = (b[0] - centre[0], b[1] - centre[1])
            angle = abs(math.atan2(ua[0] * ub[1] - ua[1] * ub[0], ua[0] * ub[0] + ua[1] * ub[1]))
            total += r * angle
    return total


# -- hand-checked cases ----------------------------------------------------------------------------
def test_empty_map_is_the_straight_line_exactly():
    g = Grid.empty(8, 8)
    sp = shortest_path(g, (5.0, 5.0), (75.0, 35.0))
    assert sp.length == math.hypot(70.0, 30.0)
    assert sp.points == ((5.0, 5.0), (75.0, 35.0)) and sp.arcs == (None,)
    assert lower_bound(g, (5.0, 5.0), (5.0, 5.0)) == 0.0


def test_one_square_in_the_way_goes_round_its_corners():
    g = Grid.empty(5, 3).with_cells({(2, 1): True})          # cell [20, 30] x [10, 20]
    sp = shortest_path(g, (5.0, 15.0), (45.0, 15.0))
    assert sp.length == pytest.approx(2 * math.hypot(15.0, 5.0) + 10.0, rel=1e-15)
    assert sp.points[1:-1] in (((20.0, 10.0), (30.0, 10.0)), ((20.0, 20.0), (30.0, 20.0)))
    # seen diagonally the square only costs a detour round one corner
    sp = shortest_path(g, (5.0, 5.0), (45.0, 25.0))
    assert sp.length == pytest.approx(math.hypot(25.0, 5.0) + math.hypot(15.0, 15.0), rel=1e-15)
    # two optima of equal length, round either corner
    assert sp.points in (((5.0, 5.0), (30.0, 10.0), (45.0, 25.0)),
                         ((5.0, 5.0), (20.0, 20.0), (45.0, 25.0)))


def test_wall_with_a_gap_goes_through_the_gap():
    rows = ["...@...", ".......", "...@...", "...@...", "...@...", "...@...", "...@..."]
    g = Grid.from_rows(rows)                                 # col 3 blocked except row 5
    sp = shortest_path(g, (5.0, 5.0), (65.0, 5.0))
    assert sp.points == ((5.0, 5.0), (30.0, 50.0), (40.0, 50.0), (65.0, 5.0))
    assert sp.length == pytest.approx(2 * math.hypot(25.0, 45.0) + 10.0, rel=1e-15)


def test_a_diagonal_pinch_is_not_passable():
    # two blocked cells touching at a corner; the free cells meet only at that point
    g = Grid.from_rows(["@.", ".@"])
    assert shortest_path(g, (5.0, 5.0), (15.0, 15.0)) is None
    assert shortest_path(g, (5.0, 5.0), (15.0, 15.0), clearance=0.1) is None
    assert lower_bound(g, (5.0, 5.0), (15.0, 15.0)) == math.inf
    # a staircase wall whose steps touch at (30, 30); the way round is through the bottom
    g = Grid.from_rows(["...@..", "...@..", "...@..", "..@...", "..@...", "......"])
    sp = shortest_path(g, (25.0, 35.0), (35.0, 25.0))
    assert sp.points == ((25.0, 35.0), (20.0, 30.0), (20.0, 10.0), (30.0, 10.0), (35.0, 25.0))
    assert sp.length == pytest.approx(math.sqrt(50.0) + 30.0 + math.sqrt(250.0), rel=1e-15)
    # running along a grid line cannot switch sides at a pinch either
    g = Grid.from_rows(["@.", ".@"])
    assert shortest_path(g, (10.0, 0.0), (10.0, 20.0)) is None
    assert lower_bound(g, (10.0, 0.0), (10.0, 10.0)) == 10.0
    # a start on the pinch point itself lies on both sides
    assert lower_bound(g, (10.0, 10.0), (5.0, 5.0)) == lower_bound(g, (10.0, 10.0), (15.0, 15.0))


def test_grazing_a_convex_corner_and_running_along_walls_is_allowed():
    g = Grid.from_rows(["....", ".@@.", "...."])              # block [10, 30] x [10, 20]
    sp = shortest_path(g, (5.0, 15.0), (15.0, 5.0))           # touches the corner (10, 10)
    assert sp.points == ((5.0, 15.0), (15.0, 5.0)) and sp.length == math.hypot(10.0, 10.0)
    sp = shortest_path(g, (5.0, 20.0), (35.0, 20.0))          # along the block's top edge
    assert sp.points == ((5.0, 20.0), (35.0, 20.0)) and sp.length == 30.0
    # but not along x = 20, between the two blocked cells: round the block instead
    assert lower_bound(g, (20.0, 5.0), (20.0, 25.0)) == pytest.approx(
        2 * math.hypot(10.0, 5.0) + 10.0, rel=1e-15)


def test_the_map_boundary_can_be_followed_but_not_left():
    g = Grid.from_rows(["@.", ".."])
    assert lower_bound(g, (0.0, 0.0), (0.0, 10.0)) == 10.0      # along x = 0 below the block
    assert lower_bound(g, (0.0, 0.0), (0.0, 15.0)) == math.inf  # (0, 15) is on the block only
    assert lower_bound(g, (-1.0, 5.0), (5.0, 5.0)) == math.inf
    assert lower_bound(g, (0.0, 0.0), (5.0, 20.0)) == math.inf  # top edge of the block only
    sp = shortest_path(g, (0.0, 0.0), (15.0, 20.0))
    assert sp.points == ((0.0, 0.0), (10.0, 10.0), (15.0, 20.0))


def test_unreachable_or_blocked_ends_give_none():
    g = Grid.from_rows([".....", ".@@@.", ".@.@.", ".@@@.", "....."])
    assert shortest_path(g, (5.0, 5.0), (25.0, 25.0)) is None       # goal walled in
    assert shortest_path(g, (5.0, 5.0), (15.0, 15.0)) is None       # goal on a blocked cell
    assert lower_bound(g, (25.0, 25.0), (25.0, 25.0)) == 0.0        # inside the pocket is fine
    assert shortest_path(g, (5.0, 5.0), (25.0, 25.0), clearance=2.0) is None
    with pytest.raises(ValueError):
        shortest_path(g, (5.0, 5.0), (45.0, 45.0), clearance=-1.0)
    with pytest.raises(ValueError):
        shortest_path(g, (math.nan, 5.0), (45.0, 45.0))


def test_paper_map_reference_lower_bounds():
    lines = (MAPS / "paper_fig2.map").read_text().splitlines()
    header = dict(line.split(None, 1) for line in lines[:lines.index("map")])
    assert header["type"] == "octile" and header["height"] == "16" and header["width"] == "16"
    rows = lines[lines.index("map") + 1:][:16]
    occ = np.array([[ch == "@" for ch in row] for row in reversed(rows)])
    g = Grid(occ, cell_size=10.0)

    def centre(cell: int) -> tuple[float, float]:
        return ((cell % 16 + 0.5) * 10.0, (cell // 16 + 0.5) * 10.0)

    expected = {(0, 15): 190.29, (15, 255): 202.37, (240, 255): 170.74, (0, 240): 224.09}
    for (a, b), value in expected.items():
        assert lower_bound(g, centre(a), centre(b)) == pytest.approx(value, abs=0.005)
        assert lower_bound(g, centre(b), centre(a)) == pytest.approx(value, abs=0.005)


# -- clearance -------------------------------------------------------------------------------------
def test_clearance_on_an_empty_map_keeps_a_clear_straight_line():
    g = Grid.empty(10, 10)
    sp = shortest_path(g, (25.0, 25.0), (75.0, 65.0), clearance=5.0)
    assert sp.length == pytest.approx(math.hypot(50.0, 40.0), rel=1e-14)
    assert sp.arcs == (None,)
    assert shortest_path(g, (25.0, 25.0), (75.0, 65.0), clearance=25.0) is not None
    assert shortest_path(g, (25.0, 25.0), (75.0, 65.0), clearance=25.1) is None   # start too near


def test_clearance_round_one_square_is_tangent_arc_tangent():
    g = Grid.empty(5, 3).with_cells({(2, 1): True})
    r = 2.0
    sp = shortest_path(g, (5.0, 15.0), (45.0, 15.0), clearance=r)
    # from the start (15, 5) away from corner (20, 20): tangent of length sqrt(d^2 - r^2), then
    # an arc from the tangent point up to the top of the circle, then 10 along the top, mirrored
    d = math.hypot(15.0, 5.0)
    tangent_angle = math.pi + math.atan2(5.0, 15.0) - math.acos(r / d)
    expected = 2 * (math.sqrt(d * d - r * r) + r * (tangent_angle - math.pi / 2)) + 10.0
    assert sp.length == pytest.approx(expected, rel=1e-12)
    assert sp.length > lower_bound(g, (5.0, 15.0), (45.0, 15.0))
    assert [c for c in sp.arcs if c is not None] in ([(20.0, 20.0), (30.0, 20.0)],
                                                     [(20.0, 10.0), (30.0, 10.0)])
    assert piece_lengths(sp) == pytest.approx(sp.length, rel=1e-12)
    assert min_clearance(g, sp) >= r - 1e-6


def test_clearance_gap_of_exactly_two_radii_is_passable():
    g = Grid.from_rows([".....", ".....", "@@.@@", ".....", "....."])   # a door [20, 30] wide
    start, goal = (25.0, 15.0), (25.0, 35.0)
    assert lower_bound(g, start, goal, clearance=5.0) == pytest.approx(20.0, rel=1e-12)
    assert lower_bound(g, start, goal, clearance=5.001) == math.inf
    assert lower_bound(g, (5.0, 15.0), (45.0, 35.0), clearance=5.0) == pytest.approx(
        lower_bound(g, (5.0, 15.0), (45.0, 35.0), clearance=4.999), abs=0.01)


# -- properties ------------------------------------------------------------------------------------
@st.composite
def maps(draw, max_side: int = 8, cell_size: float = 10.0):
    w = draw(st.integers(1, max_side))
    h = draw(st.integers(1, max_side))
    cells = st.sampled_from([False, False, True])             # about a third blocked
    occ = np.array(draw(st.lists(cells, min_size=w * h, max_size=w * h))).reshape(h, w)
    g = Grid(occ, cell_size=cell_size)
    free = [(c, r) for r in range(h) for c in range(w) if g.is_free(c, r)]
    if not free:
        g = g.with_cells({(0, 0): False})
        free = [(0, 0)]
    cells = draw(st.lists(st.sampled_from(free), min_size=3, max_size=3))
    return g, cells


@settings(max_examples=60, deadline=None)
@given(maps())
def test_symmetric_triangle_and_between_euclid_and_a_grid_path(case):
    g, (a, b, c) = case
    pa, pb, pc = g.center(*a), g.center(*b), g.center(*c)
    ab = lower_bound(g, pa, pb)
    assert ab == pytest.approx(lower_bound(g, pb, pa), rel=1e-12)
    bfs = bfs_length(g, a, b)
    assert (ab == math.inf) == (bfs == math.inf)
    if ab < math.inf:
        assert math.dist(pa, pb) <= ab * (1 + 1e-12)
        assert ab <= bfs * (1 + 1e-12)
        bc = lower_bound(g, pb, pc)
        if bc < math.inf:
            assert lower_bound(g, pa, pc) <= (ab + bc) * (1 + 1e-12)


@settings(max_examples=25, deadline=None)
@given(maps(max_side=4, cell_size=1.0),
       st.lists(st.sampled_from([0.0, 0.25, 0.5, 1.0]), min_size=4, max_size=4))
def test_matches_brute_force_over_all_grid_vertices(case, offsets):
    """Only convex corners and bitangent edges are searched; every vertex is in the reference."""
    g, (a, b, _) = case
    start = (a[0] + offsets[0], a[1] + offsets[1])           # also points on edges and vertices
    goal = (b[0] + offsets[2], b[1] + offsets[3])
    mine = lower_bound(g, start, goal)
    ref = ref_length(g, start, goal)
    assert mine == pytest.approx(ref, rel=1e-12) or mine == ref == math.inf
    sp = shortest_path(g, start, goal)
    if sp is not None:
        exact = [(Fraction(x), Fraction(y)) for x, y in sp.points]
        assert all(ref_visible(g.occupied, p, q) for p, q in pairwise(exact))


@settings(max_examples=15, deadline=None)
@given(maps(max_side=4, cell_size=1.0))
def test_unrepresentable_floats_use_exact_big_integers(case):
    """0.1 has no small binary denominator: the object-array path must agree with the reference."""
    g, (a, b, _) = case
    start, goal = (a[0] + 0.1, a[1] + 0.7), (b[0] + 0.9, b[1] + 0.3)
    assert lower_bound(g, start, goal) == pytest.approx(ref_length(g, start, goal), rel=1e-12)


def test_cell_size_scales_the_length():
    rng = np.random.default_rng(7)
    occ = rng.random((12, 12)) < 0.3
    occ[0, 0] = occ[11, 11] = False
    ref = lower_bound(Grid(occ, cell_size=1.0), (0.5, 0.5), (11.5, 11.5))
    g = Grid(occ, cell_size=0.05)                     # centres are inexact floats here
    got = lower_bound(g, g.center(0, 0), g.center(11, 11))
    assert ref < math.inf and got == pytest.approx(ref * 0.05, rel=1e-12)


#: a map on which the length's check once lost half its digits to acos (see piece_lengths)
TINY_ARC = (Grid(np.array([[0, 0, 1, 0, 0], [1, 1, 0, 0, 0], [0, 0, 0, 0, 0], [0, 0, 0, 0, 0],
                           [1, 0, 1, 0, 0], [0, 0, 0, 0, 0]], dtype=bool), cell_size=10.0),
            [(1, 5), (2, 2), (0, 0)])


@settings(max_examples=30, deadline=None)
@given(maps(max_side=6), st.floats(0.5, 5.0))
@example(TINY_ARC, 1.5360816194759206)
def test_clearance_is_monotone_feasible_and_tends_to_clearance_zero(case, r):
    g, (a, b, _) = case
    pa, pb = g.center(*a), g.center(*b)
    zero = lower_bound(g, pa, pb)
    tiny = lower_bound(g, pa, pb, clearance=1e-5)            # 1e-6 cell: the tangent graph
    assert tiny == pytest.approx(zero, rel=1e-5) or tiny == zero == math.inf
    small = lower_bound(g, pa, pb, clearance=r / 2)
    big = shortest_path(g, pa, pb, clearance=r)
    assert zero <= small * (1 + 1e-12)
    assert small <= (math.inf if big is None else big.length * (1 + 1e-12))
    assert small <= bfs_length(g, a, b) * (1 + 1e-12)    # cell-centre paths keep 5 = half a cell
    assert lower_bound(g, pb, pa, clearance=r / 2) == pytest.approx(small, rel=1e-9)
    if big is not None:
        assert min_clearance(g, big) >= r - 1e-6
        assert piece_lengths(big) == pytest.approx(big.length, rel=1e-9)


def test_random_64_map_path_is_visible_and_between_bounds():
    rng = np.random.default_rng(0)
    occ = rng.random((64, 64)) < 0.25
    occ[0, 0] = occ[63, 63] = False
    g = Grid(occ)
    sp = shortest_path(g, g.center(0, 0), g.center(63, 63))
    assert sp is not None
    assert math.dist(sp.points[0], sp.points[-1]) < sp.length < bfs_length(g, (0, 0), (63, 63))
    exact = [(Fraction(x) / 10, Fraction(y) / 10) for x, y in sp.points]
    assert all(ref_visible(g.occupied, p, q) for p, q in pairwise(exact))


# -- the seed's search in a tube round the bound's path ---------------------------------------
def test_a_tube_is_the_cells_within_its_margin_of_the_polyline():
    occ = np.zeros((30, 40), dtype=bool)
    occ[10, 10] = True
    (c0, r0), window = tube(occ, np.array([[5.5, 5.5], [20.5, 5.5]]), 3)
    assert (c0, r0) == (2, 2) and window.shape == (7, 22)          # cells 2..23, rows 2..8
    assert not window.any()                                        # all within 3 of the line
    (c0, r0), window = tube(occ, np.array([[5.5, 5.5], [15.5, 15.5]]), 2)
    assert (c0, r0) == (3, 3) and window.shape == (15, 15)
    rows, cols = np.nonzero(~window)
    # free exactly where a cell of the diagonal is within 2 (Chebyshev): |row - col| <= 4
    off = np.abs((rows + r0) - (cols + c0))
    assert off.max() == 4 and len(rows) == (~window).sum()
    r, c = np.indices(window.shape)
    inside = (np.abs((r + r0) - (c + c0)) <= 4) & ~occ[r0:r0 + 15, c0:c0 + 15]
    assert np.array_equal(~window, inside)
    assert window[10 - r0, 10 - c0]                                # the map's own obstacle
    assert window[0, 14] and not window[0, 0]
    # a margin past the map is the whole map: None (searched once), in arrays of the map's
    # size (a clearance of 6000 cells padded them by 24,000 cells a side: 1.2 GB)
    assert tube(occ, np.array([[5.5, 5.5], [15.5, 15.5]]), 10**9) is None
    assert tube(occ, np.array([[0.5, 0.5], [0.5, 0.5]]), 10**9 // 4) is None
    (c0, r0), window = tube(occ, np.array([[0.5, 0.5], [0.5, 0.5]]), 30)   # all but a corner
    assert (c0, r0) == (0, 0) and window.shape == (30, 31) and not window[:, 30].any()


def test_a_wide_tube_holds_every_cell_within_its_margin():
    """With a wide margin every k-th cell of the path is painted, its box widened by k: the
    tube may be wider, never narrower, than the cells within the margin of the polyline."""
    rng = np.random.default_rng(3)
    occ = np.zeros((300, 260), dtype=bool)
    pts = np.cumsum(rng.normal(0.0, 9.0, (40, 2)), axis=0) + [130.0, 150.0]
    pts = np.clip(pts, 0.5, [259.5, 299.5])
    margin = 40
    (c0, r0), window = tube(occ, pts, margin)
    seg = np.diff(pts, axis=0)
    fine = np.vstack([pts[i] + np.linspace(0, 1, 200)[:, None] * seg[i] for i in range(len(seg))])
    cells = np.unique(np.floor(fine).astype(int), axis=0)
    r, c = np.indices(window.shape)
    exact = np.zeros(window.shape, dtype=bool)
    for x, y in cells:
        exact |= (np.abs(c + c0 - x) <= margin) & (np.abs(r + r0 - y) <= margin)
    assert (~window)[exact].all()                       # every cell within the margin is in
    assert (~window).sum() <= 1.6 * exact.sum()         # and not much more


def _conservative(ws, start, goal, radius, near=None):
    return run(conservative_path(ws, start, goal, radius, near))


def test_the_seed_search_in_the_tube_finds_the_whole_maps_path():
    grid = Grid.from_rows((Path(__file__).parents[2] / "maps" / "cluttered64.map"
                           ).read_text().splitlines()[4:])
    ws = Workspace(grid.occupied)
    start, goal = (0.5, 0.5), (60.5, 57.5)
    bound = shortest_path(grid, (5.0, 5.0), (605.0, 575.0))
    near = np.array(bound.points) / 10.0
    whole = _conservative(ws, start, goal, 0.3)
    inside = _conservative(ws, start, goal, 0.3, near)
    assert inside.length == pytest.approx(whole.length, rel=1e-12)
    assert np.allclose(inside.points, whole.points, atol=1e-9)


def test_a_tube_with_no_route_falls_back_to_the_whole_map():
    """The route must leave the tube (here: a tube along a wall's far side): the whole map
    is searched and its path returned."""
    occ = np.zeros((60, 60), dtype=bool)
    occ[30, :50] = True                                    # a wall with its gap at the right
    ws = Workspace(occ)
    start, goal = (5.5, 5.5), (5.5, 55.5)
    decoy = np.array([[5.5, 5.5], [5.5, 29.0]])            # ends at the wall
    whole = _conservative(ws, start, goal, 0.3)
    fallback = _conservative(ws, start, goal, 0.3, decoy)
    assert whole is not None and fallback.length == whole.length
    assert fallback.points == whole.points


# -- a search too long for its budget -----------------------------------------------------------
def _cluttered() -> tuple[Workspace, tuple[float, float], tuple[float, float]]:
    occ = np.random.default_rng(2).random((100, 100)) < 0.1
    occ[0, 0] = occ[-1, -1] = False
    return Workspace(occ), (0.5, 0.5), (99.5, 99.5)


def test_a_bound_whose_search_runs_past_its_budget_is_the_least_f_it_reached(monkeypatch):
    """The exact search takes 8,343 nodes here; at 6,000 weighted A* gets there first, and
    the bound is the exact search's open list's least f then, below the shortest length; the
    path is weighted A*'s: a true path, visible leg by leg, within the weight of the shortest;
    ``exact`` is False and the kind says why."""
    from bgtui.core.geometry import shortest

    ws, s, t = _cluttered()
    exact = run(shortest.lower_bound_path(ws, s, t, 0.0))
    assert exact.exact and exact.proven is None and exact.lower_bound == exact.length
    monkeypatch.setattr(shortest, "SEARCH_NODES", 6000)
    got = run(shortest.lower_bound_path(ws, s, t, 0.0))
    assert not got.exact
    assert got.kind == ("a bound from the search for the exact shortest path, stopped after "
                        "6,000 nodes (the least f on its open list)")
    assert exact.length * (1 - 1e-2) < got.lower_bound == got.proven < exact.length
    assert got.proven >= got.length / shortest.PATH_WEIGHTS[0]      # the better of the two
    assert exact.length <= got.length <= shortest.PATH_WEIGHTS[0] * exact.length
    pts = [(Fraction(x), Fraction(y)) for x, y in got.points]
    assert all(ref_visible(ws.occ, p, q) for p, q in pairwise(pts))
    assert got.points[0] == s and got.points[-1] == t
    grid = Grid(ws.occ, cell_size=10.0)
    assert lower_bound(grid, (5.0, 5.0), (995.0, 995.0)) == pytest.approx(got.proven * 10)


def test_early_on_the_weighted_paths_length_over_its_weight_is_the_better_bound(monkeypatch):
    """After 3 nodes the least f is barely more than the straight line; weighted A*'s path
    over its weight (1.001) is a bound too (it is at most that factor above the shortest),
    and here the better one."""
    from bgtui.core.geometry import polyanya, shortest

    ws, s, t = _cluttered()
    exact = run(shortest.lower_bound_path(ws, s, t, 0.0))
    monkeypatch.setattr(shortest, "SEARCH_NODES", 3)
    got = run(shortest.lower_bound_path(ws, s, t, 0.0))
    assert got.kind.endswith("stopped after 3 nodes (then weighted A*'s path, at most 1.001 "
                             "times the shortest: its length over 1.001)")
    assert got.proven == got.length / 1.001 * polyanya.ROUNDING < exact.length
    assert got.proven > math.dist(s, t) * 1.0005


def test_when_every_weight_runs_away_the_exact_search_goes_on_to_its_end(monkeypatch):
    """With LADDER_NODES 1 no weighted search gets anywhere (as in a maze scattered with
    cells, where even a weight of 2 took 5.6 million nodes against the exact search's
    632,000): the exact search, paused at SEARCH_NODES, goes on, and its path and bound are
    the exact ones."""
    from bgtui.core.geometry import shortest

    ws, s, t = _cluttered()
    exact = run(shortest.lower_bound_path(ws, s, t, 0.0))
    monkeypatch.setattr(shortest, "SEARCH_NODES", 100)
    monkeypatch.setattr(shortest, "LADDER_NODES", 1)
    got = run(shortest.lower_bound_path(ws, s, t, 0.0))
    assert got == exact and got.exact and got.kind == "exact shortest path"
    seed = run(shortest._path(ws.mesh(), s, t, "exact shortest path", True))
    assert seed == exact


@pytest.mark.parametrize("rung", [1, 3])
def test_closing_the_bound_mid_ladder_closes_the_paused_search_and_the_weighted_one(
        monkeypatch, rung):
    """Escape or Ctrl+C while weighted A* runs, on its first rung or a later one: the bound's
    generator closes at once, and so do the exact search waiting at its pause and the weighted
    search it was driving (each holds an open list); none is left suspended."""
    from bgtui.core.geometry import polyanya, shortest

    ws, s, t = _cluttered()
    monkeypatch.setattr(shortest, "SEARCH_NODES", 100)
    monkeypatch.setattr(shortest, "LADDER_NODES", 5000)
    monkeypatch.setattr(shortest, "PATH_WEIGHTS", (1.0, 1.0, 1.0))     # each rung runs away
    made = []
    real = polyanya.search

    def search(*args, **kwargs):
        gen = real(*args, tick=50, **kwargs)
        made.append((kwargs.get("weight"), gen))
        return gen

    monkeypatch.setattr(polyanya, "search", search)
    steps = shortest.lower_bound_path(ws, s, t, 0.0)
    ticks = 0
    for _ in steps:
        ticks += 1
        if len([w for w, _ in made if w is not None]) == rung and ticks % 7 == 0:
            break
    running = [gen for _, gen in made if gen.gi_frame is not None]
    assert len(running) == 2                       # the paused exact search and one rung
    steps.close()
    assert all(gen.gi_frame is None for _, gen in made)


def test_a_seed_search_past_its_budget_still_keeps_its_clearance(monkeypatch):
    from bgtui.core.geometry import shortest

    ws, s, t = _cluttered()
    monkeypatch.setattr(shortest, "SEARCH_NODES", 50)
    near = np.array(run(shortest.lower_bound_path(ws, s, t, 0.0)).points)
    got = _conservative(ws, s, t, 0.05, near)
    assert got is not None and not got.exact and "weighted A*" in got.kind
    assert min_clearance(Grid(ws.occ, cell_size=1.0), got) >= 0.05 - 1e-9
    monkeypatch.undo()
    full = _conservative(ws, s, t, 0.05, near)
    assert full.exact is False and "weighted" not in full.kind
    assert full.length <= got.length * (1 + 1e-12)
