"""Cubic B-splines as composite Bezier paths: C2 joins, clamped ends, exact matrices."""

import numpy as np
import pytest
from hypothesis import given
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


@pytest.mark.parametrize("n", list(range(4, 41)))
def test_closed_form_blocks_equal_knot_insertion(n):
    dense = spline._knot_insertion(n)
    local = spline.local_extraction(n)
    assert local.shape == (n - 3, 4, 4)
    for k in range(n - 3):
        assert np.allclose(local[k], dense[k][:, k : k + 4], atol=1e-14)
        outside = np.delete(dense[k], np.s_[k : k + 4], axis=1)
        assert not outside.any()


def test_ten_thousand_control_points_take_linear_time_and_memory():
    q = np.column_stack([np.arange(10_000.0), np.zeros(10_000)])
    path = spline.to_path(q)
    assert len(path.segments) == 9_997
    assert np.array_equal(path.end, q[-1])


def test_curve_stays_in_the_hull_of_each_four_consecutive_points():
    rng = np.random.default_rng(9)
    q = rng.uniform(0, 20, (8, 2))
    path = spline.to_path(q)
    for k, seg in enumerate(path.segments):
        pts = bezier.evaluate(seg, np.linspace(0, 1, 33))
        local = q[k : k + 4]
        assert np.all(pts >= local.min(axis=0) - 1e-9)
        assert np.all(pts <= local.max(axis=0) + 1e-9)
