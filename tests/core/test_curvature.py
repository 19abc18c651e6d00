"""The curvature certifier proves |kappa| <= limit, or finds a violation."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from bgtui.core.curves import bezier
from bgtui.core.curves.curvature import bernstein_parts, certify_curvature

QUARTER = 4.0 / 3.0 * (math.sqrt(2.0) - 1.0)
ARC10 = np.array([[10.0, 0.0], [10.0, 10 * QUARTER], [10 * QUARTER, 10.0], [0.0, 10.0]])


def test_bernstein_parts_reproduce_cross_product_and_speed():
    rng = np.random.default_rng(4)
    ctrl = rng.uniform(0, 10, (6, 2))
    cross, s2 = bernstein_parts(ctrl)
    t = np.linspace(0, 1, 9)
    d1, d2 = bezier.derivative(ctrl, t, 1), bezier.derivative(ctrl, t, 2)
    assert np.allclose(bezier.bernstein(len(cross) - 1, t) @ cross,
                       d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0])
    assert np.allclose(bezier.bernstein(len(s2) - 1, t) @ s2, (d1**2).sum(axis=1))


def test_quarter_circle_of_radius_10_against_limits_either_side_of_its_peak():
    peak = float(np.abs(bezier.curvature(ARC10, np.linspace(0, 1, 200_001))).max())
    assert 0.1 < peak < 0.101
    ok = certify_curvature(bezier.Path.single(ARC10), peak * 1.001)
    assert ok.ok and ok.bound <= peak * 1.001
    bad = certify_curvature(bezier.Path.single(ARC10), peak * 0.999)
    assert not bad.ok and bad.bound > peak * 0.999


def test_straight_pieces_have_zero_curvature_and_a_polyline_corner_unbounded():
    straight = bezier.Path.polyline(np.array([[0.0, 0.0], [5.0, 0.0], [9.0, 0.0]]))
    assert certify_curvature(straight, 1e-9).ok
    corner = bezier.Path.polyline(np.array([[0.0, 0.0], [5.0, 0.0], [5.0, 5.0]]))
    cert = certify_curvature(corner, 1e6)
    assert not cert.ok and cert.bound == math.inf and "90 degrees" in cert.reason


def test_many_pieces_are_certified_together_and_the_worst_is_named():
    # 60 G1-joined S-shaped cubics; piece 37 has shorter handles, so it bends harder
    d = np.array([1.0 / 3.0, 0.2])
    pieces = []
    for k in range(60):
        p0, p3 = np.array([k, 0.0]), np.array([k + 1.0, 0.0])
        lam = 0.5 if k == 37 else 1.0
        pieces.append(np.array([p0, p0 + lam * d, p3 - lam * d, p3]))
    path = bezier.Path(tuple(pieces))
    t = np.linspace(0, 1, 20001)
    peaks = [float(np.abs(bezier.curvature(q, t)).max()) for q in pieces]
    assert max(peaks) == peaks[37] > 1.2 * peaks[0]
    cert = certify_curvature(path, peaks[0] * 1.001)
    assert not cert.ok and "segment 37" in cert.reason
    assert certify_curvature(path, peaks[37] * 1.001).ok


def test_a_cusp_is_never_certified():
    cusp = np.array([[0.0, 0.0], [1.0, 1.0], [1.0, 1.0], [0.0, 0.0]])
    assert not certify_curvature(bezier.Path.single(cusp), 1e6).ok


@settings(max_examples=40, deadline=None)
@given(arrays(float, (5, 2), elements=st.floats(0, 50)))
def test_a_certified_limit_holds_on_a_dense_sample(ctrl):
    dense = np.abs(bezier.curvature(ctrl, np.linspace(0, 1, 4001)))
    if not np.all(np.isfinite(dense)):
        return
    limit = float(dense.max()) * 1.05 + 1e-6
    cert = certify_curvature(bezier.Path.single(ctrl), limit)
    if cert.ok:
        assert np.all(dense <= limit * (1 + 1e-9))
    if dense.max() > 1e-6:  # a straight (collinear, cusp-free) curve has kappa = 0 exactly
        tight = certify_curvature(bezier.Path.single(ctrl), float(dense.max()) * 0.99)
        assert not tight.ok


def test_a_polyline_turning_at_a_doubled_point_is_not_certified_smooth():
    # east to (2, 0), a zero-length piece there, then north: a right angle on the spot, which
    # the certificate once proved |curvature| <= 0 for (each join had a zero-length side)
    path = bezier.Path.polyline(np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 0.0], [2.0, 3.0]]))
    cert = certify_curvature(path, 0.1)
    assert not cert.ok and cert.bound == float("inf") and cert.segment == 0
    assert "turns 90 degrees on the spot" in cert.reason
    assert path.max_abs_curvature() == float("inf")


def _reversing(degree: int, direction) -> np.ndarray:
    """A straight piece of ``degree`` that runs out along ``direction`` and comes back part of
    the way: it stops and turns 180 degrees on the spot inside the piece."""
    u = np.asarray(direction, dtype=float) / np.hypot(*direction)
    along = np.concatenate([[0.0], np.linspace(1.0, 2.0, degree - 1), [0.4]])
    return np.array([0.5, 1.5]) + along[:, None] * u


def test_a_straight_piece_that_turns_back_on_itself_is_never_certified():
    # along an axis or the diagonal its cross product is exactly 0, and 0 / (a speed^2 that
    # rounding made a hair positive) proved |curvature| <= 0 for the turn on the spot
    for degree in (2, 3, 5, 9):
        for direction in ((1, 0), (0, -1), (1, 1), (-1, 1), (3, 1)):
            cert = certify_curvature(bezier.Path.single(_reversing(degree, direction)), 1.0)
            assert not cert.ok and cert.bound > 1.0, (degree, direction, cert)
    # and through the C2 composite of via points that double back, as the paper's curve does
    c2 = bezier.composite_c2(np.array([[0.5, 2.0], [2.5, 2.0], [1.2, 2.0]]), 5)
    assert not certify_curvature(c2, 1.0).ok


def test_a_straight_piece_that_only_runs_on_is_certified_straight():
    for degree in (2, 3, 5):
        ctrl = np.array([0.5, 1.5]) + np.linspace(0.0, 3.0, degree + 1)[:, None] * [1.0, 1.0]
        cert = certify_curvature(bezier.Path.single(ctrl), 1e-9)
        assert cert.ok and cert.bound < 1e-12       # (rounding: the diagonal's is 3e-16)


def test_a_kink_of_a_microradian_is_a_corner_and_a_splines_rounding_is_not():
    th = 1e-6
    d = np.array([math.cos(th), math.sin(th)])
    a = np.array([[0.5, 2.0], [1.0, 2.0], [1.5, 2.0], [2.0, 2.0]])
    b = np.array([2.0, 2.0]) + np.array([0.0, 0.5, 1.0, 1.5])[:, None] * d
    cert = certify_curvature(bezier.Path((a, b)), 0.01)
    assert not cert.ok and "turns 5.73e-05 degrees on the spot" in cert.reason
    # a long C2 spline far from the origin, short pieces: its joins differ by rounding only
    from bgtui.core.curves import spline
    rng = np.random.default_rng(3)
    q = np.array([4000.0, -3000.0]) + np.cumsum(rng.normal(0, 0.01, (3000, 2)), axis=0)
    assert spline.to_path(q).first_corner() is None


def test_the_bound_is_the_same_at_any_scale():
    # squared speeds of 1e310 overflowed to inf and proved a bound of 0; 1e-200 underflowed
    peak = float(np.abs(bezier.curvature(ARC10, np.linspace(0, 1, 200_001))).max())
    for scale in (1e-200, 1e-150, 1e-10, 1.0, 1e10, 1e150, 1e200):
        path = bezier.Path.single(ARC10 * scale)
        ok = certify_curvature(path, peak * 1.001 / scale)
        bad = certify_curvature(path, peak * 0.999 / scale)
        assert ok.ok and not bad.ok, scale
        assert ok.bound * scale == pytest.approx(peak, rel=2e-3)


def test_non_finite_points_and_limits_are_refused():
    ctrl = ARC10.copy()
    ctrl[1, 0] = np.nan
    cert = certify_curvature(bezier.Path.single(ctrl), 1.0)
    assert not cert.ok and "segment 0 has a non-finite control point" == cert.reason
    with pytest.raises(ValueError, match="curvature limit"):
        certify_curvature(bezier.Path.single(ARC10), float("nan"))


def test_control_points_at_1e300_are_judged_at_once():
    # the cross product overflowed to inf - inf = NaN: no interval ever settled, and 2^30 of
    # them were made (out of memory)
    ctrl = np.array([[0.5, 0.5], [1e300, 0.5], [-1e300, 0.5], [0.5, 1.5]])
    cert = certify_curvature(bezier.Path.single(ctrl), 1.0)
    assert not cert.ok


def test_a_straight_piece_that_nearly_stops_but_runs_on_is_certified_straight():
    # x = (t - 1/2)^3 + 1e-7 t: its speed^2 falls to 1e-14 of its largest, below the rounding
    # floor that stops a piece turning back from being settled; it never turns back (review)
    power = np.array([-0.125 + 0.0, 0.75 + 1e-7, -1.5, 1.0])      # lowest degree first
    ctrl = np.zeros((4, 2))
    ctrl[:, 0] = [power[0], power[0] + power[1] / 3,
                  power[0] + 2 * power[1] / 3 + power[2] / 3, power.sum()]
    cert = certify_curvature(bezier.Path.single(ctrl + [0.5, 1.5]), 1.0)
    assert cert.ok and cert.bound == 0.0


def test_a_non_finite_point_of_a_polyline_is_refused():
    poly = bezier.Path.polyline(np.array([[0.0, 0.0], [1.0, 0.0], [np.inf, 5.0], [1.0, 1.0]]))
    cert = certify_curvature(poly, 1.0)
    assert not cert.ok and cert.reason == "segment 1 has a non-finite control point"


def test_a_turn_back_cut_at_a_halving_point_is_not_certified():
    # (review) the velocity along the piece rounds to exactly 0 at t = 1/2, where it turns
    # back: both halves counted as keeping one sign, and the turn was proved |curvature| <= 0
    back = bezier.Path.single(np.array([[0.0, 0.0], [-2.9, 0.0], [-3.0, 0.0], [0.1, 0.0]]))
    assert not certify_curvature(back, 1.0).ok
    from bgtui.core.curves import spline
    q = np.array([[-3.6, 3.5], [4.1, 3.5], [2.6, 3.5], [-2.1, 3.5]])
    assert not certify_curvature(spline.to_path(q), 1.0).ok
    # nor is a piece that is one point, nor one whose differences overflow (out of memory)
    assert not certify_curvature(bezier.Path.single(np.full((4, 2), 1.0)), 1.0).ok
    huge = np.array([[-1e308, 0.0], [1e308, 0.0], [1e308, 1.0], [0.0, 1.0]])
    assert not certify_curvature(bezier.Path.single(huge), 1.0).ok
