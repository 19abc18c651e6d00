"""The map being edited: the current document, undo and redo, and whether it is saved.

Plain Python (no Textual), so the rules are easy to test:

* the start and the goal sit only on free cells, and a cell holding either is never painted;
* a mouse stroke (press, drag, release) is one undo step;
* the document is *dirty* when it differs from the last one saved or opened, so undoing back
  to the saved map makes it clean again. Which cells differ is kept as a packed bit mask,
  updated by each change's own cells, so asking costs nothing on a 5000 x 5000 map. The start
  and goal, and their headings, count only when the map's file can hold them (bgtui JSON, and
  a new map, which is saved as JSON): on a MovingAI ``.map`` or a ROS map they are a query, not
  an edit, and ask no save question (the app remembers them for the file instead,
  :mod:`bgtui.tui.userstate`). Headings are set from the settings' fields, not undo steps.

Documents are immutable (:class:`~bgtui.io.maps.MapDocument`); the history keeps no copies of
them, only what each edit changed (:class:`Change`): the cells it flipped and the start and goal
before and after. An edit of k cells costs about 4k bytes of history (never more than one bit
per map cell, the size of a packed mask), so a 5000x5000 map does not grow by a grid per edit.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable
from pathlib import Path

import numpy as np

from bgtui.core.model.grid import Grid
from bgtui.io.maps import MapDocument

Cell = tuple[int, int]

UNDO_LIMIT = 200  # steps
_BITS = np.array([bin(i).count("1") for i in range(256)], dtype=np.int64)  # ones in a byte
UNDO_BYTES = 64 * 2**20  # history beyond this is forgotten, oldest first (the last step stays)


class EditRefused(Exception):
    """An edit the rules forbid; the message is one line for the user."""


@dataclasses.dataclass(frozen=True, eq=False)
class Change:
    """One undo step. ``cells`` says which cells flipped (free <-> occupied): either their flat
    indices into ``occupied`` (row-major), or, when that would be larger, the flip mask packed
    eight cells a byte (``packed``). Flipping is its own inverse, so the same cells undo and
    redo it. ``start`` and ``goal`` are (before, after)."""

    cells: np.ndarray
    packed: bool
    start: tuple[Cell | None, Cell | None]
    goal: tuple[Cell | None, Cell | None]

    @classmethod
    def between(cls, old: MapDocument, new: MapDocument) -> "Change":
        return cls.of_mask(old.grid.occupied != new.grid.occupied,
                           (old.start, new.start), (old.goal, new.goal))

    @classmethod
    def of_mask(cls, mask: np.ndarray, start: tuple[Cell | None, Cell | None],
                goal: tuple[Cell | None, Cell | None]) -> "Change":
        """The change that flips the cells where ``mask`` is True."""
        flat = mask.reshape(-1)
        return cls.of_cells(np.flatnonzero(flat), flat.size, start, goal, mask=flat)

    @classmethod
    def of_cells(cls, index: np.ndarray, size: int, start: tuple[Cell | None, Cell | None],
                 goal: tuple[Cell | None, Cell | None],
                 mask: np.ndarray | None = None) -> "Change":
        """The change that flips the cells of flat ``index`` (distinct) on a map of ``size``
        cells, stored in whichever form is smaller."""
        dtype = np.int32 if size < 2**31 else np.int64
        if index.size * np.dtype(dtype).itemsize <= (size + 7) // 8:
            cells, packed = index.astype(dtype), False
        else:
            if mask is None:
                mask = np.zeros(size, dtype=bool)
                mask[index] = True
            cells, packed = np.packbits(mask), True
        cells.flags.writeable = False
        return cls(cells, packed, start, goal)

    @property
    def empty(self) -> bool:
        flips = bool(self.cells.any()) if self.packed else self.cells.size > 0
        return (not flips and self.start[0] == self.start[1]
                and self.goal[0] == self.goal[1])

    @property
    def nbytes(self) -> int:
        return int(self.cells.nbytes)

    def flipped(self, width: int, size: int) -> np.ndarray:
        """(k, 2) array of the (row, col) cells this change flips, on a map ``width`` wide of
        ``size`` cells."""
        flat = (np.flatnonzero(np.unpackbits(self.cells, count=size)) if self.packed
                else self.cells.astype(np.int64))
        return np.column_stack([flat // width, flat % width])

    def apply(self, doc: MapDocument, forward: bool = True) -> MapDocument:
        """``doc`` with this change made (``forward``) or taken back."""
        grid = doc.grid
        if self.cells.size:
            occ = grid.occupied.copy()
            flat = occ.reshape(-1)                 # a view: writes go to occ
            if self.packed:
                flat ^= np.unpackbits(self.cells, count=flat.size).astype(bool)
            else:
                flat[self.cells] = ~flat[self.cells]
            occ.flags.writeable = False            # the new grid takes it without a copy
            grid = dataclasses.replace(grid, occupied=occ)
        side = 1 if forward else 0
        return dataclasses.replace(doc, grid=grid, start=self.start[side], goal=self.goal[side])


class MapEditor:
    def __init__(self, doc: MapDocument, path: str | None = None) -> None:
        self.doc = doc
        self.path = path
        self._saved = doc
        self._undo: list[Change] = []
        self._redo: list[Change] = []
        self._stroke_base: MapDocument | None = None
        self.last_flipped: np.ndarray | None = None  # (row, col) cells the last edit flipped
        self._differs: np.ndarray | None = None  # packed: cells unlike the saved map's
        self._differing = 0  # how many

    # -- state ---------------------------------------------------------------------------------
    @property
    def grid(self) -> Grid:
        return self.doc.grid

    @property
    def keeps_query(self) -> bool:
        """Whether the map's file holds a start and goal (see the module docstring)."""
        return self.path is None or Path(self.path).suffix.lower() == ".json"

    @property
    def dirty(self) -> bool:
        doc, saved = self.doc, self._saved
        if doc is saved:
            return False
        if self._differing:
            return True
        return self.keeps_query and doc.query != saved.query

    def set_headings(self, start: float | None, goal: float | None) -> bool:
        """The query's headings (degrees, None: none), as typed in the settings; whether they
        changed. Not an undo step: a field the user types in undoes itself."""
        doc = self.doc
        if (doc.start_heading, doc.goal_heading) == (start, goal):
            return False
        self.doc = dataclasses.replace(doc, start_heading=start, goal_heading=goal)
        return True

    def _track(self, change: Change) -> None:
        """Count the cells that differ from the saved map after ``change`` flips its cells."""
        size = self.grid.occupied.size
        if self._differs is None:
            if not (change.packed or change.cells.size):
                return
            self._differs = np.zeros((size + 7) // 8, np.uint8)
        if change.packed:
            self._differs ^= change.cells
            self._differing = int(_BITS[self._differs].sum())
            return
        index = change.cells.astype(np.int64)
        byte, bit = index >> 3, (7 - (index & 7)).astype(np.uint8)
        was = (self._differs[byte] >> bit) & 1
        self._differing += int(len(index) - 2 * int(was.sum()))
        np.bitwise_xor.at(self._differs, byte, (1 << bit).astype(np.uint8))

    @property
    def can_undo(self) -> bool:
        return bool(self._undo)

    @property
    def can_redo(self) -> bool:
        return bool(self._redo)

    @property
    def history_bytes(self) -> int:
        """Memory the undo and redo steps hold (their cell arrays)."""
        return sum(c.nbytes for c in self._undo) + sum(c.nbytes for c in self._redo)

    def replace(self, doc: MapDocument, path: str | None) -> None:
        """A different map (opened or new): forget the history, count it as saved."""
        self.doc = doc
        self.path = path
        self._saved = doc
        self._undo.clear()
        self._redo.clear()
        self._stroke_base = None
        self.last_flipped = None
        self._differs, self._differing = None, 0

    def mark_saved(self, path: str) -> None:
        self.path = path
        self._saved = self.doc
        self._differs, self._differing = None, 0

    # -- history -------------------------------------------------------------------------------
    def _record(self, change: Change) -> None:
        self._undo.append(change)
        self._redo.clear()
        del self._undo[:-UNDO_LIMIT]
        total = sum(c.nbytes for c in self._undo)
        while total > UNDO_BYTES and len(self._undo) > 1:
            total -= self._undo.pop(0).nbytes

    def _do(self, change: Change) -> bool:
        """Make ``change``; outside a stroke it becomes an undo step. False if it is empty."""
        if change.empty:
            return False
        self._flipped_by(change)
        self.doc = change.apply(self.doc)
        if self._stroke_base is None:
            self._record(change)
        return True

    def undo(self) -> bool:
        self.end_stroke()
        if not self._undo:
            return False
        change = self._undo.pop()
        self._flipped_by(change)
        self.doc = change.apply(self.doc, forward=False)
        self._redo.append(change)
        return True

    def redo(self) -> bool:
        self.end_stroke()
        if not self._redo:
            return False
        change = self._redo.pop()
        self._flipped_by(change)
        self.doc = change.apply(self.doc)
        self._undo.append(change)
        return True

    def _flipped_by(self, change: Change) -> None:
        grid = self.grid
        self.last_flipped = change.flipped(grid.width, grid.occupied.size)
        self._track(change)

    def begin_stroke(self) -> None:
        """Edits until :meth:`end_stroke` form one undo step."""
        self.end_stroke()
        self._stroke_base = self.doc

    def end_stroke(self) -> bool:
        """Close the stroke; True if it changed the map."""
        base, self._stroke_base = self._stroke_base, None
        if base is None:
            return False
        change = Change.between(base, self.doc)
        if change.empty:
            return False
        self._record(change)
        return True

    @property
    def in_stroke(self) -> bool:
        return self._stroke_base is not None

    # -- edits ---------------------------------------------------------------------------------
    def _flip(self, cells: Iterable[Cell]) -> Change:
        """The change that flips ``cells`` (each listed once), keeping the start and goal."""
        doc, grid = self.doc, self.grid
        index = np.array([c + r * grid.width for c, r in cells], dtype=np.int64)
        return Change.of_cells(index, grid.occupied.size, (doc.start, doc.start),
                               (doc.goal, doc.goal))

    def is_occupied(self, cell: Cell) -> bool:
        col, row = cell
        return bool(self.grid.occupied[row, col])

    def paint(self, cells: list[Cell] | tuple[Cell, ...], occupied: bool) -> tuple[list[Cell], str]:
        """Set ``cells`` to ``occupied``; returns the cells that changed and why any were refused.

        Cells under the start or the goal are never made occupied; the second value then names
        the reason (empty when nothing was refused).
        """
        grid = self.grid
        changes: dict[Cell, None] = {}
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
                changes[cell] = None
        if changes:
            self._do(self._flip(changes))
        return list(changes), refused

    def toggle(self, cell: Cell) -> tuple[list[Cell], str]:
        return self.paint([cell], not self.is_occupied(cell))

    def clear(self) -> bool:
        """Make every cell free (start and goal stay)."""
        doc = self.doc
        return self._do(Change.of_mask(doc.grid.occupied, (doc.start, doc.start),
                                       (doc.goal, doc.goal)))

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
        doc = self.doc
        ends = {"start": (doc.start, doc.start), "goal": (doc.goal, doc.goal)}
        ends[which] = (ends[which][0], cell)
        return self._do(Change.of_cells(np.zeros(0, dtype=np.int64), grid.occupied.size,
                                        ends["start"], ends["goal"]))

    def set_start(self, cell: Cell) -> bool:
        return self._set_end("start", cell)

    def set_goal(self, cell: Cell) -> bool:
        return self._set_end("goal", cell)


def placeable(doc: MapDocument) -> tuple[MapDocument, list[str]]:
    """``doc`` with any start or goal the rules above forbid left off (one on an occupied cell,
    a goal on the start's cell), and one line for the user about each one left off.

    A map file can hold such a query (a wall drawn over the start in a text editor): the walls
    are what the file says, so they stay and the query gives way, visibly."""
    grid, notes, ends = doc.grid, [], {}
    for which, key in (("start", "s"), ("goal", "g")):
        cell = getattr(doc, which)
        if cell is not None:
            col, row = cell
            where = f"the {which} (cell {grid.number(col, row)}, at {col},{row})"
            if grid.occupied[row, col]:
                notes.append(f"{where} is on an occupied cell, so it was left off: "
                             f"{key} puts one on a free cell")
                cell = None
            elif which == "goal" and cell == ends.get("start"):
                notes.append(f"{where} is the start's cell, so it was left off: "
                             f"{key} puts one on another cell")
                cell = None
        ends[which] = cell
    if not notes:
        return doc, notes
    return dataclasses.replace(      # a heading goes with its end
        doc, start=ends["start"], goal=ends["goal"],
        start_heading=doc.start_heading if ends["start"] is not None else None,
        goal_heading=doc.goal_heading if ends["goal"] is not None else None), notes
