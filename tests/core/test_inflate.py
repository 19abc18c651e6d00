"""Obstacles grown by a robot's radius: the relaxed lattice leaves the robot at least the room it
has (its shortest path is a lower bound), the conservative one at most (its paths keep the
clearance), and the exact tangent graph lies between them."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bgtui.core.geometry import inflate, shortest, tangent
from bgtui.core.geometry.mesh import build_mesh
from bgtui.core.geometry.obstacles import Obstacles
from bgtui.core.geometry.polyanya import shortest_path
from bgtui.core.geometry.workspace import Workspace


@st.composite
def rooms(draw):
    w, h = draw(st.integers(4, 10)), draw(st.integers(4, 10))
    occ = np.array(draw(st.lists(st.booleans(), min_size=w * h, max_size=w * h))).reshape(h, w)
    occ &= np.array(draw(st.lists(st.booleans(), min_size=w * h, max_size=w * h))).reshape(h, w)
    radius = draw(st.sampled_from([0.05, 0.2, 0.35, 0.49, 0.8, 1.3]))
    return occ, radius


def _cell_of(lat: inflate.Lattice, p: np.ndarray) -> tuple[int, int]:
    return (int(np.searchsorted(lat.xs, p[0]) - 1), int(np.searchsorted(lat.ys, p[1]) - 1))


@settings(max_examples=80, deadline=None)
@given(rooms(), st.integers(0, 2**31))
def test_relaxed_cells_hold_every_admissible_point_and_conservative_ones_only_those(room, seed):
    occ, r = room
    h, w = occ.shape
    rng = np.random.default_rng(seed)
    pts = rng.uniform([0, 0], [w, h], (400, 2))
    d = Obstacles(occ).distance(pts)[0]
    relaxed, cons = inflate.relaxed(occ, r), inflate.conservative(occ, r)
    for p, dist in zip(pts, d):
        for lat, want in ((relaxed, dist > r), (cons, None)):
            i, j = _cell_of(lat, p)
            inside = 0 <= i < lat.free.shape[1] and 0 <= j < lat.free.shape[0]
            free = inside and bool(lat.free[j, i])
            if want is not None and want:
                assert free, (p, dist)          # room the robot has is never taken away
            if lat is cons and free:
                assert dist >= r - 1e-9          # and the conservative room it surely has


@settings(max_examples=40, deadline=None)
@given(rooms(), st.data())
def test_relaxed_bound_exact_and_conservative_lengths_are_ordered(room, data):
    occ, r = room
    h, w = occ.shape
    ob = Obstacles(occ)
    centres = np.array([(c + 0.5, q + 0.5) for q in range(h) for c in range(w)])
    ok = centres[ob.distance(centres)[0] > r + 1e-6]
    if len(ok) < 2:
        return
    i = data.draw(st.integers(0, len(ok) - 1))
    j = data.draw(st.integers(0, len(ok) - 1))
    s, t = tuple(ok[i]), tuple(ok[j])
    if s == t:
        return
    lo = shortest_path(build_mesh(inflate.relaxed(occ, r).free, inflate.relaxed(occ, r).xs,
                                  inflate.relaxed(occ, r).ys), s, t)
    exact = tangent.shortest_clearance(occ, s, t, r)
    cons_lat = inflate.conservative(occ, r)
    hi = shortest_path(build_mesh(cons_lat.free, cons_lat.xs, cons_lat.ys), s, t)
    if exact is None:
        assert hi is None                      # what the disk cannot pass, squares cannot
        return
    assert lo is not None
    assert lo.length <= exact[0] + 1e-7
    if hi is not None:
        assert exact[0] <= hi.length + 1e-7
        # the conservative path keeps the clearance at every point
        pts = np.array(hi.points)
        seg = np.concatenate([a + np.linspace(0, 1, 50)[:, None] * (b - a)
                              for a, b in zip(pts, pts[1:])])
        assert ob.distance(seg)[0].min() >= r - 1e-9


def test_the_relaxation_is_tight_round_one_square():
    occ = np.zeros((9, 9), dtype=bool)
    occ[4, 4] = True
    s, t = (1.5, 4.5), (7.5, 4.5)
    for r in (0.3, 1.0, 1.4):
        exact = tangent.shortest_clearance(occ, s, t, r)[0]
        lat = inflate.relaxed(occ, r)
        lo = shortest_path(build_mesh(lat.free, lat.xs, lat.ys), s, t).length
        assert exact - 0.05 * r <= lo <= exact + 1e-9   # within ~0.04 R per quarter turn


def test_big_maps_trade_resolution_for_size_and_say_so():
    occ = np.zeros((1000, 1000), dtype=bool)
    occ[500, 100:900] = True
    lat = inflate.relaxed(occ, 3.3, budget=10_000_000)   # the full staircase needs 25M cells
    assert lat.free.size <= 10_000_000
    assert lat.kind.endswith("rounded down to 1/3 cell")
    small = inflate.relaxed(occ, 0.2, budget=10_000_000)
    assert small.kind == "square inscribed in the robot's disk"
    assert small.free.size <= 10_000_000
    fine = inflate.relaxed(occ[:100, :100], 0.2, budget=10_000_000)
    assert fine.kind == "staircase inscribed in the robot's disk"


def test_the_workspace_bound_switches_to_the_relaxation_on_many_corners():
    rng = np.random.default_rng(1)
    occ = rng.random((80, 80)) < 0.35
    occ[0:3, 0:3] = occ[-3:, -3:] = False
    ws = Workspace(occ)
    assert ws.corner_count() > shortest.EXACT_CORNERS
    got = shortest.run(shortest.lower_bound_path(ws, (1.5, 1.5), (78.5, 78.5), 0.3))
    if got is not None:
        assert not got.exact and "staircase" in got.kind
    assert math.isfinite(got.length) if got is not None else True
    small = Workspace(np.zeros((5, 5), dtype=bool))
    exact = shortest.run(shortest.lower_bound_path(small, (0.5, 0.5), (4.5, 4.5), 0.3))
    assert exact.exact and exact.length == pytest.approx(math.hypot(4, 4))


def test_a_cone_through_collinear_corners_keeps_the_vertex_to_turn_at():
    """Found by the property test above: on this room's relaxed lattice the corners of a
    45-degree staircase are collinear, the cone from one passed exactly through the next, and
    rounding cut the interval just short of that vertex, so the path could not turn there and
    Polyanya said no path, although the exact one (13.404) exists."""
    occ = np.array([[0, 0, 0, 0, 0, 0, 1, 0], [1, 0, 1, 1, 0, 1, 0, 0],
                    [0, 0, 1, 0, 1, 1, 1, 1], [0, 0, 0, 0, 0, 0, 1, 0],
                    [0, 0, 0, 1, 0, 1, 0, 0], [0, 0, 0, 0, 1, 0, 0, 0],
                    [0, 0, 0, 0, 0, 1, 0, 0], [0, 0, 0, 0, 0, 0, 0, 0],
                    [0, 0, 0, 0, 0, 0, 0, 0]], dtype=bool)
    lat = inflate.relaxed(occ, 0.2)
    lo = shortest_path(build_mesh(lat.free, lat.xs, lat.ys), (7.5, 3.5), (0.5, 0.5))
    exact = tangent.shortest_clearance(occ, (7.5, 3.5), (0.5, 0.5), 0.2)
    assert lo is not None and exact is not None
    assert exact[0] - 0.05 < lo.length <= exact[0] + 1e-7


@pytest.mark.parametrize("shape, radius", [((1, 6), 0.53), ((2, 1), 0.9999), ((2, 8), 1.0),
                                           ((1, 1), 0.6)])
def test_a_growth_past_half_the_map_leaves_a_lattice_of_no_cells(shape, radius):
    """A strip one cell high with the seed's radius of 0.53 cell (a robot of 0.49 and the
    margin): the lattice had rows but no lines, and the mesh built of it raised (an
    internal error on `--clearance 4.9` over a 6 x 1 map of 10-unit cells)."""
    occ = np.zeros(shape, dtype=bool)
    for grow in (inflate.conservative, inflate.relaxed):
        lat = grow(occ, radius)
        assert lat.free.shape == (len(lat.ys) - 1, len(lat.xs) - 1) == (0, 0)
        build_mesh(lat.free, lat.xs, lat.ys)


def test_a_robot_as_wide_as_a_strip_nearly_plans_along_its_middle():
    from bgtui.core.engine import Planner
    from bgtui.core.model.config import PlanConfig
    from bgtui.core.model.grid import Grid
    from bgtui.core.model.problem import Problem

    strip = Grid.from_rows(["......"], cell_size=10.0)
    for clearance in (4.7, 4.9, 4.999):
        r = Planner(Problem(strip, (0, 0), (5, 0)),
                    PlanConfig.for_algorithm("bgtui", seed=0, clearance=clearance)).run_to_end()
        assert r.feasible and r.length == pytest.approx(50.0, abs=1e-9)
