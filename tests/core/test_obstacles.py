"""Obstacles.distance: the exact distance to the closed occupied squares and the border, against
brute force over every square, on random maps (sparse ones send the row scan far)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bgtui.core.geometry import obstacles
from bgtui.core.geometry.obstacles import Obstacles


def brute(occ: np.ndarray, cs: float, pts: np.ndarray) -> np.ndarray:
    """min over the border and every occupied square [c cs, (c+1) cs] x [r cs, (r+1) cs]."""
    h, w = occ.shape
    x, y = pts[:, 0:1], pts[:, 1:2]
    border = np.minimum(np.minimum(x, w * cs - x), np.minimum(y, h * cs - y))[:, 0]
    rows, cols = np.nonzero(occ)
    if not len(rows):
        return np.maximum(border, 0.0)
    dx = np.maximum(np.maximum(cols * cs - x, x - (cols + 1) * cs), 0.0)
    dy = np.maximum(np.maximum(rows * cs - y, y - (rows + 1) * cs), 0.0)
    return np.maximum(np.minimum(border, np.hypot(dx, dy).min(axis=1)), 0.0)


@st.composite
def maps(draw):
    h = draw(st.integers(1, 70))
    w = draw(st.integers(1, 70))
    density = draw(st.sampled_from([0.0, 0.002, 0.02, 0.2, 0.6]))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    occ = rng.random((h, w)) < density
    cs = draw(st.sampled_from([1.0, 0.05, 10.0]))
    pts = rng.random((draw(st.integers(1, 60)), 2)) * [w * cs, h * cs]
    return occ, cs, pts


@settings(max_examples=150, deadline=None)
@given(maps())
def test_distance_is_the_brute_force_distance(case):
    occ, cs, pts = case
    d, col, row = Obstacles(occ, cs).distance(pts)
    np.testing.assert_allclose(d, brute(occ, cs, pts), rtol=0, atol=1e-9 * cs)
    sq = col >= 0                        # the square named realises the distance
    if sq.any():
        dx = np.maximum(np.maximum(col[sq] * cs - pts[sq, 0], pts[sq, 0] - (col[sq] + 1) * cs),
                        0.0)
        dy = np.maximum(np.maximum(row[sq] * cs - pts[sq, 1], pts[sq, 1] - (row[sq] + 1) * cs),
                        0.0)
        assert occ[row[sq], col[sq]].all()
        np.testing.assert_allclose(np.hypot(dx, dy), d[sq], rtol=0, atol=1e-9 * cs)


@settings(max_examples=80, deadline=None)
@given(maps(), st.sampled_from([0.5, 1.0, 3.0, 20.0]))
def test_a_cap_keeps_every_distance_below_it_exact(case, cap_cells):
    occ, cs, pts = case
    cap = cap_cells * cs
    d = Obstacles(occ, cs).distance(pts, cap=cap)[0]
    exact = brute(occ, cs, pts)
    below = exact < cap
    np.testing.assert_allclose(d[below], exact[below], rtol=0, atol=1e-9 * cs)
    np.testing.assert_allclose(d[~below], cap, rtol=0, atol=1e-9 * cs)


def test_the_model_built_in_steps_is_the_model_and_yields_per_band_of_rows(monkeypatch):
    """Built in bands of rows (so Ctrl+C and escape act on a big map), the row tables and the
    edge squares are those of one pass."""
    from bgtui.core.geometry import obstacles as module
    from bgtui.core.geometry.workspace import Workspace

    monkeypatch.setattr(module, "BUILD_ROWS", 7)
    occ = np.random.default_rng(5).random((50, 23)) < 0.3
    gen = Obstacles.build_steps(occ, 2.0)
    steps = 0
    while True:
        try:
            next(gen)
            steps += 1
        except StopIteration as stop:
            built = stop.value
            break
    assert steps == 9                                     # ceil(50 / 7), the edge squares
    whole = Obstacles(occ, 2.0)
    for name in ("left", "right", "edge_keys", "block_floor"):
        assert np.array_equal(getattr(built, name), getattr(whole, name)), name
    assert (built.cs, built.extent) == (whole.cs, whole.extent)
    pts = np.random.default_rng(6).uniform(-2, 50, (500, 2))
    assert np.array_equal(built.distance(pts)[0], whole.distance(pts)[0])
    gen = Workspace.build_steps(occ)
    while True:
        try:
            next(gen)
        except StopIteration as stop:
            ws = stop.value
            break
    assert ws.occ is ws.obstacles.occ and np.array_equal(ws.occ, occ)
    assert not ws.occ.flags.writeable


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 6), st.integers(0, 2**32 - 1), st.sampled_from([1.0, 0.05]))
def test_points_far_from_a_few_obstacles_are_exact(count, seed, cs):
    """On a 300 x 300 map with a few occupied cells, most points are nearer the border than
    any occupied block can be (Obstacles.block_floor): settled without a scan, they must come
    out as the border distance they are; the rest as scanned."""
    rng = np.random.default_rng(seed)
    occ = np.zeros((300, 300), dtype=bool)
    occ[rng.integers(0, 300, count), rng.integers(0, 300, count)] = True
    pts = rng.random((400, 2)) * 300 * cs
    model = Obstacles(occ, cs)
    np.testing.assert_allclose(model.distance(pts)[0], brute(occ, cs, pts), rtol=0,
                               atol=1e-9 * cs)
    if count == 0:
        assert np.isinf(model.block_floor).all()


def test_the_block_floor_is_the_distance_to_the_nearest_occupied_block():
    occ = np.zeros((64, 80), dtype=bool)         # 4 x 5 blocks of 16
    occ[0, 79] = True                            # the top-right... first row, last block
    floor = Obstacles(occ, 2.0).block_floor
    assert floor.shape == (4, 5)
    # Chebyshev block distance k to block (0, 4); the floor is (k - 1) blocks of 16 cells
    k = np.maximum(np.abs(np.arange(4)[:, None] - 0), np.abs(np.arange(5)[None, :] - 4))
    np.testing.assert_array_equal(floor, np.maximum(k - 1, 0) * 16 * 2.0)


class RowScan(Obstacles):
    """The model without the cells' kept candidates: every capped call scans the rows."""

    def _scan_cells(self, todo, reach, c, r, x, y, dist, col, row):
        self._scan_rows(todo, -1, reach, c, r, x, y, dist, col, row)


