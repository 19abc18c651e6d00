"""The result panel: the verdict, why, and the figures of the plan, each with its unit.

Collision and curvature are shown apart, so "clear of obstacles" never stands alone beside
NOT FEASIBLE: the verdict line says which part failed. Rows wrap, so a narrow panel (60x20)
shows every figure whole, and a result taller than the panel scrolls: a robot's cancelled plan
with a changed query has 16 rows and more, where 120x34 leaves the panel 15 (its last ones were
cut off, with no way to see them). Then tab reaches the panel too, and the arrows scroll it.
"""

from __future__ import annotations

import math
import re
from typing import TYPE_CHECKING

from rich.console import Group
from rich.table import Table
from rich.text import Text
from textual.containers import VerticalScroll
from textual.widgets import Static

from bgtui.tui.units import MAP_UNITS, Units

if TYPE_CHECKING:
    from bgtui.core.model.result import PlanResult


#: what follows a figure as its unit, and what comes before one as its comparison: a wrapped
#: row keeps them on the figure's line
_UNIT = re.compile(r"^(?:m|u|1/m|1/u|%|s)[,:;)]*$")
_COMPARISON = re.compile(r"^[<>=≤≥]+$")


class Figures:
    """A row's value, wrapped after its commas first, then at spaces, but never between a
    figure and its unit or the comparison before it: "clear by > 0.28" and "m" on two lines,
    "limit 3.571" and "1/m: ok", or "clear by >" and "0.28 m", read as other figures (two
    reviews, at 120x34)."""

    def __init__(self, text: str) -> None:
        self.text = text

    @staticmethod
    def _words(text: str) -> list[str]:
        words: list[str] = []
        for word in text.split(" "):
            if words and (_UNIT.match(word) or _COMPARISON.match(words[-1])):
                words[-1] += " " + word
            else:
                words.append(word)
        return words

    def __rich_console__(self, console, options):
        width = max(1, options.max_width)
        lines = [""]
        phrases = [p + "," for p in self.text.split(", ")]
        phrases[-1] = phrases[-1][:-1]
        for phrase in phrases:
            # a phrase whole where it fits (this line, else a line of its own), else by words
            pieces = [phrase] if len(phrase) <= width else self._words(phrase)
            for piece in pieces:
                if lines[-1] and len(lines[-1]) + 1 + len(piece) > width:
                    lines.append(piece)
                else:
                    lines[-1] = f"{lines[-1]} {piece}" if lines[-1] else piece
        for line in lines:
            yield from Text(line).wrap(console, width)      # (a word wider than the row: folded)

    def __rich_measure__(self, console, options):
        from rich.measure import Measurement

        longest = max((len(w) for w in self._words(self.text)), default=0)
        return Measurement(min(longest, options.max_width), min(len(self.text),
                                                                options.max_width))


def verdict_text(result: "PlanResult") -> str:
    """``FEASIBLE``, or ``NOT FEASIBLE:`` and what failed."""
    if result.feasible:
        return "FEASIBLE"
    why = [what for bad, what in ((not result.collision_free, "collision not cleared"),
                                  (not result.curvature_ok, "curvature over the limit")) if bad]
    return "NOT FEASIBLE: " + " and ".join(why)


def result_rows(result: "PlanResult", units: Units,
                elapsed: str = "") -> list[tuple[str, str]]:
    """(label, value) rows of the panel, in order; ``elapsed`` is the run's time as the app's
    clock measured it, labelled so: the engine's own timings go to the export, whose
    ``metrics.time`` leaves out the app's share (a review read 2.9 s here against 2.52 s)."""
    cfg = result.config
    clearance = float(cfg.clearance)
    if result.collision_free:
        collision = "certified clear" + (f" by > {clearance:g} {units.length}"
                                         if clearance > 0 else "")
    else:
        collision = f"NOT certified: {result.certificate}"
    kmax = units.of_curvature(result.max_curvature)
    limit = result.curvature_limit
    if limit is None:
        curvature = f"max {kmax} (no limit)"
    else:
        state = "ok" if result.curvature_ok else "EXCEEDED"
        curvature = f"max {kmax}, limit {units.of_curvature(limit)}: {state}"
    rows = [("collision", collision), ("curvature", curvature),
            ("length", units.of_length(result.length))]
    bound = units.of_length(result.lower_bound)
    rows.append(("shortest" if result.lower_bound_exact else "lower bnd", bound))
    if math.isfinite(result.gap):
        # a path shorter than the shortest one is not a better path: it goes through walls
        below = " (below the shortest clear path: this one is not clear)" if result.gap < 0 else ""
        rows.append(("gap", f"{result.gap * 100:.2f} %{below}"))
    if math.isfinite(result.min_clearance):
        rows.append(("clearance", f"min {_beside(result.min_clearance, clearance, units)}"))
    if not result.cancelled and result.generations_run < cfg.generations:
        # the GA stopped once its best no longer gained (--stall-generations)
        rows.append(("found at", f"generation {result.generation_found}"))
        rows.append(("converged", f"at {result.generations_run} of {cfg.generations} "
                                  f"generations"))
    else:
        rows.append(("found at", f"generation {result.generation_found} of {cfg.generations}"))
    if elapsed:
        rows.append(("app time", elapsed))
    return rows


