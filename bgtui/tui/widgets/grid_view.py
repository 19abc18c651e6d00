"""The map as characters: a ScrollView that renders only the visible lines (Line API).

The drawing itself (glyphs, braille, what reads without colour) is :mod:`bgtui.tui.cells`; the
scales are :mod:`bgtui.tui.zoom`; keys and the mouse are :mod:`bgtui.tui.widgets.grid_input`.
This widget holds the state -- map, query, curve, cursor, zoom -- and draws it. Only the
characters that change are refreshed, and nothing it keeps grows with the map but the map itself
(the overview's block counts, a third of it, built ahead in a thread for a big map).

Screen line 0 is the TOP row of the map (row ``height - 1``): the map's y axis points up.
Scrolling moves by whole cells: the view is a whole number of cells wide and high, and the
scroll offsets snap to cell boundaries.
"""

from __future__ import annotations

import math

import numpy as np
from rich.segment import Segment
from rich.style import Style
from textual.binding import Binding
from textual.geometry import Region, Size, Spacing
from textual.message import Message
from textual.scroll_view import ScrollView
from textual.strip import Strip

from bgtui.core.model.grid import Grid
from bgtui.io.maps import MapDocument
from bgtui.tui import zoom as zooms
from bgtui.tui.cells import STYLE_NAMES, Scene, detail_line, overview_line, runs
from bgtui.tui.pyramid import Pyramid
from bgtui.tui.raster import Overlay
from bgtui.tui.widgets.grid_input import GridInput
from bgtui.tui.zoom import Zoom

Cell = tuple[int, int]

_FULL_REFRESH_CELLS = 400  # beyond this many changed cells, repaint the whole view
_WARM_CELLS = 1 << 20  # maps this big get their overview built ahead, in a thread


