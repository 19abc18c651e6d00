"""Cubic B-splines as composite Bezier paths: C2 joins, clamped ends, exact matrices."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from bgtui.core.curves import bezier, spline

polygons = st.integers(4, 12).flatmap(
    lambda n: arrays(float, (n, 2), elements=st.floats(-50, 50)))


@given(polygons)
def test_spline_is_c2_and_clamped(q):
    path = spline.to_path(q)
    assert len(path.segments) == len(q) - 3
    assert np.array_equal(path.start, q[0]) and np.array_equal(path.end, q[-1])
    one, zero = np.array([1.0]), np.array([0.0])
    for a, b in zip(path.segments, path.segments[1:]):
        scale = 1.0 + float(np.abs(q).max())
        assert np.allclose(bezier.derivative(a, one)[0], bezier.derivative(b, zero)[0],
                           atol=1e-9 * scale)
        assert np.allclose(bezier.derivative(a, one, 2)[0], bezier.derivative(b, zero, 2)[0],
                           atol=1e-9 * scale)


def test_four_control_points_are_one_cubic_bezier():
    q = np.array([[0.0, 0.0], [1.0, 2.0], [3.0, 2.0], [4.0, 0.0]])
    (seg,) = spline.to_path(q).segments
    assert np.allclose(seg, q)


@settings(max_examples=25)
@given(polygons)
def test_sample_matrices_evaluate_the_exported_pieces(q):
    p, d, e = spline.sample_matrices(len(q), 5)
    path = spline.to_path(q)
    u = np.linspace(0.0, 1.0, 5, endpoint=False)
    first = path.segments[0]
    assert np.allclose((p @ q)[:5], bezier.evaluate(first, u), atol=1e-9)
    assert np.allclose((d @ q)[:5], bezier.derivative(first, u, 1), atol=1e-8)
    assert np.allclose((e @ q)[:5], bezier.derivative(first, u, 2), atol=1e-7)
    assert np.allclose((p @ q)[-1], q[-1])


def test_curve_stays_in_the_hull_of_each_four_consecutive_points():
    rng = np.random.default_rng(9)
    q = rng.uniform(0, 20, (8, 2))
    path = spline.to_path(q)
    for k, seg in enumerate(path.segments):
        pts = bezier.evaluate(seg, np.linspace(0, 1, 33))
        local = q[k : k + 4]
        assert np.all(pts >= local.min(axis=0) - 1e-9)
        assert np.all(pts <= local.max(axis=0) + 1e-9)
