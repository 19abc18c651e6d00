"""Queries are checked before any GA runs: bounds, occupancy, distinctness, connectivity."""

import pytest

from bgtui.core.model.grid import Grid
from bgtui.core.model.problem import PlanError, Problem, reachable

WALLED = Grid.from_rows([
    "..@..",
    "..@..",
    "..@..",
])
PINCH = Grid.from_rows([
    ".@",
    "@.",
])


def test_a_full_wall_makes_the_goal_unreachable():
    with pytest.raises(PlanError, match="unreachable"):
        Problem(WALLED, (0, 0), (4, 0)).validate()


def test_a_diagonal_pinch_does_not_connect_closed_squares():
    # the two free cells touch only at a corner that belongs to both occupied squares
    assert not reachable(PINCH, (0, 1), (1, 0))


def test_occupied_start_goal_and_same_cell_are_refused():
    with pytest.raises(PlanError, match="start cell 2 .* occupied"):
        Problem(WALLED, (2, 0), (0, 0)).validate()
    with pytest.raises(PlanError, match="goal .* occupied"):
        Problem(WALLED, (0, 0), (2, 1)).validate()
    with pytest.raises(PlanError, match="same cell"):
        Problem(WALLED, (0, 0), (0, 0)).validate()


def test_parse_names_the_argument():
    with pytest.raises(PlanError, match="--goal"):
        Problem.parse(WALLED, "0", "99")
    p = Problem.parse(WALLED, "0", "1,2")
    assert (p.start, p.goal) == ((0, 0), (1, 2))
    p.validate()
