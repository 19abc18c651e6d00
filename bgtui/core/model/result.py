"""A finished (or cancelled) plan: the curve, what it really measures, and the certifiers' word.

Every figure here is computed on the exported curve itself, after the algorithm's last touches
(the paper's Remark 3 removal of coincident control points, say): ``length`` by adaptive
Gauss-Legendre quadrature, ``max_curvature`` by eq. (5) with local refinement, ``feasible`` by
the exact certifiers (:mod:`bgtui.core.verdict`) -- never by the GA's sampled test. All values
are in the map's units (lengths, clearances; curvature in 1/unit); the engine measured them in
cell units and scaled them once (:func:`measure`).
"""

from __future__ import annotations

import math
from collections.abc import Generator
from dataclasses import dataclass

import numpy as np

from bgtui.core.curves import batch
from bgtui.core.curves.bezier import Path
from bgtui.core.geometry.obstacles import Obstacles
from bgtui.core.model.config import CELL, PlanConfig
from bgtui.core.model.problem import Problem
from bgtui.core.records import Candidate, HistoryRow
from bgtui.core.verdict import Verdict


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
    path: Path  # local frame, map units
    control_points: np.ndarray  # the points the algorithm chose, start and goal included
    length: float
    max_curvature: float
    collision_free: bool  # certified, with the configured clearance
    curvature_ok: bool  # certified within curvature_limit (True when no limit applies)
    certificate: str  # one line: what failed first, or what was proven
    curvature_limit: float | None  # the limit the path was held to (1/unit), None: none
    curvature_limit_source: str  # where that limit comes from
    min_clearance: float
    mean_clearance: float
    smoothness: float
    objective: float  # the GA's objective of the best chromosome (length + penalty)
    sampled_hits: int  # the GA's count of infeasible sampled points of that chromosome
    generation_found: int  # Table I's "minimal generation"
    history: tuple[HistoryRow, ...]
    lower_bound: float  # shortest length any plan can have (inf if none)
    lower_bound_kind: str  # how it was computed
    lower_bound_exact: bool  # the true shortest length, not a relaxation
    timings: dict[str, float]  # seconds per phase, and "total"
    cancelled: bool
    sample_arrays: dict[str, np.ndarray]  # s, x, y, heading, curvature, a quarter cell apart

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
        return self.sample_arrays


#: segments measured per step of :func:`measure`
CHUNK = 400


def measure(problem: Problem, config: PlanConfig, path_cells: Path, points_cells: np.ndarray,
            verdict: Verdict, obstacles: Obstacles, best: Candidate,
            history: tuple[HistoryRow, ...], bound: float, bound_kind: str, bound_exact: bool,
            limit_cells: float | None, limit_source: str, timings: dict[str, float],
            cancelled: bool) -> Generator[str, None, PlanResult]:
    """Measure the path (cell units) and build the result in map units.

    A generator: it yields the name of each measurement before making it (a long path takes a
    while), and returns the result."""
    cs = problem.grid.cell_size
    segs = path_cells.segments
    parts: dict[str, list[np.ndarray]] = {k: [] for k in ("s", "x", "y", "heading", "curvature")}
    clear_parts, kmax, total = [], 0.0, 0.0
    corners = path_cells.corners()                # their samples' curvature is inf
    for first in range(0, len(segs), CHUNK):      # a long path a few hundred pieces a step
        chunk = segs[first:first + CHUNK]
        which = f"pieces {first + 1}-{first + len(chunk)} of {len(segs)}"
        yield f"samples for the export ({which})"
        seg_len = batch.lengths(chunk)
        here = corners[(corners >= first) & (corners < first + len(chunk))] - first
        smp = batch.sample(chunk, 1.0 / 4.0, seg_len=seg_len, corners=here)
        cut = slice(1, None) if first else slice(None)       # a join is sampled once
        for k in parts:
            parts[k].append(smp[k][cut] + (total if k == "s" else 0.0))
        yield f"clearance along the path ({which})"
        clear_parts.append(obstacles.distance(np.column_stack([smp["x"], smp["y"]])[cut])[0])
        # corners (where the curvature is unbounded) are looked for once, below
        kmax = max(kmax, float(batch.max_abs_curvature(chunk).max(initial=0.0)))
        total += math.fsum(seg_len.tolist())                  # as Path.length sums them
    samples = {k: np.concatenate(v) for k, v in parts.items()}
    if len(corners):
        kmax = float("inf")
    xy = np.column_stack([samples["x"], samples["y"]])
    clear = np.concatenate(clear_parts)
    scaled = {"s": samples["s"] * cs, "x": samples["x"] * cs, "y": samples["y"] * cs,
              "heading": samples["heading"], "curvature": samples["curvature"] / cs}
    length = total * cs
    return PlanResult(
        problem=problem, config=config, path=path_cells.scaled(cs),
        control_points=np.asarray(points_cells) * cs, length=length,
        max_curvature=kmax / cs, collision_free=verdict.collision_free,
        curvature_ok=verdict.curvature_ok, certificate=verdict.reason,
        curvature_limit=_limit_in_map_units(limit_cells, cs, config),
        curvature_limit_source=limit_source,
        min_clearance=min(verdict.collision.min_clearance, float(clear.min())) * cs,
        mean_clearance=float(clear.mean()) * cs, smoothness=smoothness(xy) / cs / cs,
        objective=best.objective, sampled_hits=best.hits, generation_found=best.generation,
        history=history, lower_bound=bound * cs, lower_bound_kind=bound_kind,
        lower_bound_exact=bound_exact, timings=timings, cancelled=cancelled,
        sample_arrays=scaled)


def _limit_in_map_units(limit_cells: float | None, cs: float, config: PlanConfig
                        ) -> float | None:
    """The curvature limit in map units: the setting's own value where its cell-unit figure
    overflowed (``--max-curvature 1e308`` on 10-unit cells is inf per cell), which would be
    reported as no limit."""
    if limit_cells is None:
        return None
    if math.isinf(limit_cells) and config.max_curvature not in (None, CELL):
        return float(config.max_curvature)
    return limit_cells / cs