def _beside(value: float, limit: float, units: Units) -> str:
    """``value`` (a length) as the panel writes lengths, with more digits where that would put
    it on the other side of ``limit`` or on it: a clearance of 0.299665 m under a robot of
    0.3 m read "min 0.3 m" beside NOT FEASIBLE."""
    text = units.of_length(value)
    if limit <= 0:
        return text
    for n in (4, 6, 9, 17):
        shown = float(text.split()[0])
        if (shown > limit) == (value > limit) and (shown == limit) == (value == limit):
            break
        # more decimals, never fewer than the panel's own (1234.499 was "1234" by 4 digits)
        text = (f"{value:.{n}g} {units.length}" if abs(value) < 1
                else f"{value:.{n}f} {units.length}")
    return text


class ResultPanel(VerticalScroll):
    DEFAULT_CSS = """
    ResultPanel { height: 1fr; padding: 0 1; scrollbar-size-vertical: 1; }
    ResultPanel > Static { height: auto; }
    """

    _shown: tuple | None = None  # the last show_result arguments, redrawn in a new theme

    def compose(self):
        yield Static(id="result-body")

    def allow_focus(self) -> bool:
        """Focusable when there is more than it shows, so the keys can scroll it."""
        return self.max_scroll_y > 0

    def on_mount(self) -> None:
        self.show_hint("No plan yet: r plans (s and g move the start and the goal).")
        self.app.theme_changed_signal.subscribe(self, self._retheme)

    def _retheme(self, _theme) -> None:
        if self._shown is not None:
            self.show_result(*self._shown, home=False)   # (where the reader had scrolled to)

    def _colour(self, name: str) -> str:
        """A theme colour as a rich colour (rich renderables know no Textual variables)."""
        return self.app.theme_variables.get(name, "default").split()[0]

    plain = ""
    """What the panel shows, as plain text."""

    def show_hint(self, text: str) -> None:
        self.plain = text
        self._shown = None
        self._body(Text(text, style="italic"))

    def show_result(self, result: "PlanResult", stale: str = "",
                    units: Units = MAP_UNITS, elapsed: str = "", home: bool = True) -> None:
        """``stale`` says what changed since the plan ('' if nothing); ``home``: from the top
        (a new result), not where it was scrolled to (the same one in a new theme)."""
        self._shown = (result, stale, units, elapsed)
        cfg = result.config
        head = Text.assemble(("Result", "bold"), f"  {cfg.algorithm}, seed {cfg.seed}")
        if result.cancelled:
            head.append(f"\nCANCELLED at generation {result.generations_run} of "
                        f"{cfg.generations}", style=f"bold {self._colour('text-warning')}")
        if stale:
            head.append(f"\n({stale})", style="italic")
        verdict = verdict_text(result)
        style = "bold " + self._colour("text-success" if result.feasible else "text-error")
        table = Table.grid(padding=(0, 1))
        table.add_column(style="dim", no_wrap=True)
        table.add_column(overflow="fold")
        rows = result_rows(result, units, elapsed)
        for name, value in rows:
            table.add_row(name, Figures(value))
        self.plain = "\n".join([head.plain, verdict] + [f"{a}: {b}" for a, b in rows])
        self._body(Group(head, Text(verdict, style=style), table), home)

    def _body(self, content, home: bool = True) -> None:
        self.query_one("#result-body", Static).update(content)
        if home:
            self.scroll_home(animate=False, immediate=True)
        self.call_after_refresh(self._leave_if_short)

    def _leave_if_short(self) -> None:
        """Focused, and now short enough to need no scrolling (the hint of a new run): the
        focus goes back to the map, where the keys do something again."""
        if self.has_focus and not self.allow_focus():
            self.screen.set_focus(self.screen.grid_view)
