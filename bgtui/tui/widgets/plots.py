"""Live plots (textual-plotext): the objective per generation (paper Fig. 4) and the curvature
along the best path against arc length (Fig. 5), its maximum marked where its value is.

* Fig. 4 draws the engine's ``best`` -- the best so far, which never rises -- and, as other
  labelled series, the population's best and mean of each generation (the mean is cut at the
  top when it would squash the rest). Generation ticks are whole numbers; both axes have evenly
  spaced 1-2-5 ticks (:func:`bgtui.io.svg.nice_ticks`).
* Every label carries its unit; titles are shortened to the plot's width so they are never
  dropped, and a plot too small for a legend shows the best so far alone and says so.
* A series longer than the plot is wide is thinned to the lowest and highest point of each
  braille column (:func:`min_max_thin`): the same picture, but plotext draws a few hundred
  segments instead of a whole path's samples (on a 1006x1674 map one curvature plot took
  ~150 ms of the UI thread, long enough to hold back escape).

Each widget owns its ``self.plt`` (never the global plotext module) and every series has an
explicit colour and marker, so the series differ without colour too and snapshots are stable.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np
from rich.text import Text
from textual_plotext import PlotextPlot

from bgtui.core.records import HistoryRow
from bgtui.io.svg import loose_extent, nice_ticks, plottable_limit
from bgtui.tui.units import MAP_UNITS, Units

BEST_COLOUR = (230, 57, 70)  # the paper draws the optimum in red
GEN_BEST_COLOUR = (245, 130, 32)
MEAN_COLOUR = (66, 135, 245)
CURVATURE_COLOUR = (230, 57, 70)
MAX_COLOUR = (245, 130, 32)
LIMIT_COLOUR = (140, 140, 140)
LEGEND_LINES = 11  # a plot this tall or taller has room for a legend


def tick_labels(ticks: Sequence[float], step: float) -> list[str]:
    """Labels with as many decimals as the step needs, all alike."""
    decimals = max(0, -math.floor(math.log10(step) + 1e-9)) if step > 0 else 0
    if step >= 1e6:
        return [f"{t:.3g}" for t in ticks]
    return [f"{t:.{decimals}f}" for t in ticks]


def fit_title(width: int, left: int, *titles: str) -> str:
    """The first of ``titles`` (longest first) that plotext shows on a framed plot ``width``
    columns wide whose canvas starts at column ``left`` (the y labels and the axis): it centres
    a title on the canvas, not on the plot, and drops one that would run past the plot's edge
    (at 60x20 Fig. 5 lost its title when the curvature gained a digit)."""
    centre = left + max(0, width - left - 1) // 2

    def shown(title: str) -> bool:
        start = centre - len(title) // 2
        return start >= 0 and start + len(title) <= width

    for title in titles:
        if shown(title):
            return title
    last = titles[-1]
    while last and not shown(last):
        last = last[:-1]
    return last


def min_max_thin(xs: np.ndarray, ys: np.ndarray,
                 columns: int) -> tuple[np.ndarray, np.ndarray]:
    """The points of the series ``(xs, ys)`` (``xs`` non-decreasing) that a plot ``columns``
    pixels wide can show: in each of ``columns`` equal slices of the x range, its lowest and
    highest point, in their order; the first and last points always. Every slice's extremes
    are kept exactly, so the line drawn through what is left covers the same pixels' range."""
    xs, ys = np.asarray(xs, dtype=float), np.asarray(ys, dtype=float)
    n = len(xs)
    if n <= 2 * columns + 2 or columns < 1:
        return xs, ys
    lo, hi = float(xs[0]), float(xs[-1])
    if not hi > lo:
        keep = np.unique([0, int(np.argmin(ys)), int(np.argmax(ys)), n - 1])
        return xs[keep], ys[keep]
    bucket = np.minimum(((xs - lo) / (hi - lo) * columns).astype(np.int64), columns - 1)
    picks = [np.array([0, n - 1])]
    for order in (np.lexsort((ys, bucket)), np.lexsort((-ys, bucket))):
        # sorted by slice, then by value (stable: the earliest of equal values first): the
        # first of each slice is its lowest (highest) point
        first = np.r_[True, bucket[order][1:] != bucket[order][:-1]]
        picks.append(order[first])
    keep = np.unique(np.concatenate(picks))
    return xs[keep], ys[keep]


