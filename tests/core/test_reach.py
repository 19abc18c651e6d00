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


def test_an_end_within_the_certifiers_tolerance_of_the_radius_is_refused_at_once():
    """A robot a hair (1e-8 of 10-unit cells) under the start's distance fits by less than
    the certifier's tolerance: planned, every curve came out NOT FEASIBLE, 'within 5 of the
    workspace border (distance 5)'. It is an impossible query now, with the digits that
    tell the two apart."""
    rows = ["." * 16] * 16
    with pytest.raises(PlanError) as err:
        check(rows, (0.5, 0.5), (15.5, 15.5), 0.499999999, unit=10.0)
    assert str(err.value) == ("the start (5, 5) is 5 from the map border; a robot of radius "
                              "4.99999999 does not fit there (it is 1e-08 over it, within the "
                              "certifier's tolerance of 1.6e-07)")
    check(rows, (0.5, 0.5), (15.5, 15.5), 0.4999, unit=10.0)      # 1e-3 over: it fits


def test_lengths_are_named_on_a_map_in_metres():
    """On a ROS map the messages gave "0.285 from occupied cell (6,29); a robot of radius 3"
    with no unit, where the app and the batch line say m (a review): each length is named."""
    rows = ["....", "....", "....", "...."]
    ws = Workspace(Grid.from_rows(rows).occupied)
    with pytest.raises(PlanError) as err:
        for _ in reach.check(ws, (0.5, 0.5), (3.5, 3.5), 0.6, unit=0.05, units="m"):
            pass
    assert str(err.value) == ("the start (0.025, 0.025) is 0.025 m from the map border; a "
                              "robot of radius 0.03 m does not fit there")
    room = ["....@....", "....@....", "....@....", ".........", "....@....", "....@....",
            "....@...."]
    ws = Workspace(Grid.from_rows(room).occupied)
    with pytest.raises(PlanError) as err:
        for _ in reach.check(ws, (1.5, 3.5), (7.5, 3.5), 0.6, unit=0.05, units="m"):
            pass
    assert str(err.value).startswith("no route for a robot of radius 0.03 m: the widest "
                                     "passage between")
    assert "leaves room for a radius below 0.02" in str(err.value)
    assert " m (a test that gives the robot a little more room lets " in str(err.value)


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
    # five halvings of [0, 0.7]: the test lets 0.4813 through and stops 0.5031, so the
    # widest passage is below 0.5031 (a bound, printed rounded up), about 0.4813
    below = float(msg.split("a radius below ")[1].split(" ")[0])
    about = float(msg.split("more room lets ")[1].split(" ")[0])
    assert below == 0.5032 and about == 0.4812
    x, y = (float(v) for v in msg.split("near (")[1].rstrip(")").split(", "))
    assert 4.0 <= x <= 5.0 and 3.0 <= y <= 4.0


def test_the_widest_passage_s_bound_is_true_on_both_sides_of_the_door():
    """Below the printed bound a robot gets through the test (a 0.4999 robot fits the
    one-cell door); at it, none does. The review found "about 0.2422 at most" where 0.249 fit."""
    rows = ["." * 9] * 3 + ["@@@@.@@@@"] + ["." * 9] * 3
    ws = Workspace(Grid.from_rows(rows).occupied)
    s, g = (4.5, 1.5), (4.5, 5.5)
    for radius in (0.52, 0.6, 0.9, 1.4):
        with pytest.raises(PlanError) as err:
            for _ in reach.check(ws, s, g, radius):
                pass
        below = float(str(err.value).split("a radius below ")[1].split(" ")[0])
        assert 0.5 <= below <= 0.5 + radius / 32 + 1e-3, (radius, below)
        for _ in reach.check(ws, s, g, 0.4999):
            pass


