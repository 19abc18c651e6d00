"""Queries get the cheap checks at once: bounds, occupancy, distinctness, points in their cells."""

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from bgtui.core.engine import Planner
from bgtui.core.model.config import PlanConfig
from bgtui.core.model.grid import Grid
from bgtui.core.model.problem import PlanError, Problem, heading_radians

WALLED = Grid.from_rows([
    "..@..",
    "..@..",
    "..@..",
])


def test_occupied_start_goal_and_same_cell_are_refused():
    with pytest.raises(PlanError, match="start cell 2 .* occupied"):
        Problem(WALLED, (2, 0), (0, 0)).validate()
    with pytest.raises(PlanError, match="goal .* occupied"):
        Problem(WALLED, (0, 0), (2, 1)).validate()
    with pytest.raises(PlanError, match="same cell"):
        Problem(WALLED, (0, 0), (0, 0)).validate()


@pytest.mark.parametrize("gap", [1e-12, 1e-8, 9e-6])
def test_points_a_millionth_of_a_cell_apart_are_one_point(gap):
    """@5,5 to @5.00000001,5 on 10-unit cells was an internal error (an empty seed), and
    1e-7 apart "NOT feasible" for a straight line, its curvature all rounding."""
    with pytest.raises(PlanError, match=r"apart, closer than 1e-05 \(a millionth of a cell\)"):
        Problem(WALLED, (0, 0), (0, 0), start_point=(5.0, 5.0),
                goal_point=(5.0 + gap, 5.0)).validate()


def test_points_further_apart_are_planned_as_a_straight_line():
    prob = Problem(WALLED, (0, 0), (0, 0), start_point=(5.0, 5.0), goal_point=(5.0 + 1.1e-5, 5.0))
    prob.validate()
    r = Planner(prob, PlanConfig.for_algorithm("bgtui", seed=0)).run_to_end()
    assert r.feasible and r.length == pytest.approx(1.1e-5, rel=1e-6)


def test_outside_the_map_is_refused():
    with pytest.raises(PlanError, match="outside the 5x3 map"):
        Problem(WALLED, (5, 0), (0, 0)).validate()


def test_a_point_must_lie_in_its_cell_and_be_finite():
    Problem(WALLED, (0, 0), (4, 2), start_point=(1.0, 9.0)).validate()
    with pytest.raises(PlanError, match=r"start point \(12, 5\) is not in cell \(0,0\)"):
        Problem(WALLED, (0, 0), (4, 2), start_point=(12.0, 5.0)).validate()
    with pytest.raises(PlanError, match="finite"):
        Problem(WALLED, (0, 0), (4, 2), goal_point=(math.nan, 5.0)).validate()
    with pytest.raises(PlanError, match="heading"):
        Problem(WALLED, (0, 0), (4, 2), start_heading=math.inf).validate()


def test_points_default_to_cell_centres_and_convert_to_cells():
    p = Problem(WALLED, (0, 0), (4, 2), goal_point=(47.5, 22.5))
    assert p.start_xy.tolist() == [5.0, 5.0]
    assert p.ends_in_cells() == ((0.5, 0.5), (4.75, 2.25))


def test_parse_names_the_argument():
    with pytest.raises(PlanError, match="--goal"):
        Problem.parse(WALLED, "0", "99")
    p = Problem.parse(WALLED, "0", "1,2")
    assert (p.start, p.goal) == ((0, 0), (1, 2))
    p.validate()


def test_a_huge_heading_is_the_heading_it_is_mod_360():
    assert heading_radians(2.0**63) == pytest.approx(math.radians(8.0), abs=1e-15)
    assert heading_radians(36000008.0) == pytest.approx(math.radians(8.0), abs=1e-15)
    assert heading_radians(-370.0) == pytest.approx(math.radians(-10.0), abs=1e-15)
    assert heading_radians(1e300) == pytest.approx(math.radians(math.fmod(1e300, 360.0)))


@given(st.integers(-(2**53), 2**53), st.integers(0, 900))
def test_whole_degrees_reduce_exactly(k, shift):
    """Any whole number of degrees that a float holds exactly (k 2^shift, |k| <= 2^53) is
    its residue mod 360, worked out in integers."""
    n = k << shift
    d = float(n)
    assert int(d) == n
    residue = (abs(n) % 360) * (1 if n >= 0 else -1)              # fmod's sign: the dividend's
    assert heading_radians(d) == pytest.approx(math.radians(residue), abs=1e-12)
    assert -2 * math.pi < heading_radians(d) < 2 * math.pi


@given(st.integers(0, 999), st.integers(0, 999),
       st.floats(1e-3, 1e3, allow_nan=False, allow_infinity=False))
def test_an_end_given_as_a_cell_is_its_centre_exactly_at_any_cell_size(c, r, cs):
    grid = Grid.empty(1000, 1000, cell_size=cs)
    goal = (999 - c, 999 - r) if (c, r) != (999 - c, 999 - r) else (0, 0 if c else 1)
    start, end = Problem(grid, (c, r), goal).ends_in_cells()
    assert start == (c + 0.5, r + 0.5) and end == (goal[0] + 0.5, goal[1] + 0.5)
    # a point given in map units is that point in cells
    p = Problem(grid, (c, r), goal, start_point=((c + 0.25) * cs, (r + 0.75) * cs))
    assert p.ends_in_cells()[0] == ((c + 0.25) * cs / cs, (r + 0.75) * cs / cs)
