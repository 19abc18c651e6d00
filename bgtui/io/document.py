"""The record every map reader returns: a grid, an optional query, and what loading it saw."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from bgtui.core.model.grid import Grid, MapError

__all__ = ["UNITS", "Cell", "MapDocument", "check_cell"]

Cell = tuple[int, int]

#: the units a map can say it is in: metres, or none named (map units)
UNITS = ("m", None)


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
    #: the query's headings, degrees in the map frame as the user gave them (None: none)
    start_heading: float | None = None
    goal_heading: float | None = None
    #: "m" when the map's units are metres (a ROS map, or a JSON map saved from one); None:
    #: map units, which have no name
    units: str | None = dataclasses.field(default=None, compare=False)
    #: a MovingAI map's letters (ASCII codes, row 0 at the bottom), so that a save keeps its
    #: terrain (``T``, ``S``, ``W``...) where the cells are as the letters say; None: none
    terrain: np.ndarray | None = dataclasses.field(default=None, compare=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "start", check_cell(self.grid, self.start, "start"))
        object.__setattr__(self, "goal", check_cell(self.grid, self.goal, "goal"))
        for name in ("start_heading", "goal_heading"):
            value = getattr(self, name)
            if value is not None:
                if isinstance(value, bool) or not isinstance(value, (int, float)) \
                        or not math.isfinite(value):
                    raise MapError(f"{name} must be a finite number of degrees or null, got "
                                   f"{value!r}")
                object.__setattr__(self, name, float(value))
        if self.units not in UNITS:
            raise MapError(f"units must be 'm' (metres) or null (map units), got "
                           f"{self.units!r}")

    @property
    def query(self) -> tuple[Cell | None, Cell | None, float | None, float | None]:
        """Start, goal and their headings: what a file that keeps a query keeps."""
        return self.start, self.goal, self.start_heading, self.goal_heading


def check_cell(grid: Grid, cell: Cell | None, what: str) -> Cell | None:
    """``cell`` as a (col, row) tuple of ints, or MapError if it is not a cell of ``grid``."""
    if cell is None:
        return None
    col, row = (int(v) for v in cell)
    if not grid.in_bounds(col, row):
        raise MapError(f"{what} ({col}, {row}) is outside the {grid.width}x{grid.height} map")
    return col, row