def make_lists_at_once(mp: pytest.MonkeyPatch) -> None:
    """Every call tracked, and a cell's list made the second time it is asked about."""
    for name in ("FEW_ROWS", "MERGE_ROWS", "MERGE_ROWS_PER_HELD", "MERGE_ROWS_PER_PLACE"):
        mp.setattr(obstacles, name, 0)


@pytest.fixture
def at_once(monkeypatch):
    make_lists_at_once(monkeypatch)


def count_merges(mp: pytest.MonkeyPatch) -> list[int]:
    """The number of cells each merge adds, as they happen."""
    merges: list[int] = []
    merge = Obstacles._merge

    def counted(self, reach, store, new):
        merges.append(len(new))
        return merge(self, reach, store, new)
    mp.setattr(Obstacles, "_merge", counted)
    return merges


@st.composite
def clustered(draw):
    """A random map and points crowded into a few cells (as the optimiser's are), a tenth of
    them on vertical cell edges, a tenth on horizontal ones and a tenth on corners."""
    occ, cs, _ = draw(maps())
    h, w = occ.shape
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    cells = rng.integers(0, [w, h], (draw(st.integers(1, 12)), 2))
    n = draw(st.integers(1, 300))
    pts = (cells[rng.integers(0, len(cells), n)] + rng.random((n, 2))) * cs
    for axes in ([0], [1], [0, 1]):                    # on vertical, horizontal edges, corners
        on = np.flatnonzero(rng.random(n) < 0.1)
        pts[np.ix_(on, axes)] = np.round(pts[np.ix_(on, axes)] / cs) * cs
    return occ, cs, pts


@settings(max_examples=150, deadline=None)
@given(clustered(), st.sampled_from([0.3, 1.0, 2.5, 11.0, 40.0]),
       st.sampled_from([1 << 19, 300]), st.booleans())
