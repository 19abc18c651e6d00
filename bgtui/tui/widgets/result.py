"""The result panel: the certifier's verdict and the figures of the plan."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from rich.console import Group
from rich.table import Table
from rich.text import Text
from textual.widgets import Static

if TYPE_CHECKING:
    from bgtui.core.model.result import PlanResult


def _num(value: float, digits: int = 4) -> str:
    return f"{value:.{digits}g}" if math.isfinite(value) else "-"


class ResultPanel(Static):
    DEFAULT_CSS = """
    ResultPanel { height: 1fr; padding: 0 1; }
    """

    def on_mount(self) -> None:
        self.show_hint("No plan yet: set a start (s) and a goal (g), then press r.")

    plain = ""
    """What the panel shows, as plain text."""

    def show_hint(self, text: str) -> None:
        self.plain = text
        self.update(Text(text, style="italic"), layout=False)  # 1fr high: no new layout

    def show_result(self, result: "PlanResult", stale: bool = False) -> None:
        cfg = result.config
        head = Text.assemble(("Result", "bold"), f"  {cfg.algorithm}, seed {cfg.seed}")
        if result.cancelled:
            head.append(f"  CANCELLED at generation {result.generations_run} of {cfg.generations}",
                        style="bold #ffb300")
        if stale:
            head.append("  (map edited since)", style="italic")
        verdict = (Text("FEASIBLE", style="bold #43a047") if result.feasible
                   else Text("NOT FEASIBLE", style="bold #ff5252"))
        gap = f"  gap {result.gap * 100:.2f}%" if math.isfinite(result.gap) else ""
        limit = result.curvature_limit
        kline = _num(result.max_curvature)
        if limit is not None:
            kline += f"  (limit {limit:.4g}: {'ok' if result.curvature_ok else 'EXCEEDED'})"
        rows = [
            ("verdict", verdict),
            ("certifier", Text(result.certificate)),
            ("length", Text(f"{result.length:.4f}")),
            ("lower bound", Text(f"{_num(result.lower_bound, 6)}{gap}")),
            ("max |curv.|", Text(kline)),
            ("found at", Text(f"generation {result.generation_found}")),
        ]
        table = Table.grid(padding=(0, 1))
        table.add_column(style="dim", no_wrap=True)
        table.add_column()
        for name, value in rows:
            table.add_row(name, value)
        self.plain = "\n".join([head.plain] + [f"{a}: {b}" for a, b in rows])
        self.update(Group(head, table), layout=False)
