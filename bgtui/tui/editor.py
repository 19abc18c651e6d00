"""The map being edited: the current document, undo and redo, and whether it is saved.

Plain Python (no Textual), so the rules are easy to test:

* the start and the goal sit only on free cells, and a cell holding either is never painted;
* a mouse stroke (press, drag, release) is one undo step;
* the document is *dirty* when it differs from the last one saved or opened, so undoing back
  to the saved map makes it clean again.

Documents are immutable (:class:`~bgtui.io.maps.MapDocument`), so the undo stack simply holds
earlier documents.
"""

from __future__ import annotations

import dataclasses

from bgtui.core.model.grid import Grid
from bgtui.io.maps import MapDocument

Cell = tuple[int, int]

UNDO_LIMIT = 200


class EditRefused(Exception):
    """An edit the rules forbid; the message is one line for the user."""


class MapEditor:
    def __init__(self, doc: MapDocument, path: str | None = None) -> None:
        self.doc = doc
        self.path = path
        self._saved = doc
        self._undo: list[MapDocument] = []
        self._redo: list[MapDocument] = []
        self._stroke_base: MapDocument | None = None

    # -- state ---------------------------------------------------------------------------------
    @property
    def grid(self) -> Grid:
        return self.doc.grid

    @property
    def dirty(self) -> bool:
        return self.doc != self._saved

    @property
    def can_undo(self) -> bool:
        return bool(self._undo)

    @property
    def can_redo(self) -> bool:
        return bool(self._redo)

    def replace(self, doc: MapDocument, path: str | None) -> None:
        """A different map (opened or new): forget the history, count it as saved."""
        self.doc = doc
        self.path = path
        self._saved = doc
        self._undo.clear()
        self._redo.clear()
        self._stroke_base = None

    def mark_saved(self, path: str) -> None:
        self.path = path
        self._saved = self.doc

    # -- history -------------------------------------------------------------------------------
    def _commit(self, new: MapDocument) -> bool:
        if new == self.doc:
            return False
        if self._stroke_base is None:
            self._undo.append(self.doc)
            del self._undo[:-UNDO_LIMIT]
            self._redo.clear()
        self.doc = new
        return True

    def undo(self) -> bool:
        if not self._undo:
            return False
        self._redo.append(self.doc)
        self.doc = self._undo.pop()
        return True

    def redo(self) -> bool:
        if not self._redo:
            return False
        self._undo.append(self.doc)
        self.doc = self._redo.pop()
        return True

    def begin_stroke(self) -> None:
        """Edits until :meth:`end_stroke` form one undo step."""
        self.end_stroke()
        self._stroke_base = self.doc

    def end_stroke(self) -> bool:
        """Close the stroke; True if it changed the map."""
        base, self._stroke_base = self._stroke_base, None
        if base is None or base == self.doc:
            return False
        self._undo.append(base)
        del self._undo[:-UNDO_LIMIT]
        self._redo.clear()
        return True

    @property
    def in_stroke(self) -> bool:
        return self._stroke_base is not None

    # -- edits ---------------------------------------------------------------------------------
    def is_occupied(self, cell: Cell) -> bool:
        col, row = cell
        return bool(self.grid.occupied[row, col])

    def paint(self, cells: list[Cell] | tuple[Cell, ...], occupied: bool) -> tuple[list[Cell], str]:
        """Set ``cells`` to ``occupied``; returns the cells that changed and why any were refused.

        Cells under the start or the goal are never made occupied; the second value then names
        the reason (empty when nothing was refused).
        """
        grid = self.grid
        changes: dict[Cell, bool] = {}
        refused = ""
        for cell in cells:
            if not grid.in_bounds(*cell):
                continue
            if occupied and cell in (self.doc.start, self.doc.goal):
                what = "start" if cell == self.doc.start else "goal"
                refused = (f"the {what} is on cell {grid.number(*cell)}: "
                           f"move it before painting there")
                continue
            if self.is_occupied(cell) != occupied:
                changes[cell] = occupied
        if changes:
            self._commit(dataclasses.replace(self.doc, grid=grid.with_cells(changes)))
        return list(changes), refused

    def toggle(self, cell: Cell) -> tuple[list[Cell], str]:
        return self.paint([cell], not self.is_occupied(cell))

    def clear(self) -> bool:
        """Make every cell free (start and goal stay)."""
        if not self.grid.occupied.any():
            return False
        g = self.grid
        empty = Grid.empty(g.width, g.height, cell_size=g.cell_size, name=g.name)
        empty = dataclasses.replace(empty, origin=g.origin)
        return self._commit(dataclasses.replace(self.doc, grid=empty))

    def _set_end(self, which: str, cell: Cell) -> bool:
        grid = self.grid
        if not grid.in_bounds(*cell):
            raise EditRefused(f"cell {cell} is outside the {grid.width}x{grid.height} map")
        n = grid.number(*cell)
        if self.is_occupied(cell):
            raise EditRefused(f"cell {n} is occupied: the {which} must be on a free cell")
        other = "goal" if which == "start" else "start"
        if getattr(self.doc, other) == cell:
            raise EditRefused(f"cell {n} is the {other}: start and goal must differ")
        return self._commit(dataclasses.replace(self.doc, **{which: cell}))

    def set_start(self, cell: Cell) -> bool:
        return self._set_end("start", cell)

    def set_goal(self, cell: Cell) -> bool:
        return self._set_end("goal", cell)
