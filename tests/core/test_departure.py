"""Leaving a start heading and reaching a goal heading: arc-line-arc paths of a turning radius,
kept only where they are clear, and the plans they seed."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from bgtui.core.algorithms import departure
from bgtui.core.engine import Planner
from bgtui.core.geometry.obstacles import Obstacles
from bgtui.core.model.config import ConfigError, PlanConfig
from bgtui.core.model.grid import Grid
from bgtui.core.model.problem import PlanError, Problem
from tests.core.test_newton import _run
from tests.core.test_seeding import _direction, check_g1

coord = st.floats(-5.0, 5.0, allow_nan=False)
angle = st.floats(-4.0, 4.0, allow_nan=False)


def _ends(pieces):
    first, last = pieces[0], pieces[-1]
    return (first[1] if first[0] == "line" else first[2],
            last[2] if last[0] == "line" else last[3])


@given(coord, coord, angle, coord, coord, angle, st.floats(0.1, 3.0))
def test_every_word_goes_from_pose_to_pose_within_the_radius(x0, y0, h0, x1, y1, h1, rho):
    p0, p1 = np.array([x0, y0]), np.array([x1, y1])
    for length, pieces in departure.csc(p0, h0, p1, h1, rho):
        check_g1(pieces)
        a, b = _ends(pieces)
        assert np.allclose(a, p0, atol=1e-9) and np.allclose(b, p1, atol=1e-9)
        assert np.allclose(_direction(pieces[0], False), [math.cos(h0), math.sin(h0)], atol=1e-7)
        assert np.allclose(_direction(pieces[-1], True), [math.cos(h1), math.sin(h1)], atol=1e-7)
        for p in pieces:
            if p[0] == "arc":
                assert np.hypot(*(p[2] - p[1])) == pytest.approx(rho, rel=1e-9)
                assert np.hypot(*(p[3] - p[1])) == pytest.approx(rho, rel=1e-9)
        pts = departure.sample(pieces, 1e-3)
        assert np.hypot(*np.diff(pts, axis=0).T).max() <= 1e-3 + 1e-12
        # the samples' polyline is made of chords: shorter, by at most (step / rho)^2 / 24
        chords = float(np.hypot(*np.diff(pts, axis=0).T).sum())
        assert length * (1 - (1e-3 / rho) ** 2 / 20) - 1e-9 <= chords <= length + 1e-9


def test_hand_checked_words():
    o = np.zeros(2)
    # a U-turn onto the parallel line 2 radii over: half a circle, pi * rho
    best = min(departure.csc(o, 0.0, np.array([0.0, 2.0]), math.pi, 1.0), key=lambda w: w[0])
    assert best[0] == pytest.approx(math.pi) and [p[0] for p in best[1]] == ["arc"]
    # straight ahead: the segment itself, for every word
    words = departure.csc(o, 0.0, np.array([4.0, 0.0]), 0.0, 1.0)
    assert len(words) == 4 and all(w[0] == pytest.approx(4.0) for w in words)
    # a quarter turn left onto a line: the quarter circle, then the rest of the line
    best = min(departure.csc(o, 0.0, np.array([1.0, 3.0]), math.pi / 2, 1.0),
               key=lambda w: w[0])
    assert best[0] == pytest.approx(math.pi / 2 + 2.0)
    assert [p[0] for p in best[1]] == ["arc", "line"]


def _grid(rows: list[str]) -> Grid:
    """Rows top first, '#' occupied."""
    return Grid(np.array([[c == "#" for c in r] for r in reversed(rows)]), cell_size=10.0)


# start (1, 1) facing 100 degrees (up, a little left) under a wall; the route goes right
WALL_ABOVE = _grid(["..........", "..........", "..........", ".##.......", "..........",
                    ".........."])


def test_a_departure_facing_a_wall_turns_away_clear_of_it():
    obstacles = Obstacles(WALL_ABOVE.occupied, 1.0)
    w = np.array([[1.5, 1.5], [8.5, 1.5]])

    def clear(pts):
        return obstacles.distance(pts)[0] >= 0.05

    heading = math.radians(100)
    got = _run(departure.leave(w, heading, (0.55, 0.5), clear))
    assert got is not None
    pieces, rest = got
    check_g1(pieces)
    assert clear(departure.sample(pieces)).all()
    assert np.allclose(_direction(pieces[0], False), [math.cos(heading), math.sin(heading)])
    a, b = _ends(pieces)
    assert np.allclose(a, w[0]) and np.allclose(b, rest[0]) and np.allclose(rest[-1], w[-1])
    assert np.allclose(_direction(pieces[-1], True), [1.0, 0.0])    # along the route's leg
    # the old seed's circle through the start (radius 0.55, turning right) runs into the wall
    old = departure.csc(w[0], heading, w[-1], 0.0, 0.55)
    assert not any(clear(departure.sample(p)).all() for _, p in old if p[0][4] == -1)


def test_no_clear_way_is_none():
    obstacles = Obstacles(WALL_ABOVE.occupied, 1.0)
    # facing straight up at the wall half a cell away: no circle of one cell turns away
    got = _run(departure.leave(np.array([[1.5, 1.5], [8.5, 1.5]]), math.pi / 2, (1.0,),
                                  lambda pts: obstacles.distance(pts)[0] > 0))
    assert got is None


def test_a_plan_facing_a_wall_is_certified():
    """With a turning radius of half a cell, the old seed's circle ran into the wall and all
    three seeds ended NOT FEASIBLE; the departure turns away from it."""
    prob = Problem(WALL_ABOVE, (1, 1), (8, 1), start_heading=math.radians(100))
    for seed in range(2):
        r = Planner(prob, PlanConfig.for_algorithm("bgtui", seed=seed, max_curvature=0.2)
                    ).run_to_end()
        assert r.feasible and r.max_curvature <= 0.2
        d0 = r.path.segments[0][1] - r.path.segments[0][0]
        assert math.atan2(d0[1], d0[0]) == pytest.approx(math.radians(100), abs=1e-9)


def test_a_batch_samples_each_candidate_as_alone():
    rng = np.random.default_rng(3)
    cands = [pieces for _ in range(20)
             for _, pieces in departure.csc(rng.uniform(-3, 3, 2), rng.uniform(-4, 4),
                                            rng.uniform(-3, 3, 2), rng.uniform(-4, 4),
                                            rng.uniform(0.2, 2.0))]
    table = departure._piece_table(cands)
    pts, owner = departure._sample_table(table, np.arange(len(cands)), 0.05)
    for k, pieces in enumerate(cands):
        assert np.array_equal(pts[owner == k], departure.sample(pieces, 0.05))
    some = np.array([1, 4, 5])                          # and a subset, as the coarse pass sends
    pts, owner = departure._sample_table(table, some, 0.05)
    assert set(owner.tolist()) == set(some.tolist())
    for k in some:
        assert np.array_equal(pts[owner == k], departure.sample(cands[k], 0.05))
    # a candidate is clear exactly when all its own samples are
    x_ok = lambda p: p[:, 0] < 1.0  # noqa: E731
    want = [bool(x_ok(departure.sample(c)).all()) for c in cands]
    assert departure.all_clear(x_ok, cands).tolist() == want and 0 < sum(want) < len(want)


# a 16 x 16 random map (rows top first) where the start, (0, 4) facing 137 degrees, has walls
# too near for any arc-line-arc path of one cell's turning radius onto the shortest path
POCKET = _grid([".....#.#........", "#..........##.##", "..##....#..##...", "..#.......###...",
                "..........#..#..", "................", "..#.......#.....", "...#.....#...#..",
                "....#....#.#....", ".#..............", "......#.........", "....#......#....",
                ".###..#.........", "#.......##......", "...#........#.#.", "..#..#.......#.."])


def test_a_start_with_no_direct_way_out_is_left_by_a_manoeuvre(monkeypatch):
    """No arc-line-arc departure is clear, so the search over short manoeuvres finds one; with
    that search turned off the plan was NOT FEASIBLE (the curve ran through walls)."""
    prob = Problem(POCKET, (0, 4), (14, 0), start_heading=2.395928931220878)
    plans = []
    for poses in (departure.EXPLORE_POSES, 0):
        monkeypatch.setattr(departure, "EXPLORE_POSES", poses)
        plans.append(Planner(prob, PlanConfig.for_algorithm("bgtui", seed=0)).run_to_end())
    found, without = plans
    assert found.feasible and found.max_curvature <= 0.1
    assert not without.feasible


def _refused_in_reach(planner: Planner, message: str) -> None:
    """The plan ends in the reach phase with a PlanError matching ``message``."""
    with pytest.raises(PlanError, match=message):
        for p in planner.run():
            assert p.phase == "reach"


def test_a_heading_into_a_wall_too_near_to_turn_is_refused_in_the_first_phase():
    """Facing straight up at the wall half a cell away with the default turning radius of one
    cell, every path is inside the wall before it can turn (a proof: reach.heading_blocked):
    the query is refused before any search, the goal's heading likewise backwards."""
    for prob in (Problem(WALL_ABOVE, (1, 1), (8, 1), start_heading=math.pi / 2),
                 Problem(WALL_ABOVE, (8, 1), (1, 1), goal_heading=-math.pi / 2)):
        _refused_in_reach(Planner(prob, PlanConfig.for_algorithm("bgtui", seed=0)),
                          r"has occupied cells too near (ahead of|behind) it to (leave|arrive) "
                          r"along its heading of (90|-90) deg: turning no tighter than a "
                          r"radius of 10, every such path meets them")
    # without a turning limit the same robot turns on the spot
    r = Planner(Problem(WALL_ABOVE, (1, 1), (8, 1), start_heading=math.pi / 2),
                PlanConfig.for_algorithm("bgtui", seed=0, max_curvature="none")).run_to_end()
    assert r.feasible


