"""The OMPL comparison's own judge: what it certifies, and its validity check.

OMPL is not needed here: a straight-line stand-in for its state space has the three methods
:func:`benchmarks.vs_ompl.judge` uses, so the checks are exact and hand-checked.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from benchmarks.vs_ompl import Clearance, judge
from bgtui.core.geometry.obstacles import Obstacles


class State:
    def __init__(self, x: float = 0.0, y: float = 0.0) -> None:
        self.x, self.y = x, y

    def getX(self) -> float:  # noqa: N802 (OMPL's names)
        return self.x

    def getY(self) -> float:  # noqa: N802
        return self.y


class Straight:
    """Motions are segments, interpolated by length."""

    def allocState(self) -> State:  # noqa: N802
        return State()

    def distance(self, a: State, b: State) -> float:
        return math.hypot(b.x - a.x, b.y - a.y)

    def interpolate(self, a: State, b: State, t: float, out: State) -> None:
        out.x, out.y = a.x + t * (b.x - a.x), a.y + t * (b.y - a.y)


def room() -> np.ndarray:
    """6 x 6, one occupied cell (2, 2): its square is [2, 3] x [2, 3]."""
    occ = np.zeros((6, 6), dtype=bool)
    occ[2, 2] = True
    return occ


def test_judge_certifies_a_path_that_keeps_the_radius_with_the_sampling_slack() -> None:
    obstacles = Obstacles(room())
    # y = 3.5 runs 0.5 above the square's top edge; its ends are 0.5 from the side borders
    path = [State(0.5, 3.5), State(5.5, 3.5)]
    ok, length, least = judge(Straight(), path, obstacles, 0.45, step=0.02)
    assert ok and length == pytest.approx(5.0) and least == pytest.approx(0.5)
    # the slack is half a step: 0.5 - 0.01 is not above 0.495
    assert not judge(Straight(), path, obstacles, 0.495, step=0.02)[0]
    assert judge(Straight(), path, obstacles, 0.485, step=0.02)[0]


def test_judge_finds_a_corner_grazed_between_motion_ends() -> None:
    obstacles = Obstacles(room())
    # the motion's ends are far from the square, its middle passes 0.1 from the corner (3, 3)
    d = 0.1 / math.sqrt(2.0)
    path = [State(1.0 + d, 5.0 + d), State(5.0 + d, 1.0 + d)]
    ok, length, least = judge(Straight(), path, obstacles, 0.2)
    assert not ok
    assert least == pytest.approx(0.1, abs=0.02)
    assert length == pytest.approx(4.0 * math.sqrt(2.0))


def test_judge_adds_the_motions_lengths() -> None:
    obstacles = Obstacles(np.zeros((6, 6), dtype=bool))
    path = [State(1.0, 1.0), State(4.0, 1.0), State(4.0, 5.0)]
    ok, length, least = judge(Straight(), path, obstacles, 0.5)
    assert ok and length == pytest.approx(7.0) and least == pytest.approx(1.0)


@pytest.mark.parametrize(("x", "y", "radius", "valid"), [
    (0.5, 0.5, 0.4, True),     # a corner cell: 0.5 from two borders
    (0.5, 0.5, 0.5, False),    # not farther than the radius
    (2.5, 2.5, 0.1, False),    # inside the occupied square
    (1.5, 2.5, 0.4, True),     # 0.5 left of the square (exact distance: not a clear cell)
    (1.5, 2.5, 0.6, False),
    (1.9, 1.9, 0.14, True),    # diagonal to the corner (2, 2): 0.1414...
    (1.9, 1.9, 0.15, False),
    (-0.1, 3.0, 0.0, False),   # outside the map
    (6.0, 3.0, 0.0, False),
])
def test_clearance_is_the_distance_to_squares_and_border(x: float, y: float, radius: float,
                                                         valid: bool) -> None:
    assert Clearance(room(), radius)(State(x, y)) is valid


def test_clearance_fast_cells_agree_with_exact_distance() -> None:
    occ = np.random.default_rng(3).random((12, 12)) < 0.25
    check = Clearance(occ, 0.3)
    pts = np.random.default_rng(4).uniform(0.0, 12.0, (2000, 2))
    d = check.obstacles.distance(pts)[0]
    got = np.array([check(State(x, y)) for x, y in pts])
    assert (got == (d > 0.3)).all()
    assert check.clear.any() and not check.clear.all()
