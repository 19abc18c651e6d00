"""Planning from the main screen: start, stream, cancel, finish -- a mixin of MainScreen.

Planning runs in a thread worker (:func:`bgtui.tui.planning.drive`) that posts a
:class:`~bgtui.tui.messages.Progress` for engine steps (each new phase, generation and drawing at
once, others at most every ``POST_INTERVAL``); a newer one replaces a queued one, so the UI is
never flooded, and the status line takes a run text at most every :data:`STATUS_INTERVAL`.
A map edit, a heading typed or a new run supersedes the running one;
``escape`` cancels it and keeps the best path found so far (a run whose thread has not begun
yet, as in ``r r r escape``, ends at once: such a thread never posts the run's end). A result
is shown stale while the walls or the query (start, goal, headings) differ from those it was
planned for, and fresh again once an undo brings them back. The elapsed time ticks on a timer
of its own, so it moves during a long engine step too (a lower bound on a big map), not only
when a step ends.

The status line says what the GA's best is so far and how its samples fare ("7 samples in
walls" for the paper's GA, "over a limit" for bgtui's clearance and curvature): the best so far
is the shortest clear one once there is one, so its length can rise when the first clear one
appears (bgtui counts samples a hair over as clear: see ``smooth.NEAR_FEASIBLE``). The verdict
at the end is the certifiers', not the samples'.

It relies on the screen's ``editor``, ``params``, ``status``, ``grid_view``, ``result_panel``,
``units``, ``show_pane`` and ``_clock``.
"""

from __future__ import annotations

import time
from typing import TYPE_CHECKING, Callable

from textual import work
from textual.timer import Timer
from textual.worker import Worker, WorkerState, get_current_worker

from bgtui.core.model.config import ConfigError, PlanConfig, gib, physical_memory
from bgtui.core.model.problem import PlanError, Problem
from bgtui.tui.messages import Progress, RunFailed, RunFinished
from bgtui.tui.planning import Ticket, drive, failure_text
from bgtui.tui.widgets.plots import ConvergencePlot, CurvaturePlot
from bgtui.tui.widgets.result import verdict_text

if TYPE_CHECKING:
    from bgtui.core.model.result import PlanResult

PLOT_INTERVAL = 0.5  # seconds between live plot redraws during a run (plotext is slow)
CLOCK_INTERVAL = 0.2  # seconds between ticks of the elapsed time
#: seconds between the status line's run texts during a run, at least (the latest one wins):
#: a long plan posts hundreds of steps a second, and a repaint for each took GIL time from the
#: worker (maze-128: 746 repaints in a 10 s run, 1.9 s of the UI thread's 3 s)
STATUS_INTERVAL = 0.1


def samples_text(algorithm: str, hits: int) -> str:
    """What the GA's sampled check says of its best curve, in words."""
    if hits == 0:
        return "samples clear"
    what = "in walls" if algorithm == "paper" else "over a limit"
    return f"{hits} sample{'s' if hits != 1 else ''} {what}"


def memory_refusal(config: PlanConfig, grid) -> str:
    """'' when the settings' estimated memory fits this machine, else why not (as ``--batch``
    refuses them up front: a paper GA of population 100000 and 6000 samples grew 600 MB a
    second in the app, past what escape could stop)."""
    need = config.memory_estimate(grid.width, grid.height)
    have = physical_memory()
    if have is None or need <= have:
        return ""
    return (f"these settings need about {gib(need)} of memory ({config.algorithm}, population "
            f"{config.population}, samples {config.samples} on a {grid.width}x{grid.height} "
            f"map), more than this machine's {gib(have)}: lower the population or the samples")

