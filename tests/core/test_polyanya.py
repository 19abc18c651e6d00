"""Polyanya on the rectangle mesh: exactly the shortest any-angle path, as the brute force over
every pair of grid vertices says, on random maps, with start and goal anywhere in free space."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bgtui.core.geometry.mesh import build_mesh
from bgtui.core.geometry.polyanya import search, shortest_path
from bgtui.core.model.grid import Grid
from test_shortest import ref_length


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
