"""Every verdict on a path, decided once and in one place: collision, clearance, curvature.

``judge`` runs the exact collision certifier (:mod:`bgtui.core.geometry.collision`: the curve
keeps a distance greater than the clearance from every occupied closed square and the border)
and, when a curvature limit applies, the Bernstein-bound curvature certifier
(:mod:`bgtui.core.curves.curvature`). Both algorithms, the polish loop of the default planner and
the final result ask this function; nothing else decides feasibility.
"""

from __future__ import annotations

from collections.abc import Generator
from dataclasses import dataclass

from bgtui.core.curves.bezier import Path
from bgtui.core.curves.curvature import (NO_FINITE_LIMIT, CurvatureCertificate,
                                         certify_curvature)
from bgtui.core.geometry.collision import Certificate, certify
from bgtui.core.geometry.obstacles import Obstacles


@dataclass(frozen=True)
class Verdict:
    collision: Certificate
    curvature: CurvatureCertificate | None  # None: no curvature limit applies

    @property
    def collision_free(self) -> bool:
        return self.collision.feasible

    @property
    def curvature_ok(self) -> bool:
        return self.curvature is None or self.curvature.ok

    @property
    def feasible(self) -> bool:
        return self.collision_free and self.curvature_ok

    @property
    def reason(self) -> str:
        """One line: what failed first, or that everything holds."""
        if not self.collision_free:
            return self.collision.reason
        if not self.curvature_ok:
            return f"clear of obstacles, but {self.curvature.reason}"
        if self.curvature is None:
            return "clear"
        return f"clear; {self.curvature.reason}"


#: segments judged per step of :func:`judge_steps`
CHUNK = 200


def judge_steps(path: Path, obstacles: Obstacles, clearance: float, limit: float | None,
                unit: float = 1.0, chunk: int = CHUNK,
                origin: tuple[float, float] = (0.0, 0.0)) -> Generator[int, None, Verdict]:
    """:func:`judge` a few hundred segments at a time, yielding the number judged so far
    between chunks (a long path takes a while); the verdict is the return value. The first
    failure found is the one reported; segments are numbered as in the whole path."""
    segs = path.segments
    corner = path.first_corner() if limit is not None else None
    col: Certificate | None = None
    curv: CurvatureCertificate | None = None
    low, worst = float("inf"), 0.0
    for first in range(0, len(segs), chunk):
        part = Path(segs[first:first + chunk])
        # the least clearance so far bounds what the rest can matter (points far from every
        # obstacle cost a scan of the rows within their distance: see collision.SEED_BATCH)
        c = certify(part, obstacles, clearance=clearance, unit=unit, first=first,
                    origin=origin, known=low)
        low = min(low, c.min_clearance)
        if not c.feasible and col is None:
            col = c
        if limit is not None and curv is None:
            k = certify_curvature(part, limit, unit=unit, first=first)
            worst = max(worst, k.bound)
            if not k.ok:
                curv = k
        if first + chunk < len(segs):
            yield first + chunk
    if col is None:
        col = Certificate(True, "clear", None, low)
    if limit is not None:
        if corner is not None and curv is None:
            k, angle = corner
            curv = CurvatureCertificate(False, float("inf"),
                                        f"the path turns {angle:.3g} degrees on the spot at the "
                                        f"end of segment {k}: unbounded curvature", k)
        if curv is None:
            curv = CurvatureCertificate(True, worst, NO_FINITE_LIMIT if worst == float("inf")
                                        else f"|curvature| <= {worst:.6g} proven")
    return Verdict(col, curv)


def judge(path: Path, obstacles: Obstacles, clearance: float, limit: float | None,
          unit: float = 1.0, origin: tuple[float, float] = (0.0, 0.0)) -> Verdict:
    """The verdict on ``path`` (all in the obstacles' units): clearance > ``clearance`` and, if
    ``limit`` is set, |curvature| <= ``limit`` everywhere, corners between pieces included.
    The reasons are written in ``unit`` times those units (map units for cell geometry), points
    plus ``origin`` (the map's frame)."""
    cert = certify(path, obstacles, clearance=clearance, unit=unit, origin=origin)
    curv = None if limit is None else certify_curvature(path, limit, unit=unit)
    return Verdict(cert, curv)