def test_on_a_big_map_fewer_lattices_measure_the_passage(monkeypatch):
    """A lattice grows over the whole map (0.3 s on the nav2 warehouse; five of them made an
    impossible robot take 2.2 s there): past BISECT_CELLS cells none is grown, and the message
    says where the passage closes at the radius asked."""
    monkeypatch.setattr(reach, "BISECT_CELLS", 62)              # the map has 63 cells
    rows = ["." * 9] * 3 + ["@@@@.@@@@"] + ["." * 9] * 3
    ws = Workspace(Grid.from_rows(rows).occupied)
    grown = []
    real = Workspace.grown_steps

    def counted(self, how, radius, keep=True):
        grown.append(radius)
        return real(self, how, radius, keep)
    monkeypatch.setattr(Workspace, "grown_steps", counted)
    with pytest.raises(PlanError) as err:
        for _ in reach.check(ws, (4.5, 1.5), (4.5, 5.5), 0.7):
            pass
    assert grown == [0.7]
    msg = str(err.value)
    assert msg.startswith("no route for a robot of radius 0.7: the passages between the start "
                          "(4.5, 1.5) and the goal (4.5, 5.5) are too narrow for it; the start's "
                          "side and the goal's come closest near (")


def test_working_out_how_narrow_the_passage_is_can_be_stopped_between_its_lattices():
    # the message's bisection grows six more lattices (seconds on a big map); it ran without
    # yielding, so escape in the app could not stop it (1.6 s on the nav2 warehouse)
    rows = ["." * 9] * 3 + ["@@@@.@@@@"] + ["." * 9] * 3
    ws = Workspace(Grid.from_rows(rows).occupied)
    said = []
    with pytest.raises(PlanError, match="no route for a robot of radius 0.7"):
        for step in reach.check(ws, (4.5, 1.5), (4.5, 5.5), 0.7):
            said.append(step)
    measuring = said[said.index("how wide the widest passage is"):]
    assert set(measuring) == {"how wide the widest passage is"}
    # at least one step per lattice grown (five to bisect) and per flood fill
    assert len(measuring) >= 12


def test_a_huge_radius_is_answered_at_once_on_a_big_map():
    occ = np.zeros((1000, 1000), dtype=bool)
    occ[::50, :] = True
    ws = Workspace(occ)
    t0 = time.perf_counter()
    with pytest.raises(PlanError, match="does not fit"):
        for _ in reach.check(ws, (0.5, 1.5), (999.5, 998.5), 1000.0):
            pass
    assert time.perf_counter() - t0 < 5.0   # generous: the benchmark quotes the real figure


# -- a heading that faces walls too near to turn away from ------------------------------------
import math  # noqa: E402

from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402


def _curve(p, heading, rho, turns, step):
    """Points of a curve of curvature at most 1 / rho: arcs of length ``step``, each with
    curvature ``turns[i] / rho`` (|turns[i]| <= 1), every 1/20 of a piece; (points, arc
    lengths)."""
    pts, ss = [np.array(p, dtype=float)], [0.0]
    x, h, s = np.array(p, dtype=float), heading, 0.0
    for k in turns:
        for _ in range(20):
            dl = step / 20
            if abs(k) < 1e-6:                    # (a straight step: r would lose digits)
                x = x + dl * np.array([math.cos(h), math.sin(h)])
            else:
                r = rho / k                       # signed radius
                x = x + r * np.array([math.sin(h + dl / r) - math.sin(h),
                                      math.cos(h) - math.cos(h + dl / r)])
                h += dl / r
            s += dl
            pts.append(x.copy())
            ss.append(s)
    return np.array(pts), np.array(ss)


@settings(max_examples=60)
@given(st.lists(st.floats(-1.0, 1.0), min_size=8, max_size=8), st.floats(-4.0, 4.0),
       st.floats(0.2, 3.0))
