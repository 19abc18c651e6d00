"""The main screen: the map, the settings, the result and the plots, and what every key does.

The screen owns the behaviour; the widgets draw. Planning runs in a thread worker
(:func:`bgtui.tui.planning.drive`) that posts one :class:`~bgtui.tui.messages.Progress` per
generation; a newer one replaces a queued one, so the UI is never flooded. A map edit or a new
run supersedes the running one; ``escape`` cancels it and keeps the best path found so far.
"""

from __future__ import annotations

import time
from pathlib import Path as FsPath
from typing import TYPE_CHECKING, Callable

from textual import work
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Horizontal, Vertical
from textual.screen import Screen
from textual.widgets import Footer, Tab, Tabs
from textual.worker import Worker, WorkerState, get_current_worker

from bgtui.core.model.config import ConfigError, PlanConfig
from bgtui.core.model.problem import PlanError, Problem
from bgtui.io.maps import MapDocument
from bgtui.tui.editor import EditRefused, MapEditor
from bgtui.tui.messages import Progress, RunFailed, RunFinished
from bgtui.tui.planning import Ticket, drive, failure_text
from bgtui.tui.screens.files import FileActions, as_opened
from bgtui.tui.screens.help import HelpScreen
from bgtui.tui.widgets.grid_view import GridView
from bgtui.tui.widgets.params import ParamsPanel
from bgtui.tui.widgets.plots import ConvergencePlot, CurvaturePlot
from bgtui.tui.widgets.result import ResultPanel
from bgtui.tui.widgets.status import StatusLine, cursor_text

if TYPE_CHECKING:
    from bgtui.core.model.result import PlanResult

PANES = ("plan", "result", "plots")
WIDE = (120, 34)  # from this size on, settings, result and plots are all shown
PLOT_INTERVAL = 0.5  # seconds between live plot redraws during a run (plotext is slow)


