"""A planning query: a map, a start cell and a goal cell, checked before any GA runs."""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

from bgtui.core.model.grid import Grid, MapError


class PlanError(ValueError):
    """A query that cannot be planned (bad start or goal, unreachable goal); one-line message."""


def reachable(grid: Grid, start: tuple[int, int], goal: tuple[int, int]) -> bool:
    """Whether goal's cell is reachable from start's through free cells.

    Occupied cells are closed squares, so two free cells connect exactly when they share an edge
    (the open edge is free; a shared corner alone belongs to the two other, closing cells when
    either is occupied). A 4-neighbour flood fill therefore decides reachability in the
    continuous free space, not just on the grid.
    """
    if start == goal:
        return True
    free = ~grid.occupied
    seen = np.zeros_like(free)
    seen[start[1], start[0]] = True
    todo = deque([start])
    w, h = grid.width, grid.height
    while todo:
        c, r = todo.popleft()
        for nc, nr in ((c + 1, r), (c - 1, r), (c, r + 1), (c, r - 1)):
            if 0 <= nc < w and 0 <= nr < h and free[nr, nc] and not seen[nr, nc]:
                if (nc, nr) == goal:
                    return True
                seen[nr, nc] = True
                todo.append((nc, nr))
    return False


@dataclass(frozen=True)
class Problem:
    grid: Grid
    start: tuple[int, int]
    goal: tuple[int, int]

    def validate(self) -> None:
        """Raise PlanError unless start and goal are distinct free cells joined by free space."""
        g = self.grid
        for what, (c, r) in (("start", self.start), ("goal", self.goal)):
            if not g.in_bounds(c, r):
                raise PlanError(f"{what} ({c},{r}) is outside the {g.width}x{g.height} map")
            if g.occupied[r, c]:
                raise PlanError(f"{what} cell {g.number(c, r)} ({c},{r}) is occupied")
        if self.start == self.goal:
            raise PlanError("start and goal are the same cell")
        if not reachable(g, self.start, self.goal):
            raise PlanError(f"goal cell {g.number(*self.goal)} is unreachable from start cell "
                            f"{g.number(*self.start)}: no free connection between them")

    @property
    def start_xy(self) -> np.ndarray:
        return np.array(self.grid.center(*self.start))

    @property
    def goal_xy(self) -> np.ndarray:
        return np.array(self.grid.center(*self.goal))

    @classmethod
    def parse(cls, grid: Grid, start: str, goal: str) -> "Problem":
        """From user text (``N`` or ``col,row``); raises PlanError with the argument named."""
        try:
            s = grid.parse_cell(start, "--start")
            g = grid.parse_cell(goal, "--goal")
        except MapError as exc:
            raise PlanError(str(exc)) from None
        return cls(grid, s, g)