def test_a_robot_too_wide_to_turn_away_from_a_wall_is_refused_in_the_first_phase():
    """A turning radius of 0.45 cell lets the centre turn away half a cell under the wall, but
    only 0.05 cell from it: a robot of radius 0.3 cell cannot, and the proof says so at once
    (the plan used to polish and end NOT FEASIBLE); one of radius 0.02 cell is planned."""
    prob = Problem(WALL_ABOVE, (1, 1), (8, 1), start_heading=math.pi / 2)
    tight = {"max_curvature": 1 / 4.5}
    _refused_in_reach(Planner(prob, PlanConfig.for_algorithm("bgtui", seed=0, clearance=3.0,
                                                            **tight)),
                      r"the start \(15, 15\) has occupied cells too near ahead of it to leave "
                      r"along its heading of 90 deg: turning no tighter than a radius of 4.5, "
                      r"every such path comes within the robot's radius 3 of them ")
    r = Planner(prob, PlanConfig.for_algorithm("bgtui", seed=0, clearance=0.2, **tight)
                ).run_to_end()
    assert r.feasible and r.max_curvature <= 1 / 4.5 + 1e-9


def test_the_search_for_a_way_out_can_be_stopped():
    """The search over manoeuvres yields every YIELD_POSES poses (the engine passes each on as
    progress, where escape and Ctrl+C take effect), and so does the planner's seed phase."""
    obstacles = Obstacles(POCKET.occupied, 1.0)
    w = np.array([[0.5, 4.5], [14.5, 0.5]])
    search = departure.headed_path(w, 1.1, 2.395928931220878, None, (1.1, 1.0),
                                   lambda pts: obstacles.distance(pts)[0] >= 0.05)
    ticks = 0
    while True:
        try:
            next(search)
            ticks += 1
        except StopIteration:
            break
    assert ticks >= 3
    prob = Problem(POCKET, (0, 4), (14, 0), start_heading=2.395928931220878)
    phases = [p.detail for p in Planner(prob, PlanConfig.for_algorithm("bgtui", seed=0)).run()]
    assert phases.count("a way out along the heading") >= 3


def test_a_planner_that_cannot_keep_a_heading_is_not_given_one():
    prob = Problem(WALL_ABOVE, (1, 1), (8, 1), goal_heading=0.0)
    with pytest.raises(ConfigError, match="--goal-heading needs --algorithm bgtui"):
        Planner(prob, PlanConfig.for_algorithm("paper"))
