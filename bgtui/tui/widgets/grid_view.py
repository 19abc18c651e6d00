"""The map as characters: a ScrollView that renders only the visible lines (Line API).

Each map cell is two columns wide so it looks square. Glyphs tell the cells apart without
colour (NO_COLOR): free ``· ``, occupied ``██``, start ``S``, goal ``G``, and the cursor is a
``[`` in front of the cell's key glyph, in reverse video. The best curve is drawn over the map
in braille dots (4 x 4 dots per cell), control points as ``o`` and, on a toggle, their convex
hull as a dashed braille line (the paper's Fig. 3). Where the curve crosses an occupied cell
its dots are shown in reverse video.

Screen line 0 is the TOP row of the map (row ``height - 1``): the map's y axis points up.
Only lines and cells that change are refreshed.
"""

from __future__ import annotations

import numpy as np
from rich.segment import Segment
from rich.style import Style
from textual import events
from textual.binding import Binding
from textual.geometry import Region, Size, Spacing
from textual.message import Message
from textual.scroll_view import ScrollView
from textual.strip import Strip

from bgtui.core.model.grid import Grid
from bgtui.io.maps import MapDocument
from bgtui.tui.raster import BRAILLE, Overlay

Cell = tuple[int, int]

FREE, BLOCKED = "·", "█"
_FULL_REFRESH_CELLS = 400  # beyond this many changed cells, repaint the whole view
_STYLE_NAMES = ("free", "occupied", "start", "goal", "cursor", "path", "path-blocked", "hull",
                "hull-blocked", "mark", "mark-blocked")
(_FREE, _OCCUPIED, _START, _GOAL, _CURSOR, _PATH, _PATH_BLOCKED, _HULL, _HULL_BLOCKED, _MARK,
 _MARK_BLOCKED) = range(len(_STYLE_NAMES))