def clip_band(xs: Sequence[float], ys: Sequence[float], lo: float,
              hi: float) -> tuple[list[float], list[float]]:
    """The polyline ``(xs, ys)`` as drawn in the band ``lo <= y <= hi``: where a segment crosses
    an edge the crossing point is added, and a vertex farther than the band's height outside
    it moves in to that distance, so what is drawn inside the band is the line itself and
    what is outside stays outside. plotext draws a segment point by point, also outside its
    limits: a mean 10^4 plot heights above the view took it ~0.5 s a frame."""
    reach = hi - lo
    out_x: list[float] = []
    out_y: list[float] = []
    for i, (x, y) in enumerate(zip(xs, ys)):
        if i and math.isfinite(y) and math.isfinite(ys[i - 1]):
            px, py = xs[i - 1], ys[i - 1]
            for t, edge in sorted(((edge - py) / (y - py), edge) for edge in (lo, hi)
                                  if (py - edge) * (y - edge) < 0):
                out_x.append(px + t * (x - px))
                out_y.append(edge)
        out_x.append(x)
        out_y.append(min(max(y, lo - reach), hi + reach) if math.isfinite(y) else y)
    return out_x, out_y


def peak_marker(s: np.ndarray, kappa: np.ndarray,
                peak: float | None) -> tuple[float, float, float]:
    """Where Fig. 5's max marker goes and the value its label gives: at the sample of largest
    |kappa|, at height +-``peak`` (the certified maximum, when known) with that sample's sign,
    so the marker stands at the value the title states."""
    i = int(np.argmax(np.abs(kappa)))
    value = abs(float(kappa[i])) if peak is None else float(peak)
    return float(s[i]), math.copysign(value, float(kappa[i])), value


class _Plot(PlotextPlot):
    DEFAULT_CSS = """
    _Plot { height: 1fr; min-height: 6; }
    """

    _args: tuple = ()

    def render(self):
        try:
            return super().render()
        except Exception as exc:  # plotext has corner cases; a plot must never stop the app
            return Text(f"(plot not drawn: {type(exc).__name__})", style="italic")

    def on_resize(self) -> None:
        self._draw(*self._args)  # titles and ticks follow the size

    def _frame(self, xlabel: str) -> None:
        plt = self.plt
        plt.clear_figure()
        plt.xlabel(xlabel)
        plt.frame(True)
        self._left = 1  # the canvas's first column: the y axis, after any y labels

    def _title(self, *titles: str) -> None:
        """The first of ``titles`` that plotext will show (set after the y ticks)."""
        self.plt.title(fit_title(self.size.width, self._left, *titles))

    def _ticks(self, axis: str, lo: float, hi: float, count: int,
               integer: bool = False) -> tuple[float, float]:
        """Evenly spaced 1-2-5 ticks. The y axis ends on ticks; the x axis ends where the data
        does (generation 12 is the last, not 15), with the ticks inside it."""
        if hi - lo < 1e-6 * max(1.0, abs(hi)):  # a constant series: a narrow band around it
            pad = max(abs(hi) * 0.005, 0.01)
            lo, hi = lo - pad, hi + pad
        start, end, step, ticks = nice_ticks(lo, hi, count=count, integer=integer)
        if axis == "x":
            start, end = lo, hi
            ticks = [t for t in ticks if lo - 1e-9 <= t <= hi + 1e-9]
        labels = tick_labels(ticks, step)
        if axis == "y":
            self._left = max(map(len, labels), default=0) + 1
        (self.plt.xticks if axis == "x" else self.plt.yticks)(ticks, labels)
        (self.plt.xlim if axis == "x" else self.plt.ylim)(start, end)
        return start, end

    def _thinned(self, xs, ys) -> tuple[list[float], list[float]]:
        """The series as plotext takes it, thinned to what the plot's braille dots (two a
        character across) can show."""
        tx, ty = min_max_thin(xs, ys, 2 * max(1, self.size.width))
        return tx.tolist(), ty.tolist()

    def _draw(self, *args) -> None:
        raise NotImplementedError


