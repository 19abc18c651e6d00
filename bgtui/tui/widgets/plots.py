"""Live plots (textual-plotext): the best objective per generation (paper Fig. 4) and the
curvature along the best path against arc length (Fig. 5), its maximum marked.

Each widget owns its ``self.plt`` (never the global plotext module) and every series has an
explicit colour, because plotext's automatic colours vary and would break the snapshots.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np
from textual_plotext import PlotextPlot

from bgtui.core.records import HistoryRow

BEST_COLOUR = (255, 82, 82)  # the paper draws the optimum in red
CURVATURE_COLOUR = (255, 82, 82)
MAX_COLOUR = (255, 179, 0)
LIMIT_COLOUR = (158, 158, 158)


class _Plot(PlotextPlot):
    DEFAULT_CSS = """
    _Plot { height: 1fr; min-height: 6; }
    """

    def _frame(self, title: str, xlabel: str) -> None:
        plt = self.plt
        plt.clear_figure()
        plt.title(title)
        plt.xlabel(xlabel)
        plt.frame(True)


class ConvergencePlot(_Plot):
    """Best objective so far per generation (Fig. 4)."""

    def on_mount(self) -> None:
        self.show_history(())

    def show_history(self, history: Sequence[HistoryRow]) -> None:
        # short titles: plotext drops a title wider than the plot (44 columns at 80x24)
        title = "Fig. 4: best objective"
        if history:
            title += f" {history[-1].best:.2f}"
        self._frame(title, "generation")
        if history:
            gens = [row.generation for row in history]
            self.plt.plot(gens, [row.best for row in history], color=BEST_COLOUR,
                          marker="braille")
            self.plt.xlim(0, max(1, gens[-1]))
        self.refresh()


class CurvaturePlot(_Plot):
    """Signed curvature against arc length along the best path (Fig. 5), max |kappa| marked."""

    def on_mount(self) -> None:
        self.show_profile(None, None)

    def show_profile(self, s: np.ndarray | None, kappa: np.ndarray | None,
                     limit: float | None = None, peak: float | None = None) -> None:
        """Plot kappa(s); ``peak`` is the certified max |kappa| (else the samples' maximum)."""
        title = "Fig. 5: curvature"
        points = None
        if s is not None and kappa is not None and len(s):
            k = np.asarray(kappa, dtype=float)
            ok = np.isfinite(k)
            if ok.any():
                points = np.asarray(s, dtype=float)[ok], k[ok]
        if points is not None:
            xs, ks = points
            i = int(np.argmax(np.abs(ks)))
            shown = abs(float(ks[i])) if peak is None else peak
            title += f", max |k| {shown:.4g}" if math.isfinite(shown) else ", max |k| inf (cusp)"
        self._frame(title, "arc length")
        if points is not None:
            self.plt.plot(xs.tolist(), ks.tolist(), color=CURVATURE_COLOUR, marker="braille")
            self.plt.scatter([float(xs[i])], [float(ks[i])], color=MAX_COLOUR, marker="*")
            if limit is not None and math.isfinite(limit):
                for y in (limit, -limit):
                    self.plt.hline(y, color=LIMIT_COLOUR)
            self.plt.xlim(0, max(float(xs[-1]), 1e-9))
        self.refresh()
