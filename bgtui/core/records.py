"""Records the engine, the algorithms and the drivers share; this module imports none of theirs.

``Candidate`` (the best individual so far), ``Step`` (what an algorithm reports per generation),
``HistoryRow`` / ``HistoryView`` (the per-generation history), ``Progress`` (what a driver sees)
and the ``Algorithm`` protocol every planner implements.
"""

from __future__ import annotations

from collections.abc import Generator, Iterator, Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from bgtui.core.curves.bezier import Path


@dataclass(frozen=True, eq=False)
class Candidate:
    """The best individual so far: its objective (length + penalty), parts and curve points."""

    objective: float
    length: float
    hits: int
    points: np.ndarray  # the curve's defining points, start and goal included
    generation: int  # the first generation at which this objective was reached
    # whether the algorithm counts it feasible at its samples; None: when it has no hits
    feasible: bool | None = None

    @property
    def clear(self) -> bool:
        """Feasible at its samples, as its algorithm counts it."""
        return self.hits == 0 if self.feasible is None else self.feasible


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
    # the objective of the best-ranked candidate so far (Fig. 4), never rising: bgtui ranks
    # feasible first, so it can be above population_best, the least objective, when that one
    # is infeasible (the geometry audit found 17 such rows in 224 exports)
    best: float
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


@dataclass(frozen=True)
class Phase:
    """An algorithm's report that it is in a phase other than a generation (e.g. "seed")."""

    name: str
    detail: str = ""


@dataclass(frozen=True, eq=False)
class Progress:
    """What a driver sees at each step of a plan: the phase, and once the GA runs, its best.

    Lengths, objectives and the path are in the map's units. ``best`` and ``path`` are None
    until the first generation has been evaluated (phases "reach", "lower bound", "seed").
    """

    phase: str  # reach, lower bound, seed, GA, polish, certify, measure
    detail: str  # one line for a status bar
    generation: int  # the latest generation evaluated, -1 before the first
    generations: int  # total planned, for progress bars
    best: Candidate | None
    path: Path | None  # the best-so-far curve
    history: HistoryView  # every generation so far
    elapsed: float  # seconds of engine time so far


class Algorithm(Protocol):
    """A planner the engine drives. Everything it sees and returns is in cell units.

    ``steps`` yields a :class:`Phase` for each preparatory phase and a :class:`Step` per
    generation; ``finish`` is a generator (yielding Phases) whose return value is the final
    control points of the best candidate; ``build_path`` turns control points into the curve.
    """

    def steps(self, rng: np.random.Generator) -> Iterator[Step | Phase]: ...
    def finish(self, best: Candidate) -> Generator[Phase, None, np.ndarray]: ...
    def build_path(self, points: np.ndarray) -> Path: ...
