"""A planning query: a map, a start and a goal (cells, or points in them), optional headings.

``validate`` does the cheap checks a user expects at once (inside the map, not occupied, start
and goal distinct, finite numbers). Whether the goal can be reached -- at all, or by a robot of
some radius -- is decided by the engine's first phase (:mod:`bgtui.core.geometry.reach`), on
the mesh it builds anyway, where it is timed, reported and can be cancelled.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from bgtui.core.model.grid import Grid, MapError, coordinate_text


class PlanError(ValueError):
    """A query that cannot be planned (bad start or goal, unreachable goal); one-line message."""


Point = tuple[float, float]


def heading_radians(degrees: float) -> float:
    """A heading given in degrees, in radians: reduced to (-360, 360) in degrees first, where
    ``fmod`` is exact, so 2^63 deg is the 8 deg it is (converted first, 2^63 deg became radians
    that had lost every turn's digits, and a map arrow and the planner disagreed)."""
    return math.radians(math.fmod(degrees, 360.0))


#: start and goal closer than this (cells) are one point: a curve that short is below what
#: floating point resolves on a map (1e-8 of a cell apart: an internal error; 1e-7 of one:
#: "NOT feasible" for a straight line, its curvature all rounding)
SAME_POINT = 1e-6


@dataclass(frozen=True)
class Problem:
    """``start``/``goal`` are (col, row) cells. ``start_point``/``goal_point``, when given, are
    local-frame points (map units, cell 0's corner at the origin) inside those cells; otherwise
    the cell centres (eq. 7) are used. Headings are radians in the map frame (x right, y up)."""

    grid: Grid
    start: tuple[int, int]
    goal: tuple[int, int]
    start_point: Point | None = None
    goal_point: Point | None = None
    start_heading: float | None = None
    goal_heading: float | None = None
    #: "m" when the map's lengths are metres (a ROS map): the messages about the query name
    #: them; None: map units, which have no name
    units: str | None = None

    def validate(self) -> None:
        """Raise PlanError unless start and goal are distinct free points of the map."""
        g = self.grid
        for what, (c, r), point in (("start", self.start, self.start_point),
                                    ("goal", self.goal, self.goal_point)):
            if not g.in_bounds(c, r):
                raise PlanError(f"{what} ({c},{r}) is outside the {g.width}x{g.height} map")
            if g.occupied[r, c]:
                raise PlanError(f"{what} cell {g.number(c, r)} ({c},{r}) is occupied")
            if point is not None:
                x, y = point
                if not (math.isfinite(x) and math.isfinite(y)):
                    raise PlanError(f"{what} point must be finite")
                if g.cell_at(x, y) != (c, r):
                    raise PlanError(f"{what} point ({x:g}, {y:g}) is not in cell ({c},{r})")
        for what, h in (("start", self.start_heading), ("goal", self.goal_heading)):
            if h is not None and not math.isfinite(h):
                raise PlanError(f"{what} heading must be a finite angle")
        if np.array_equal(self.start_xy, self.goal_xy):
            raise PlanError("start and goal are the same cell" if self.start_point is None
                            and self.goal_point is None else "start and goal are the same point")
        apart = float(np.hypot(*(self.goal_xy - self.start_xy))) / g.cell_size
        if apart < SAME_POINT:
            u = f" {self.units}" if self.units else ""
            raise PlanError(f"start and goal are {apart * g.cell_size:.3g}{u} apart, closer "
                            f"than {SAME_POINT * g.cell_size:g}{u} (a millionth of a cell): the "
                            f"same point for planning")

    @property
    def start_xy(self) -> np.ndarray:
        """The start point in local map units."""
        if self.start_point is not None:
            return np.array(self.start_point, dtype=float)
        return np.array(self.grid.center(*self.start))

    @property
    def goal_xy(self) -> np.ndarray:
        if self.goal_point is not None:
            return np.array(self.goal_point, dtype=float)
        return np.array(self.grid.center(*self.goal))

    def ends_in_cells(self) -> tuple[Point, Point]:
        """Start and goal in cell units (cell (c, r) is [c, c + 1] x [r, r + 1]). An end given
        as a cell is that cell's centre exactly: through map units, ``6.5 * 0.37 / 0.37`` is
        6.499999999999999, and the paper's Remark 3 then kept a control point on the goal
        (a doubled end point: speed 0 there, an unbounded curvature)."""
        cs = self.grid.cell_size

        def one(point: Point | None, cell: tuple[int, int]) -> Point:
            if point is None:
                return (cell[0] + 0.5, cell[1] + 0.5)
            return (float(point[0] / cs), float(point[1] / cs))
        return one(self.start_point, self.start), one(self.goal_point, self.goal)

    @classmethod
    def parse(cls, grid: Grid, start: str, goal: str, start_heading: float | None = None,
              goal_heading: float | None = None, units: str | None = None) -> "Problem":
        """From user text -- ``N`` (a cell number), ``col,row``, or ``@x,y``: a point in the map
        frame (the map's own units and origin; metres on a ROS map) -- and headings in radians.
        Raises PlanError with the argument named."""
        ends = []
        for text, what in ((start, "--start"), (goal, "--goal")):
            if text.strip().startswith("@"):
                point = parse_point(grid, text, what)
                ends.append((grid.cell_at(*point), point))
                continue
            try:
                ends.append((grid.parse_cell(text, what), None))
            except MapError as exc:
                raise PlanError(str(exc)) from None
        (s, sp), (g, gp) = ends
        return cls(grid, s, g, sp, gp, start_heading, goal_heading, units)


def parse_point(grid: Grid, text: str, what: str = "point") -> Point:
    """``@x,y`` in the map frame to a local point (map units); PlanError if it is not one or
    lies outside the map."""
    body = text.strip()[1:]
    parts = body.split(",")
    try:
        if len(parts) != 2:
            raise ValueError
        x, y = (float(v) for v in parts)
        if not (math.isfinite(x) and math.isfinite(y)):
            raise ValueError
    except ValueError:
        raise PlanError(f"{what} {text!r} is not a point @x,y") from None
    lx, ly = x - grid.origin[0], y - grid.origin[1]
    w, h = grid.extent
    if not (0.0 < lx < w and 0.0 < ly < h):
        ox, oy = grid.origin
        at = functools.partial(coordinate_text, cell_size=grid.cell_size, origin=grid.origin)
        raise PlanError(f"{what} {text!r} is outside the map, which spans x {at(ox)}.."
                        f"{at(ox + w)} and y {at(oy)}..{at(oy + h)}")
    return (lx, ly)
