"""The record every map reader returns: a grid, an optional query, and what loading it saw."""

from __future__ import annotations

import dataclasses

from bgtui.core.model.grid import Grid, MapError

__all__ = ["Cell", "MapDocument", "check_cell"]

Cell = tuple[int, int]


@dataclasses.dataclass(frozen=True)
class MapDocument:
    """A map with an optional planning query, as stored in a bgtui JSON map.

    ``warnings`` are one-line notes about the file that did not stop it loading (a MovingAI
    header that counts fewer rows than the file has, say); ``sources`` are the files it was
    read from (a ROS map is its YAML and its image), so a caller can refuse to overwrite them.
    Neither takes part in equality: two documents are equal when their maps and queries are.
    """

    grid: Grid
    start: Cell | None = None
    goal: Cell | None = None
    warnings: tuple[str, ...] = dataclasses.field(default=(), compare=False)
    sources: tuple[str, ...] = dataclasses.field(default=(), compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "start", check_cell(self.grid, self.start, "start"))
        object.__setattr__(self, "goal", check_cell(self.grid, self.goal, "goal"))


def check_cell(grid: Grid, cell: Cell | None, what: str) -> Cell | None:
    """``cell`` as a (col, row) tuple of ints, or MapError if it is not a cell of ``grid``."""
    if cell is None:
        return None
    col, row = (int(v) for v in cell)
    if not grid.in_bounds(col, row):
        raise MapError(f"{what} ({col}, {row}) is outside the {grid.width}x{grid.height} map")
    return col, row
