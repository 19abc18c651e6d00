"""Keys and the mouse on the map: cursor moves, pages, paint strokes -- a mixin of GridView.

Arrows move one cell (in the overview, one character's block of cells: 2m across, 4m down);
a click puts the cursor on a cell and starts a paint stroke there (free: paint, occupied: erase),
a drag continues it along a gap-free line of cells, the release ends it. In the overview a click
only moves the cursor: a character is many cells.

It relies on GridView's ``_cursor``, ``_grid``, ``_zoom``, ``move_cursor`` and its messages.
"""

from __future__ import annotations

from textual import events

Cell = tuple[int, int]


class GridInput:
    _last_drag: Cell | None = None

    # -- keyboard -------------------------------------------------------------------------------
    def action_move(self, dc: int, dr: int) -> None:
        col, row = self._cursor
        mx, my = self._zoom.move
        self.move_cursor(col + dc * mx, row + dr * my)

    def action_page(self, direction: int) -> None:
        uy = self._zoom.cell_chars[1]
        lines = max(1, self.scrollable_content_region.height // uy - 1)
        col, row = self._cursor
        self.move_cursor(col, row + direction * lines * self._zoom.move[1])

    def action_edge(self, direction: int) -> None:
        col, row = self._cursor
        self.move_cursor(0 if direction < 0 else self._grid.width - 1, row)

    # -- mouse ----------------------------------------------------------------------------------
    def _virtual(self, offset) -> tuple[int, int]:
        return int(offset.x + self.scroll_offset.x), int(offset.y + self.scroll_offset.y)

    def cell_at(self, event: events.MouseEvent) -> Cell | None:
        offset = event.get_content_offset(self)
        if offset is None:
            return None
        vx, vy = self._virtual(offset)
        vw, vh = self.virtual_size
        if not (0 <= vx < vw and 0 <= vy < vh):
            return None
        g = self._grid
        return self._zoom.cell_at(vx, vy, g.width, g.height)

    def on_mouse_down(self, event: events.MouseDown) -> None:
        if event.button != 1:
            return
        cell = self.cell_at(event)
        if cell is None:
            return
        event.stop()
        self.focus()
        self.move_cursor(*cell)
        if not self._zoom.detail:  # the overview is for finding your way: a click moves there
            return
        self.capture_mouse()
        self._last_drag = cell
        self.post_message(self.StrokeStarted(cell))

    def on_mouse_move(self, event: events.MouseMove) -> None:
        if self._last_drag is None:
            return
        vx, vy = self._virtual(event.get_content_offset_capture(self))
        g = self._grid
        vw, vh = self.virtual_size
        cell = self._zoom.cell_at(max(0, min(vw - 1, vx)), max(0, min(vh - 1, vy)),
                                  g.width, g.height)
        if cell == self._last_drag:
            return
        cells = _line_cells(self._last_drag, cell)
        self._last_drag = cell
        self.move_cursor(*cell)
        self.post_message(self.StrokeMoved(tuple(cells)))

    def on_mouse_up(self, event: events.MouseUp) -> None:
        if self._last_drag is None:
            return
        self._last_drag = None
        self.release_mouse()
        self.post_message(self.StrokeEnded())


def _line_cells(a: Cell, b: Cell) -> list[Cell]:
    """The cells on the straight line from a (excluded) to b (included)."""
    steps = max(abs(b[0] - a[0]), abs(b[1] - a[1]))
    out: list[Cell] = []
    for i in range(1, steps + 1):
        t = i / steps
        cell = (round(a[0] + (b[0] - a[0]) * t), round(a[1] + (b[1] - a[1]) * t))
        if not out or out[-1] != cell:
            out.append(cell)
    return out
