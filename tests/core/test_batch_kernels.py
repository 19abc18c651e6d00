"""Path measurements batched over pieces of one degree agree with the one-curve kernels."""

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from bgtui.core.curves import batch, bezier, spline

# coordinates on a 1/8 grid: distinct points, coincident ones (cusps) and collinear runs are all
# common, without the subnormal values that make any arc length meaningless
polygons = st.integers(4, 40).flatmap(
    lambda n: arrays(np.int64, (n, 2), elements=st.integers(-160, 160)).map(lambda a: a / 8.0))


@settings(max_examples=60, deadline=None)
@given(polygons)
def test_lengths_agree_with_adaptive_quadrature_per_piece(q):
    path = spline.to_path(q)
    got = batch.lengths(path.segments)
    ref = [bezier.arc_length(s) for s in path.segments]
    assert got == pytest.approx(ref, rel=1e-9, abs=1e-12)


# a near-cusp on a piece 8.1 long: one search found a peak of 762,420, the other 1,524,839
NEAR_CUSP = np.array([[129, 129]] * 23 + [[126, 129], [129, 129], [129, -1]] + [[129, 129]] * 3
                     ) / 8.0


# a straight piece that stops at its end, next to one that turns back: zooming in on the
# stop (a dip of the speed), one search rounded its speed to 0 and called it a spike, the other
# to 1e-32 and found no turn (hypothesis)
STOP = np.array([[51, 51], [51, 51], [51, 51], [-15, 51], [51, 51], [51, 51], [51, 51]]) / 8.0


@settings(max_examples=60, deadline=None)
@given(polygons)
@example(NEAR_CUSP)
@example(STOP)
def test_max_curvature_agrees_with_the_one_curve_search(q):
    path = spline.to_path(q)
    got = batch.max_abs_curvature(path.segments)
    ref = [bezier.max_abs_curvature(s) for s in path.segments]
    for a, b, seg in zip(got, ref, path.segments):
        length = bezier.arc_length(seg)
        if length < 1e-9:                        # a piece that is a point has no curvature
            continue
        # at a near-cusp (a turning radius under 1/10,000 of the piece's length) the peak is a
        # numerical spike: both must see one, of no fixed height (a bound of 1e6 on the
        # curvature alone let the near-cusp above through as a plain peak)
        if b * length > 1e4:
            assert a * length > 1e4
        else:
            assert a == pytest.approx(b, rel=1e-6, abs=1e-12)


@st.composite
def walks(draw):
    """Control polygons as a planner makes them: steps of 0.3 to 3 that turn by less than 110
    degrees (no back-and-forth, where the curve would have a cusp)."""
    n = draw(st.integers(4, 30))
    turns = draw(st.lists(st.floats(-1.9, 1.9), min_size=n - 1, max_size=n - 1))
    steps = draw(st.lists(st.floats(0.3, 3.0), min_size=n - 1, max_size=n - 1))
    heading = np.cumsum(turns)
    d = np.column_stack([np.cos(heading), np.sin(heading)]) * np.array(steps)[:, None]
    return np.vstack([[0.0, 0.0], np.cumsum(d, axis=0)])


@settings(max_examples=40, deadline=None)
@given(walks())
def test_samples_are_on_the_curve_with_their_arc_length_and_curvature(q):
    path = spline.to_path(q)
    if path.length() < 1e-9:                          # all one point: nothing to sample
        return
    s = path.sample(0.5)
    assert s["s"][0] == 0.0 and np.all(np.diff(s["s"]) >= -1e-12)
    assert s["s"][-1] == pytest.approx(path.length(), rel=1e-9, abs=1e-12)
    assert (s["x"][0], s["y"][0]) == tuple(q[0]) and (s["x"][-1], s["y"][-1]) == tuple(q[-1])
    # every sample lies on some piece, where that piece's curvature is the one reported
    pts = np.column_stack([s["x"], s["y"]])
    for seg in path.segments[:3]:
        if bezier.arc_length(seg) < 1e-6:            # a point: it has no curvature
            continue
        t = np.linspace(0, 1, 4001)
        on = bezier.evaluate(seg, t)
        d = np.hypot(*(pts[:, None, :] - on[None, :, :]).transpose(2, 0, 1))
        hit = d.min(axis=1) < 1e-9
        if hit.any():
            k = bezier.curvature(seg, t[d[hit].argmin(axis=1)])
            # where the speed vanishes (a cusp) the curvature is a numerical spike: skip it
            finite = (np.abs(k) < 1e6) & (np.abs(s["curvature"][hit]) < 1e6)
            assert s["curvature"][hit][finite] == pytest.approx(k[finite], rel=1e-3, abs=1e-6)


