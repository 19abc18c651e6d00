"""Bezier kernels: hand-checked values and the laws every Bezier curve obeys."""

import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from bgtui.core.curves import batch, bezier

coords = st.floats(-100, 100, allow_nan=False, allow_infinity=False)
ctrl_polys = st.integers(1, 9).flatmap(lambda n: arrays(float, (n + 1, 2), elements=coords))
params = arrays(float, st.integers(1, 20), elements=st.floats(0, 1))


def test_straight_segment_length_is_its_chord():
    assert bezier.arc_length(np.array([[0.0, 0.0], [3.0, 4.0]])) == pytest.approx(5.0, rel=1e-14)


def test_degree_elevated_line_has_the_same_length_and_zero_curvature():
    ctrl = np.linspace([1.0, 2.0], [7.0, 10.0], 6)
    assert bezier.arc_length(ctrl) == pytest.approx(10.0, rel=1e-12)
    assert np.allclose(bezier.curvature(ctrl, np.linspace(0, 1, 11)), 0.0)


def test_curvature_of_a_known_cubic_at_its_ends():
    # P0=(0,0) P1=(1,0) P2=(1,1) P3=(0,1): P'(0)=(3,0), P''(0)=6(P2-2P1+P0)=(-6,6)
    # kappa(0) = (3*6 - 0*(-6)) / 3^3 = 18/27 = 2/3 (a left turn, positive)
    ctrl = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    k = bezier.curvature(ctrl, np.array([0.0, 1.0]))
    assert k[0] == pytest.approx(2.0 / 3.0, rel=1e-14)
    assert k[1] == pytest.approx(2.0 / 3.0, rel=1e-14)  # symmetric
    mirrored = ctrl * np.array([1.0, -1.0])
    assert bezier.curvature(mirrored, np.array([0.0]))[0] == pytest.approx(-2.0 / 3.0)


def test_quadratic_arc_length_matches_the_closed_form():
    # P(t) = (2t, t^2) from P0=(0,0) P1=(1,0) P2=(2,1); |P'| = 2 sqrt(1 + t^2)
    exact = math.sqrt(2.0) + math.asinh(1.0)
    ctrl = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 1.0]])
    assert bezier.arc_length(ctrl) == pytest.approx(exact, rel=1e-12)
    assert float(bezier.length_fixed(ctrl)) == pytest.approx(exact, rel=1e-10)


def test_quarter_circle_cubic_curvature_at_its_ends():
    # P'(0) = 3(0, c), P''(0) = 6(c - 1, 1 - 2c): kappa(0) = 18 c (1 - c) / (3c)^3 = 2(1-c)/(3c^2)
    c = 4.0 / 3.0 * (math.sqrt(2.0) - 1.0)  # the standard quarter-circle cubic
    ctrl = np.array([[1.0, 0.0], [1.0, c], [c, 1.0], [0.0, 1.0]])
    k = bezier.curvature(ctrl, np.linspace(0, 1, 101))
    assert k[0] == pytest.approx(2 * (1 - c) / (3 * c * c), rel=1e-13)
    assert np.all((k > 0.97) & (k < 1.01))  # within 3 % of the unit circle everywhere


def test_a_cusp_reports_infinite_curvature():
    ctrl = np.array([[0.0, 0.0], [1.0, 1.0], [1.0, 1.0], [2.0, 0.0]])
    # speed at t=1/2: 3*(B0(P1-P0)+B1(P2-P1)+B2(P3-P2)) = 3*(0.25*(1,1)+0+0.25*(1,-1)) != 0
    # so use a true cusp: P1 = P2 and P0, P3 symmetric about them gives zero speed only if
    # (P1-P0) + (P3-P2) = 0
    ctrl = np.array([[0.0, 0.0], [1.0, 1.0], [1.0, 1.0], [0.0, 0.0]])
    assert bezier.speed(ctrl, np.array([0.5]))[0] == pytest.approx(0.0, abs=1e-15)
    assert math.isinf(bezier.curvature(ctrl, np.array([0.5]))[0])


