"""Every verdict on a path, decided once and in one place: collision, clearance, curvature.

``judge`` runs the exact collision certifier (:mod:`bgtui.core.geometry.collision`: the curve
keeps a distance greater than the clearance from every occupied closed square and the border)
and, when a curvature limit applies, the Bernstein-bound curvature certifier
(:mod:`bgtui.core.curves.curvature`). Both algorithms, the polish loop of the default planner and
the final result ask this function; nothing else decides feasibility.
"""

from __future__ import annotations

from dataclasses import dataclass

from bgtui.core.curves.bezier import Path
from bgtui.core.curves.curvature import CurvatureCertificate, certify_curvature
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


def judge(path: Path, obstacles: Obstacles, clearance: float, limit: float | None,
          unit: float = 1.0) -> Verdict:
    """The verdict on ``path`` (all in the obstacles' units): clearance > ``clearance`` and, if
    ``limit`` is set, |curvature| <= ``limit`` everywhere, corners between pieces included.
    The reasons are written in ``unit`` times those units (map units for cell geometry)."""
    cert = certify(path, obstacles, clearance=clearance, unit=unit)
    curv = None if limit is None else certify_curvature(path, limit, unit=unit)
    return Verdict(cert, curv)
