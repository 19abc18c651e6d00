"""What a turning radius must cost on a map: an estimate of the length any curve adds.

    python benchmarks/turning_cost.py [--maps DIR] [--queries 6] [--radii 1,0.5,0.2]

For far-apart queries of each shared map (as ``bench_maps.py`` picks them) it takes the exact
shortest path (no clearance) and, for each turning radius ``rho`` (cells), sums over its
corners the least length a curve of curvature at most ``1 / rho`` adds to turn there:
``rho * (t - 2 sin(t / 2))`` for a turn of angle ``t``. That is what an arc of radius
``rho`` through the corner adds to the two legs (the obstacle corner is inside the turn, so
the curve must pass outside it); it is exact for an isolated corner with long legs and an
underestimate where corners crowd (a U-turn round a one-cell wall end costs 0.41 cell at
``rho = 1``, against 0.31 for two isolated right angles). Printed per map: the median over
the queries of that sum as a share of the shortest length -- the gap below which no planner
can go, give or take the crowding. Figures, not assertions.

On ``maze-128-128-1`` (one-cell corridors) it is 1.84 % at one cell, 0.92 % at half a cell and
0.37 % at a fifth; bgtui's gaps there are 3.44-3.51 %, 1.78-1.81 % and 1.12-1.16 %, with
0.82 % when no limit is set at all (what the B-spline pays for ~300 corners).
"""

from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_maps import SHARED, far_queries  # noqa: E402

from bgtui.core.geometry import shortest  # noqa: E402
from bgtui.core.geometry.workspace import Workspace  # noqa: E402
from bgtui.core.model.problem import Problem  # noqa: E402
from bgtui.io.maps import load_document  # noqa: E402


def turn_angles(points: np.ndarray) -> np.ndarray:
    """The absolute turn at each interior vertex of a polyline (radians)."""
    d = np.diff(points, axis=0)
    cross = d[:-1, 0] * d[1:, 1] - d[:-1, 1] * d[1:, 0]
    return np.abs(np.arctan2(cross, np.einsum("ij,ij->i", d[:-1], d[1:])))


def turning_cost(angles: np.ndarray, rho: float) -> float:
    """The least length curves of turning radius ``rho`` add at isolated corners."""
    return float((rho * (angles - 2.0 * np.sin(angles / 2.0))).sum())


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--maps", type=Path, default=SHARED)
    ap.add_argument("--queries", type=int, default=6)
    ap.add_argument("--radii", default="1,0.5,0.2", help="turning radii in cells")
    args = ap.parse_args(argv)
    radii = [float(r) for r in args.radii.split(",")]
    maps = sorted(args.maps.glob("movingai/*.map")) + sorted(args.maps.glob("ros/*/*.yaml"))
    print(f"{'map':26s} {'corners':>8s} {'length':>9s}  "
          + "  ".join(f"rho={r:g}".rjust(9) for r in radii) + "   (median share of the length)")
    for m in maps:
        grid = load_document(m).grid
        ws = Workspace(grid.occupied)
        shares: list[list[float]] = [[] for _ in radii]
        corners, lengths = [], []
        for s, g in far_queries(m, args.queries, 0.0):
            a, b = Problem(grid, s, g).ends_in_cells()
            path = shortest.run(shortest.lower_bound_path(ws, a, b, 0.0))
            if path is None:
                continue
            angles = turn_angles(np.array(path.points, dtype=float))
            corners.append(len(angles))
            lengths.append(path.length)
            for i, rho in enumerate(radii):
                shares[i].append(100.0 * turning_cost(angles, rho) / path.length)
        if not lengths:
            continue
        print(f"{m.name:26s} {statistics.median(corners):8.0f} "
              f"{statistics.median(lengths):9.1f}  "
              + "  ".join(f"{statistics.median(x):8.2f}%" for x in shares))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