@given(st.integers(0, 12), params)
def test_bernstein_partition_of_unity(n, t):
    assert np.allclose(bezier.bernstein(n, t).sum(axis=1), 1.0)


@given(ctrl_polys)
def test_endpoints_are_interpolated(ctrl):
    pts = bezier.evaluate(ctrl, np.array([0.0, 1.0]))
    assert np.allclose(pts[0], ctrl[0]) and np.allclose(pts[1], ctrl[-1])


@given(ctrl_polys, params)
def test_reversal_runs_the_same_curve_backwards(ctrl, t):
    assert np.allclose(bezier.evaluate(ctrl[::-1], 1.0 - t), bezier.evaluate(ctrl, t),
                       atol=1e-9)


@given(ctrl_polys, params)
def test_curve_lies_in_the_bounding_box_of_its_control_points(ctrl, t):
    pts = bezier.evaluate(ctrl, t)
    lo, hi = ctrl.min(axis=0), ctrl.max(axis=0)
    assert np.all(pts >= lo - 1e-9) and np.all(pts <= hi + 1e-9)


@given(ctrl_polys, params)
def test_curve_lies_in_the_convex_hull_of_its_control_points(ctrl, t):
    # every direction u: u.P(t) <= max_i u.P_i
    pts = bezier.evaluate(ctrl, t)
    for ang in np.linspace(0, 2 * np.pi, 12, endpoint=False):
        u = np.array([np.cos(ang), np.sin(ang)])
        assert np.all(pts @ u <= (ctrl @ u).max() + 1e-9)


@given(ctrl_polys, st.floats(-3, 3), st.floats(0.1, 3), st.floats(-50, 50))
def test_affine_invariance(ctrl, angle, scale, shift):
    a = scale * np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    t = np.linspace(0, 1, 7)
    moved = bezier.evaluate(ctrl @ a.T + shift, t)
    assert np.allclose(moved, bezier.evaluate(ctrl, t) @ a.T + shift, atol=1e-7)


@settings(max_examples=50)
@given(ctrl_polys)
def test_length_is_at_least_the_chord_and_at_most_the_control_polygon(ctrl):
    length = bezier.arc_length(ctrl)
    chord = float(np.linalg.norm(ctrl[-1] - ctrl[0]))
    polygon = float(np.linalg.norm(np.diff(ctrl, axis=0), axis=1).sum())
    assert chord - 1e-9 <= length <= polygon + 1e-9


@given(ctrl_polys, st.floats(0.01, 0.99))
def test_derivative_matches_a_finite_difference(ctrl, t):
    h = 1e-6
    fd = (bezier.evaluate(ctrl, np.array([t + h])) - bezier.evaluate(ctrl, np.array([t - h])))
    fd = fd[0] / (2 * h)
    scale = 1.0 + float(np.abs(ctrl).max()) * ctrl.shape[0] ** 2
    assert np.allclose(bezier.derivative(ctrl, np.array([t]))[0], fd, atol=1e-6 * scale)


@given(ctrl_polys, st.floats(0.05, 0.95))
def test_split_halves_trace_the_same_curve_and_add_up_in_length(ctrl, t):
    left, right = bezier.split(ctrl, t)
    u = np.linspace(0, 1, 9)
    assert np.allclose(bezier.evaluate(left, u), bezier.evaluate(ctrl, t * u), atol=1e-8)
    assert np.allclose(bezier.evaluate(right, u), bezier.evaluate(ctrl, t + (1 - t) * u),
                       atol=1e-8)
    whole = bezier.arc_length(ctrl)
    assert bezier.arc_length(left) + bezier.arc_length(right) == pytest.approx(
        whole, rel=1e-7, abs=1e-9)


def test_batched_evaluation_matches_one_by_one():
    rng = np.random.default_rng(3)
    pop = rng.uniform(0, 100, size=(5, 10, 2))
    t = np.linspace(0, 1, 13)
    batch = bezier.evaluate(pop, t)
    assert batch.shape == (5, 13, 2)
    for i in range(5):
        assert np.allclose(batch[i], bezier.evaluate(pop[i], t))
    assert np.allclose(bezier.length_fixed(pop), [bezier.arc_length(p) for p in pop], rtol=1e-3)


