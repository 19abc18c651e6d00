"""Gap to the exact lower bound on every bundled map, for the default planner's options.

    python -m benchmarks.gaps [--seeds 3]

Per map: the bottom-left to top-right query and two more between free cells picked by a
fixed-seed generator, each over the seeds, without limits, with ``--max-curvature 0.1`` and with
``--clearance 2`` (a fifth of the 10-unit cell). The gap under clearance is against the lower
bound computed with obstacles grown by the clearance. Prints feasible share, median and worst
gap, and median time.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from benchmarks.common import Cell
from bgtui.core.model.config import PlanConfig
from bgtui.core.model.problem import Problem, reachable
from bgtui.io.maps import load_map

ROOT = Path(__file__).resolve().parents[1]
MAPS = ["paper_fig2", "empty16", "corridor", "maze", "cluttered64", "rect_24x40"]
OPTIONS = {"none": {}, "k<=0.1": {"max_curvature": 0.1}, "clear 2": {"clearance": 2.0}}


def queries(grid, count: int, rng: np.random.Generator) -> list[tuple]:
    out = [((0, 0), (grid.width - 1, grid.height - 1))]
    free = np.argwhere(~grid.occupied)
    while len(out) < count:
        a, b = free[rng.integers(len(free), size=2)]
        s, g = (int(a[1]), int(a[0])), (int(b[1]), int(b[0]))
        far = np.hypot(s[0] - g[0], s[1] - g[1]) > 0.5 * max(grid.width, grid.height)
        if s != g and far and reachable(grid, s, g):
            out.append((s, g))
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--queries", type=int, default=3)
    args = ap.parse_args()
    rng = np.random.default_rng(2016)
    print(f"{'map':12s} {'size':>7s} {'option':>8s} {'feasible':>9s} {'gap med':>8s} "
          f"{'gap max':>8s} {'time med':>9s}")
    for name in MAPS:
        grid = load_map(ROOT / "maps" / f"{name}.map")
        qs = queries(grid, args.queries, rng)
        for label, opts in OPTIONS.items():
            cell = Cell()
            for s, g in qs:
                for seed in range(args.seeds):
                    cell.run(Problem(grid, s, g),
                             PlanConfig.for_algorithm("bgtui", seed=seed, **opts))
            print(f"{name:12s} {grid.width:3d}x{grid.height:<3d} {label:>8s} {cell.figures()}",
                  flush=True)


if __name__ == "__main__":
    main()