def test_the_cells_candidates_give_the_row_scans_floats_and_squares(case, cap_cells, budget,
                                                                    at_once):
    """Bit for bit: the same distances, and the same square for each (the gradient is taken
    from it), on a first call, on the same points again, and on a part of them -- also when
    the kept lists overflow their budget and are forgotten; with the lists made at a cell's
    second call, and as they are made by default (cells waiting, few points scanned)."""
    occ, cs, pts = case
    model, scan = Obstacles(occ, cs), RowScan(occ, cs)
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(obstacles, "CELL_CANDIDATES", budget)
        if at_once:
            make_lists_at_once(mp)
        for some in (pts, pts, pts[::3], pts[::-1], pts, pts):
            for got, want in zip(model.distance(some, cap_cells * cs),
                                 scan.distance(some, cap_cells * cs)):
                np.testing.assert_array_equal(got, want)


def test_a_cell_beside_a_wall_keeps_three_squares_of_the_rows_scan(at_once):
    """A wall along column 0, the points in cell (10, 20), the cap 11 cells: the scan weighs the
    wall's square in each of 23 rows; only the cell's own row and the rows just above and below
    (which tie with it on the cell's edge) can be nearest. The distances are still exact."""
    occ = np.zeros((41, 40), dtype=bool)
    occ[:, 0] = True
    model = Obstacles(occ, 1.0)
    rng = np.random.default_rng(3)
    pts = np.array([10.0, 20.0]) + rng.random((50, 2))
    model.distance(pts[:10], cap=11.0)           # the first time: the rows are scanned
    assert not model._cells
    d, col, row = model.distance(pts, cap=11.0)
    np.testing.assert_allclose(d, pts[:, 0] - 1.0, rtol=0, atol=1e-12)
    assert (col == 0).all() and (row == 20).all()
    keys, count, cols, rows = model._cells[11][:4]
    assert keys.tolist() == [20 * 40 + 10] and count.tolist() == [3]
    assert cols[:3, 0].tolist() == [0, 0, 0] and rows[:3, 0].tolist() == [19, 20, 21]


def test_a_cell_gets_its_list_once_its_scans_since_its_second_call_cost_a_merge():
    """A check of points never asked about again (the certifier's, the reachability test's)
    is not worth a list per cell: the first call on a cell is the row scan's and keeps
    nothing. From the second, the cells wait, scanned row by row, until the rows scanned for
    their points add up to what their merge costs: 20,000, plus 4 a place of each new cell's
    scan (26 at a reach of 6). Here 583 points (and 17 in the wall) in 480 free cells at a cap
    of 6 cells (13 rows): 7,579 rows a call against 69,920, so the eleventh call makes the
    lists. Every call gives the row scan's floats and squares."""
    occ = np.zeros((40, 40), dtype=bool)
    occ[5:35, 20] = True
    model, scan = Obstacles(occ, 1.0), RowScan(occ, 1.0)
    pts = np.random.default_rng(4).random((600, 2)) * 40
    col, row = pts.astype(int).T
    free = ~occ[row, col]
    cells = set((row * 40 + col)[free].tolist())
    assert free.sum() == 583 and len(cells) == 480
    assert obstacles.MERGE_ROWS + obstacles.MERGE_ROWS_PER_PLACE * 26 * 480 == 69_920
    for call in range(1, 13):
        for got, want in zip(model.distance(pts, cap=6.0), scan.distance(pts, 6.0)):
            np.testing.assert_array_equal(got, want)
        if call in (2, 10):
            waiting, rows = model._waiting[6]
            assert len(waiting) == 480 and rows == 7_579 * (call - 1)
        assert bool(model._cells) == (call >= 11), call
    assert set(model._cells[6][0].tolist()) == cells and not model._waiting