def test_a_path_of_mixed_degrees_is_measured_by_groups():
    line = np.array([[0.0, 0.0], [3.0, 4.0]])
    cubic = np.array([[3.0, 4.0], [4.0, 5.0], [6.0, 5.0], [7.0, 4.0]])
    quad = np.array([[7.0, 4.0], [8.0, 3.0], [9.0, 4.0]])
    path = bezier.Path((line, cubic, quad))
    assert path.segment_lengths()[0] == 5.0
    assert path.segment_lengths()[1:] == pytest.approx(
        [bezier.arc_length(cubic), bezier.arc_length(quad)], rel=1e-12)
    assert path.max_abs_curvature() == float("inf")      # the line meets the cubic at a corner


def test_a_polyline_corner_is_unbounded_curvature_and_a_straight_one_zero():
    bent = bezier.Path.polyline(np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]]))
    assert bent.first_corner() == (0, pytest.approx(90.0))
    assert bent.max_abs_curvature() == float("inf")
    straight = bezier.Path.polyline(np.array([[0.0, 0.0], [1.0, 0.0], [3.0, 0.0]]))
    assert straight.first_corner() is None and straight.max_abs_curvature() == 0.0


def test_a_piece_that_turns_back_has_unbounded_curvature_and_an_arc_its_own():
    # straight out and back inside one piece: 0 at every grid point (the cross product is
    # exactly 0), yet the piece turns 180 degrees on the spot -- the export said 0
    back = np.array([[0.5, 1.5], [1.5, 1.5], [0.6, 1.5]])
    assert batch.max_abs_curvature((back,))[0] == float("inf")
    # a quarter circle turns 90 degrees over the piece: finite, its own peak
    q = 4.0 / 3.0 * (np.sqrt(2.0) - 1.0)
    arc = np.array([[1.0, 0.0], [1.0, q], [q, 1.0], [0.0, 1.0]])
    peak = np.abs(bezier.curvature(arc, np.linspace(0, 1, 100_001))).max()
    assert batch.max_abs_curvature((arc,))[0] == pytest.approx(peak, rel=1e-9)


def test_a_hairpin_that_turns_back_smoothly_keeps_its_finite_peak():
    # 180 degrees within a grid step or two, but round a radius of ~4e-5: finite, not a stop
    hairpin = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1e-4], [0.0, 1e-4]])
    assert not bezier.turns_back(hairpin[None], np.linspace(0.0, 1.0, 257))[0]
    k = batch.max_abs_curvature((hairpin,))[0]
    assert np.isfinite(k) and k == pytest.approx(bezier.max_abs_curvature(hairpin), rel=1e-6)
    assert k > 1e8


# (review) curves whose tangent reverses off the grid, checked exactly with fractions: the
# halving went on below the tangent's rounding, where which half turns back is noise, and
# dropped them as smooth, reporting 550.8 and 30.3 -- the latter below the 187.97 that the
# curvature certificate itself finds on the same curve
TURN_BACK_QUARTIC = [[0.6273764788355353, 0.4017070914409699],
                     [0.9279739638093094, 0.379789222981791],
                     [1.0535713149315853, 0.41109817183888686],
                     [0.9680833085627925, 0.38657362433647885],
                     [0.9818364896873997, 0.40263635096389705]]
