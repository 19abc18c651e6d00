"""Polyanya on the rectangle mesh: exactly the shortest any-angle path, as the brute force over
every pair of grid vertices says, on random maps, with start and goal anywhere in free space."""

import math
from fractions import Fraction
from itertools import pairwise

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bgtui.core.geometry.mesh import build_mesh
from bgtui.core.geometry.polyanya import Unfinished, search, shortest_path, until_pause
from bgtui.core.model.grid import Grid
from bgtui.core.steps import finish
from test_shortest import ref_length, ref_visible


@st.composite
def scenes(draw):
    w, h = draw(st.integers(2, 9)), draw(st.integers(2, 9))
    occ = np.array(draw(st.lists(st.booleans(), min_size=w * h, max_size=w * h))).reshape(h, w)
    free = np.argwhere(~occ)
    if len(free) < 2:
        occ[:] = False
        free = np.argwhere(~occ)
    i, j = draw(st.tuples(st.integers(0, len(free) - 1), st.integers(0, len(free) - 1)))

    def point(rc):
        r, c = rc
        mode = draw(st.integers(0, 3))
        fx = draw(st.sampled_from([0.0, 0.25, 0.5, 0.75, 1.0])) if mode else 0.5
        fy = draw(st.sampled_from([0.0, 0.25, 0.5, 0.75, 1.0])) if mode else 0.5
        return (c + fx, r + fy)

    return occ, point(free[i]), point(free[j])


@settings(max_examples=150, deadline=None)
@given(scenes())
def test_length_equals_the_brute_force_shortest_path(scene):
    occ, s, t = scene
    grid = Grid(occ, cell_size=1.0)
    ref = ref_length(grid, s, t)
    got = shortest_path(build_mesh(~occ), s, t)
    if math.isinf(ref):
        assert got is None
    else:
        assert got is not None and got.length == pytest.approx(ref, rel=1e-9, abs=1e-9)
        pts = np.array(got.points)
        assert tuple(pts[0]) == s and tuple(pts[-1]) == t
        assert got.length == pytest.approx(np.hypot(*np.diff(pts, axis=0).T).sum(), rel=1e-12)


def test_the_search_is_a_generator_that_can_be_stopped():
    occ = np.zeros((61, 40), dtype=bool)
    occ[1::2, :] = True                       # a serpentine: walls with alternating gaps
    occ[1::4, -1] = False
    occ[3::4, 0] = False
    mesh = build_mesh(~occ)
    gen = search(mesh, (0.5, 0.5), (0.5, 60.5), tick=10)
    ticks = []
    for tick in gen:
        ticks.append(tick)
        if len(ticks) == 2:
            break
    gen.close()                                  # stopping early is allowed
    assert ticks == [10, 20]


def test_start_and_goal_in_one_rectangle_is_the_straight_line():
    mesh = build_mesh(np.ones((3, 5), dtype=bool))
    got = shortest_path(mesh, (0.2, 0.3), (4.9, 2.8))
    assert got.points == ((0.2, 0.3), (4.9, 2.8)) and got.expanded == 0


def test_a_blocked_or_outside_end_has_no_path():
    free = np.ones((3, 3), dtype=bool)
    free[1, 1] = False
    mesh = build_mesh(free)
    assert shortest_path(mesh, (1.5, 1.5), (0.5, 0.5)) is None
    assert shortest_path(mesh, (-0.5, 0.5), (0.5, 0.5)) is None


# -- a pause after so many nodes, and weighted A* ------------------------------------------------
@settings(max_examples=120, deadline=None)
@given(scenes(), st.integers(1, 12), st.sampled_from([1.0, 1.01, 1.5, 3.0]))
def test_a_paused_search_bounds_the_shortest_length_and_a_weighted_one_is_within_its_factor(
        scene, pause, weight):
    occ, s, t = scene
    ref = ref_length(Grid(occ, cell_size=1.0), s, t)
    mesh = build_mesh(~occ)
    gen = search(mesh, s, t, pause=pause, weight=weight)
    paused = finish(until_pause(gen))
    if isinstance(paused, Unfinished):
        assert paused.expanded == pause
        assert paused.bound <= ref                  # inf when there is no path
        assert math.dist(s, t) / weight * (1 - 1e-9) <= paused.bound
        rest = finish(until_pause(gen))             # driven on, it goes on to its end
    else:
        rest = paused
    got = finish(search(mesh, s, t, weight=weight))
    assert rest == got
    if math.isinf(ref):
        assert got is None
        return
    assert ref * (1 - 1e-12) <= got.length <= weight * ref * (1 + 1e-12)
    exact = [(Fraction(x), Fraction(y)) for x, y in got.points]
    assert all(ref_visible(occ, p, q) for p, q in pairwise(exact))
    assert got.points[0] == s and got.points[-1] == t


def _clutter(side: int, share: float, seed: int) -> np.ndarray:
    occ = np.random.default_rng(seed).random((side, side)) < share
    occ[0, 0] = occ[-1, -1] = False
    return occ


def test_on_a_cluttered_map_the_bound_at_a_pause_is_close_and_below():
    """Scattered single cells: every corner near the line to the goal is a root whose cone
    goes on row by row, so the exact search is long; paused halfway its open list's least f
    is within 0.2 % of the length, and below it; weighted A* is quick and within its factor."""
    occ = _clutter(100, 0.1, 2)
    mesh = build_mesh(~occ)
    s, t = (0.5, 0.5), (99.5, 99.5)
    exact = shortest_path(mesh, s, t)
    assert exact.expanded > 5000                      # a long search, for 100 x 100 cells
    gen = search(mesh, s, t, pause=exact.expanded // 2)
    half = finish(until_pause(gen))
    assert isinstance(half, Unfinished) and half.expanded == exact.expanded // 2
    assert exact.length * (1 - 2e-3) < half.bound <= exact.length * (1 - 1e-12)
    assert finish(until_pause(gen)) == exact          # and then on to the same end
    quick = finish(search(mesh, s, t, weight=1.01))
    assert quick.expanded < exact.expanded / 10
    assert exact.length <= quick.length <= 1.01 * exact.length


@pytest.mark.parametrize("kwargs", [{"weight": 0.99}, {"weight": math.nan},
                                    {"weight": math.inf}, {"pause": 0}])
def test_a_weight_below_one_or_a_pause_before_any_node_is_refused(kwargs):
    mesh = build_mesh(np.ones((3, 3), dtype=bool))
    with pytest.raises(ValueError):
        finish(search(mesh, (0.5, 0.5), (2.5, 2.5), **kwargs))