class MainScreen(FileActions, Screen):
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
        Binding("o", "open", "Open", show=False),
        Binding("w", "save", "Save"),
        Binding("e", "export", "Export"),
        Binding("v", "export_svg", "SVG", show=False),
        Binding("h", "hull", "Hull", show=False),
        Binding("t", "next_pane", "Panel", show=False),
        Binding("question_mark", "help", "Help"),
        Binding("q", "quit", "Quit"),
    ]

    def __init__(self, doc: MapDocument, path: str | None, *,
                 clock: Callable[[], float] = time.monotonic, cursor_blink: bool = True) -> None:
        super().__init__()
        doc, self._load_notes = as_opened(doc)
        self.editor = MapEditor(doc, path)
        self._clock = clock
        self._cursor_blink = cursor_blink
        self._ticket: Ticket | None = None
        self._worker: Worker | None = None
        self._launched = 0  # the run_id of the run self._worker is running
        self._runs = 0
        self._started = 0.0
        self._last_plot = 0.0
        self._plotted_curvature: object = None
        self._plot_turn = False
        self._frame_epoch = 0
        self._pending_steps = 0
        self._stroke_value = True
        self._stroke_refused = False
        self.result: PlanResult | None = None
        self._finished: RunFinished | None = None  # the last finished run's message
        self._stale = False  # the map was edited since that run

    # -- layout ---------------------------------------------------------------------------------
    def compose(self) -> ComposeResult:
        with Horizontal(id="body"):
            yield GridView(self.editor.doc, id="grid")
            with Vertical(id="side"):
                yield Tabs(Tab("Settings", id="plan"), Tab("Result", id="result"),
                           Tab("Plots", id="plots"), id="side-tabs")
                yield ParamsPanel(id="params", cursor_blink=self._cursor_blink)
                # this order places the wide layout's grid: settings | plots (two rows), result
                with Vertical(id="plots-panel"):
                    yield ConvergencePlot(id="plot-convergence")
                    yield CurvaturePlot(id="plot-curvature")
                yield ResultPanel(id="result-panel")
        yield StatusLine(id="status")
        yield Footer(compact=True)

    def on_mount(self) -> None:
        self._layout_for(self.app.size.width, self.app.size.height)
        self._show_panes()
        self._update_title()
        self._show_cursor()
        self.status.set_run("ready: s start, g goal, r run, ? help")
        self.say_notes(self._load_notes, self.editor.path)

    def on_resize(self, event) -> None:
        self._layout_for(event.size.width, event.size.height)

    def _layout_for(self, width: int, height: int) -> None:
        wide = width >= WIDE[0] and height >= WIDE[1]
        if wide != self.has_class("-wide"):
            self.set_class(wide, "-wide")
            self._show_panes()

    @property
    def wide(self) -> bool:
        return self.has_class("-wide")

    def _show_panes(self) -> None:
        # display is set on the three panes themselves: a class on their parent would restyle
        # every field of the settings, which is slow enough to stall the UI
        active = self.query_one("#side-tabs", Tabs).active
        for name, pane in zip(PANES, ("#params", "#result-panel", "#plots-panel")):
            self.query_one(pane).display = self.wide or name == active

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

    def on_tabs_tab_activated(self, event: Tabs.TabActivated) -> None:
        self._show_panes()

    def action_next_pane(self) -> None:
        tabs = self.query_one("#side-tabs", Tabs)
        i = PANES.index(tabs.active) if tabs.active in PANES else -1
        self.show_pane(PANES[(i + 1) % len(PANES)])

    def _update_title(self) -> None:
        g = self.editor.grid
        name = FsPath(self.editor.path).name if self.editor.path else (g.name or "untitled")
        mark = " *" if self.editor.dirty else ""
        view = self.grid_view
        view.border_title = f"{name}{mark}"
        view.border_subtitle = f"{g.width}x{g.height}" + (" hull" if view.show_hull else "")

    def _show_cursor(self) -> None:
        self.status.set_cursor(cursor_text(self.editor.grid, self.grid_view.cursor))

    def on_input_submitted(self, event) -> None:
        """enter in a settings field goes back to the map."""
        self.grid_view.focus()

    def on_grid_view_cursor_moved(self, message: GridView.CursorMoved) -> None:
        self._show_cursor()

    # -- editing --------------------------------------------------------------------------------
    def _edited(self) -> None:
        """After a real change to the map: supersede a run, repaint, mark the result stale.

        A refused edit (painting on the start, say) changes nothing and never comes here: it
        is only a warning, and a running plan goes on."""
        newly_stale = self.result is not None and not self._stale
        self._stale = self.result is not None
        if not self._supersede_run() and newly_stale:
            self.result_panel.show_result(self.result, stale=True)
        self.grid_view.set_document(self.editor.doc)
        self._update_title()
        self._show_cursor()

    def _refused(self, reason: str) -> None:
        self.notify(reason, severity="warning")

    def action_toggle(self) -> None:
        changed, refused = self.editor.toggle(self.grid_view.cursor)
        if changed:
            self._edited()
        if refused:
            self._refused(refused)

    def on_grid_view_stroke_started(self, message: GridView.StrokeStarted) -> None:
        self._stroke_value = not self.editor.is_occupied(message.cell)
        self._stroke_refused = False
        self.editor.begin_stroke()
        self._paint([message.cell])

    def on_grid_view_stroke_moved(self, message: GridView.StrokeMoved) -> None:
        if self.editor.in_stroke:
            self._paint(list(message.cells))

    def on_grid_view_stroke_ended(self, message: GridView.StrokeEnded) -> None:
        self.editor.end_stroke()
        self._update_title()

    def _paint(self, cells) -> None:
        changed, refused = self.editor.paint(cells, self._stroke_value)
        if changed:
            self._edited()
        if refused and not self._stroke_refused:
            self._stroke_refused = True  # say it once per stroke
            self._refused(refused)

    def _set_end(self, which: str) -> None:
        try:
            changed = getattr(self.editor, f"set_{which}")(self.grid_view.cursor)
        except EditRefused as exc:
            self.notify(str(exc), severity="warning", title=f"cannot put the {which} here")
            return
        if changed:
            self._edited()

    def action_set_start(self) -> None:
        self._set_end("start")

    def action_set_goal(self) -> None:
        self._set_end("goal")

    def action_undo(self) -> None:
        if self.editor.undo():
            self._edited()
        else:
            self.notify("nothing to undo", severity="information")

    def action_redo(self) -> None:
        if self.editor.redo():
            self._edited()
        else:
            self.notify("nothing to redo", severity="information")

    def action_clear(self) -> None:
        if self.editor.clear():
            self._edited()
            self.notify("every obstacle cleared (u undoes it)")

    def action_hull(self) -> None:
        view = self.grid_view
        view.show_hull = not view.show_hull
        self._update_title()

    def _replace_document(self, doc: MapDocument, path: str | None) -> None:
        self._supersede_run(restore=False)
        self.editor.replace(doc, path)
        view = self.grid_view
        view.set_document(doc)
        if doc.start is not None:
            view.move_cursor(*doc.start)
        self.result = None
        self._finished = None
        self._stale = False
        self._show_finished()
        self._update_title()
        self._show_cursor()
        self.status.set_run("ready")

    def action_help(self) -> None:
        self.app.push_screen(HelpScreen())

    # -- planning -------------------------------------------------------------------------------
    @property
    def running(self) -> bool:
        return self._ticket is not None

    def action_run(self) -> None:
        doc = self.editor.doc
        if doc.start is None or doc.goal is None:
            missing = " and ".join(w for w, c in (("a start (s)", doc.start),
                                                 ("a goal (g)", doc.goal)) if c is None)
            self.notify(f"put {missing} on the map first", severity="error", title="cannot plan")
            return
        try:
            config = self.params.config()
        except ConfigError as exc:
            self.show_pane("plan")
            self.notify(str(exc), severity="error", title="check the settings")
            return
        problem = Problem(doc.grid, doc.start, doc.goal)
        try:
            problem.validate()
        except PlanError as exc:
            self.notify(str(exc), severity="error", title="cannot plan")
            return
        self.start_run(problem, config)

    def start_run(self, problem: Problem, config: PlanConfig) -> None:
        self._supersede_run(restore=False)
        self._runs += 1
        self._ticket = Ticket(self._runs)
        self._started = self._clock()
        self._last_plot = 0.0
        self._frame_epoch += 1  # drop plot updates still pending from the last result
        self._pending_steps = 0
        self.status.set_run(f"planning: {config.algorithm}, population {config.population}, "
                            f"{config.generations} generations")
        self.result_panel.show_hint("Planning... escape cancels and keeps the best path so far.")
        self.show_pane("plots")
        ticket = self._ticket
        # start computing after this frame is drawn, so the two do not fight over the GIL
        self.call_after_refresh(self._launch, problem, config, ticket)

    def _launch(self, problem: Problem, config: PlanConfig, ticket: Ticket) -> None:
        if self._ticket is ticket:  # not superseded meanwhile
            self._launched = ticket.run_id
            self._worker = self._plan(problem, config, ticket)

    @work(thread=True, exclusive=True, group="plan", exit_on_error=False)
    def _plan(self, problem: Problem, config: PlanConfig, ticket: Ticket) -> None:
        worker = get_current_worker()
        drive(problem, config, ticket, self.post_message, lambda: worker.is_cancelled)

    def _supersede_run(self, restore: bool = True) -> bool:
        """Stop the running plan without keeping its result (a map edit, a new run).

        With ``restore`` the screen goes back to the last finished result (or to nothing).
        Returns whether a run was stopped.
        """
        if self._ticket is None:
            return False
        self._ticket.keep_partial = False
        self._ticket = None
        if self._worker is not None:
            self._worker.cancel()
        if restore:
            self.status.set_run("run stopped: the map changed")
            self._show_finished()
        return True

    def _show_finished(self) -> None:
        """Show the last finished run (path, plots, result), or an empty map and plots."""
        done = self._finished
        convergence = self.query_one(ConvergencePlot)
        curvature = self.query_one(CurvaturePlot)
        if done is None:
            self.grid_view.set_overlay(None)
            self.result_panel.show_hint("No plan yet: press r to plan.")
            self._frames(lambda: convergence.show_history(()),
                         lambda: curvature.show_profile(None, None))
            return
        result = done.result
        self.grid_view.set_overlay(done.overlay)
        self.result_panel.show_result(result, stale=self._stale)
        self._frames(lambda: convergence.show_history(result.history),
                     lambda: curvature.show_profile(*done.curvature, result.curvature_limit,
                                                    result.max_curvature))

    def _frames(self, *steps: Callable[[], None]) -> None:
        """Run each step after the next repaint, one a frame: a plot costs some 10-20 ms to
        draw, and spreading them keeps every frame short. A later call replaces the pending
        steps."""
        self._frame_epoch += 1
        epoch = self._frame_epoch
        self._pending_steps = len(steps)

        def run(rest: tuple[Callable[[], None], ...]) -> None:
            if rest and epoch == self._frame_epoch:
                rest[0]()
                self._pending_steps = len(rest) - 1
                self.call_after_refresh(run, rest[1:])

        self.call_after_refresh(run, steps)

    @property
    def settled(self) -> bool:
        """No run going and nothing left to draw (tests and screenshots wait for this)."""
        return self._ticket is None and self._pending_steps == 0

    def action_cancel(self) -> None:
        if self.cancel_open():
            return
        if self._ticket is None or self._worker is None:
            self.grid_view.focus()
            return
        self._ticket.keep_partial = True
        self._worker.cancel()
        self.status.set_run("cancelling: certifying the best path so far...")

    def _current(self, run_id: int) -> bool:
        return self._ticket is not None and self._ticket.run_id == run_id

    def _elapsed(self) -> str:
        return f"{max(0.0, self._clock() - self._started):.1f} s"

    def on_progress(self, message: Progress) -> None:
        if not self._current(message.run_id):
            return
        p = message.progress
        best = p.best
        if best is None or message.curvature is None:  # the engine is still preparing
            self.status.set_run(f"{p.phase}: {p.detail}...  {self._elapsed()}")
            return
        self.grid_view.set_overlay(message.overlay)
        where = (f"gen {p.generation}/{p.generations}" if p.phase == "GA"
                 else f"{p.phase}: {p.detail}")
        self.status.set_run(
            f"{where}  best {best.length:.2f}  "
            f"{'feasible' if best.hits == 0 else f'{best.hits} hits'}  {self._elapsed()}")
        now = time.monotonic()
        if now - self._last_plot >= PLOT_INTERVAL / 2:
            # the two plots take turns, so one frame never has to draw both
            self._last_plot = now
            self._plot_turn = not self._plot_turn
            if self._plot_turn:
                self.query_one(ConvergencePlot).show_history(p.history)
            elif message.curvature is not self._plotted_curvature:  # the best changed
                self._plotted_curvature = message.curvature
                self.query_one(CurvaturePlot).show_profile(*message.curvature)

    def on_run_finished(self, message: RunFinished) -> None:
        if not self._current(message.run_id):
            return
        self._ticket = None
        result = message.result
        self.result = result
        self._finished = message
        self._stale = False
        self._show_finished()
        verdict = "feasible" if result.feasible else "NOT feasible"
        state = "cancelled" if result.cancelled else "done"
        self.status.set_run(f"{state}: gen {result.generations_run}  length {result.length:.2f}  "
                            f"{verdict}  {self._elapsed()}")
        self.show_pane("result")
        if result.cancelled:
            self.notify(f"cancelled at generation {result.generations_run}: "
                        f"showing the best path so far")

    def on_run_failed(self, message: RunFailed) -> None:
        if not self._current(message.run_id):
            return
        self._ticket = None
        self._show_finished()
        if message.cancelled:
            self.status.set_run(message.error)
            self.notify(message.error)
            return
        self.status.set_run("planning failed: see the Result tab")
        self.result_panel.show_hint(message.error)
        self.show_pane("result")
        self.notify(message.error, severity="error", title="cannot plan")

    def on_worker_state_changed(self, event: Worker.StateChanged) -> None:
        """A worker that died of an error nothing caught still ends as a message."""
        if event.state != WorkerState.ERROR:
            return
        worker, error = event.worker, event.worker.error
        if worker is self._worker and self._ticket is not None \
                and self._launched == self._ticket.run_id:
            self.on_run_failed(RunFailed(self._ticket.run_id, failure_text(error)))
        elif worker.group == "open":
            self.open_failed(failure_text(error, f"{self._opening}: cannot open it"))
