"""The main screen: the map, the settings, the result and the plots, and what every key does.

The screen owns the behaviour; the widgets draw. Editing is the :class:`EditActions` mixin
(:mod:`bgtui.tui.screens.editing`), planning :class:`RunActions`
(:mod:`bgtui.tui.screens.running`), files :class:`FileActions` (:mod:`bgtui.tui.screens.files`);
this module is layout, focus and the view.

Layout follows the terminal. From :data:`WIDE` on, settings, result and both plots are shown
together; below it they are tabs (``t``). The map takes the room the side panel leaves (the side
panel keeps a minimum width: :func:`side_width`) and zooms to fit it, more characters a cell
when there is room; ``z`` switches to the overview, ``+``/``-`` zoom by hand.
"""

from __future__ import annotations

import time
from pathlib import Path as FsPath
from typing import Callable

from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Horizontal, Vertical
from textual.notifications import Notification
from textual.screen import Screen
from textual.content import Content
from textual.widgets import Input, Select, Tab, Tabs

from bgtui.core.model.config import ConfigError
from bgtui.io.maps import MapDocument
from bgtui.printable import printable
from bgtui.tui.editor import MapEditor
from bgtui.tui.screens.editing import EditActions
from bgtui.tui.screens.files import FileActions, as_opened
from bgtui.tui.screens.help import HelpScreen
from bgtui.tui.screens.running import RunActions
from bgtui.tui.units import units_for
from bgtui.tui.userstate import Queries
from bgtui.tui.widgets.footer import RankedFooter
from bgtui.tui.widgets.grid_view import GridView
from bgtui.tui.widgets.params import ParamsPanel
from bgtui.tui.widgets.plots import ConvergencePlot, CurvaturePlot
from bgtui.tui.widgets.result import ResultPanel
from bgtui.tui.widgets.status import StatusLine, cursor_text

PANES = ("plan", "result", "plots")
WIDE = (120, 34)  # from this size on, settings, result and plots are all shown
SETTINGS_WIDTH = 38  # the settings column of the wide layout
PLOTS_MIN = 40  # the plots column of the wide layout, at least
NARROW = 80  # below this width the side panel and the status line get their short forms
# actions whose keys are printable: while a text field has the focus they type into it, so
# the footer does not offer them
_TYPED = frozenset({"run", "toggle", "set_start", "set_goal", "undo", "redo", "clear", "new",
                    "open", "save", "export", "export_svg", "overview", "zoom_in", "zoom_out",
                    "hull", "marks", "next_pane", "help", "quit"})


def side_width(width: int, height: int) -> int:
    """The least room the side panel keeps, in columns."""
    if width >= WIDE[0] and height >= WIDE[1]:
        return SETTINGS_WIDTH + PLOTS_MIN
    return 26 if width < NARROW else 40


