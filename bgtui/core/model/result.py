"""A finished (or cancelled) plan: the curve, what it really measures, and the certifier's word.

Every figure here is computed on the exported curve itself, after the algorithm's last touches
(the paper's Remark 3 removal of coincident control points, say): ``length`` by adaptive
Gauss-Legendre quadrature, ``max_curvature`` by eq. (5) with local refinement, ``feasible``
by the exact certifier in :mod:`bgtui.core.geometry.collision` -- never by the GA's sampled test.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from bgtui.core.geometry import collision, obstacles, shortest
from bgtui.core.curves.bezier import Path
from bgtui.core.model.config import PlanConfig
from bgtui.core.records import Candidate, HistoryRow
from bgtui.core.model.problem import Problem


def smoothness(xy: np.ndarray) -> float:
    """OMPL's ``PathGeometric::smoothness`` of a sampled path (lower is smoother).

    For consecutive samples a, b, c with side lengths |ab|, |bc| and |ac|, the turning angle
    ``pi - angle(abc)`` over the mean side length approximates curvature; the squares are summed.
    """
    p = np.asarray(xy, dtype=float)
    if len(p) < 3:
        return 0.0
    a = np.linalg.norm(p[1:-1] - p[:-2], axis=1)
    b = np.linalg.norm(p[2:] - p[1:-1], axis=1)
    c = np.linalg.norm(p[2:] - p[:-2], axis=1)
    ok = (a > 0) & (b > 0)
    cos = np.clip((a[ok] ** 2 + b[ok] ** 2 - c[ok] ** 2) / (2 * a[ok] * b[ok]), -1.0, 1.0)
    k = 2.0 * (math.pi - np.arccos(cos)) / (a[ok] + b[ok])
    return float(np.sum(k**2))


@dataclass(frozen=True, eq=False)
class PlanResult:
    problem: Problem
    config: PlanConfig
    path: Path
    control_points: np.ndarray  # the points the algorithm chose, start and goal included
    length: float
    max_curvature: float
    collision_free: bool  # certified, with the configured clearance
    curvature_ok: bool  # max |kappa| within --max-curvature (True when no limit is set)
    certificate: str  # the certifier's one-line reason
    min_clearance: float
    mean_clearance: float
    smoothness: float
    objective: float  # the GA's objective of the best chromosome (length + penalty)
    sampled_hits: int  # the GA's count of infeasible sampled points of that chromosome
    generation_found: int  # Table I's "minimal generation"
    history: tuple[HistoryRow, ...]
    lower_bound: float  # exact shortest free-space length (inf if none)
    timings: dict[str, float]
    cancelled: bool

    @property
    def feasible(self) -> bool:
        """Certified collision-free (with clearance) and within the curvature limit."""
        return self.collision_free and self.curvature_ok

    @property
    def gap(self) -> float:
        """length / lower_bound - 1: how far from the shortest possible path."""
        if not math.isfinite(self.lower_bound) or self.lower_bound <= 0:
            return math.nan
        gap = self.length / self.lower_bound - 1.0
        # a straight optimum: quadrature and the exact bound agree to ~1e-12, not bit for bit
        return 0.0 if abs(gap) < 1e-9 else gap

    @property
    def generations_run(self) -> int:
        return len(self.history) - 1

    def samples(self) -> dict[str, np.ndarray]:
        """Samples along the path about a quarter cell apart: s, x, y, heading, curvature."""
        return self.path.sample(self.problem.grid.cell_size / 4.0)


def finalise(problem: Problem, config: PlanConfig, path: Path, points: np.ndarray,
             best: Candidate, history: tuple[HistoryRow, ...], ga_seconds: float,
             cancelled: bool) -> PlanResult:
    t0 = time.perf_counter()
    grid = problem.grid
    cert = collision.certify(path, grid, clearance=config.clearance)
    t1 = time.perf_counter()
    kmax = path.max_abs_curvature()
    curvature_ok = config.max_curvature is None or kmax <= config.max_curvature
    dense = path.sample(grid.cell_size / 8.0)
    xy = np.column_stack([dense["x"], dense["y"]])
    clear = obstacles.point_clearance(grid, xy)
    t2 = time.perf_counter()
    bound = shortest.lower_bound(grid, tuple(problem.start_xy), tuple(problem.goal_xy),
                                 clearance=config.clearance)
    t3 = time.perf_counter()
    return PlanResult(
        problem=problem, config=config, path=path, control_points=np.asarray(points),
        length=path.length(), max_curvature=kmax, collision_free=cert.feasible,
        curvature_ok=curvature_ok, certificate=cert.reason,
        min_clearance=min(cert.min_clearance, float(clear.min())),
        mean_clearance=float(clear.mean()), smoothness=smoothness(xy),
        objective=best.objective, sampled_hits=best.hits, generation_found=best.generation,
        history=history, lower_bound=float(bound),
        timings={"ga": ga_seconds, "certify": t1 - t0, "measure": t2 - t1,
                 "lower_bound": t3 - t2},
        cancelled=cancelled,
    )