def test_a_search_s_many_small_checks_are_scanned_without_book_keeping():
    """The tangent graph checks a few points at a time (a median of 7 over 388 calls on
    cluttered64): a call whose scan weighs at most FEW_ROWS point-rows (571 points at a cap of
    3 cells, 7 rows) scans them and records nothing."""
    occ = np.zeros((40, 40), dtype=bool)
    occ[5:35, 20] = True
    model, scan = Obstacles(occ, 1.0), RowScan(occ, 1.0)
    rng = np.random.default_rng(6)
    for n in (7, obstacles.FEW_ROWS // 7):
        pts = np.array([18.5, 20.5]) + rng.random((n, 2))
        for _ in range(50):
            for got, want in zip(model.distance(pts, cap=3.0), scan.distance(pts, 3.0)):
                np.testing.assert_array_equal(got, want)
    assert model._seen is None and not model._cells and not model._waiting


def test_a_stream_of_cells_asked_about_twice_keeps_no_growing_record(monkeypatch):
    """Each call asks about 400 new cells and the 400 of the call before: no cell is asked
    about a third time, so no list would pay. At most MOST_WAITING cells wait; past it the
    oldest are forgotten (the review found 400,000 waiting after 4,000 calls, each call
    155 ms). The waiting ones are merged only as their scans pay for it: rarely."""
    monkeypatch.setattr(obstacles, "MOST_WAITING", 1000)
    occ = np.zeros((200, 200), dtype=bool)
    occ[::7, :] = True
    model, scan = Obstacles(occ, 1.0), RowScan(occ, 1.0)
    rng = np.random.default_rng(8)
    free = np.argwhere(~occ)[:, ::-1]                       # (col, row) of the free cells
    merges = count_merges(monkeypatch)
    most = 0
    for call in range(40):
        cells = np.concatenate([free[400 * call:400 * (call + 1)],
                                free[400 * (call - 1):400 * call]])
        pts = cells + rng.random(cells.shape)
        for got, want in zip(model.distance(pts, cap=3.0), scan.distance(pts, 3.0)):
            np.testing.assert_array_equal(got, want)
        most = max(most, len(model._waiting.get(3, ([],))[0]))
    assert 400 <= most <= 1000 and len(merges) <= 3, (most, merges)


def test_more_cells_asked_about_at_every_call_than_may_wait_still_get_lists(monkeypatch):
    """5,000 cells asked about at every call, past MOST_WAITING (here 1,000): those that fit
    wait and are listed, then the next ones (the review's set, dropped whole at every call,
    was never listed and cost 7 times the code before)."""
    monkeypatch.setattr(obstacles, "MOST_WAITING", 1000)
    occ = np.zeros((200, 200), dtype=bool)
    occ[::7, :] = True
    model, scan = Obstacles(occ, 1.0), RowScan(occ, 1.0)
    rng = np.random.default_rng(10)
    cells = np.argwhere(~occ)[:5000, ::-1]
    pts = np.repeat(cells, 4, axis=0) + 0.05
    for _ in range(30):
        some = pts + rng.random(pts.shape) * 0.9
        for got, want in zip(model.distance(some, cap=3.0), scan.distance(some, 3.0)):
            np.testing.assert_array_equal(got, want)
    assert len(model._cells[3].keys) == 5000


def test_cells_asked_about_again_a_few_at_a_time_are_merged_rarely(monkeypatch):
    """Calls of 770 points: 760 in 19 cells asked about every time, 5 in a new cell and 5 in
    the one the call before asked about first. Made at once, every call from the second
    would merge (its one cell again) and copy the whole store, 1.2 ms against the call's
    0.1 ms scan. Waiting, the 19 cells and the a-second-time cells of calls 1-3 have cost
    3 x 9,945 rows (765 points, 13 rows) by call 3, against 20,000 + 4 x 26 x 22: one merge,
    of 22 cells. Each later call then adds one waiting cell at 65 rows, far from another
    merge's 20,000 and up, in the 90 calls."""
    occ = np.zeros((100, 100), dtype=bool)
    occ[[14, 74], :] = True                      # walls 3.5 cells above each set of points
    model, scan = Obstacles(occ, 1.0), RowScan(occ, 1.0)
    merges = count_merges(monkeypatch)
    rng = np.random.default_rng(7)
    hot = np.array([[10.5 + i, 10.5] for i in range(19)])
    for call in range(90):
        fresh = [[2.5 + call, 70.5], [1.5 + call, 70.5]]
        pts = np.concatenate([np.repeat(hot, 40, axis=0), np.repeat(fresh, 5, axis=0)])
        pts += rng.random(pts.shape) * 0.9 - 0.45
        for got, want in zip(model.distance(pts, cap=6.0), scan.distance(pts, 6.0)):
            np.testing.assert_array_equal(got, want)
        assert len(merges) == (call >= 3), call
        if call == 2:
            assert model._waiting[6][1] == 2 * 9_945
    assert merges == [22] and len(model._waiting[6][0]) == 86       # calls 4-89
    assert model._waiting[6][1] == 86 * 65


def test_the_lists_stay_within_their_budget_and_a_crowded_cell_is_scanned(monkeypatch):
    """Every list is padded to the longest, so a cell at the centre of a ring (every row's
    squares about as near) keeps none and is scanned row by row; and however many cells are
    asked about, the lists never hold more than CELL_CANDIDATES places."""
    monkeypatch.setattr(obstacles, "CELL_CANDIDATES", 20000)
    yy, xx = np.mgrid[0:200, 0:200]
    occ = np.abs(np.hypot(yy + 0.5 - 100, xx + 0.5 - 100) - 20) < 0.6
    occ[::17, ::17] |= np.hypot(yy + 0.5 - 100, xx + 0.5 - 100)[::17, ::17] > 30
    model, scan = Obstacles(occ, 1.0), RowScan(occ, 1.0)
    rng = np.random.default_rng(5)
    most = 0
    for _ in range(20):                            # 150 new cells a round: 3,000 in all
        cells = rng.integers(0, 200, (150, 2))
        pts = (cells[rng.integers(0, 150, 3000)] + rng.random((3000, 2))).astype(float)
        pts[:40] = [100.3, 100.6]
        for _ in range(2):
            for got, want in zip(model.distance(pts, 25.0), scan.distance(pts, 25.0)):
                np.testing.assert_array_equal(got, want)
            held = sum(v[2].size + 2 * len(v[0]) for v in model._cells.values())
            assert held <= 20000
            most = max(most, held)
    assert most > 10000                            # the budget, not a lack of cells, held it
    keys, count = model._cells[25][:2]
    centre = np.searchsorted(keys, 100 * 200 + 100)
    assert keys[centre] == 100 * 200 + 100 and count[centre] == -1


def test_at_a_reach_of_one_the_budget_holds_too(monkeypatch):
    """A cell at a reach of one weighs 6 squares and may keep all of them, 8 places with its
    key and count: the budget counts that, not the 10 of the widest lists only before a
    clear (the review held 400 places against a budget of 300)."""
    make_lists_at_once(monkeypatch)
    monkeypatch.setattr(obstacles, "CELL_CANDIDATES", 300)
    occ = np.zeros((60, 60), dtype=bool)
    occ[:, [12, 14]] = True                      # 40 cells between two walls: 6 squares each
    model, scan = Obstacles(occ, 1.0), RowScan(occ, 1.0)
    pts = np.array([[13.5, r + 0.5] for r in range(5, 45)])
    for _ in range(3):
        for got, want in zip(model.distance(pts, 1.0), scan.distance(pts, 1.0)):
            np.testing.assert_array_equal(got, want)
        assert sum(v.size() for v in model._cells.values()) <= 300     # 40 x 8 would be 320
    rng = np.random.default_rng(9)
    occ = rng.random((60, 60)) < 0.3
    model, scan = Obstacles(occ, 1.0), RowScan(occ, 1.0)
    for _ in range(30):
        cells = rng.integers(0, 60, (40, 2))
        pts = cells[rng.integers(0, 40, 400)] + rng.random((400, 2))
        for _ in range(2):
            for got, want in zip(model.distance(pts, 1.0), scan.distance(pts, 1.0)):
                np.testing.assert_array_equal(got, want)
            assert sum(v.size() for v in model._cells.values()) <= 300


def test_in_a_row_the_square_nearer_in_x_wins_when_the_squared_distances_round_equal(at_once):
    """Squares in columns 9 and 11 of row 10, a point a hair right of x = 10.5 and six rows
    below: the right square is nearer in x (0.4999... against 0.5000...), but with dy = 4.5
    both squared distances round to the same float. The row scan takes the right one; so must
    the cells' lists, or the gradient (from the square) points the wrong way in x."""
    occ = np.zeros((20, 21), dtype=bool)
    occ[10, 9] = occ[10, 11] = True
    pts = np.array([[np.nextafter(10.5, 11.0), 5.5]] * 4)
    model, scan = Obstacles(occ, 1.0), RowScan(occ, 1.0)
    for _ in range(2):                             # the row scan, then the cell's list
        d, col, row = model.distance(pts, cap=6.0)
        assert (col == 11).all() and (row == 10).all()
        for got, want in zip((d, col, row), scan.distance(pts, cap=6.0)):
            np.testing.assert_array_equal(got, want)
    assert model._cells
    assert model.signed(pts, 6.0)[1][0, 0] < 0     # away from the square on the right
