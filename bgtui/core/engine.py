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
from dataclasses import dataclass
from collections.abc import Iterator, Sequence
from typing import TYPE_CHECKING, Protocol

import numpy as np

from bgtui.core.bezier import Path
from bgtui.core.config import PlanConfig
from bgtui.core.problem import Problem

if TYPE_CHECKING:
    from bgtui.core.result import PlanResult


@dataclass(frozen=True, eq=False)
class Candidate:
    """The best individual so far: its objective (length + penalty), parts and curve points."""

    objective: float
    length: float
    hits: int
    points: np.ndarray  # the curve's defining points, start and goal included
    generation: int  # the first generation at which this objective was reached


@dataclass(frozen=True)
class Step:
    """What an algorithm reports after evaluating one generation."""

    generation: int
    best: Candidate
    population_best: float
    mean: float
    feasible_share: float  # fraction of the population with no infeasible sampled point


@dataclass(frozen=True)
class HistoryRow:
    generation: int
    best: float  # best objective so far (Fig. 4)
    population_best: float  # best objective in this generation's population
    mean: float  # mean objective of this generation's population
    feasible_share: float

    def to_json(self) -> dict[str, float | int]:
        return {"generation": self.generation, "best": self.best,
                "population_best": self.population_best, "mean": self.mean,
                "feasible_share": self.feasible_share}


class HistoryView(Sequence[HistoryRow]):
    """The first ``n`` rows of the planner's history list, without copying them.

    The planner only appends, so a view stays valid and unchanged while the run goes on; each
    Progress gets one in O(1) instead of a tuple copy that would make a long run quadratic.
    """

    __slots__ = ("_rows", "_n")

    def __init__(self, rows: list[HistoryRow], n: int) -> None:
        self._rows, self._n = rows, n

    def __len__(self) -> int:
        return self._n

    def __getitem__(self, i):  # type: ignore[override]
        if isinstance(i, slice):
            return tuple(self._rows[: self._n][i])
        if not -self._n <= i < self._n:
            raise IndexError("history index out of range")
        return self._rows[i % self._n]

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Sequence) and tuple(self) == tuple(other)

    __hash__ = None  # type: ignore[assignment]


@dataclass(frozen=True, eq=False)
class Progress:
    """One generation as a driver sees it."""

    generation: int
    generations: int  # total planned, for progress bars
    best: Candidate
    path: Path  # the best-so-far curve
    history: HistoryView  # every generation so far
    elapsed: float  # seconds of engine time so far


class Algorithm(Protocol):
    def steps(self, rng: np.random.Generator) -> Iterator[Step]: ...
    def final_points(self, best: Candidate) -> np.ndarray: ...
    def build_path(self, points: np.ndarray) -> Path: ...


def make_algorithm(problem: Problem, config: PlanConfig) -> Algorithm:
    if config.algorithm == "paper":
        from bgtui.core.paper import PaperGA

        return PaperGA(problem, config)
    from bgtui.core.smooth import SmoothGA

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
        from bgtui.core.result import finalise

        points = self.algorithm.final_points(self.best)
        path = self.algorithm.build_path(points)
        return finalise(self.problem, self.config, path, points, self.best,
                        tuple(self.history), self.ga_seconds, cancelled=not self.finished)