class GridView(GridInput, ScrollView, can_focus=True):
    """The editable map with the planned curve drawn over it."""

    COMPONENT_CLASSES = {f"grid-view--{name}" for name in STYLE_NAMES}

    # Theme colours only: the map follows the theme, light or dark, and reads without colour.
    DEFAULT_CSS = """
    GridView {
        width: auto;
        height: auto;
        background: $surface;
        scrollbar-size: 1 1;
        & > .grid-view--free { color: $foreground 40%; }
        & > .grid-view--occupied { color: $foreground 75%; }
        & > .grid-view--start { color: $background; background: $success; text-style: bold; }
        & > .grid-view--goal { color: $background; background: $warning; text-style: bold; }
        & > .grid-view--cursor { color: $accent; text-style: bold reverse; }
        & > .grid-view--path { color: $error; text-style: bold; }
        & > .grid-view--path-blocked { color: $error; text-style: bold reverse; }
        & > .grid-view--hull { color: $primary; }
        & > .grid-view--hull-blocked { color: $primary; text-style: reverse; }
        & > .grid-view--mark { color: $secondary; text-style: bold; }
        & > .grid-view--mark-blocked { color: $secondary; text-style: bold reverse; }
        & > .grid-view--route { color: $error; text-style: bold reverse; }
        & > .grid-view--route-blocked { color: $error; text-style: bold reverse underline; }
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
        Binding("tab", "screen.focus_settings", "Settings", show=False),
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
        self._show_marks = True
        self._headings: tuple[float | None, float | None] = (None, None)
        self._cursor: Cell = doc.start or (0, 0)
        self._styles: list[Style] | None = None
        self._last_drag: Cell | None = None
        self._pyramid = self._new_pyramid(doc.grid)
        self._zoom = Zoom.of_detail(1)
        self._auto = True  # the detail zoom follows the room (zoom to fit)
        self._room = (2 * doc.grid.width, doc.grid.height)
        self.virtual_size = Size(*self._zoom.virtual_size(doc.grid.width, doc.grid.height))

    # -- public state ---------------------------------------------------------------------------
    @property
    def cursor(self) -> Cell:
        return self._cursor

    @property
    def zoom(self) -> Zoom:
        return self._zoom

    @property
    def cursor_visible(self) -> bool:
        """Whether the cursor's cell is inside the visible part of the map."""
        cell = Region(*self._zoom.region(*self._cursor, self._grid.height))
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
            self._refresh_lines(self._layers().hull.span)

    @property
    def show_marks(self) -> bool:
        return self._show_marks

    @show_marks.setter
    def show_marks(self, value: bool) -> None:
        if value != self._show_marks:
            self._show_marks = value
            self._refresh_lines(self._layers().marks.span)

    @property
    def headings(self) -> tuple[float | None, float | None]:
        return self._headings

    def set_headings(self, start: float | None, goal: float | None) -> None:
        """Draw the start's and the goal's heading (radians, None: none) as arrows."""
        if (start, goal) != self._headings:
            self._headings = (start, goal)
            self.refresh_cells({c for c in (self._start, self._goal) if c is not None})

    def set_document(self, doc: MapDocument, flipped: np.ndarray | None = None) -> None:
        """Show ``doc``; repaints only the cells that changed (all of them for a new size).
        ``flipped`` are the (row, col) cells whose occupancy changed, if the caller knows."""
        old = self._grid
        grid = doc.grid
        ends_before = {self._start, self._goal}
        self._grid, self._start, self._goal = grid, doc.start, doc.goal
        if old.occupied.shape != grid.occupied.shape:
            self._pyramid = self._new_pyramid(grid)
            self._overlay = Overlay.empty(grid)
            self._auto = True
            self._apply_zoom(self._fitting())
            col, row = self._cursor
            self.move_cursor(min(col, grid.width - 1), min(row, grid.height - 1))
            self.refresh()
            return
        if flipped is None:
            flipped = np.argwhere(old.occupied != grid.occupied)
        self._pyramid.rebase(grid.occupied, flipped)
        changed = {(int(c), int(r)) for r, c in flipped} if len(flipped) <= \
            _FULL_REFRESH_CELLS else None
        if changed is None:
            self.refresh()
            return
        changed |= {c for c in ends_before ^ {doc.start, doc.goal} if c is not None}
        self.refresh_cells(changed)

    def set_overlay(self, overlay: Overlay | None) -> None:
        """Draw ``overlay`` (None: no curve); repaints only the lines that differ."""
        if overlay is self._overlay:
            return
        new = overlay if overlay is not None and overlay.fits(self._grid) \
            else Overlay.empty(self._grid)
        old_layers, self._overlay = self._layers(), new
        new_layers = self._layers()
        top = int(self.scroll_offset.y)
        changed = [line for line in range(top, top + self.size.height)
                   if not (old_layers.path.same_row(new_layers.path, line)
                           and (not self._show_marks
                                or old_layers.marks.same_row(new_layers.marks, line))
                           and (not self._show_hull
                                or old_layers.hull.same_row(new_layers.hull, line)))]
        if changed:
            self._refresh_lines((changed[0], changed[-1]))

    @staticmethod
    def _new_pyramid(grid: Grid) -> Pyramid:
        pyramid = Pyramid(grid.occupied)
        if grid.occupied.size >= _WARM_CELLS:
            pyramid.warm_up()
        return pyramid

    # -- zoom -----------------------------------------------------------------------------------
    def set_room(self, room: tuple[int, int]) -> None:
        """The characters and lines the map may take (inside its border); the view zooms to
        fit when it follows the room, and sizes itself to whole cells."""
        self._room = (max(4, room[0]), max(2, room[1]))
        self._apply_zoom(self._fitting() if self._auto else self._zoom)

    def _fitting(self) -> Zoom:
        g = self._grid
        return zooms.fit_detail(g.width, g.height, self._room)

    def toggle_overview(self) -> None:
        """Switch between the overview (the whole map in view) and the detail view at the
        cursor, zoomed to fit."""
        g = self._grid
        if self._zoom.detail:
            self._auto = False
            self._apply_zoom(zooms.fit_overview(g.width, g.height, self._room))
        else:
            self._auto = True
            self._apply_zoom(self._fitting())

    def zoom_step(self, direction: int) -> None:
        g = self._grid
        self._auto = False
        self._apply_zoom(zooms.step(self._zoom, direction, g.width, g.height, self._room))

    def frame_for(self, zoom: Zoom | None = None) -> tuple[int, int]:
        """Columns and lines the view takes at ``zoom`` (default: the zoom that fits the room),
        border and scroll bars included: whole cells, at most the room -- and never wider than
        at the zoom that fits, which is the map column's width (MainScreen._fit_map_column):
        a zoom that scrolls both ways took a column more and slid its right border under the
        side panel."""
        fit = self._fitting()
        cols, lines = self._room
        if zoom is not None and zoom != fit:
            cols = min(cols, self._frame(fit, cols, lines)[0] - self.styles.gutter.totals[0])
        return self._frame(zoom or fit, cols, lines)

    def _frame(self, zoom: Zoom, cols: int, lines: int) -> tuple[int, int]:
        g = self._grid
        vw, vh = zoom.virtual_size(g.width, g.height)
        ux, uy = zoom.cell_chars
        need_v = vh > lines
        need_h = vw > cols - need_v
        need_v = vh > lines - need_h
        width = min(vw, (cols - need_v) // ux * ux)
        height = min(vh, (lines - need_h) // uy * uy)
        border = self.styles.gutter.totals
        return (max(ux, width) + need_v + border[0], max(uy, height) + need_h + border[1])

    def _apply_zoom(self, zoom: Zoom) -> None:
        g = self._grid
        changed = zoom != self._zoom
        self._zoom = zoom
        self.styles.width, self.styles.height = self.frame_for(zoom)
        self.virtual_size = Size(*zoom.virtual_size(g.width, g.height))
        if changed:
            self.refresh()
        self.call_after_refresh(self.scroll_to_cursor)

    # -- cursor and scrolling -------------------------------------------------------------------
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
        x, y, w, h = self._zoom.region(*self._cursor, self._grid.height)
        ux, uy = self._zoom.cell_chars
        self.scroll_to_region(Region(x, y, w, h), animate=False,
                              spacing=Spacing(uy, ux, uy, ux), immediate=True)

    def _snap(self, value: float, current: float, unit: int, limit: float) -> float:
        """``value`` on a cell boundary, rounded the way it moves from ``current``."""
        value = max(0.0, min(float(value), limit))
        if unit <= 1:
            return round(value)
        cells = value / unit
        cells = math.ceil(cells - 1e-9) if value > current else math.floor(cells + 1e-9)
        return float(max(0, min(int(limit) // unit, cells)) * unit)

    def validate_scroll_x(self, value: float) -> float:
        return self._snap(value, self.scroll_x, self._zoom.cell_chars[0], self.max_scroll_x)

    def validate_scroll_target_x(self, value: float) -> float:
        return self._snap(value, self.scroll_target_x, self._zoom.cell_chars[0],
                          self.max_scroll_x)

    def validate_scroll_y(self, value: float) -> float:
        return self._snap(value, self.scroll_y, self._zoom.cell_chars[1], self.max_scroll_y)

    def validate_scroll_target_y(self, value: float) -> float:
        return self._snap(value, self.scroll_target_y, self._zoom.cell_chars[1],
                          self.max_scroll_y)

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
        sx, sy = self.scroll_offset
        h = self._grid.height
        regions = []
        for col, row in cells:
            x, y, w, hh = self._zoom.region(col, row, h)
            regions.append(Region(x - sx, y - sy, w, hh))
        if regions:
            self.refresh(*regions)

    def _refresh_lines(self, span: tuple[int, int]) -> None:
        """Repaint the visible part of virtual lines span[0]..span[1]."""
        lo, hi = span
        if hi < lo:
            return
        sy = int(self.scroll_offset.y)
        lo, hi = max(lo, sy), min(hi, sy + self.size.height - 1)
        if lo <= hi:
            self.refresh(Region(0, lo - sy, self.size.width, hi - lo + 1))

    def notify_style_update(self) -> None:
        super().notify_style_update()
        self._styles = None

    # -- rendering ------------------------------------------------------------------------------
    def _layers(self):
        return self._overlay.layers(self._zoom.dots)

    def _style_table(self) -> list[Style]:
        """The rich style of each style number of :mod:`bgtui.tui.cells` (cached until the
        CSS or the theme changes)."""
        if self._styles is None:
            self._styles = [self.get_component_rich_style(f"grid-view--{name}")
                            for name in STYLE_NAMES]
        return self._styles

    def render_line(self, y: int) -> Strip:
        sx, sy = (int(v) for v in self.scroll_offset)
        width = self.size.width
        g = self._grid
        line = y + sy
        vw, vh = self.virtual_size
        if line >= vh or width <= 0:
            return Strip.blank(width, self.rich_style)
        scene = Scene(self._layers(), self._start, self._goal, self._cursor, self._show_hull,
                      self._show_marks, *self._headings)
        zoom = self._zoom
        if zoom.detail:
            k = 2 * zoom.n
            c0, c1 = sx // k, min(g.width, -(-(sx + width) // k))
            codes, styles = detail_line(g.occupied, zoom.n, line, c0, c1, scene)
            offset = sx - k * c0
        else:
            x1 = min(vw, sx + width)
            codes, styles = overview_line(self._pyramid, zoom.n, line, sx, x1, scene)
            offset = 0
        table = self._style_table()
        strip = Strip([Segment(text, table[sid]) for text, sid in runs(codes, styles)],
                      len(codes))
        strip = strip.crop(offset, offset + width)
        return strip.extend_cell_length(width, self.rich_style)