class RunActions:
    _ticket: Ticket | None = None
    _worker: Worker | None = None
    _launched = 0  # the run_id of the run self._worker is running
    _runs = 0
    _started = 0.0
    _last_plot = 0.0
    _plotted_curvature: object = None
    _plotted_rows = -1  # the history rows the convergence plot shows during a run
    _plot_turn = False
    _frame_epoch = 0
    _pending_steps = 0
    _clock_timer: Timer | None = None
    _line: tuple[Ticket, str] | None = None  # a run text waiting for its STATUS_INTERVAL
    _line_at = 0.0  # when the last run text was shown
    _line_timer: Timer | None = None
    _algorithm = ""
    _run_time = ""  # the finished run's elapsed time, as the status line showed it
    result: "PlanResult | None" = None
    _finished: RunFinished | None = None  # the last finished run's message
    _stale = ""  # what changed since the shown result was planned ('' if nothing)
    _planned_query: tuple = ()  # the query the shown result was planned for
    _finished_status = ""  # the status line the last finished run left

    @property
    def running(self) -> bool:
        return self._ticket is not None

    def action_run(self) -> None:
        doc = self.editor.doc
        if doc.start is None or doc.goal is None:
            missing = " and ".join(w for w, c in (("a start (s)", doc.start),
                                                 ("a goal (g)", doc.goal)) if c is None)
            self._refuse_run(f"put {missing} on the map first", "cannot plan")
            return
        try:
            config = self.params.config()
            headings = self.params.headings()
        except ConfigError as exc:
            self._refuse_run(str(exc), "check the settings", pane="plan")
            return
        problem = Problem(doc.grid, doc.start, doc.goal, start_heading=headings[0],
                          goal_heading=headings[1], units=self.units.saved)
        try:
            problem.validate()
        except PlanError as exc:
            self._refuse_run(str(exc), "cannot plan")
            return
        except Exception as exc:  # whatever a check raises is a message, never a crash
            self._refuse_run(failure_text(exc), "cannot plan")
            return
        too_big = memory_refusal(config, doc.grid)
        if too_big:
            self._refuse_run(too_big, "check the settings", pane="plan")
            return
        self.start_run(problem, config)

    def _refuse_run(self, why: str, title: str, pane: str | None = None) -> None:
        """r refused: the message, and the status line says so too (it kept saying "ready:
        r plans" after r was refused). A run going on, or a result shown, keeps its line."""
        if pane:
            self.show_pane(pane)
        self.app.say(why, severity="error", title=title)
        if not self.running and self.status.run_text.startswith("ready:"):
            self.status.set_run(f"not planned ({title}): {why}")

    def start_run(self, problem: Problem, config: PlanConfig) -> None:
        self._supersede_run(restore=False)
        self._runs += 1
        self._ticket = Ticket(self._runs, query=self.editor.doc.query,
                              covered=self.app.screen is not self)
        self._started = self._clock()
        self._last_plot, self._plotted_rows = 0.0, -1
        self._frame_epoch += 1  # drop plot updates still pending from the last result
        self._pending_steps = 0
        self._line, self._line_at = None, 0.0
        self._algorithm = config.algorithm
        self.status.set_run(f"planning: {config.algorithm}, population {config.population}, "
                            f"{config.generations} generations", self._elapsed())
        self._start_clock()
        self.refresh_bindings()  # Stop is offered while a run goes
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
        ticket.started = True
        view = self.grid_view  # its zoom is an immutable value: safe to read from here
        drive(problem, config, ticket, self.post_message, lambda: worker.is_cancelled,
              dots=lambda: view.zoom.dots)

    # -- the clock --------------------------------------------------------------------------------
    def _elapsed(self) -> str:
        return f"{max(0.0, self._clock() - self._started):.1f} s"

    def _start_clock(self) -> None:
        if self._clock_timer is None:
            self._clock_timer = self.set_interval(CLOCK_INTERVAL, self._tick)
        else:
            self._clock_timer.resume()

    def _tick(self) -> None:
        if self._ticket is None:
            self._clock_timer.pause()
            return
        if self._ticket.covered:      # a tick under way as the timer paused (see below)
            return
        self.status.set_clock(self._elapsed())

    # -- under a dialog ---------------------------------------------------------------------------
    def on_screen_suspend(self) -> None:
        """A dialog, the help or the palette is over this screen. Textual draws a screen under
        a dialog again whole for every message it takes (see ``planning.COVERED_INTERVAL``):
        the clock stops ticking and the worker posts its progress seldom until it closes."""
        if self._ticket is not None:
            self._ticket.covered = True
        if self._clock_timer is not None:
            self._clock_timer.pause()

    def on_screen_resume(self) -> None:
        if self._ticket is not None:
            self._ticket.covered = False
            self._start_clock()
            self.status.set_clock(self._elapsed())

    def _stop_clock(self) -> None:
        """The run is over (finished, failed or superseded): the clock stops, Stop goes."""
        if self._clock_timer is not None:
            self._clock_timer.pause()
        self.status.set_clock(self._elapsed())
        self.refresh_bindings()

    # -- superseding and cancelling -------------------------------------------------------------
    def _supersede_run(self, restore: bool = True, why: str = "the map changed",
                       earlier: str = "") -> bool:
        """Stop the running plan without keeping its result (a map edit, a new run).

        With ``restore`` the screen goes back to the last finished result (or to nothing),
        labelled with ``earlier`` (see :meth:`_show_finished`). Returns whether a run was
        stopped.
        """
        if self._ticket is None:
            return False
        self._ticket.keep_partial = False
        self._ticket = None
        if self._worker is not None:
            self._worker.cancel()
        self._stop_clock()
        if restore:
            self.status.set_run(f"run stopped: {why}", "")
            self._show_finished(earlier=earlier)
        return True

    def action_cancel(self) -> None:
        if self.cancel_open():
            return
        ticket = self._ticket
        if ticket is None:
            self.grid_view.focus()
            return
        launched = self._worker is not None and self._launched == ticket.run_id
        if not (launched and ticket.started):
            # not computing yet (launched after the next frame, or its thread not begun): it
            # ends here, with nothing to keep; its thread, if it begins, finds it cancelled
            ticket.keep_partial = False
            self._ticket = None
            if launched:
                self._worker.cancel()
            self._stop_clock()
            self._show_finished(earlier="the last run was cancelled before planning began")
            self.status.set_run("cancelled before planning began")
            return
        if ticket.cancelling and ticket.has_best:
            # escape again while the best so far is certified (a second on a big map): drop
            # it, and the run ends now, as one superseded does
            self._supersede_run(why="its best path was not certified (escape again)",
                                earlier="the last run was stopped before its best path was "
                                        "certified")
            return
        ticket.keep_partial = True
        ticket.cancelling = True
        self._worker.cancel()
        # (before the first path -- a reach check, a lower bound -- there is nothing to keep)
        # (what matters first: a narrow status line cuts its end)
        self.status.set_run("cancelling, esc drops it: certifying the best path so far..."
                            if ticket.has_best else "cancelling...")

    def _current(self, run_id: int) -> bool:
        return self._ticket is not None and self._ticket.run_id == run_id

    # -- staleness --------------------------------------------------------------------------------
    def _stale_reason(self) -> str:
        """What changed since the shown result was planned: the walls (an export is refused
        then), the query, or nothing ('')."""
        if self.result is None:
            return ""
        if self._walls_changed():
            return "the map was edited since"
        if self.editor.doc.query != self._planned_query:
            return "the start, goal or a heading changed since"
        return ""

    def _restale(self) -> None:
        """Show the result as stale, or no longer (an undo back to the planned map), where
        that changed; the status line says so too once no run is going."""
        reason = self._stale_reason()
        if reason == self._stale:
            return
        self._stale = reason
        if self.result is None or self.running:
            return
        self.result_panel.show_result(self.result, stale=reason, units=self.units,
                                      elapsed=self._run_time)
        self.status.set_run(f"{reason}: r plans again" if reason else self._finished_status)

    # -- showing ----------------------------------------------------------------------------------
    def _show_finished(self, earlier: str = "") -> None:
        """Show the last finished run (path, plots, result), or an empty map and plots.
        ``earlier`` says why a later run left nothing of its own (the result is labelled as
        an earlier run's: it looked like the cancelled run's, with other settings)."""
        done = self._finished
        convergence = self.query_one(ConvergencePlot)
        curvature = self.query_one(CurvaturePlot)
        curvature.units = self.units
        if done is None:
            self.grid_view.set_overlay(None)
            # (after a run that left nothing, "no plan yet" read as if none had run)
            self.result_panel.show_hint(
                f"No plan to show: {earlier}. r plans again." if earlier else
                "No plan yet: r plans (s and g move the start and the goal).")
            self._frames(lambda: convergence.show_history(()),
                         lambda: curvature.show_profile(None, None))
            return
        result = done.result
        self.grid_view.set_overlay(done.overlay)
        note = f"an earlier run's result: {earlier}" if earlier else ""
        self.result_panel.show_result(result, stale=self._stale or note, units=self.units,
                                      elapsed=self._run_time)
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

    # -- the worker's messages --------------------------------------------------------------------
    def on_progress(self, message: Progress) -> None:
        if not self._current(message.run_id) or self._ticket.cancelling:
            return  # a step that was under way when escape was pressed: the run is over
        p = message.progress
        best = p.best
        if best is None or message.curvature is None:  # the engine is still preparing
            self._run_line(f"{p.phase}: {p.detail}...")
            return
        self._ticket.has_best = True
        self.grid_view.set_overlay(message.overlay)
        where = (f"gen {p.generation}/{p.generations}" if p.phase == "GA"
                 else f"{p.phase}: {p.detail}")
        self._run_line(f"{where}  best {self.units.of_length(best.length)}, "
                       f"{samples_text(self._algorithm, best.hits)}")
        # a plot is drawn again only when what it shows changed: a plotext plot took 44 ms to
        # draw, and redrawing both every half second through a polish that changes neither
        # took a second of GIL time from a 10 s run on maze-128
        rows = len(p.history)                # a generation's row never changes once posted
        history_new = rows != self._plotted_rows
        curvature_new = message.curvature is not self._plotted_curvature   # the best changed
        now = time.monotonic()
        if now - self._last_plot >= PLOT_INTERVAL / 2 and (history_new or curvature_new):
            # the two plots take turns, so one frame never has to draw both
            self._last_plot = now
            self._plot_turn = not self._plot_turn
            if history_new and (self._plot_turn or not curvature_new):
                self._plotted_rows = rows
                self.query_one(ConvergencePlot).show_history(p.history)
            else:
                self._plotted_curvature = message.curvature
                self.query_one(CurvaturePlot).show_profile(*message.curvature)

    def _run_line(self, text: str) -> None:
        """The running plan's status text, shown now or, within :data:`STATUS_INTERVAL` of the
        last one, when that has passed (whatever text is the latest then)."""
        self._line = (self._ticket, text)
        wait = STATUS_INTERVAL - (time.monotonic() - self._line_at)
        if wait <= 0:
            if self._line_timer is not None:   # late (a busy loop): it would show the next
                self._line_timer.stop()        # text at once after this one
            self._show_line()
        elif self._line_timer is None:
            self._line_timer = self.set_timer(wait, self._show_line)

    def _show_line(self) -> None:
        self._line_timer = None
        line, self._line = self._line, None
        # a run that ended, or is cancelling, since has put its own text there
        if line is None or line[0] is not self._ticket or self._ticket.cancelling:
            return
        self._line_at = time.monotonic()
        self.status.set_run(line[1], self._elapsed())

    def on_run_finished(self, message: RunFinished) -> None:
        if not self._current(message.run_id):
            return
        planned, self._ticket = self._ticket.query, None
        self._stop_clock()
        self._run_time = self._elapsed()
        result = message.result
        self.result = result
        self._finished = message
        self._planned_query = planned
        self._stale = self._stale_reason()   # a run planned for walls since changed is stale
        self._show_finished()
        state = "cancelled" if result.cancelled else "done"
        # the verdict first: a narrow status line cuts its end, and the verdict is the news
        self._finished_status = (f"{state}: {verdict_text(result)}, length "
                                 f"{self.units.of_length(result.length)}, "
                                 f"gen {result.generations_run}")
        self.status.set_run(self._finished_status)
        self.show_pane("result")
        if result.cancelled:
            self.app.say(f"cancelled at generation {result.generations_run}: "
                        f"showing the best path so far", timeout=4)

    def on_run_failed(self, message: RunFailed) -> None:
        if not self._current(message.run_id):
            return
        self._ticket = None
        self._stop_clock()
        if message.cancelled:
            self._show_finished(earlier=f"the last run was {message.error}")
            self.status.set_run(message.error)
            self.app.say(message.error, timeout=4)
            return
        self._show_finished()
        self.status.set_run("planning failed: see the Result panel")
        # the map and plots still show the last finished run: say so, or its curve passes for
        # this query's (a review)
        earlier = ("\n\nThe map and plots show the last finished run's path."
                   if self._finished is not None else "")
        self.result_panel.show_hint(message.error + earlier)
        self.show_pane("result")
        self.app.say(message.error, severity="error", title="cannot plan")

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
