"""Seeds of the default planner: legs and arcs with the turning radius, joined smoothly, keeping
the clearance from the obstacle corners they turn round, leaving and arriving along headings."""

import math

import numpy as np
import pytest

from bgtui.core.algorithms import seeding
from bgtui.core.curves import spline


def _direction(piece, at_end: bool) -> np.ndarray:
    if piece[0] == "line":
        v = piece[2] - piece[1]
        return v / np.hypot(*v)
    _, c, a, b, sigma = piece
    p = b if at_end else a
    r = p - c
    return sigma * np.array([-r[1], r[0]]) / np.hypot(*r)


def check_g1(pieces):
    """Consecutive pieces meet at one point with one tangent direction."""
    for p, q in zip(pieces, pieces[1:]):
        end = p[2] if p[0] == "line" else p[3]
        start = q[1] if q[0] == "line" else q[2]
        assert np.allclose(end, start, atol=1e-9)
        assert np.allclose(_direction(p, True), _direction(q, False), atol=1e-7)


def test_a_right_angle_turn_is_line_arc_line_with_the_radius():
    w = np.array([[0.5, 0.5], [10.0, 0.5], [10.0, 10.0]])
    pieces = seeding.turning_path(w, 2.0)
    assert [p[0] for p in pieces] == ["line", "arc", "line"]
    check_g1(pieces)
    _, c, a, b, sigma = pieces[1]
    assert np.hypot(*(a - c)) == pytest.approx(2.0) and sigma == 1
    q = seeding.polygon_along(pieces)
    k = spline.to_path(q).max_abs_curvature()
    assert 0.4 <= k <= 0.5 * 1.06              # the B-spline bends a little harder than 1/rho


def test_arcs_keep_the_clearance_from_the_corner_they_turn_round():
    # a path round obstacles grown by squares of 0.3: the corner (10, 0.2) lies behind (10.3,.5)
    w = np.array([[0.5, 0.5], [10.3, 0.5], [10.3, 10.0]])
    corner = np.array([10.0, 0.2])
    for rho in (0.25, 1.0, 3.0):
        pieces = seeding.turning_path(w, rho, grown=0.3, keep=0.25)
        check_g1(pieces)
        pts = seeding.polygon_along(pieces, leg_step=0.2, arc_step=0.05)
        dense = spline.to_path(pts).sample(0.01)
        d = np.hypot(dense["x"] - corner[0], dense["y"] - corner[1])
        assert d.min() >= 0.25 - 0.02 * max(rho, 1.0)


def test_corners_too_close_for_the_radius_turn_tighter_but_stay_joined():
    # an S-bend one cell long: circles of radius 3 cannot make it, smaller ones can
    w = np.array([[0.0, 0.0], [5.0, 0.0], [5.0, 1.0], [10.0, 1.0]])
    pieces = seeding.turning_path(w, 3.0)
    check_g1(pieces)
    radii = [np.hypot(*(p[2] - p[1])) for p in pieces if p[0] == "arc"]
    assert radii and max(radii) < 3.0
    assert np.allclose(pieces[0][1], w[0]) and np.allclose(pieces[-1][2], w[-1])


def test_headings_are_where_the_path_starts_and_ends():
    w = np.array([[0.0, 0.0], [10.0, 0.0]])
    pieces = seeding.turning_path(w, 1.0, start_heading=math.pi / 2, goal_heading=-math.pi / 2)
    check_g1(pieces)
    assert np.allclose(_direction(pieces[0], False), [0.0, 1.0])
    assert np.allclose(_direction(pieces[-1], True), [0.0, -1.0])
    assert np.allclose(pieces[0][2], w[0]) and np.allclose(pieces[-1][3], w[-1])


def test_the_corner_polygon_crowds_points_near_corners():
    w = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]])
    q = seeding.corner_polygon(w, spacing=1.0, corner=0.25)
    near = np.hypot(q[:, 0] - 10.0, q[:, 1]) <= 0.5 + 1e-9
    assert near.sum() >= 4 and np.array_equal(q[0], w[0]) and np.array_equal(q[-1], w[-1])
    assert np.hypot(*np.diff(q, axis=0).T).max() <= 1.0 + 1e-9


def test_resample_keeps_the_ends_and_spaces_points_evenly():
    q = seeding.resample(np.array([[0.0, 0.0], [3.0, 0.0], [3.0, 3.0]]), 7)
    assert len(q) == 7 and np.array_equal(q[0], [0.0, 0.0]) and np.array_equal(q[-1], [3.0, 3.0])
    assert np.allclose(np.hypot(*np.diff(q, axis=0).T), 1.0)


def test_corners_too_close_for_their_circles_turn_sharply_and_the_rest_keep_arcs():
    """A fine staircase (steps of 0.2 with circles that must keep 1.0 from each corner) has no
    room for any circle: those corners turn sharply at their waypoints, and the big corner
    after them keeps its arc. The whole path used to fall back to the bare polyline."""
    stairs = [[10.0, 0.3], [10.3, 0.3], [10.3, 0.6], [10.6, 0.6]]     # right, up, right, up
    w = np.array([[0.0, 0.0], [10.0, 0.0], *stairs, [10.6, 10.0], [0.0, 10.0]])
    pieces = seeding.turning_path(w, 2.0, grown=0.1, keep=1.0)
    for p, q in zip(pieces, pieces[1:]):                 # joined end to start
        end = p[2] if p[0] == "line" else p[3]
        start = q[1] if q[0] == "line" else q[2]
        assert np.allclose(end, start, atol=1e-9)
    assert np.allclose(pieces[0][1], w[0]) and np.allclose(pieces[-1][2], w[-1])
    arcs = [p for p in pieces if p[0] == "arc"]
    assert arcs                                          # the corner at (10.6, 10) at least
    ends = [tuple(np.round(p[2] if p[0] == "line" else p[3], 9)) for p in pieces]
    assert sum(tuple(pt) in ends for pt in stairs) >= 2  # sharp at waypoints of the stairs