TURN_BACK_DEGREE_20 = [
    [0.000147172101078509, 0.00030715749818858415], [0.010602533939176633, 0.005207455454399191],
    [0.01681712073203731, 0.00824100050492066], [0.018620217923367974, 0.00919377864322008],
    [0.015779289549028727, 0.007847300064842551], [0.007978358967677025, 0.003994799317318665],
    [-0.005200191635566644, -0.002552802862626216], [-0.02429259128427649, -0.01197067563937831],
    [-0.04996924981076511, -0.024433747190495278], [-0.08304549283563055, -0.04013958332212069],
    [-0.12447973044738955, -0.05933800312622764], [-0.17534657510683696, -0.08236375974186731],
    [-0.236768340462084, -0.10967056308155128], [-0.30978714728311924, -0.14187197672065796],
    [-0.39516746113047774, -0.1798061677432242], [-0.4931473533369869, -0.22464501245442647],
    [-0.6032137252776376, -0.2780160910662251], [-0.72400276021779, -0.3417814260419319],
    [-0.8528089784900408, -0.41585549927885057], [-0.977913189342617, -0.4898083791745112],
    [-1.0308879733440508, -0.4534132660738736]]


@pytest.mark.parametrize("points, at", [(TURN_BACK_QUARTIC, 0.6934138670),
                                        (TURN_BACK_DEGREE_20, 0.1227)])
def test_a_turn_back_below_the_tangents_rounding_is_still_a_turn_back(points, at):
    from fractions import Fraction
    from math import comb

    c = np.array(points)
    n = len(c) - 1

    def exact_tangent(t):
        t = Fraction(t)
        return [sum(comb(n - 1, i) * t**i * (1 - t) ** (n - 1 - i)
                    * n * (Fraction(c[i + 1][d]) - Fraction(c[i][d])) for i in range(n))
                for d in (0, 1)]
    lo, hi = exact_tangent(at - 1e-4), exact_tangent(at + 1e-4)
    assert lo[0] * hi[0] + lo[1] * hi[1] < 0                 # the tangent does reverse
    assert bezier.turns_back(c[None], np.linspace(0.0, 1.0, 257))[0]
    assert bezier.Path.single(c).max_abs_curvature() == float("inf")
    assert batch.max_abs_curvature((c,))[0] == float("inf")


def test_a_turn_back_at_a_halving_midpoint_or_after_a_hairpin_is_still_found():
    # (review) the tangent exactly 0 at a midpoint of the halving read as a smooth turn, and
    # only the first grid step that turned more than a right angle was looked at
    t0 = 257 / 512
    back = np.array([[0.0, 0.0], [-t0 / 2, 0.0], [-t0 / 2 + (1 - t0) / 2, 0.0]])
    assert bezier.max_abs_curvature(back) == float("inf")
    assert batch.max_abs_curvature((back,))[0] == float("inf")
    # P'(t) = (t - 0.7) ((t - 0.2), 1e-4): a hairpin round t = 0.2, then a cusp at t = 0.7
    hodo_power = np.array([[0.14, -0.7e-4], [-0.9, 1e-4], [1.0, 0.0]])      # x', y' by power
    p0 = np.zeros(2)
    ctrl = np.array([p0, p0 + hodo_power[0] / 3,
                     p0 + 2 * hodo_power[0] / 3 + hodo_power[1] / 6,
                     p0 + hodo_power[0] + hodo_power[1] / 2 + hodo_power[2] / 3])
    t = np.linspace(0.0, 1.0, 11)
    want = np.stack([np.polyval([1 / 3, -0.45, 0.14, 0], t), np.polyval([0, 0.5e-4, -0.7e-4, 0],
                                                                        t)], axis=1)
    assert np.allclose(bezier.evaluate(ctrl[None], t)[0], want, atol=1e-12)   # the curve meant
    assert batch.max_abs_curvature((ctrl,))[0] == float("inf")
