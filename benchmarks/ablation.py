"""Which parts of the default planner pay? Prints gap, feasibility and time per variant.

    python -m benchmarks.ablation [--seeds 5]

Each variant runs the six paper-map queries (Table I's four and the two diagonals) over the
seeds, with and without the 0.1 curvature limit. Variants change one design choice each:

* ``default``            the shipped settings
* ``no-ga``              population 2, one generation: seed + L-BFGS polish, almost no GA
* ``big-ga``             population 12, 20 generations
* ``uniform-seed``       control points spread evenly along the shortest path instead of
                         concentrated at its corners
* ``flat-penalty``       the constraint weight fixed at the value the schedule ends with
"""

from __future__ import annotations

import argparse
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from bgtui.core.algorithms import smooth
from benchmarks.common import Cell
from bgtui.core.model.config import PlanConfig
from bgtui.core.model.problem import Problem
from bgtui.io.maps import load_map

ROOT = Path(__file__).resolve().parents[1]
QUERIES = [(0, 15), (15, 255), (240, 255), (0, 240), (0, 255), (15, 240)]


@contextmanager
def uniform_seed():
    original = smooth.seed_polygon

    def even(waypoints: np.ndarray, spacing: float, corner: float) -> np.ndarray:
        seg = np.hypot(*np.diff(waypoints, axis=0).T)
        cum = np.r_[0.0, np.cumsum(seg)]
        count = len(original(waypoints, spacing, corner))
        s = np.linspace(0.0, cum[-1], count)
        return np.column_stack([np.interp(s, cum, waypoints[:, 0]),
                                np.interp(s, cum, waypoints[:, 1])])

    smooth.seed_polygon = even
    try:
        yield
    finally:
        smooth.seed_polygon = original


@contextmanager
def nothing():
    yield


@contextmanager
def flat_penalty():
    smooth.SmoothGA.penalty_growth = 1.0
    try:
        yield
    finally:
        smooth.SmoothGA.penalty_growth = 2.0


VARIANTS = {
    "default": ({}, nothing),
    "no-ga": ({"population": 2, "generations": 1}, nothing),
    "big-ga": ({"population": 12, "generations": 20}, nothing),
    "uniform-seed": ({}, uniform_seed),
    "flat-penalty": ({"penalty": 100.0 * 2**10}, flat_penalty),
}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=5)
    args = ap.parse_args()
    grid = load_map(ROOT / "maps" / "paper_fig2.map")
    print(f"paper map, 6 queries x {args.seeds} seeds per row")
    print(f"{'variant':14s} {'limit':>6s} {'feasible':>9s} {'gap med':>8s} {'gap max':>8s} "
          f"{'time med':>9s}")
    for name, (overrides, context) in VARIANTS.items():
        for kmax in (None, 0.1):
            cell = Cell()
            with context():
                for s, g in QUERIES:
                    prob = Problem(grid, grid.cell(s), grid.cell(g))
                    for seed in range(args.seeds):
                        cell.run(prob, PlanConfig.for_algorithm(
                            "bgtui", seed=seed, max_curvature=kmax, **overrides))
            print(f"{name:14s} {kmax or '-':>6} {cell.figures()}", flush=True)


if __name__ == "__main__":
    main()