class ConvergencePlot(_Plot):
    """Objective per generation: best so far, population best, mean (Fig. 4)."""

    def on_mount(self) -> None:
        self.show_history(())

    def show_history(self, history: Sequence[HistoryRow]) -> None:
        self._args = (tuple(history),)
        self._draw(*self._args)

    def _draw(self, history: tuple[HistoryRow, ...] = ()) -> None:
        width, height = self.size
        last = f" {history[-1].best:.2f}" if history else ""
        small = height < LEGEND_LINES
        what = "best so far" if small else "objective"
        self._frame("generation")
        if history:
            self._series(history, small, max(4, width // 10), max(2, height // 4))
        self._title(f"Fig. 4: {what}{last}", f"Fig. 4 {what}{last}", f"Fig. 4{last}", "Fig. 4")
        self.refresh()

    def _series(self, history: tuple[HistoryRow, ...], small: bool, xcount: int,
                ycount: int) -> None:
        gens = [row.generation for row in history]
        best = [row.best for row in history]
        others = [] if small else [
            ([row.population_best for row in history], "generation best", GEN_BEST_COLOUR,
             "dot"),
            ([row.mean for row in history], "mean", MEAN_COLOUR, "+")]
        core = [v for v in best + [v for s in others[:1] for v in s[0]] if math.isfinite(v)]
        if not core:
            return
        means = [v for s in others[1:] for v in s[0] if math.isfinite(v)]
        # a far mean is cut off at the top, but its lowest point always shows (plotext cannot
        # label a series with no point in view)
        low, top = loose_extent(min(core), max(core), means)
        self._ticks("x", 0, max(1, gens[-1]), xcount, integer=True)
        bottom, ceiling = self._ticks("y", low, top, ycount)
        for ys, label, colour, marker in reversed(others):  # the best so far on top
            self.plt.plot(*clip_band(*self._thinned(gens, ys), bottom, ceiling), color=colour,
                          marker=marker, label=label)
        self.plt.plot(*clip_band(*self._thinned(gens, best), bottom, ceiling),
                      color=BEST_COLOUR, marker="braille", label=None if small else "best so far")


class CurvaturePlot(_Plot):
    """Signed curvature against arc length along the best path (Fig. 5), max |kappa| marked."""

    units: Units = MAP_UNITS

    def on_mount(self) -> None:
        self.show_profile(None, None)

    def show_profile(self, s: np.ndarray | None, kappa: np.ndarray | None,
                     limit: float | None = None, peak: float | None = None) -> None:
        """Plot kappa(s); ``peak`` is the certified max |kappa| (else the samples' maximum):
        the marker stands at that value, at the sample where |kappa| is largest."""
        self._args = (s, kappa, limit, peak)
        self._draw(*self._args)

    def _draw(self, s=None, kappa=None, limit=None, peak=None) -> None:
        width, height = self.size
        limit = plottable_limit(limit)
        u = self.units
        points = None
        if s is not None and kappa is not None and len(s):
            k = np.asarray(kappa, dtype=float)
            ok = np.isfinite(k)
            if ok.any():
                points = np.asarray(s, dtype=float)[ok], k[ok]
        shown = ""
        if points is not None:
            xs, ks = points
            mx, my, value = peak_marker(xs, ks, peak)
            shown = (f" max |k| {value:.3g} {u.curvature}" if math.isfinite(value)
                     else " max |k| inf (cusp)")
        self._frame(f"arc length ({u.length})")
        if points is not None:
            self._ticks("x", 0.0, max(float(xs[-1]), 1e-9), max(4, width // 10))
            bound = max(float(np.max(np.abs(ks))), limit or 0.0,
                        value if math.isfinite(value) else 0.0) * 1.05 or 1.0
            # the axis holds the marker too: a certified peak between the samples (420 where
            # they reach 0.03) was off the plot its title names
            top = my if math.isfinite(value) else 0.0
            self._ticks("y", min(-bound if limit else min(float(ks.min()), top), 0.0),
                        max(bound if limit else max(float(ks.max()), top), 0.0),
                        max(2, height // 4))
            self.plt.plot(*self._thinned(xs, ks), color=CURVATURE_COLOUR, marker="braille")
            if limit is not None and math.isfinite(limit):
                for y in (limit, -limit):
                    self.plt.hline(y, color=LIMIT_COLOUR)
            if math.isfinite(value):
                self.plt.scatter([mx], [my], color=MAX_COLOUR, marker="*")
        self._title(f"Fig. 5: curvature{shown}", f"Fig. 5{shown}",
                    f"Fig. 5 curvature ({u.curvature})", "Fig. 5")
        self.refresh()
