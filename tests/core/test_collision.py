"""Collision tests: sampled cell hits, exact point clearance and the exact path certifier.

Most cases use ``GRID``: a 4 x 4 map of 10-unit cells (workspace [0, 40]^2) whose only
occupied cell is (col 2, row 2), the closed square [20, 30] x [20, 30].
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bgtui.core.geometry import collision
from bgtui.core.curves.bezier import Path, evaluate
from bgtui.core.geometry.collision import Certificate, certify
from bgtui.core.geometry.obstacles import RasterHits, point_clearance, sampled_hits
from bgtui.core.model.grid import Grid

GRID = Grid.empty(4, 4).with_cells({(2, 2): True})
SQUARE = (20.0, 30.0)
S2 = math.sqrt(2.0)


def dense(path: Path, count: int = 20001) -> np.ndarray:
    t = np.linspace(0.0, 1.0, count)
    return np.concatenate([evaluate(s, t) for s in path.segments])


def in_square(p: tuple[float, float], lo: float = SQUARE[0], hi: float = SQUARE[1]) -> bool:
    return lo <= p[0] <= hi and lo <= p[1] <= hi


# ---------------------------------------------------------------------------------------------
# sampled_hits
# ---------------------------------------------------------------------------------------------
def test_sampled_hits_hand_checked_counts() -> None:
    # 3 x 2 map, padded to 4 x 4 (column 3 and rows 2, 3 are padding, occupied)
    grid = Grid.from_rows([".@.",
                           "@.."], cell_size=10.0)
    occ = grid.padded()
    assert occ.shape == (4, 4)
    pts = np.array([
        [[5.0, 15.0],     # cell (0, 1) free
         [15.0, 15.0],    # cell (1, 1) occupied
         [5.0, 5.0],      # cell (0, 0) occupied
         [25.0, 5.0],     # cell (2, 0) free
         [35.0, 5.0],     # cell (3, 0) padding
         [5.0, 25.0]],    # cell (0, 2) padding
        [[10.0, 15.0],    # x on the boundary free (0,1) | occupied (1,1): floor -> (1, 1) hit
         [20.0, 15.0],    # boundary occupied (1,1) | free (2,1): floor -> (2, 1) free
         [15.0, 10.0],    # boundary (1,0) free below | (1,1) occupied above: -> (1, 1) hit
         [15.0, 0.0],     # bottom edge of cell (1, 0), free
         [-1e-9, 5.0],    # outside the padded square
         [40.0, 5.0]],    # x = side * cell_size: outside
    ])
    assert sampled_hits(pts, occ, 10.0).tolist() == [4, 4]
    assert sampled_hits(pts, occ, 10.0).dtype.kind == "i"
    hits = RasterHits(occ, 10.0)
    assert hits(pts).tolist() == [4, 4]
    assert hits.of_xy(pts[..., 0], pts[..., 1]).tolist() == [4, 4]


@settings(max_examples=200, deadline=None)
@given(st.integers(1, 6), st.sampled_from([1.0, 0.5, 10.0]), st.integers(0, 2**32 - 1),
       st.integers(1, 5), st.integers(1, 40))
def test_the_sampled_test_counts_alike_from_points_and_from_coordinates(side, pixel, seed,
                                                                          curves, samples):
    """``RasterHits(points)`` and ``RasterHits.of_xy(x, y)`` are one test: on random rasters
    with points inside, outside, on cell edges and NaN, they count alike, and each count is
    the number of points whose eq. 8 cell is blocked or off the raster."""
    rng = np.random.default_rng(seed)
    raster = rng.random((side, side)) < 0.4
    pts = rng.uniform(-1.0, side + 1.0, (curves, samples, 2)) * pixel
    pts[rng.random(pts.shape) < 0.2] = rng.integers(-1, side + 2) * pixel  # on edges
    pts[rng.random(pts.shape) < 0.05] = np.nan
    hits = RasterHits(raster, pixel)
    counts = hits(pts)
    assert counts.tolist() == hits.of_xy(pts[..., 0], pts[..., 1]).tolist()
    cells = np.floor(pts / pixel)
    with np.errstate(invalid="ignore"):
        inside = ((cells >= 0) & (cells < side)).all(axis=-1)
    expected = [[not inside[c, k] or raster[int(cells[c, k, 1]), int(cells[c, k, 0])]
                 for k in range(samples)] for c in range(curves)]
    assert counts.tolist() == [sum(row) for row in expected]


def test_sampled_hits_outside_nan_and_batch_shape() -> None:
    occ = np.zeros((2, 2), dtype=bool)
    pts = np.array([[[1.0, 1.0], [np.nan, 1.0], [1.0, np.inf], [-np.inf, 1.0]],
                    [[0.0, 0.0], [19.999, 19.999], [20.0, 0.0], [0.0, 20.0]]])
    assert sampled_hits(pts, occ, 10.0).tolist() == [3, 2]
    many = np.broadcast_to(pts, (5, 2, 4, 2))
    assert sampled_hits(many, occ, 10.0).shape == (5, 2)


def test_sampled_hits_matches_cell_at() -> None:
    rng = np.random.default_rng(3)
    grid = Grid(rng.random((5, 7)) < 0.3, cell_size=0.3)
    occ = grid.padded()
    pts = rng.random((50, 40, 2)) * 3.0 - 0.2
    pts[:, :10] = np.round(pts[:, :10] / 0.3) * 0.3          # many exact boundary points
    expected = np.zeros(50, dtype=int)
    for i in range(50):
        for x, y in pts[i]:
            c, r = grid.cell_at(x, y)
            expected[i] += not (0 <= c < grid.side and 0 <= r < grid.side) or occ[r, c]
    assert sampled_hits(pts, occ, 0.3).tolist() == expected.tolist()


# ---------------------------------------------------------------------------------------------
# point_clearance
# ---------------------------------------------------------------------------------------------
def test_point_clearance_hand_checked() -> None:
    pts = np.array([
        [25.0, 25.0],    # inside the square
        [20.0, 25.0],    # on its left edge
        [20.0, 20.0],    # on its corner
        [17.0, 25.0],    # 3 left of the left edge
        [25.0, 33.0],    # 3 above the top edge (top border is 7 away)
        [17.0, 16.0],    # diagonal from corner (20, 20): hypot(3, 4)
        [2.0, 25.0],     # the left border is nearer than the square
        [35.0, 35.0],    # corner (30, 30) at hypot(5, 5) but borders at 5
        [0.0, 5.0],      # on the border
        [-1.0, 5.0],     # outside
        [40.0, 5.0],     # on the right border
        [5.0, 45.0],     # outside, above
    ])
    expected = [0, 0, 0, 3, 3, 5, 2, 5, 0, 0, 0, 0]
    assert point_clearance(GRID, pts) == pytest.approx(expected, abs=1e-12)


def test_point_clearance_shapes_and_rectangular_map() -> None:
    grid = Grid.from_rows(["....@",
                           ".....",
                           "@...."], cell_size=0.5)          # workspace [0, 2.5] x [0, 1.5]
    pts = np.array([[[2.4, 0.75], [1.0, 0.75]], [[1.0, 0.25], [0.9, 1.1]]])
    d = point_clearance(grid, pts)
    assert d.shape == (2, 2)
    # (2.4, 0.75): right border 0.1 (cell (4, 2) is 0.25 below); (1.0, 0.75): corner (0.5, 0.5)
    # of cell (0, 0) at hypot(0.5, 0.25), borders 0.75; (1.0, 0.25): cell (0, 0)'s right edge
    # 0.5 away, bottom border 0.25; (0.9, 1.1): top border 0.4
    np.testing.assert_allclose(d, [[0.1, math.hypot(0.5, 0.25)], [0.25, 0.4]], rtol=0, atol=1e-12)


def brute_clearance(grid: Grid, xy: np.ndarray) -> np.ndarray:
    cs = grid.cell_size
    w, h = grid.extent
    x, y = xy[:, 0], xy[:, 1]
    d = np.clip(np.minimum(np.minimum(x, w - x), np.minimum(y, h - y)), 0.0, None)
    for r, c in zip(*np.nonzero(grid.occupied), strict=True):
        dx = np.maximum(np.maximum(c * cs - x, x - (c + 1) * cs), 0.0)
        dy = np.maximum(np.maximum(r * cs - y, y - (r + 1) * cs), 0.0)
        d = np.minimum(d, np.hypot(dx, dy))
    return d


@settings(max_examples=40, deadline=None)
@given(st.integers(1, 12), st.integers(1, 12), st.floats(0.0, 0.6), st.integers(0, 10**6),
       st.sampled_from([1.0, 10.0, 0.3]))
def test_point_clearance_matches_brute_force(w: int, h: int, density: float, seed: int,
                                             cs: float) -> None:
    rng = np.random.default_rng(seed)
    grid = Grid(rng.random((h, w)) < density, cell_size=cs)
    xy = rng.random((300, 2)) * (np.array(grid.extent) + 2 * cs) - cs
    xy[:100] = np.round(xy[:100] / cs) * cs                   # lattice points: edges, corners
    np.testing.assert_allclose(point_clearance(grid, xy), brute_clearance(grid, xy),
                               rtol=0, atol=1e-12)


# ---------------------------------------------------------------------------------------------
# certify: straight segments
# ---------------------------------------------------------------------------------------------
def test_segment_through_corner_is_infeasible_and_beside_it_feasible() -> None:
    # the line x + y = 40 meets the square [20, 30]^2 only in its corner (20, 20)
    through = certify(Path.polyline([[15.0, 25.0], [25.0, 15.0]]), GRID)
    assert not through.feasible
    assert "touches occupied cell (2, 2)" in through.reason
    assert through.witness == pytest.approx((20.0, 20.0), abs=1e-12)
    assert through.min_clearance == 0.0
    # 1e-6 away on the free side (down-left): feasible, clearance 1e-6
    off = 1e-6 / S2
    beside = certify(Path.polyline([[15.0 - off, 25.0 - off], [25.0 - off, 15.0 - off]]), GRID)
    assert beside.feasible and beside.reason == "clear" and beside.witness is None
    assert beside.min_clearance == pytest.approx(1e-6, abs=5e-8)
    # 1e-6 the other way it cuts the corner off
    cut = certify(Path.polyline([[15.0 + off, 25.0 + off], [25.0 + off, 15.0 + off]]), GRID)
    assert not cut.feasible
    assert in_square(cut.witness)


def test_segment_along_an_edge_touches() -> None:
    along_bottom = certify(Path.polyline([[5.0, 20.0], [35.0, 20.0]]), GRID)
    assert not along_bottom.feasible
    assert "occupied cell (2, 2)" in along_bottom.reason
    assert along_bottom.witness[1] == 20.0 and 20.0 <= along_bottom.witness[0] <= 30.0
    along_left = certify(Path.polyline([[20.0, 22.0], [20.0, 28.0]]), GRID)
    assert not along_left.feasible and "touches occupied cell (2, 2)" in along_left.reason
    # running down the edge shared by two occupied cells
    two = Grid.empty(4, 4).with_cells({(1, 1): True, (2, 1): True})
    shared = certify(Path.polyline([[20.0, 35.0], [20.0, 15.0]]), two)
    assert not shared.feasible
    assert shared.witness[0] == 20.0 and 15.0 <= shared.witness[1] <= 20.0
    # stopping 0.01 short of the corner is fine
    short = certify(Path.polyline([[5.0, 20.0], [19.99, 20.0]]), GRID)
    assert short.feasible and short.min_clearance == pytest.approx(0.01, abs=1e-7)


def test_a_reason_names_its_point_in_the_maps_frame() -> None:
    """A ROS map's origin is added to the point a reason names, as to every exported point:
    a NOT feasible line named (10.98, 7.36) on a map spanning -10..9.2."""
    path = Path.polyline([[5.0, 25.0], [35.0, 25.0]])
    local = certify(path, GRID)
    shifted = certify(path, GRID, origin=(-100.0, 250.0))
    assert shifted.witness == local.witness         # the geometry is the same; the words differ
    x, y = local.witness
    assert local.reason.endswith(f"near ({x:.6g}, {y:.6g})")
    assert shifted.reason.endswith(f"near ({x - 100:.6g}, {y + 250:.6g})")
    assert shifted.reason == "segment 0 touches occupied cell (2, 2) near (-80, 275)"


def test_polyline_entering_a_cell_names_the_segment_and_cell() -> None:
    path = Path.polyline([[5.0, 5.0], [15.0, 5.0], [25.0, 26.0], [35.0, 35.0]])
    cert = certify(path, GRID)
    assert not cert.feasible
    assert cert.reason.startswith("segment 1 enters occupied cell (2, 2) near (")
    assert in_square(cert.witness)
    assert point_clearance(GRID, np.array([cert.witness]))[0] == 0.0


def test_clearance_of_a_segment_two_away() -> None:
    path = Path.polyline([[5.0, 18.0], [35.0, 18.0]])        # 2 below the square
    ok = certify(path, GRID, 1.9)
    assert ok.feasible and ok.min_clearance == pytest.approx(2.0, abs=1e-9)
    bad = certify(path, GRID, 2.1)
    assert not bad.feasible and bad.min_clearance == pytest.approx(2.0, abs=1e-9)
    assert "comes within 2.1 of occupied cell (2, 2)" in bad.reason
    assert bad.witness[1] == 18.0 and 20.0 <= bad.witness[0] <= 30.0
    # the requirement is strict: clearance exactly R is not enough
    assert not certify(path, GRID, 2.0).feasible
    assert certify(path, GRID, 0.0).min_clearance == pytest.approx(2.0, abs=1e-9)


# ---------------------------------------------------------------------------------------------
# certify: curves
# ---------------------------------------------------------------------------------------------
def test_quadratic_whose_control_polygon_crosses_the_square_is_feasible() -> None:
    # x(t) = 10 + 26 t is linear; y(t) = 10 + 32 t (1 - t) peaks at 18 at x = 23, 2 below the
    # square, while the control point (23, 26) is inside it
    ctrl = np.array([[10.0, 10.0], [23.0, 26.0], [36.0, 10.0]])
    assert in_square(tuple(ctrl[1]))
    path = Path.single(ctrl)
    cert = certify(path, GRID)
    assert cert.feasible
    assert cert.min_clearance == pytest.approx(2.0, abs=1e-5)
    assert point_clearance(GRID, dense(path)).min() == pytest.approx(2.0, abs=1e-9)
    assert certify(path, GRID, 1.9).feasible
    assert not certify(path, GRID, 2.1).feasible


def test_cubic_whose_control_polygon_crosses_the_square_is_feasible() -> None:
    # y(t) = 10 (1 - t)^3 + 66 t (1 - t) + 10 t^3 peaks at 19 at t = 1/2, x(1/2) = 24.5;
    # both inner control points are inside the square
    ctrl = np.array([[10.0, 10.0], [21.0, 22.0], [29.0, 22.0], [36.0, 10.0]])
    assert in_square(tuple(ctrl[1])) and in_square(tuple(ctrl[2]))
    path = Path.single(ctrl)
    samples = point_clearance(GRID, dense(path))
    assert samples.min() == pytest.approx(1.0, abs=1e-9)
    cert = certify(path, GRID)
    assert cert.feasible and cert.min_clearance == pytest.approx(1.0, abs=1e-5)
    assert cert.min_clearance <= samples.min()


def test_curve_dipping_into_the_square_has_a_witness_inside() -> None:
    # peak y = 20.05 at x = 23: 0.05 into the square
    path = Path.single([[10.0, 10.0], [23.0, 30.1], [36.0, 10.0]])
    cert = certify(path, GRID)
    assert not cert.feasible
    assert "enters occupied cell (2, 2)" in cert.reason
    assert in_square(cert.witness)
    assert cert.min_clearance == 0.0
    # a shallower, lopsided dip (peak off any dyadic parameter)
    shallow = Path.single([[10.0, 12.0], [17.0, 26.0], [30.0, 21.0], [36.0, 10.0]])
    peak = dense(shallow)[:, 1].max()
    assert 20.0 < peak < 21.0
    cert = certify(shallow, GRID)
    assert not cert.feasible and in_square(cert.witness)


def test_grazing_a_corner_at_1e3_resolves() -> None:
    # quadratic whose point at t = 1/2 is 1e-3 from the corner (20, 20), bending around it
    p0, p2 = np.array([12.0, 25.0]), np.array([25.0, 12.0])
    for delta, feasible in [(1e-3, True), (1e-6, True), (0.0, False), (-1e-3, False)]:
        near = np.array([20.0, 20.0]) - delta / S2
        ctrl = np.array([p0, 2.0 * near - 0.5 * (p0 + p2), p2])
        cert = certify(Path.single(ctrl), GRID)
        assert cert.feasible is feasible, (delta, cert)
        if feasible:
            assert cert.min_clearance == pytest.approx(delta, abs=1e-7)


def test_workspace_border() -> None:
    touching = certify(Path.polyline([[0.0, 5.0], [10.0, 5.0]]), GRID)
    assert not touching.feasible and "touches the workspace border" in touching.reason
    leaving = certify(Path.polyline([[5.0, 5.0], [-3.2, 5.0]]), GRID)
    assert not leaving.feasible and "leaves the workspace" in leaving.reason
    assert leaving.witness[0] < 0.0
    # quadratics bulging towards x = 0: min x = 5/2 + P1x / 2 at t = 1/2
    inside = certify(Path.single([[5.0, 5.0], [-4.0, 10.0], [5.0, 15.0]]), GRID)
    assert inside.feasible and inside.min_clearance == pytest.approx(0.5, abs=1e-6)
    tangent = certify(Path.single([[5.0, 5.0], [-5.0, 10.0], [5.0, 15.0]]), GRID)
    assert not tangent.feasible
    out = certify(Path.single([[5.0, 5.0], [-6.0, 10.0], [5.0, 15.0]]), GRID)
    assert not out.feasible and "leaves the workspace" in out.reason
    # the padding of a non-square map is outside too
    wide = Grid.empty(3, 2)                                    # workspace [0, 30] x [0, 20]
    assert not certify(Path.polyline([[5.0, 5.0], [5.0, 25.0]]), wide).feasible
    assert certify(Path.polyline([[5.0, 5.0], [5.0, 15.0]]), wide).feasible
    near_border = certify(Path.polyline([[5.0, 5.0], [5.0, 15.0]]), wide, 5.0)
    assert not near_border.feasible and "workspace border" in near_border.reason


def test_composite_of_mixed_degrees_names_the_failing_segment() -> None:
    path = Path((np.array([[5.0, 5.0], [15.0, 5.0]]),
                 np.array([[15.0, 5.0], [35.0, 5.0], [35.0, 25.0], [25.0, 25.0]])))
    cert = certify(path, GRID)
    assert not cert.feasible and cert.reason.startswith("segment 1 ")
    assert certify(Path((path.segments[0],)), GRID).feasible


def test_undecided_is_infeasible(monkeypatch: pytest.MonkeyPatch) -> None:
    # a lopsided cubic passing 1e-3 below the square's bottom edge, its peak at no dyadic
    # parameter: deciding it needs more than the first cut into 16 pieces
    ctrl = np.array([[10.0, 12.0], [17.0, 26.0], [30.0, 21.0], [36.0, 10.0]])
    ctrl[:, 1] -= dense(Path.single(ctrl))[:, 1].max() - (20.0 - 1e-3)
    path = Path.single(ctrl)
    assert certify(path, GRID).feasible
    monkeypatch.setattr(collision, "MAX_DEPTH", 4)
    cert = certify(path, GRID)
    assert not cert.feasible
    assert cert.reason.startswith("segment 0 undecided within subdivision limit near (")
    assert cert.reason.endswith("treated as infeasible")
    assert cert.witness is not None
    assert 0.0 <= cert.min_clearance <= 1e-3


def test_bad_input() -> None:
    path = Path.polyline([[5.0, 5.0], [10.0, 5.0]])
    with pytest.raises(ValueError):
        certify(path, GRID, -1.0)
    with pytest.raises(ValueError):
        certify(path, GRID, float("nan"))
    cert = certify(Path.polyline([[5.0, 5.0], [np.nan, 5.0]]), GRID)
    assert not cert.feasible and "non-finite" in cert.reason
    with pytest.raises(dataclasses.FrozenInstanceError):
        cert.feasible = True  # type: ignore[misc]
    assert isinstance(cert, Certificate)


# ---------------------------------------------------------------------------------------------
# certify: properties
# ---------------------------------------------------------------------------------------------
@st.composite
def scenes(draw: st.DrawFn) -> tuple[Grid, Path, float]:
    w, h = draw(st.integers(2, 8)), draw(st.integers(2, 8))
    seed = draw(st.integers(0, 10**6))
    rng = np.random.default_rng(seed)
    grid = Grid(rng.random((h, w)) < draw(st.floats(0.0, 0.3)), cell_size=10.0)
    degree = draw(st.sampled_from([1, 2, 3, 5, 9]))
    pieces = draw(st.integers(1, 3))
    extent = np.array(grid.extent)
    pts = rng.random((pieces * degree + 1, 2)) * (extent + 4.0) - 2.0
    segs = tuple(pts[k * degree:(k + 1) * degree + 1] for k in range(pieces))
    clearance = draw(st.sampled_from([0.0, 0.0, 0.5, 3.0]))
    return grid, Path(segs), clearance


@settings(max_examples=80, deadline=None)
@given(scenes())
def test_certify_is_sound_and_symmetric(scene: tuple[Grid, Path, float]) -> None:
    grid, path, clearance = scene
    cert = certify(path, grid, clearance)
    samples = dense(path, 4001)
    clear = point_clearance(grid, samples)
    assert certify(path.reversed(), grid, clearance).feasible == cert.feasible
    assert cert.min_clearance <= clear.min() + 1e-9
    if cert.feasible:
        assert clear.min() > clearance - 1e-9
        assert cert.min_clearance > clearance
        assert cert.witness is None
    else:
        assert cert.witness is not None
        if "undecided" not in cert.reason:
            w = point_clearance(grid, np.array([cert.witness]))[0]
            assert w <= clearance + 1e-6
            assert cert.min_clearance <= w
    if sampled_hits(samples[None], grid.padded(), grid.cell_size)[0] > 0:
        assert not cert.feasible


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 10**6), st.floats(0.0, 1.0))
def test_certify_feasible_curves_keep_sampled_clearance(seed: int, frac: float) -> None:
    # curves in free space near a wall: mostly feasible, with R just below or above the
    # sampled clearance
    rng = np.random.default_rng(seed)
    occ = np.zeros((16, 16), dtype=bool)
    occ[7, 3:13] = True
    grid = Grid(occ, cell_size=10.0)
    ctrl = np.column_stack([np.linspace(15.0, 145.0, 10), 95.0 + rng.normal(0.0, 8.0, 10)])
    path = Path.single(ctrl)
    sampled = point_clearance(grid, dense(path)).min()
    clearance = float(sampled * (0.5 + frac))
    cert = certify(path, grid, clearance)
    if cert.feasible:
        assert sampled > clearance
    if clearance >= sampled:
        assert not cert.feasible
    assert cert.min_clearance <= sampled + 1e-9
    if "undecided" not in cert.reason:
        assert cert.min_clearance >= sampled - 1e-3


@settings(max_examples=60, deadline=None)
@given(scenes(), st.floats(0.0, 200.0))
def test_a_clearance_known_elsewhere_changes_nothing_but_the_bound(
        scene: tuple[Grid, Path, float], known: float) -> None:
    """``known`` (the least clearance of the path's other parts, as judge_steps passes it)
    starts the search lower: the decision, and a failure's witness, are the same; the clearance
    reported is the least of the two."""
    grid, path, clearance = scene
    alone = certify(path, grid, clearance)
    told = certify(path, grid, clearance, known=known)
    assert told.feasible == alone.feasible
    if alone.feasible and known > clearance + 1e-6:
        assert told.min_clearance == pytest.approx(min(alone.min_clearance, known), abs=1e-6)
    elif alone.feasible and known <= clearance:   # a failure elsewhere: not used
        assert told.min_clearance == alone.min_clearance
    else:
        assert (told.reason, told.witness, told.segment) == (alone.reason, alone.witness,
                                                            alone.segment)


def test_seeds_far_from_everything_are_capped_by_what_was_found():
    """A path across an empty 2000 x 2000 map: each seed point's exact distance costs a scan
    of the rows within it, so they are taken in batches, each capped at the least found
    before (judging it took 0.3 s a chunk of 200 pieces). Counted here: the rows scanned."""
    from bgtui.core.geometry.obstacles import Obstacles

    geo = Obstacles(np.zeros((2000, 2000), dtype=bool), 1.0)
    scanned = []
    real = geo._scan_rows

    def counting(todo, done, reach, *rest):
        scanned.append(len(todo) * 2 * (reach - done))
        return real(todo, done, reach, *rest)

    geo._scan_rows = counting
    line = Path.polyline([[0.5, 0.5], [1999.5, 700.5]])
    cert = certify(composite(line), geo, 0.0)
    assert cert.feasible and cert.min_clearance == pytest.approx(0.5, abs=1e-6)
    assert sum(scanned) < 2_000_000       # uncapped: every seed's ~700 rows, 14.6 million


def composite(line: Path) -> Path:
    """The line as 300 cubic pieces (a polished curve's shape on a long leg)."""
    a, b = line.segments[0]
    t = np.linspace(0.0, 1.0, 301)
    pts = a + (b - a) * t[:, None]
    return Path(tuple(np.array([p, p + (q - p) / 3, p + 2 * (q - p) / 3, q])
                      for p, q in zip(pts[:-1], pts[1:])))


def test_a_reason_writes_a_clearance_and_a_distance_apart():
    assert collision.apart(2.0, 3.0) == ("2", "3")
    assert collision.apart(4.99999999, 5.0) == ("4.99999999", "5")
    assert collision.apart(0.1 + 0.2, 0.3) == ("0.30000000000000004", "0.29999999999999999")
    assert collision.apart(1.0, 1.0) == ("1", "1")
