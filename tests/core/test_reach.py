"""Can a robot of radius R get there? Decided before any GA runs, with the reason and the place."""

import time

import numpy as np
import pytest

from bgtui.core.geometry import reach
from bgtui.core.geometry.workspace import Workspace
from bgtui.core.model.grid import Grid
from bgtui.core.model.problem import PlanError


def check(rows, start, goal, radius, unit=1.0):
    ws = Workspace(Grid.from_rows(rows).occupied)
    for _ in reach.check(ws, start, goal, radius, unit=unit):
        pass


def test_a_full_wall_makes_the_goal_unreachable():
    with pytest.raises(PlanError, match="unreachable"):
        check(["..@..", "..@..", "..@.."], (0.5, 0.5), (4.5, 0.5), 0.0)


def test_a_diagonal_pinch_does_not_connect_closed_squares():
    # the two free cells touch only at a corner that belongs to both occupied squares
    with pytest.raises(PlanError, match="unreachable"):
        check([".@", "@."], (0.5, 1.5), (1.5, 0.5), 0.0)


def test_start_closer_than_the_radius_to_the_border_says_how_close():
    rows = ["....", "....", "....", "...."]
    check(rows, (0.5, 0.5), (3.5, 3.5), 0.49)
    with pytest.raises(PlanError, match=r"start \(5, 5\) is 5 from the map border; a robot of "
                                         r"radius 6 does not fit"):
        check(rows, (0.5, 0.5), (3.5, 3.5), 0.6, unit=10.0)


def test_goal_next_to_a_wall_names_the_cell():
    rows = ["......", "......", "......", "..@...", "......", "......"]
    with pytest.raises(PlanError, match=r"goal \(2.5, 3.5\) is 0.5 from occupied cell \(2,2\)"):
        check(rows, (4.5, 4.5), (2.5, 3.5), 0.6)


def test_a_corridor_too_narrow_names_its_width_and_place():
    # a 9 x 7 room split by a wall with a one-cell door at column 4
    rows = ["." * 9] * 3 + ["@@@@.@@@@"] + ["." * 9] * 3
    ws = Workspace(Grid.from_rows(rows).occupied)
    s, g = (4.5, 1.5), (4.5, 5.5)
    for _ in reach.check(ws, s, g, 0.45):            # a door one cell wide fits radius < 1/2
        pass
    with pytest.raises(PlanError) as err:
        for _ in reach.check(ws, s, g, 0.7):
            pass
    msg = str(err.value)
    assert "no route for a robot of radius 0.7" in msg
    width = float(msg.split("a radius of about ")[1].split(" ")[0])
    assert 0.45 <= width <= 0.5 + 1e-9
    x, y = (float(v) for v in msg.split("near (")[1].rstrip(")").split(", "))
    assert 4.0 <= x <= 5.0 and 3.0 <= y <= 4.0


def test_a_huge_radius_is_answered_at_once_on_a_big_map():
    occ = np.zeros((1000, 1000), dtype=bool)
    occ[::50, :] = True
    ws = Workspace(occ)
    t0 = time.perf_counter()
    with pytest.raises(PlanError, match="does not fit"):
        for _ in reach.check(ws, (0.5, 1.5), (999.5, 998.5), 1000.0):
            pass
    assert time.perf_counter() - t0 < 5.0   # generous: the benchmark quotes the real figure