def test_a_curve_of_bounded_curvature_stays_in_the_rectangle(turns, heading, rho):
    """The bound heading_blocked rests on: after a length s <= pi rho / 2 the point is at
    rho sin(s / rho) .. s along the heading and within rho (1 - cos(s / rho)) of its line."""
    step = 0.5 * math.pi * rho / len(turns)
    pts, ss = _curve((0.0, 0.0), heading, rho, turns, step)
    u = np.array([math.cos(heading), math.sin(heading)])
    x, y = pts @ u, pts @ np.array([-u[1], u[0]])
    eps = 1e-9 * rho
    assert (x >= rho * np.sin(ss / rho) - eps).all() and (x <= ss + eps).all()
    assert (np.abs(y) <= rho * (1 - np.cos(ss / rho)) + eps).all()


# start (1, 1) under a wall two cells wide, the rows top first
WALL = Grid.from_rows(["......", "......", ".@@...", "......", "......"]).occupied


def test_facing_a_wall_half_a_cell_away_with_a_turn_of_one_cell_is_blocked():
    s, what = reach.heading_blocked(WALL, (1.5, 1.5), math.pi / 2, 1.0, 10.0)
    assert 0.5 < s <= math.pi / 2 and what == "occupied cells"
    # half a cell: the tightest arc reaches the wall's corner, and closed squares include it
    assert reach.heading_blocked(WALL, (1.5, 1.5), math.pi / 2, 0.5, 10.0) is not None
    # and every curve that bends no tighter is inside the wall by then
    rng = np.random.default_rng(0)
    for _ in range(200):
        pts, ss = _curve((1.5, 1.5), math.pi / 2, 1.0, rng.uniform(-1, 1, 8), s / 8)
        x, y = pts[-1]
        assert WALL[int(math.floor(y)), int(math.floor(x))]


@pytest.mark.parametrize("p, heading, rho, within", [
    ((1.5, 1.5), math.pi / 2, 0.45, 10.0),   # under half a cell: it turns away below the wall
    ((1.5, 1.5), 0.0, 1.0, 10.0),            # facing along the wall, not at it
    ((1.5, 1.5), math.pi / 2, 1.0, 0.4),     # the goal is nearer than the wall
    ((4.5, 3.5), math.pi / 2, 1.0, 10.0),    # the map's top border a cell and a half away
])
def test_what_is_not_shown_blocked(p, heading, rho, within):
    assert reach.heading_blocked(WALL, p, heading, rho, within) is None


def test_the_map_border_blocks_like_a_wall():
    # the top border half a cell ahead, a turning radius of one cell
    assert reach.heading_blocked(WALL, (4.5, 4.5), math.pi / 2, 1.0, 10.0)[1] == "the map border"
    # into the corner: the border and the wall's cell both
    rows = ["@.....", "......"]
    corner = Grid.from_rows(rows).occupied
    found = reach.heading_blocked(corner, (1.5, 1.5), 3 * math.pi / 4, 1.0, 10.0)
    assert found is not None and found[1] == "occupied cells and the map border"


def test_a_robot_too_wide_to_turn_away_below_a_wall_is_blocked():
    # half a cell under the wall, a turning radius of 0.45: the centre can turn away below
    # the wall (see test_what_is_not_shown_blocked), but only 0.05 from it
    ws = Workspace(WALL)
    p, up, rho = (1.5, 1.5), math.pi / 2, 0.45
    assert reach.heading_blocked(WALL, p, up, rho, 10.0, clearance=0.02,
                                 obstacles=ws.obstacles) is None
    found = reach.heading_blocked(WALL, p, up, rho, 10.0, clearance=0.3, obstacles=ws.obstacles)
    assert found is not None and found[1] == "occupied cells"
    s = found[0]
    # the centre has moved at least 0.2 towards the wall by then, whichever way it turned
    assert rho * math.sin(s / rho) >= 0.2 - 1e-9 and s <= math.pi * rho / 2
    # and every curve that bends no tighter is within 0.3 of the wall at that length
    rng = np.random.default_rng(1)
    for _ in range(300):
        pts, _ = _curve(p, up, rho, rng.uniform(-1, 1, 8), s / 8)
        assert ws.obstacles.distance(pts[-1:])[0][0] <= 0.3
    # without the obstacles to measure the clearance, only the cells count
    assert reach.heading_blocked(WALL, p, up, rho, 10.0, clearance=0.3) is None


