"""How big the map is drawn: the detail view at zoom z, or the overview (pure arithmetic).

* **Detail, zoom z >= 1**: a cell is ``2z`` characters by ``z`` lines (it looks square), the
  curve has ``4z x 4z`` braille dots per cell. z = 1 is the classic two columns a cell.
* **Overview, level L >= 0**: one braille dot is a block of ``m x m`` cells, ``m = 2^L``, so a
  character covers ``2m`` cells across and ``4m`` down; a dot is drawn when at least half of its
  block is occupied, and the curve over it at the same resolution.

Virtual coordinates (what the ScrollView scrolls) start at the top-left of the map; map row 0 is
at the bottom. Zooms are ordered from the most zoomed out (the overview's top level) to the
most zoomed in (:data:`ZMAX`): :meth:`Zoom.step` goes one way or the other.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

ZMAX = 6  # the largest detail zoom: a cell of 12 x 6 characters


@dataclass(frozen=True)
class Zoom:
    detail: bool
    n: int  # z (detail) or L (overview)

    @classmethod
    def of_detail(cls, z: int) -> "Zoom":
        return cls(True, max(1, min(ZMAX, z)))

    @classmethod
    def of_overview(cls, level: int) -> "Zoom":
        return cls(False, max(0, level))

    @property
    def block(self) -> int:
        """Overview: cells per braille dot along each axis (1 in the detail view)."""
        return 1 if self.detail else 1 << self.n

    @property
    def dots(self) -> float:
        """Braille dots per cell along each axis (the raster's scale)."""
        return 4.0 * self.n if self.detail else 1.0 / self.block

    @property
    def cell_chars(self) -> tuple[int, int]:
        """Detail: characters and lines of one cell; overview: (1, 1)."""
        return (2 * self.n, self.n) if self.detail else (1, 1)

    @property
    def move(self) -> tuple[int, int]:
        """Cells an arrow key moves the cursor across and up: a cell, or an overview
        character (2m x 4m cells)."""
        return (1, 1) if self.detail else (2 * self.block, 4 * self.block)

    def virtual_size(self, width: int, height: int) -> tuple[int, int]:
        """Characters and lines of the whole map."""
        if self.detail:
            return 2 * self.n * width, self.n * height
        m = self.block
        return math.ceil(width / (2 * m)), math.ceil(height / (4 * m))

    def region(self, col: int, row: int, height: int) -> tuple[int, int, int, int]:
        """x, y, width, height (virtual) of what draws cell (col, row)."""
        top = height - 1 - row
        if self.detail:
            z = self.n
            return 2 * z * col, z * top, 2 * z, z
        m = self.block
        return col // (2 * m), top // (4 * m), 1, 1

    def cell_at(self, x: int, y: int, width: int, height: int) -> tuple[int, int]:
        """The cell drawn at virtual (x, y) -- in the overview, the middle of the character's
        block -- clamped to the map."""
        if self.detail:
            col, top = x // (2 * self.n), y // self.n
        else:
            m = self.block
            col, top = x * 2 * m + m, y * 4 * m + 2 * m
        col = max(0, min(width - 1, col))
        return col, max(0, min(height - 1, height - 1 - top))

    def label(self) -> str:
        if self.detail:
            return f"zoom {self.n}" if self.n > 1 else ""
        m = self.block
        return f"overview 1:{m}"


def fit_detail(width: int, height: int, room: tuple[int, int]) -> Zoom:
    """The largest detail zoom at which a ``width x height`` map fits ``room`` (characters,
    lines); zoom 1 (scrolling) when none does."""
    cols, lines = room
    z = min(cols // (2 * width), lines // height, ZMAX)
    return Zoom.of_detail(max(1, z))


def fit_overview(width: int, height: int, room: tuple[int, int]) -> Zoom:
    """The overview level at which the whole map fits ``room`` with the most detail."""
    cols, lines = max(1, room[0]), max(1, room[1])
    level = 0
    while True:
        w, h = Zoom.of_overview(level).virtual_size(width, height)
        if (w <= cols and h <= lines) or level > 40:
            return Zoom.of_overview(level)
        level += 1


def step(zoom: Zoom, direction: int, width: int, height: int,
         room: tuple[int, int] = (1, 1)) -> Zoom:
    """One zoom in (``direction`` 1) or out (-1); the overview ends at the level where the whole
    map fits ``room`` (smaller would only shrink it: the warehouse map went down to a 4 x 4 box
    that had no room for its title), the detail view at :data:`ZMAX`."""
    if zoom.detail:
        if direction > 0:
            return Zoom.of_detail(zoom.n + 1)
        return Zoom.of_detail(zoom.n - 1) if zoom.n > 1 else Zoom.of_overview(0)
    if direction > 0:
        return Zoom.of_overview(zoom.n - 1) if zoom.n > 0 else Zoom.of_detail(1)
    top = fit_overview(width, height, room).n
    return Zoom.of_overview(max(zoom.n, min(top, zoom.n + 1)))
