"""The one engine loop that both ``bgtui --batch`` and the TUI's worker drive.

>>> planner = Planner(problem, config)          # validates both, raises PlanError/ConfigError
>>> for progress in planner.run():              # one Progress per generation
...     if cancelled: break
>>> result = planner.result()                   # certified; also valid after a break

``run`` is a plain generator: a driver may stop pulling at any time and still ask for the
best result found so far. Every :class:`Progress` carries the whole history, so a consumer that
drops intermediate messages (the TUI coalesces them) loses nothing it needs to plot.
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from typing import TYPE_CHECKING

import numpy as np

from bgtui.core.records import Algorithm, Candidate, HistoryRow, HistoryView, Progress
from bgtui.core.model.config import PlanConfig
from bgtui.core.model.problem import Problem

if TYPE_CHECKING:
    from bgtui.core.model.result import PlanResult


def make_algorithm(problem: Problem, config: PlanConfig) -> Algorithm:
    if config.algorithm == "paper":
        from bgtui.core.algorithms.paper import PaperGA

        return PaperGA(problem, config)
    from bgtui.core.algorithms.smooth import SmoothGA

    return SmoothGA(problem, config)


class Planner:
    """One planning run: validated query and settings, the generation loop, the result."""

    def __init__(self, problem: Problem, config: PlanConfig) -> None:
        config.validate()
        problem.validate()
        self.problem = problem
        self.config = config
        self.algorithm = make_algorithm(problem, config)
        self.history: list[HistoryRow] = []
        self.best: Candidate | None = None
        self.ga_seconds = 0.0
        self.finished = False

    def run(self) -> Iterator[Progress]:
        rng = np.random.default_rng(self.config.seed)
        steps = self.algorithm.steps(rng)
        while True:
            t0 = time.perf_counter()
            try:
                step = next(steps)
            except StopIteration:
                self.finished = True
                return
            self.ga_seconds += time.perf_counter() - t0
            self.best = step.best
            self.history.append(HistoryRow(step.generation, step.best.objective,
                                           step.population_best, step.mean,
                                           step.feasible_share))
            yield Progress(step.generation, self.config.generations, step.best,
                           self.algorithm.build_path(step.best.points),
                           HistoryView(self.history, len(self.history)), self.ga_seconds)

    def run_to_end(self) -> "PlanResult":
        for _ in self.run():
            pass
        return self.result()

    def result(self) -> "PlanResult":
        """The certified result of the best candidate so far (after at least one generation)."""
        if self.best is None:
            raise RuntimeError("no generation has run yet")
        from bgtui.core.model.result import finalise

        points = self.algorithm.final_points(self.best)
        path = self.algorithm.build_path(points)
        return finalise(self.problem, self.config, path, points, self.best,
                        tuple(self.history), self.ga_seconds, cancelled=not self.finished)

