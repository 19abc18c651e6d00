"""What an algorithm is given: the query in cell units and what the engine built for it.

The engine converts once, at its boundary: lengths in cells (cell ``(c, r)`` is the square
``[c, c + 1] x [r, r + 1]``), curvature in 1/cell, so every geometric decision is the same
whatever the map's unit; results are scaled back to the map's units on the way out.
"""

from __future__ import annotations

from dataclasses import dataclass
from collections.abc import Generator
from typing import Callable

import numpy as np

from bgtui.core.geometry.shortest import ShortestPath
from bgtui.core.geometry.workspace import Workspace
from bgtui.core.model.config import PlanConfig
from bgtui.core.model.problem import Problem
from bgtui.core.verdict import Verdict

Point = tuple[float, float]


@dataclass(frozen=True, eq=False)
class Context:
    problem: Problem  # the query as the user gave it (map units)
    config: PlanConfig
    ws: Workspace  # the map in cell units, with its meshes
    start: Point  # cell units
    goal: Point
    start_heading: float | None  # radians, map frame
    goal_heading: float | None
    radius: float  # the clearance to keep, cells
    kappa: float | None  # the curvature limit every result is held to, 1/cell (None: none)
    bound: ShortestPath  # the lower bound's path, cells
    #: the engine's verdict on control points (cells): a generator (it yields now and then),
    #: the verdict its return value
    judge: Callable[[np.ndarray], Generator[int, None, Verdict]]
