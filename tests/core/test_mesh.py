"""The rectangle mesh: it covers exactly the free cells, its edges agree on both sides, and its
components are the free space's connected pieces (closed squares: a pinch joins nothing)."""

from collections import deque

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from bgtui.core.geometry.mesh import build_mesh, components

grids = st.tuples(st.integers(1, 14), st.integers(1, 14)).flatmap(
    lambda hw: arrays(bool, hw, elements=st.booleans()))


def reference_components(free: np.ndarray) -> np.ndarray:
    """4-neighbour labels of free cells by breadth-first search (-1 for blocked)."""
    h, w = free.shape
    lab = np.full((h, w), -1)
    n = 0
    for r0 in range(h):
        for c0 in range(w):
            if not free[r0, c0] or lab[r0, c0] >= 0:
                continue
            lab[r0, c0] = n
            todo = deque([(r0, c0)])
            while todo:
                r, c = todo.popleft()
                for rr, cc in ((r + 1, c), (r - 1, c), (r, c + 1), (r, c - 1)):
                    if 0 <= rr < h and 0 <= cc < w and free[rr, cc] and lab[rr, cc] < 0:
                        lab[rr, cc] = n
                        todo.append((rr, cc))
            n += 1
    return lab


@settings(max_examples=150, deadline=None)
@given(grids)
def test_rectangles_tile_exactly_the_free_cells(free):
    mesh = build_mesh(free)
    cover = np.zeros(free.shape, dtype=int)
    for k in range(mesh.size):
        cover[mesh.y0[k]:mesh.y1[k], mesh.x0[k]:mesh.x1[k]] += 1
    assert np.array_equal(cover, free.astype(int))


@settings(max_examples=150, deadline=None)
@given(grids)
def test_left_and_right_sides_are_walls_and_shared_edges_match(free):
    mesh = build_mesh(free)
    h, w = free.shape
    for k in range(mesh.size):
        rows = slice(mesh.y0[k], mesh.y1[k])
        if mesh.x0[k] > 0:
            assert not free[rows, mesh.x0[k] - 1].any()
        if mesh.x1[k] < w:
            assert not free[rows, mesh.x1[k]].any()
        for a, b, nb in mesh.bottom[k]:
            assert (a, b, k) in mesh.top[nb]
            assert mesh.y1[nb] == mesh.y0[k]
            lo, hi = max(mesh.x0[k], mesh.x0[nb]), min(mesh.x1[k], mesh.x1[nb])
            assert (a, b) == (lo, hi) and a < b
        # every free cell under the bottom side is in a listed neighbour
        if mesh.y0[k] > 0:
            under = free[mesh.y0[k] - 1, mesh.x0[k]:mesh.x1[k]]
            listed = np.zeros(mesh.x1[k] - mesh.x0[k], dtype=bool)
            for a, b, _ in mesh.bottom[k]:
                listed[a - mesh.x0[k]:b - mesh.x0[k]] = True
            assert np.array_equal(under, listed)


@settings(max_examples=150, deadline=None)
@given(grids)
def test_components_are_the_four_neighbour_pieces(free):
    mesh = build_mesh(free)
    label = components(mesh)
    ref = reference_components(free)
    # the same partition: a bijection between mesh labels and reference labels
    pairs = set()
    for k in range(mesh.size):
        for r in range(mesh.y0[k], mesh.y1[k]):
            for c in range(mesh.x0[k], mesh.x1[k]):
                pairs.add((label[k], int(ref[r, c])))
    mesh_ids = {a for a, _ in pairs}
    ref_ids = {b for _, b in pairs}
    assert len(pairs) == len(mesh_ids) == len(ref_ids)


def test_a_pinch_vertex_is_flagged_and_joins_nothing():
    free = np.array([[True, False], [False, True]])       # rows from the bottom
    mesh = build_mesh(free)
    assert mesh.pinch[1, 1] and not mesh.pinch[0, 0]
    assert mesh.corner[1, 1] and mesh.corner[0, 0]       # the map border is obstacle too
    label = components(mesh)
    assert len(set(label)) == 2


def test_points_on_lines_belong_to_every_rectangle_they_touch():
    free = np.array([[True, True, True], [True, False, True]])
    mesh = build_mesh(free)
    below = mesh.rects_at(0.5, 0.5)
    assert len(below) == 1
    on_line = mesh.rects_at(0.5, 1.0)                    # between row 0's run and row 1's
    assert set(below) <= set(on_line) and len(on_line) == 2
    assert mesh.rects_at(1.5, 1.5) == []                 # inside the blocked cell
    assert mesh.rects_at(3.5, 0.5) == []                 # outside the map
    assert len(mesh.rects_at(1.0, 1.5)) == 1             # on the blocked cell's wall


def test_a_stretched_lattice_keeps_its_coordinates():
    free = np.ones((2, 3), dtype=bool)
    mesh = build_mesh(free, xs=np.array([0.0, 0.2, 1.8, 2.0]), ys=np.array([0.0, 0.5, 3.0]))
    assert mesh.size == 1 and mesh.xs == [0.0, 0.2, 1.8, 2.0]
    assert mesh.rects_at(1.9, 2.9) == [0]


@settings(max_examples=100, deadline=None)
@given(grids, st.integers(1, 40))
def test_a_mesh_built_in_bands_is_the_one_pass_mesh(free, band_cells):
    """The whole-lattice passes go a band of rows at a time (a 4000 x 4000 lattice took a
    0.22 s step): bands of any size, down to part of one row, give the same mesh."""
    from bgtui.core.geometry import mesh as mesh_module

    whole = build_mesh(free)
    saved = mesh_module.BAND_CELLS
    mesh_module.BAND_CELLS = band_cells
    try:
        banded = build_mesh(free)
    finally:
        mesh_module.BAND_CELLS = saved
    for name in ("xs", "ys", "x0", "x1", "y0", "y1", "bottom", "top"):
        assert getattr(banded, name) == getattr(whole, name), name
    for name in ("corner", "pinch", "run_key", "run_end", "run_rect"):
        assert np.array_equal(getattr(banded, name), getattr(whole, name)), name