def test_adaptive_length_reaches_1e_minus_6_on_a_wiggly_degree_9_curve():
    rng = np.random.default_rng(0)
    ctrl = rng.uniform(0, 160, size=(10, 2))
    reference = bezier.arc_length(ctrl, rtol=1e-13)
    t = np.linspace(0, 1, 2_000_001)
    pts = bezier.evaluate(ctrl, t)
    polyline = float(np.linalg.norm(np.diff(pts, axis=0), axis=1).sum())
    assert bezier.arc_length(ctrl) == pytest.approx(reference, rel=1e-9)
    assert polyline == pytest.approx(reference, rel=1e-6)


class TestCompositeC2:
    def test_joins_are_c2_with_zero_curvature(self):
        pts = np.array([[0.0, 0.0], [30.0, 5.0], [40.0, 40.0], [80.0, 50.0]])
        path = bezier.composite_c2(pts)
        for a, b in zip(path.segments, path.segments[1:]):
            assert np.array_equal(a[-1], b[0])
            d1a = bezier.derivative(a, np.array([1.0]))[0]
            d1b = bezier.derivative(b, np.array([0.0]))[0]
            assert np.allclose(d1a, d1b)
            assert np.allclose(bezier.derivative(a, np.array([1.0]), 2)[0], 0.0, atol=1e-9)
            assert np.allclose(bezier.derivative(b, np.array([0.0]), 2)[0], 0.0, atol=1e-9)

    def test_passes_through_the_via_points(self):
        pts = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]])
        path = bezier.composite_c2(pts)
        assert np.array_equal(path.start, pts[0]) and np.array_equal(path.end, pts[-1])
        assert np.array_equal(path.segments[0][-1], pts[1])

    def test_two_points_give_a_straight_line(self):
        path = bezier.composite_c2(np.array([[0.0, 0.0], [3.0, 4.0]]))
        assert path.length() == pytest.approx(5.0)
        assert path.max_abs_curvature() == pytest.approx(0.0, abs=1e-12)


class TestPath:
    def test_rejects_disjoint_segments(self):
        with pytest.raises(ValueError):
            bezier.Path((np.array([[0.0, 0], [1, 0]]), np.array([[2.0, 0], [3, 0]])))

    def test_samples_run_from_start_to_end_with_exact_arc_length(self):
        ctrl = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 1.0]])
        path = bezier.Path((ctrl, np.array([[2.0, 1.0], [2.0, 5.0]])))
        s = path.sample(0.1)
        assert s["s"][0] == 0.0
        assert s["s"][-1] == pytest.approx(path.length(), rel=1e-12)
        assert np.all(np.diff(s["s"]) > 0)
        assert (s["x"][-1], s["y"][-1]) == (2.0, 5.0)
        assert s["curvature"][-1] == 0.0  # the straight piece
        assert s["heading"][-1] == pytest.approx(math.pi / 2)

    def test_polyline_length_and_reversal(self):
        path = bezier.Path.polyline(np.array([[0.0, 0.0], [3.0, 4.0], [3.0, 10.0]]))
        assert path.length() == pytest.approx(11.0)
        assert path.reversed().length() == pytest.approx(11.0)
        assert np.array_equal(path.reversed().start, [3.0, 10.0])

    def test_max_curvature_of_the_quarter_circle_cubic(self):
        c = 4.0 / 3.0 * (math.sqrt(2.0) - 1.0)
        ctrl = np.array([[10.0, 0.0], [10.0, 10 * c], [10 * c, 10.0], [0.0, 10.0]])
        k = bezier.curvature(ctrl, np.linspace(0, 1, 100_001))
        assert bezier.Path.single(ctrl).max_abs_curvature() == pytest.approx(k.max(), rel=1e-9)
        assert 0.1 < k.max() < 0.101