def test_the_clearance_makes_the_border_block_sooner():
    ws = Workspace(WALL)
    # 1.5 cells under the top border, facing it with a turning radius of one cell: the
    # centre alone turns away in time (test_what_is_not_shown_blocked), a disk of 0.6 does not
    p = (4.5, 3.5)
    found = reach.heading_blocked(WALL, p, math.pi / 2, 1.0, 10.0, clearance=0.6,
                                  obstacles=ws.obstacles)
    assert found is not None and found[1] == "the map border"
    assert reach.heading_blocked(WALL, p, math.pi / 2, 1.0, 10.0, clearance=0.2,
                                 obstacles=ws.obstacles) is None


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1), st.floats(0.0, 2 * math.pi), st.floats(0.3, 3.0),
       st.floats(0.05, 1.0))
def test_a_heading_shown_blocked_for_a_disk_is(seed, heading, rho, radius):
    """Soundness on random rooms: where the proof says every curve comes within the radius
    of an obstacle at length s, random curves of bounded curvature all do."""
    rng = np.random.default_rng(seed)
    occ = rng.random((10, 10)) < 0.25
    ws = Workspace(occ)
    free = np.argwhere(~occ)
    r, c = free[rng.integers(len(free))]
    p = (c + rng.uniform(0.2, 0.8), r + rng.uniform(0.2, 0.8))
    if ws.obstacles.distance(np.array([p]))[0][0] <= radius:
        return
    found = reach.heading_blocked(occ, p, heading, rho, 100.0, clearance=radius,
                                  obstacles=ws.obstacles)
    if found is None:
        return
    s = found[0]
    ends = np.array([_curve(p, heading, rho, rng.uniform(-1, 1, 6), s / 6)[0][-1]
                     for _ in range(100)])
    assert (ws.obstacles.distance(ends)[0] <= radius + 1e-9).all()


class TestWithin:
    """reach._within: is every point of a rectangle within a radius of obstacles?"""

    ws = Workspace(WALL)          # cells (1, 2) and (2, 2) occupied: the square [1, 3] x [2, 3]
    u, v = np.array([1.0, 0.0]), np.array([0.0, 1.0])

    def within(self, centre, ax, ay, radius, **kw):
        return reach._within(self.ws.obstacles, np.array(centre, dtype=float), self.u, self.v,
                             ax, ay, radius, **kw)

    def test_inside_the_wall_and_near_it(self):
        assert self.within((2.0, 2.5), 0.5, 0.2, 0.1) == "occupied cells"
        # 0.40 .. 0.45 under the wall: within 0.5 everywhere, not within 0.42
        assert self.within((1.5, 1.575), 0.3, 0.025, 0.5) == "occupied cells"
        assert self.within((1.5, 1.575), 0.3, 0.025, 0.42) is None

    def test_an_ambiguous_piece_is_split_until_it_is_shown(self):
        # at the first level the half-diagonal (0.10) over the centre's 0.425 exceeds 0.5:
        # only a split shows it, so with no split there is no proof
        assert self.within((1.5, 1.575), 0.3, 0.025, 0.5, depth=0) is None
        assert self.within((1.5, 1.575), 0.3, 0.025, 0.5, depth=1) == "occupied cells"

    def test_the_border(self):
        # the map is 6 x 5 cells: its top border is y = 5
        assert self.within((4.5, 4.8), 0.3, 0.05, 0.3) == "the map border"
        assert self.within((4.5, 4.5), 0.3, 0.05, 0.3) is None

    def test_too_many_pieces_is_no_proof(self):
        # a whole cell at a radius of a thousandth would need a million centres
        assert self.within((2.0, 2.5), 0.5, 0.5, 0.001) is None
