"""Gap to the exact lower bound on every bundled map, for the default planner's options.

    python benchmarks/gaps.py [--seeds 3]

Per map: the bottom-left to top-right query and two more between free cells picked by a
fixed-seed generator, each over the seeds, without limits, with ``--max-curvature 0.1`` and with
``--clearance 2`` (a fifth of the 10-unit cell). The gap under clearance is against the lower
bound computed with obstacles grown by the clearance. Prints feasible share, median and worst
gap, and median time.
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import numpy as np

from bgtui.core.config import PlanConfig
from bgtui.core.engine import Planner
from bgtui.core.problem import Problem, reachable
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
            gaps, times, ok, total = [], [], 0, 0
            for s, g in qs:
                prob = Problem(grid, s, g)
                for seed in range(args.seeds):
                    cfg = PlanConfig.for_algorithm("bgtui", seed=seed, **opts)
                    t0 = time.perf_counter()
                    r = Planner(prob, cfg).run_to_end()
                    times.append(time.perf_counter() - t0)
                    total += 1
                    if r.feasible:
                        ok += 1
                        gaps.append(r.gap)
            med = f"{statistics.median(gaps):.2%}" if gaps else "-"
            worst = f"{max(gaps):.2%}" if gaps else "-"
            print(f"{name:12s} {grid.width:3d}x{grid.height:<3d} {label:>8s} {ok:4d}/{total:<4d} "
                  f"{med:>8s} {worst:>8s} {statistics.median(times) * 1000:7.0f}ms", flush=True)


if __name__ == "__main__":
    main()