# the paper's GA on a 5x3 map, --seed 2 (a review): a degree-8 curve whose speed nearly
# vanishes at t ~ 0.93606, where it turns sharply; its curvature on the measuring grid peaks
# at 44.09 elsewhere, and the export said 44.09
SPIKE = np.array([[5.0, 5.0], [15.0, 15.0], [25.0, 35.0], [35.0, 15.0], [15.0, 25.0],
                  [65.0, 25.0], [55.0, 25.0], [35.0, 25.0], [45.0, 25.0]])


def test_max_curvature_finds_a_spike_between_grid_points_away_from_the_grid_peak():
    dense = np.abs(bezier.curvature(SPIKE, np.linspace(0.9355, 0.9365, 1_000_001))).max()
    assert dense > 6.6e5
    assert bezier.max_abs_curvature(SPIKE) == pytest.approx(dense, rel=1e-6)
    assert batch.max_abs_curvature((SPIKE,))[0] == pytest.approx(dense, rel=1e-6)
    assert bezier.Path.single(SPIKE).max_abs_curvature() == pytest.approx(dense, rel=1e-6)


# control points at cell centres of a small map, as the paper's GA lays them: near-cusps
cell_polys = st.integers(3, 9).flatmap(
    lambda n: arrays(float, (n + 1, 2), elements=st.integers(0, 6).map(lambda v: 10.0 * v + 5)))


# a review's two misses of the search that zoomed in on the grid's peak and the speed's dips
# only: two near-equal peaks ranked wrong by the grid (0.627263 measured, 0.629900 true), and
# a near-cusp's peak 1.5 grid steps from the dip (13653.2 measured, 14515.2 true)
TWIN_PEAKS = np.array([[45, 15], [25, 25], [45, 5], [45, 55], [15, 25], [55, 55], [5, 45],
                       [5, 25], [45, 25], [55, 55]], dtype=float)
BESIDE_THE_DIP = np.array([[94.43528351196072, 21.891389120624904],
                           [99.43676408160266, 21.891345388889203],
                           [92.59829312477132, 21.894354569804136],
                           [101.94846097687032, 21.9004091758045]])


@settings(max_examples=150, deadline=None)
@given(cell_polys)
@example(SPIKE)
@example(TWIN_PEAKS)
@example(BESIDE_THE_DIP)
def test_max_curvature_is_never_below_what_a_dense_grid_sees(ctrl):
    """The measured maximum is at least the curvature at each of 20,001 parameters: the
    search zooms in, from a grid of 257, on every place a peak may be (the grid's highest
    peaks, the speed's dips; bezier.peak_places), and no place it leaves out should hold one
    a finer grid sees. (The review's own search of 20,000 such curves and 150,000 random ones
    of degrees 3, 5 and 9 found none below an 8,001-point grid.)"""
    k = np.abs(bezier.curvature(ctrl, np.linspace(0.0, 1.0, 20_001)))
    got = bezier.max_abs_curvature(ctrl)
    assert batch.max_abs_curvature((ctrl,))[0] == got or (
        got == pytest.approx(batch.max_abs_curvature((ctrl,))[0], rel=1e-9))
    if math.isinf(got):
        return                                      # a cusp or a turn on the spot
    assert np.isfinite(k).all()
    assert got >= k.max() * (1 - 1e-9)


def test_convex_hull_of_a_square_with_its_centre():
    hull = bezier.convex_hull([[0, 0], [2, 0], [2, 2], [0, 2], [1, 1]])
    assert hull.tolist() == [[0, 0], [2, 0], [2, 2], [0, 2]]  # counter-clockwise, no centre


@given(arrays(float, st.tuples(st.integers(3, 12), st.just(2)), elements=coords))
def test_every_point_lies_in_the_convex_hull(pts):
    hull = bezier.convex_hull(pts)
    if len(hull) < 3:
        return
    edges = np.roll(hull, -1, axis=0) - hull
    rel = pts[:, None, :] - hull[None, :, :]
    cross = edges[None, :, 0] * rel[..., 1] - edges[None, :, 1] * rel[..., 0]
    scale = 1.0 + float(np.abs(pts).max()) ** 2
    assert np.all(cross >= -1e-9 * scale)


