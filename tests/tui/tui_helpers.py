"""Helpers for the app's tests: the app from the CLI's own factory, with what varies pinned."""

from __future__ import annotations

import numpy as np

from bgtui.core.model.grid import Grid
from bgtui.io.bundled import path_of
from bgtui.io.maps import MapDocument, load_document
from bgtui.tui.app import BgtuiApp, make_app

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
    """Offset of a map cell's left character inside the grid view (border included)."""
    view = app.main.grid_view
    top_left = view.content_region.offset - view.region.offset
    sx, sy = view.scroll_offset
    line = view._grid.height - 1 - row
    return top_left.x + 2 * col - sx, top_left.y + line - sy