class MainScreen(EditActions, FileActions, RunActions, Screen):
    AUTO_FOCUS = "#grid"

    BINDINGS = [
        Binding("r", "run", "Run"),
        Binding("escape", "cancel", "Stop"),
        Binding("space", "toggle", "Wall"),
        Binding("s", "set_start", "Start"),
        Binding("g", "set_goal", "Goal"),
        Binding("u", "undo", "Undo"),
        Binding("U,ctrl+r", "redo", "Redo", show=False),
        Binding("c", "clear", "Clear", show=False),
        Binding("n", "new", "New", show=False),
        Binding("o", "open", "Open"),
        Binding("w", "save", "Save"),
        Binding("e", "export", "Export", show=False),
        Binding("v", "export_svg", "SVG", show=False),
        Binding("z", "overview", "Overview"),
        Binding("plus,equals_sign", "zoom_in", "Zoom in", show=False),
        Binding("minus", "zoom_out", "Zoom out", show=False),
        Binding("h", "hull", "Hull", show=False),
        Binding("p", "marks", "Points", show=False),
        Binding("t", "next_pane", "Panel", show=False),
        Binding("question_mark", "help", "Help"),
        Binding("q", "quit", "Quit"),
    ]

    def __init__(self, doc: MapDocument, path: str | None, *,
                 clock: Callable[[], float] = time.monotonic, cursor_blink: bool = True) -> None:
        super().__init__()
        self.queries = Queries.load()
        doc, self._load_notes = as_opened(doc)
        doc, self._query_source = self.with_query(doc, path)
        self.editor = MapEditor(doc, path)
        self.units = units_for(path, doc)
        self._clock = clock
        self._cursor_blink = cursor_blink
        self._undoable: list[Notification] = []

    # -- layout ---------------------------------------------------------------------------------
    def compose(self) -> ComposeResult:
        with Horizontal(id="body"):
            with Vertical(id="map-column"):
                yield GridView(self.editor.doc, id="grid")
            with Vertical(id="side"):
                tabs = Tabs(Tab("Settings", id="plan"), Tab("Result", id="result"),
                            Tab("Plots", id="plots"), id="side-tabs")
                tabs.can_focus = False  # t and the mouse switch them; tab goes to the settings
                yield tabs
                yield ParamsPanel(id="params", cursor_blink=self._cursor_blink,
                                  length_unit=self.units.length)
                # this order places the wide layout's grid: settings | plots (two rows), result
                with Vertical(id="plots-panel"):
                    yield ConvergencePlot(id="plot-convergence")
                    yield CurvaturePlot(id="plot-curvature")
                yield ResultPanel(id="result-panel")
        yield StatusLine(id="status")
        yield RankedFooter(compact=True)

    def on_mount(self) -> None:
        self.query_one(CurvaturePlot).units = self.units
        self._layout_for(self.app.size.width, self.app.size.height)
        self._show_panes()
        self._show_headings(self.editor.doc)
        self._update_title()
        self._show_cursor()
        self.status.set_run(self._ready_text(self._query_source))
        self.say_notes(self._load_notes, self.editor.path)
        for note in (self.queries.note,):
            if note:
                self.app.say(note, severity="warning", title="bgtui settings")

    def _ready_text(self, source: str = "") -> str:
        doc = self.editor.doc
        if doc.start is not None and doc.goal is not None:
            return f"ready: r plans{' ' + source if source else ''}; ? help"
        return "ready: s start, g goal, r run; ? help"

    def on_resize(self, event) -> None:
        self._layout_for(event.size.width, event.size.height)

    def _layout_for(self, width: int, height: int) -> None:
        wide = width >= WIDE[0] and height >= WIDE[1]
        if wide != self.has_class("-wide"):
            self.set_class(wide, "-wide")
            self._show_panes()
        self.query_one("#side").styles.min_width = side_width(width, height)
        # the map's border takes two columns and two lines; the status line and footer two
        view = self.grid_view
        view.set_room((width - side_width(width, height) - 2, height - 4))
        self._fit_map_column()
        self._show_cursor()
        self._update_title()

    def _fit_map_column(self) -> None:
        """The map's column is as wide as the map zoomed to fit, whatever zoom it is shown at,
        so z and +/- never resize the side panel (and never redraw its plots)."""
        self.query_one("#map-column").styles.width = self.grid_view.frame_for()[0]

    @property
    def wide(self) -> bool:
        return self.has_class("-wide")

    def _show_panes(self) -> None:
        # display is set on the three panes themselves: a class on their parent would restyle
        # every field of the settings, which is slow enough to stall the UI
        active = self.query_one("#side-tabs", Tabs).active
        for name, pane in zip(PANES, ("#params", "#result-panel", "#plots-panel")):
            widget = self.query_one(pane)
            widget.display = self.wide or name == active
            focused = self.focused
            if not widget.display and focused is not None and (
                    focused is widget or widget in focused.ancestors):
                self.set_focus(self.grid_view)  # (hidden with the focus in it: keys went nowhere)

    @property
    def grid_view(self) -> GridView:
        return self.query_one("#grid", GridView)

    @property
    def params(self) -> ParamsPanel:
        return self.query_one("#params", ParamsPanel)

    @property
    def status(self) -> StatusLine:
        return self.query_one("#status", StatusLine)

    @property
    def result_panel(self) -> ResultPanel:
        return self.query_one("#result-panel", ResultPanel)

    def show_pane(self, pane: str) -> None:
        """Bring a side pane to the front (only matters below the wide layout)."""
        tabs = self.query_one("#side-tabs", Tabs)
        if tabs.active != pane:
            tabs.active = pane
            self._show_panes()  # now, not when the tab's message comes: a focus waits on it

    def on_tabs_tab_activated(self, event: Tabs.TabActivated) -> None:
        self._show_panes()

    def action_next_pane(self) -> None:
        tabs = self.query_one("#side-tabs", Tabs)
        i = PANES.index(tabs.active) if tabs.active in PANES else -1
        self.show_pane(PANES[(i + 1) % len(PANES)])

    def action_focus_settings(self) -> None:
        """tab on the map: the settings come forward and their first field takes the focus,
        at once: a focus after the next refresh came after the other keys of a burst, which
        each found the map still focused and went to the first field again (twelve tabs
        typed fast reached only the first)."""
        self.show_pane("plan")
        self.set_focus(self.params.first_field())

    def _update_title(self) -> None:
        g = self.editor.grid
        name = FsPath(self.editor.path).name if self.editor.path else (g.name or "untitled")
        mark = " *" if self.editor.dirty else ""
        view = self.grid_view
        view.border_title = Content(printable(name) + mark)    # (a str would be markup)
        flags = [f"{g.width}x{g.height}", view.zoom.label(),
                 "hull" if view.show_hull else "", "" if view.show_marks else "no points"]
        view.border_subtitle = " ".join(f for f in flags if f)

    def _show_cursor(self) -> None:
        short = self.app.size.width < NARROW
        self.status.set_cursor(cursor_text(self.editor.grid, self.grid_view.cursor, self.units,
                                           short=short))

    def on_input_submitted(self, event) -> None:
        """enter in a settings field goes back to the map."""
        self.grid_view.focus()

    def on_grid_view_cursor_moved(self, message: GridView.CursorMoved) -> None:
        self._show_cursor()

    def on_params_panel_headings_changed(self, message: ParamsPanel.HeadingsChanged) -> None:
        self.grid_view.set_headings(message.start, message.goal)
        if self._sync_headings():      # the query changed, as when the start moves
            self._supersede_run(why="a heading changed")
            self._restale()

    def _sync_headings(self) -> bool:
        """The headings typed in the settings become the query's (degrees; one only with its
        end, and a field that is not a number yet leaves its heading as it was): kept in a
        JSON map, which they make unsaved, or remembered for a file that cannot hold them.
        Returns whether the query changed."""
        doc = self.editor.doc
        typed = []
        for name, end, now in (("start_heading", doc.start, doc.start_heading),
                               ("goal_heading", doc.goal, doc.goal_heading)):
            try:
                value = self.params.raw(name)
            except ConfigError:
                value = now
            typed.append(value if end is not None else None)
        if self.editor.set_headings(*typed):
            self._update_title()
            self.remember_query()
            return True
        return False

    def _show_headings(self, doc: MapDocument) -> None:
        """The settings' heading fields show the query's (an opened map's own)."""
        for name, value in (("start_heading", doc.start_heading),
                            ("goal_heading", doc.goal_heading)):
            text = None if value is None else repr(float(value)).removesuffix(".0")
            self.params.set_value(name, text)

    def check_action(self, action: str, parameters: tuple[object, ...]) -> bool | None:
        """Keys that would type into the focused field are not offered in the footer; Stop
        only while there is something to stop."""
        if action in _TYPED and isinstance(self.focused, (Input, Select)):
            return False
        if action == "cancel":
            return self.running or self._open_worker is not None
        return True

    # -- the view -------------------------------------------------------------------------------
    def action_hull(self) -> None:
        self.grid_view.show_hull = not self.grid_view.show_hull
        self._update_title()

    def action_marks(self) -> None:
        self.grid_view.show_marks = not self.grid_view.show_marks
        self._update_title()

    def action_overview(self) -> None:
        self.grid_view.toggle_overview()
        self._update_title()

    def action_zoom_in(self) -> None:
        self.grid_view.zoom_step(1)
        self._update_title()

    def action_zoom_out(self) -> None:
        self.grid_view.zoom_step(-1)
        self._update_title()

    def action_help(self) -> None:
        self.app.push_screen(HelpScreen())

    # -- another map ----------------------------------------------------------------------------
    def _replace_document(self, doc: MapDocument, path: str | None, source: str = "") -> None:
        self._supersede_run(restore=False)
        old = self.editor.grid
        self.editor.replace(doc, path)
        if path is not None:
            self.units = units_for(path, doc)
            self.params.set_units(self.units.length)
        view = self.grid_view
        view.set_document(doc)
        self._fit_map_column()
        if doc.start is not None:
            view.move_cursor(*doc.start)
        self.result = None
        self._finished = None
        self._stale = ""
        self._planned_query = ()
        self._finished_status = ""
        self._show_finished()
        self._update_title()
        self._show_cursor()
        self.status.set_run(self._ready_text(source), "")
        g = doc.grid
        if (old.width, old.height, old.cell_size) != (g.width, g.height, g.cell_size):
            reset = self.params.reset_map_settings()
            if reset:
                self.app.say("settings back to their defaults for this "
                            f"{g.width}x{g.height} map: " + ", ".join(reset),
                            title="settings", timeout=8)
        self._show_headings(doc)