class GridView(ScrollView, can_focus=True):
    """The editable map with the planned curve drawn over it."""

    COMPONENT_CLASSES = {f"grid-view--{name}" for name in _STYLE_NAMES}

    DEFAULT_CSS = """
    GridView {
        width: auto;
        height: auto;
        background: #101418;
        scrollbar-size: 1 1;
        & > .grid-view--free { color: #5c6670; background: #101418; }
        & > .grid-view--occupied { color: #9aa4ae; background: #101418; }
        & > .grid-view--start { color: #000000; background: #43a047; text-style: bold; }
        & > .grid-view--goal { color: #000000; background: #ffb300; text-style: bold; }
        & > .grid-view--cursor { color: #ffee58; background: #101418; text-style: bold reverse; }
        & > .grid-view--path { color: #ff5252; background: #101418; text-style: bold; }
        & > .grid-view--path-blocked {
            color: #ff5252; background: #101418; text-style: bold reverse;
        }
        & > .grid-view--hull { color: #42a5f5; background: #101418; }
        & > .grid-view--hull-blocked { color: #42a5f5; background: #101418; text-style: reverse; }
        & > .grid-view--mark { color: #64b5f6; background: #101418; text-style: bold; }
        & > .grid-view--mark-blocked {
            color: #64b5f6; background: #101418; text-style: bold reverse;
        }
    }
    """

    BINDINGS = [
        Binding("up", "move(0, 1)", "Up", show=False),
        Binding("down", "move(0, -1)", "Down", show=False),
        Binding("left", "move(-1, 0)", "Left", show=False),
        Binding("right", "move(1, 0)", "Right", show=False),
        Binding("shift+up", "move(0, 8)", show=False),
        Binding("shift+down", "move(0, -8)", show=False),
        Binding("shift+left", "move(-8, 0)", show=False),
        Binding("shift+right", "move(8, 0)", show=False),
        Binding("pageup", "page(1)", show=False),
        Binding("pagedown", "page(-1)", show=False),
        Binding("home", "edge(-1)", show=False),
        Binding("end", "edge(1)", show=False),
    ]

    class CursorMoved(Message):
        def __init__(self, cell: Cell) -> None:
            super().__init__()
            self.cell = cell

    class StrokeStarted(Message):
        """The mouse went down on ``cell``: start a paint/erase stroke there."""

        def __init__(self, cell: Cell) -> None:
            super().__init__()
            self.cell = cell

    class StrokeMoved(Message):
        """The mouse was dragged across ``cells`` (in order, no gaps)."""

        def __init__(self, cells: tuple[Cell, ...]) -> None:
            super().__init__()
            self.cells = cells

    class StrokeEnded(Message):
        pass

    def __init__(self, doc: MapDocument, *, id: str | None = None) -> None:
        super().__init__(id=id)
        self._grid: Grid = doc.grid
        self._start = doc.start
        self._goal = doc.goal
        self._overlay = Overlay.empty(doc.grid)
        self._show_hull = False
        self._cursor: Cell = doc.start or (0, 0)
        self._styles: dict[str, Style] | None = None
        self._last_drag: Cell | None = None
        self.virtual_size = Size(2 * doc.grid.width, doc.grid.height)

    # -- public state ---------------------------------------------------------------------------
    @property
    def cursor(self) -> Cell:
        return self._cursor

    @property
    def cursor_visible(self) -> bool:
        """Whether the cursor's cell is inside the visible part of the map."""
        col, row = self._cursor
        cell = Region(2 * col, self._grid.height - 1 - row, 2, 1)
        window = Region(*self.scroll_offset, *self.scrollable_content_region.size)
        return window.contains_region(cell)

    @property
    def overlay(self) -> Overlay:
        return self._overlay

    @property
    def show_hull(self) -> bool:
        return self._show_hull

    @show_hull.setter
    def show_hull(self, value: bool) -> None:
        if value != self._show_hull:
            self._show_hull = value
            rows = np.nonzero(self._overlay.hull.any(axis=1))[0]
            self._refresh_chars({int(r): (0, 2 * self._grid.width - 1) for r in rows})

    def set_document(self, doc: MapDocument) -> None:
        """Show ``doc``; repaints only the cells that changed (all of them for a new size)."""
        old = self._grid
        grid = doc.grid
        ends_before = {self._start, self._goal}
        self._grid, self._start, self._goal = grid, doc.start, doc.goal
        if old.occupied.shape != grid.occupied.shape:
            self._overlay = Overlay.empty(grid)
            self.virtual_size = Size(2 * grid.width, grid.height)
            col, row = self._cursor
            self.move_cursor(min(col, grid.width - 1), min(row, grid.height - 1))
            self.refresh()
            self.call_after_refresh(self.scroll_to_cursor)  # once the new size is laid out
            return
        changed = {(int(c), int(r)) for r, c in np.argwhere(old.occupied != grid.occupied)}
        changed |= {c for c in ends_before ^ {doc.start, doc.goal} if c is not None}
        self.refresh_cells(changed)

    def set_overlay(self, overlay: Overlay | None) -> None:
        """Draw ``overlay`` (None: no curve); repaints only the characters that differ."""
        if overlay is self._overlay:
            return
        new = overlay if overlay is not None else Overlay.empty(self._grid)
        if new.path.shape != (self._grid.height, 2 * self._grid.width):
            new = Overlay.empty(self._grid)
        diff = new.differs(self._overlay)
        if not self._show_hull:
            diff &= (new.path != self._overlay.path) | (new.marks != self._overlay.marks)
        self._overlay = new
        spans: dict[int, tuple[int, int]] = {}
        for line in np.nonzero(diff.any(axis=1))[0]:
            cols = np.nonzero(diff[line])[0]
            spans[int(line)] = (int(cols[0]), int(cols[-1]))
        self._refresh_chars(spans)

    def move_cursor(self, col: int, row: int) -> None:
        g = self._grid
        col = max(0, min(g.width - 1, col))
        row = max(0, min(g.height - 1, row))
        old, self._cursor = self._cursor, (col, row)
        if old != self._cursor:
            self.refresh_cells({old, self._cursor})
            self.post_message(self.CursorMoved(self._cursor))
        self.scroll_to_cursor()

    def scroll_to_cursor(self) -> None:
        """Scroll (without animation) so the cursor's cell is in view."""
        col, row = self._cursor
        line = self._grid.height - 1 - row
        self.scroll_to_region(Region(2 * col, line, 2, 1), animate=False,
                              spacing=Spacing(1, 2, 1, 2), immediate=True)

    def on_mount(self) -> None:
        self.call_after_refresh(self.scroll_to_cursor)

    def on_resize(self) -> None:
        self.call_after_refresh(self.scroll_to_cursor)  # a smaller view keeps the cursor in it

    # -- refresh helpers -------------------------------------------------------------------------
    def refresh_cells(self, cells) -> None:
        cells = [c for c in cells if c is not None and self._grid.in_bounds(*c)]
        if len(cells) > _FULL_REFRESH_CELLS:
            self.refresh()
            return
        h = self._grid.height
        spans: dict[int, tuple[int, int]] = {}
        for col, row in cells:
            line = h - 1 - row
            lo, hi = spans.get(line, (2 * col, 2 * col + 1))
            spans[line] = (min(lo, 2 * col), max(hi, 2 * col + 1))
        self._refresh_chars(spans)

    def _refresh_chars(self, spans: dict[int, tuple[int, int]]) -> None:
        """Repaint, per screen line, the characters lo..hi (virtual coordinates)."""
        if not spans:
            return
        if len(spans) > _FULL_REFRESH_CELLS:
            self.refresh()
            return
        sx, sy = self.scroll_offset
        regions = [Region(lo - sx, line - sy, hi - lo + 1, 1) for line, (lo, hi) in spans.items()]
        self.refresh(*regions)

    def notify_style_update(self) -> None:
        super().notify_style_update()
        self._styles = None

    # -- rendering ------------------------------------------------------------------------------
    def _style_table(self) -> dict[str, Style]:
        if self._styles is None:
            self._styles = {name.removeprefix("grid-view--"): self.get_component_rich_style(name)
                            for name in self.COMPONENT_CLASSES}
        return self._styles

    def render_line(self, y: int) -> Strip:
        sx, sy = self.scroll_offset
        width = self.size.width
        g = self._grid
        line = y + sy
        if line >= g.height or width <= 0:
            return Strip.blank(width, self.rich_style)
        c0 = sx // 2
        c1 = min(g.width, (sx + width) // 2 + 1)
        runs = self._cells(line, c0, c1)
        segments = [Segment(text, style) for text, style in runs]
        strip = Strip(segments, 2 * (c1 - c0))
        strip = strip.crop(sx - 2 * c0, sx - 2 * c0 + width)
        return strip.extend_cell_length(width, self.rich_style)

    def _cells(self, line: int, c0: int, c1: int) -> list[tuple[str, Style]]:
        """Text runs (merged by style) for map cells c0..c1-1 of screen ``line``.

        Vectorised over the line: one code point and one style per character, then runs.
        """
        st = self._style_table()
        g = self._grid
        row = g.height - 1 - line
        a, b = 2 * c0, 2 * c1
        occ = np.repeat(g.occupied[row, c0:c1], 2)
        right = (np.arange(b - a) % 2).astype(bool)
        code = np.where(occ, ord(BLOCKED), np.where(right, ord(" "), ord(FREE))).astype(np.uint32)
        style = np.where(occ, _OCCUPIED, _FREE).astype(np.uint8)
        ov = self._overlay
        bits = ov.path[line, a:b].astype(np.uint32)
        if self._show_hull:
            hull = ov.hull[line, a:b].astype(np.uint32)
            on = hull > 0
            code[on] = BRAILLE + hull[on]
            style[on] = np.where(occ[on], _HULL_BLOCKED, _HULL)
            bits = np.where(bits > 0, bits | hull, 0)
        on = bits > 0
        code[on] = BRAILLE + bits[on]
        style[on] = np.where(occ[on], _PATH_BLOCKED, _PATH)
        on = ov.marks[line, a:b]
        code[on] = ord("o")
        style[on] = np.where(occ[on], _MARK_BLOCKED, _MARK)
        for cell, key, sid in ((self._start, "S", _START), (self._goal, "G", _GOAL)):
            if cell is not None and cell[1] == row and c0 <= cell[0] < c1:
                j = 2 * (cell[0] - c0)
                code[j] = ord(key)
                code[j + 1] = BRAILLE + bits[j + 1] if bits[j + 1] else ord(" ")
                style[j:j + 2] = sid
        col, crow = self._cursor
        if crow == row and c0 <= col < c1:
            j = 2 * (col - c0)
            key = ("S" if self._start == (col, row) else "G" if self._goal == (col, row)
                   else BLOCKED if g.occupied[row, col] else FREE)
            code[j], code[j + 1] = ord("["), ord(key)
            style[j:j + 2] = _CURSOR
        text = code.astype("<u4").tobytes().decode("utf-32-le")
        cuts = [0, *(np.flatnonzero(style[1:] != style[:-1]) + 1).tolist(), len(text)]
        names = _STYLE_NAMES
        return [(text[i:j], st[names[style[i]]]) for i, j in zip(cuts, cuts[1:])]

    # -- keyboard -------------------------------------------------------------------------------
    def action_move(self, dc: int, dr: int) -> None:
        col, row = self._cursor
        self.move_cursor(col + dc, row + dr)

    def action_page(self, direction: int) -> None:
        rows = max(1, self.scrollable_content_region.height - 1)
        col, row = self._cursor
        self.move_cursor(col, row + direction * rows)

    def action_edge(self, direction: int) -> None:
        col, row = self._cursor
        self.move_cursor(0 if direction < 0 else self._grid.width - 1, row)

    # -- mouse ----------------------------------------------------------------------------------
    def cell_at(self, event: events.MouseEvent) -> Cell | None:
        offset = event.get_content_offset(self)
        if offset is None:
            return None
        vx = offset.x + self.scroll_offset.x
        vy = offset.y + self.scroll_offset.y
        col, row = vx // 2, self._grid.height - 1 - vy
        return (col, row) if self._grid.in_bounds(col, row) else None

    def on_mouse_down(self, event: events.MouseDown) -> None:
        if event.button != 1:
            return
        cell = self.cell_at(event)
        if cell is None:
            return
        event.stop()
        self.focus()
        self.capture_mouse()
        self._last_drag = cell
        self.move_cursor(*cell)
        self.post_message(self.StrokeStarted(cell))

    def on_mouse_move(self, event: events.MouseMove) -> None:
        if self._last_drag is None:
            return
        offset = event.get_content_offset_capture(self)
        vx = offset.x + self.scroll_offset.x
        vy = offset.y + self.scroll_offset.y
        g = self._grid
        col = max(0, min(g.width - 1, vx // 2))
        row = max(0, min(g.height - 1, g.height - 1 - vy))
        if (col, row) == self._last_drag:
            return
        cells = _line_cells(self._last_drag, (col, row))
        self._last_drag = (col, row)
        self.move_cursor(col, row)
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
