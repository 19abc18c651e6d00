"""The body of the planning worker: the same engine loop ``--batch`` drives, one message per
generation. It runs in a thread; its only link to the UI is ``post`` (``post_message``, the one
thread-safe call) and ``is_cancelled``, checked after every engine step (none takes more than
a few hundredths of a second), before anything is drawn.

Whatever goes wrong, from building the planner to certifying its result, ends as one
:class:`~bgtui.tui.messages.RunFailed`: the screen must always learn that the run is over.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Callable

from bgtui.core.model.config import ConfigError, PlanConfig
from bgtui.core.engine import Planner
from bgtui.core.records import Candidate
from bgtui.core.model.problem import PlanError, Problem
from bgtui.tui import raster
from bgtui.tui.messages import Progress, RunFailed, RunFinished

#: seconds between two drawings of a new best curve during a run
RASTER_INTERVAL = 0.25
#: seconds between two posts of steps of one phase and generation, at least: each post wakes
#: the UI thread, which then takes the interpreter from the engine (a polish on maze-128 made
#: hundreds of steps a second). A new phase, generation or drawing is posted at once.
POST_INTERVAL = 0.05
#: ... and while a dialog covers the screen (``Ticket.covered``): Textual draws the screen under
#: a dialog again, whole and dimmed, for every message it takes (76 ms a time on the nav2
#: warehouse at 120x34), and a 7 s plan took 12-14 s with the help screen open, the UI thread
#: using 4-6 s of it where it used 1 (a review)
COVERED_INTERVAL = 1.0


@dataclass
class Ticket:
    """One run as the screen knows it. ``keep_partial`` is cleared when the run is superseded
    (a new run, a map edit): then a cancelled run does not bother to certify its partial result.
    ``cancelling`` is set by escape: from then on the screen ignores the run's progress."""

    run_id: int
    keep_partial: bool = True
    cancelling: bool = False
    #: the map's query (start, goal, headings) the run plans for, to tell when it is stale
    query: tuple = ()
    #: set by the worker's thread once it runs: a worker cancelled before then never starts
    #: it, and so never posts the message that ends the run
    started: bool = False
    #: set once the screen has shown a best path of the run: escape keeps and certifies it
    has_best: bool = False
    #: set by the screen while a dialog, the help or the palette is over it: the worker then
    #: posts its progress once a COVERED_INTERVAL
    covered: bool = False


def failure_text(exc: BaseException | None, what: str = "planning failed") -> str:
    """One line for the user about an error nobody foresaw (the engine's own errors, PlanError
    and ConfigError, are shown as they are)."""
    if isinstance(exc, MemoryError):
        return f"{what}: out of memory"
    detail = str(exc) if exc is not None else ""
    return f"{what}: {type(exc).__name__}" + (f": {detail}" if detail else "")


def drive(problem: Problem, config: PlanConfig, ticket: Ticket,
          post: Callable[[object], object], is_cancelled: Callable[[], bool],
          dots: Callable[[], float] | None = None) -> None:
    """Run the engine, posting its steps. ``dots`` gives the scale the map is drawn at, so the
    curve's braille for it is computed here rather than in the UI thread."""
    try:
        _drive(problem, config, ticket, post, is_cancelled, dots)
    except (PlanError, ConfigError) as exc:
        post(RunFailed(ticket.run_id, str(exc)))
    except Exception as exc:  # the app must keep running whatever the engine does
        post(RunFailed(ticket.run_id, failure_text(exc)))


def _drive(problem: Problem, config: PlanConfig, ticket: Ticket,
           post: Callable[[object], object], is_cancelled: Callable[[], bool],
           dots: Callable[[], float] | None) -> None:
    planner = Planner(problem, config)
    grid = problem.grid
    last: Candidate | None = None       # the best the engine reported last
    drawn: Candidate | None = None      # the best that overlay and curvature show
    drawn_at = -RASTER_INTERVAL
    overlay = curvature = None
    # the last post: when, of what phase and generation, with what drawing
    posted_at, posted_as, posted_overlay = -math.inf, None, None

    def rasterised(path, points) -> raster.Overlay:
        drawn = raster.overlay(path, points, grid)
        if dots is not None:
            drawn.layers(dots())
        return drawn

    for progress in planner.run():
        best = progress.best  # None while the engine prepares
        last = best or last
        if is_cancelled():              # checked before any drawing: escape stops at once
            break
        now = time.monotonic()
        if best is not None and not ticket.covered:     # (nobody sees it under a dialog)
            # a new best is drawn at most every RASTER_INTERVAL: drawing competes with the
            # engine and the UI for the interpreter
            if best is not drawn and (drawn is None or now - drawn_at >= RASTER_INTERVAL):
                drawn, drawn_at = best, now
                overlay = rasterised(progress.path, best.points)
                curvature = raster.curvature_profile(progress.path)
        what = (progress.phase, progress.generation)
        if ticket.covered:
            due = now - posted_at >= COVERED_INTERVAL
        else:
            due = (what != posted_as or overlay is not posted_overlay
                   or now - posted_at >= POST_INTERVAL)
        if due:
            posted_at, posted_as, posted_overlay = now, what, overlay
            post(Progress(ticket.run_id, progress, overlay, curvature))
        if is_cancelled():              # and before the engine's next step
            break
    if is_cancelled():
        if not ticket.keep_partial:
            return
        if last is None:
            post(RunFailed(ticket.run_id, "cancelled before any path was found",
                           cancelled=True))
            return
    concluding = planner.result_steps()    # a stopped run's best is certified here
    while True:
        try:
            next(concluding)
        except StopIteration as stop:
            result = stop.value
            break
        if not ticket.keep_partial:    # superseded (a new run, an edit) meanwhile
            return
    samples = result.samples()
    post(RunFinished(ticket.run_id, result, rasterised(result.path, result.control_points),
                     (samples["s"], samples["curvature"])))
