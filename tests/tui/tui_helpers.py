"""Helpers for the app's tests: the app from the CLI's own factory, with what varies pinned,
and the Pilot steps the tests share."""

from __future__ import annotations

import numpy as np
from textual import events
from textual.notifications import Notify
from textual.widgets import Static

from bgtui.core.model.grid import Grid
from bgtui.io.bundled import path_of
from bgtui.io.maps import MapDocument, load_document
from bgtui.tui.app import BgtuiApp, make_app
from bgtui.tui.messages import Progress

PAPER_MAP = str(path_of("paper_fig2.map"))


def frozen_clock() -> float:
    return 0.0


def app_for(doc: MapDocument, path: str | None = None,
            size: tuple[int, int] = (80, 24)) -> BgtuiApp:
    """The app as ``bgtui MAP`` makes it, with the clock frozen and the cursor not blinking."""
    return make_app(doc, path, size_hint=size, clock=frozen_clock, cursor_blink=False)


def paper_doc() -> MapDocument:
    return load_document(PAPER_MAP)


def large_doc(side: int = 256) -> MapDocument:
    """A deterministic cluttered map: walls every 16 cells with gaps, plus scattered blocks."""
    occ = np.zeros((side, side), dtype=bool)
    rng = np.random.default_rng(7)
    occ[rng.random((side, side)) < 0.08] = True
    for k in range(8, side, 16):
        occ[k, :] = True
        occ[k, (np.arange(side) % 32) < 3] = False
    occ[0, 0] = occ[side - 1, side - 1] = False
    return MapDocument(Grid(occ, name="large256"), start=(0, 0), goal=(side - 1, side - 1))


def cell_offset(app: BgtuiApp, col: int, row: int) -> tuple[int, int]:
    """Offset of a map cell's top-left character inside the grid view (border included), at
    whatever zoom the view has."""
    view = app.main.grid_view
    top_left = view.content_region.offset - view.region.offset
    sx, sy = view.scroll_offset
    x, y, _, _ = view.zoom.region(col, row, view._grid.height)
    return top_left.x + x - sx, top_left.y + y - sy


# the paper's GA: milliseconds a generation, so the tests exercise the UI, not the optimiser
SMALL_RUN = {"algorithm": "paper", "population": 30, "generations": 8}
ENDLESS_RUN = {"algorithm": "paper", "population": 40, "generations": 100000}


async def settle(pilot, until, timeout: float = 10.0) -> None:
    """Pause until ``until()`` holds (a thread worker's messages arrive asynchronously)."""
    waited = 0.0
    while not until():
        assert waited < timeout, "timed out waiting for the app"
        await pilot.pause(0.02)
        waited += 0.02


async def set_query(pilot, start=(0, 0), goal=(15, 15)) -> None:
    """Put the start and the goal through the s and g actions (TestKeys presses the keys)."""
    main = pilot.app.main
    main.grid_view.move_cursor(*start)
    main.action_set_start()
    main.grid_view.move_cursor(*goal)
    main.action_set_goal()
    await pilot.pause()


def configure(pilot, settings: dict) -> None:
    for name, value in settings.items():
        pilot.app.main.params.set_value(name, value)


async def tap(pilot, key: str) -> None:
    """Press a key through the driver, as a terminal would, without Pilot's wait for an idle
    process (which a busy planning thread would stretch to a second)."""
    pilot.app._driver.send_message(events.Key(key, key if len(key) == 1 else None))
    await pilot.pause(0.05)


async def start_endless_run(pilot, seen: list) -> None:
    """Set a query, start a run too long to finish, and wait for its first Progress with a best
    path (its own: ``seen`` may hold an earlier run's, and the app starts the worker after a
    refresh). The phases before the GA post Progress too, with no path yet: escape there ends
    the run with RunFailed, not RunFinished, and a loaded machine can land a key in them."""
    main = pilot.app.main
    configure(pilot, ENDLESS_RUN)
    await set_query(pilot)
    before, mark = main._worker, len(seen)
    await tap(pilot, "r")
    await settle(pilot, lambda: main._worker is not before and main.running
                 and any(isinstance(m, Progress) and m.progress.best is not None
                         for m in seen[mark:]))


def notes(seen, severity: str | None = None) -> list[str]:
    return [m.notification.message for m in seen if isinstance(m, Notify)
            and (severity is None or m.notification.severity == severity)]


def status_text(app: BgtuiApp) -> str:
    """What the status line says about the run (its left part)."""
    return str(app.main.status.query_one("#run-status", Static).render())