def test_length_across_a_near_cusp():
    # found by hypothesis: x' changes sign where y' is tiny, a sharp valley in the speed
    ctrl = np.array([[-33.125, 0.0], [99.0, 0.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0],
                     [0.0, 0.0625]])
    left, right = bezier.split(ctrl, 0.5)
    t = np.linspace(0, 1, 2_000_001)
    pts = bezier.evaluate(ctrl, t)
    dense = float(np.linalg.norm(np.diff(pts, axis=0), axis=1).sum())
    whole = bezier.arc_length(ctrl)
    assert whole == pytest.approx(dense, rel=1e-8)
    assert bezier.arc_length(left) + bezier.arc_length(right) == pytest.approx(whole, rel=1e-9)


# -- Path: construction and corners ---------------------------------------------------------------

def test_a_right_angle_join_is_the_first_corner_and_a_smooth_join_none():
    square = bezier.Path.polyline(np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 0.0], [2.0, 3.0]]))
    # a doubled point (a zero-length piece) hides no turn: the path turns on the spot there,
    # and the first join already sees it (this was certified |curvature| <= 0 before)
    assert square.first_corner() == (0, pytest.approx(90.0))
    # starting with the zero-length piece there is no direction before the turn: no corner
    assert bezier.Path(square.segments[1:]).first_corner() is None
    smooth = bezier.Path((np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]]),
                          np.array([[2.0, 0.0], [3.0, 0.0], [3.0, 1.0]])))
    assert smooth.first_corner() is None
    turn = bezier.Path((np.array([[0.0, 0.0], [1.0, 0.0]]), np.array([[1.0, 0.0], [2.0, 1.0]]),
                        np.array([[2.0, 1.0], [2.0, 1.0], [2.0, 5.0]])))
    k, deg = turn.first_corner()
    assert k == 0 and deg == pytest.approx(45.0)
    # the second join: (1, 1) in, (0, 4) out past the doubled point: 45 degrees too
    assert bezier.Path(turn.segments[1:]).first_corner() == (0, pytest.approx(45.0))


def test_a_corner_between_tiny_or_huge_tangents_is_still_found():
    for scale in (1e-200, 1e200):
        p = bezier.Path.polyline(np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]]) * scale)
        assert p.first_corner() == (0, pytest.approx(90.0))


def test_a_path_of_one_degenerate_piece_or_of_points_only_has_no_corner():
    dots = bezier.Path.polyline(np.array([[1.0, 1.0], [1.0, 1.0], [1.0, 1.0]]))
    assert dots.first_corner() is None
    assert bezier.Path.single(np.array([[0.0, 0.0], [1.0, 0.0]])).first_corner() is None


def _first_corner_one_by_one(path):
    """The definition, join by join: the nearest different control point either side, and a
    jump above CORNER_ULPS units in the last place of the points over the tangents' sizes, or
    above CORNER_MAX."""
    pts = [tuple(p) for p in path.control_points()]
    eps = np.finfo(float).eps

    def beyond(i, step):      # the nearest point either way that differs from pts[i]
        j = pts[i]
        while 0 <= i + step < len(pts) and pts[i + step] == j:
            i += step
        return pts[i + step] if 0 <= i + step < len(pts) else None
    at = 0
    for k, seg in enumerate(path.segments[:-1]):
        at += len(seg) - 1
        j = pts[at]
        a, b = beyond(at, -1), beyond(at, 1)
        if a is None or b is None:
            continue
        out, into = np.subtract(j, a), np.subtract(b, j)
        turn = abs(math.atan2(out[0] * into[1] - out[1] * into[0], out @ into))
        size = max(np.abs(a).max(), np.abs(j).max(), np.abs(b).max())
        tol = bezier.CORNER_ULPS * eps * size * (1 / np.abs(out).max() + 1 / np.abs(into).max())
        if turn > min(tol, bezier.CORNER_MAX):
            return k, math.degrees(turn)
    return None


small_ints = st.integers(-3, 3).map(float)


