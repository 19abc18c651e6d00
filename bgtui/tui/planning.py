"""The body of the planning worker: the same engine loop ``--batch`` drives, one message per
generation. It runs in a thread; its only link to the UI is ``post`` (``post_message``, the one
thread-safe call) and ``is_cancelled``, checked between generations.

Whatever goes wrong, from building the planner to certifying its result, ends as one
:class:`~bgtui.tui.messages.RunFailed`: the screen must always learn that the run is over.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from bgtui.core.model.config import ConfigError, PlanConfig
from bgtui.core.engine import Planner
from bgtui.core.records import Candidate
from bgtui.core.model.problem import PlanError, Problem
from bgtui.tui import raster
from bgtui.tui.messages import Progress, RunFailed, RunFinished


@dataclass
class Ticket:
    """One run as the screen knows it. ``keep_partial`` is cleared when the run is superseded
    (a new run, a map edit): then a cancelled run does not bother to certify its partial result."""

    run_id: int
    keep_partial: bool = True


def failure_text(exc: BaseException | None, what: str = "planning failed") -> str:
    """One line for the user about an error nobody foresaw (the engine's own errors, PlanError
    and ConfigError, are shown as they are)."""
    if isinstance(exc, MemoryError):
        return f"{what}: out of memory"
    detail = str(exc) if exc is not None else ""
    return f"{what}: {type(exc).__name__}" + (f": {detail}" if detail else "")


def drive(problem: Problem, config: PlanConfig, ticket: Ticket,
          post: Callable[[object], object], is_cancelled: Callable[[], bool]) -> None:
    try:
        _drive(problem, config, ticket, post, is_cancelled)
    except (PlanError, ConfigError) as exc:
        post(RunFailed(ticket.run_id, str(exc)))
    except Exception as exc:  # the app must keep running whatever the engine does
        post(RunFailed(ticket.run_id, failure_text(exc)))


def _drive(problem: Problem, config: PlanConfig, ticket: Ticket,
           post: Callable[[object], object], is_cancelled: Callable[[], bool]) -> None:
    planner = Planner(problem, config)
    grid = problem.grid
    last: Candidate | None = None
    overlay = curvature = None
    for progress in planner.run():
        best = progress.best  # None while the engine prepares
        if best is not None and best is not last:  # rasterise only when the best changed
            last = best
            overlay = raster.overlay(progress.path, best.points, grid)
            curvature = raster.curvature_profile(progress.path)
        post(Progress(ticket.run_id, progress, overlay, curvature))
        if is_cancelled():
            break
    if is_cancelled():
        if not ticket.keep_partial:
            return
        if last is None:
            post(RunFailed(ticket.run_id, "cancelled before any path was found",
                           cancelled=True))
            return
    result = planner.result()
    samples = result.samples()
    post(RunFinished(ticket.run_id, result,
                     raster.overlay(result.path, result.control_points, grid),
                     (samples["s"], samples["curvature"])))
