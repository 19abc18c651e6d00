"""What the benchmark scripts share: run plans and summarise their certified gaps."""

from __future__ import annotations

import statistics
import time
from dataclasses import dataclass, field

from bgtui.core.model.config import PlanConfig
from bgtui.core.engine import Planner
from bgtui.core.model.problem import Problem


@dataclass
class Cell:
    """Plans of one table cell: how many were certified feasible, their gaps, all times."""

    total: int = 0
    feasible: int = 0
    gaps: list[float] = field(default_factory=list)
    times: list[float] = field(default_factory=list)

    def run(self, prob: Problem, cfg: PlanConfig) -> None:
        t0 = time.perf_counter()
        r = Planner(prob, cfg).run_to_end()
        self.times.append(time.perf_counter() - t0)
        self.total += 1
        if r.feasible:
            self.feasible += 1
            self.gaps.append(r.gap)

    def figures(self) -> str:
        """``feasible/total  gap median  gap max  time median``."""
        med = f"{statistics.median(self.gaps):.2%}" if self.gaps else "-"
        worst = f"{max(self.gaps):.2%}" if self.gaps else "-"
        return (f"{self.feasible:4d}/{self.total:<4d} {med:>8s} {worst:>8s} "
                f"{statistics.median(self.times) * 1000:7.0f}ms")