@settings(max_examples=200)
@given(st.lists(arrays(float, (3, 2), elements=small_ints), min_size=1, max_size=8),
       st.booleans())
def test_first_corner_is_the_first_join_at_an_angle(pieces, smooth_some):
    # pieces on a small integer lattice, so doubled points and straight joins are common
    segs = []
    for p in pieces:
        p = p.copy()
        if segs:
            p[0] = segs[-1][-1]
            if smooth_some:          # continue straight on: the tangent carries over
                p[1] = 2 * p[0] - segs[-1][-2]
        segs.append(p)
    path = bezier.Path(tuple(segs))
    want = _first_corner_one_by_one(path)
    got = path.first_corner()
    if want is None:
        assert got is None
    else:
        assert got[0] == want[0] and got[1] == pytest.approx(want[1], abs=1e-9)


def test_stacked_pieces_make_the_same_read_only_path_as_a_tuple():
    stack = np.arange(24, dtype=float).reshape(3, 4, 2)
    stack[1, 0], stack[2, 0] = stack[0, 3], stack[1, 3]
    a, b = bezier.Path(stack), bezier.Path(tuple(stack))
    assert len(a.segments) == 3
    for s, t in zip(a.segments, b.segments):
        assert np.array_equal(s, t) and not s.flags.writeable
    stack[0, 0] = -1.0                         # the path copied its input
    assert a.segments[0][0, 0] == 0.0
    with pytest.raises(ValueError):
        a.segments[1][0, 0] = 5.0


@pytest.mark.parametrize("make", [lambda s: s, tuple])
def test_pieces_that_do_not_join_are_refused_stacked_or_not(make):
    stack = np.zeros((2, 3, 2))
    stack[1] = 1.0
    with pytest.raises(ValueError, match="join end to start"):
        bezier.Path(make(stack))
    with pytest.raises(ValueError, match="two or more 2-D"):
        bezier.Path(make(np.zeros((2, 1, 2))))
    with pytest.raises(ValueError, match="two or more 2-D"):
        bezier.Path(make(np.zeros((2, 3, 3))))


@pytest.mark.parametrize("d", [1e-13, 1e-12, 1e-9])
def test_a_turn_behind_a_tangent_a_few_ulps_long_is_a_corner(d):
    # the tolerance grows as the tangent shrinks; a 90 degree turn on the spot at (1000, 1000)
    # behind a leg of 1e-13 was excused by it (review): it never exceeds CORNER_MAX now
    poly = bezier.Path.polyline(np.array([(0.0, 1e3), (1e3, 1e3), (1e3, 1e3 + d), (1e3, 2e3)]))
    assert poly.first_corner() == (0, pytest.approx(90.0))
    assert poly.max_abs_curvature() == math.inf
    a = np.array([[0.0, 1e3], [300.0, 1e3], [600.0, 1e3], [1e3, 1e3]])
    b = np.array([[1e3, 1e3], [1e3, 1e3 + d], [1e3, 1e3 + 2 * d], [1e3, 2e3]])
    assert bezier.Path((a, b)).first_corner() == (0, pytest.approx(90.0))


def test_a_turn_back_along_the_line_by_a_few_ulps_is_a_corner():
    # (review) with points near each other taken as one, joins inside such a run compared
    # only the points outside it, and a turn back along the line of travel disappeared
    out_and_back = [(0, 1e3), (1e3, 1e3), (1e3 + 2e-10, 1e3), (1e3, 1e3), (2e3, 1e3)]
    assert bezier.Path.polyline(np.array(out_and_back)).first_corner() == (1, 180.0)
    hook = [(0, 1e3), (1e3, 1e3), (1e3 - 2e-10, 1e3)]
    assert bezier.Path.polyline(np.array(hook)).first_corner() == (0, 180.0)
    # and a staircase of right angles at subnormal scale (0 * inf made the tolerance NaN)
    stairs = np.array([[0, 0], [1, 0], [1, 1], [2, 1]]) * 5e-324
    assert bezier.Path.polyline(stairs).first_corner() == (0, 90.0)
