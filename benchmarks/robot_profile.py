"""A robot with a radius and a turning radius, several seeds per query, on every map.

    python benchmarks/robot_profile.py [--seeds 5] [--queries 6] [--maps paper,maze,shared]

For the paper map's six queries (Table I's four and the two diagonals), six far-apart queries
of ``maps/maze.map`` and of every shared real map (``../shared/maps``; far-apart as
``bench_maps.py`` picks them), plans each query with ``--seeds`` seeds in-process and prints
per map: runs certified within both limits, the median and worst gap to the clearance-aware
lower bound (and whether that bound is exact), and the median time per plan; then the same
over every run of every map together (the done-when's "every run ..., median gap <= 2 %, none
above 5 %" read as one set of runs, beside the per-map reading above it).

The profile is ``--clearance 2 --max-curvature 0.1`` on the 10-unit cells of the paper map,
the bundled maze and the MovingAI maps (a radius of 0.2 cell, a turning radius of one cell);
on the ROS maps, whose units are metres, the robot of ``bench_maps.py``'s robot profile.
Figures, not assertions.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_maps import SHARED, far_queries, robot_profile  # noqa: E402

from bgtui.core.engine import Planner  # noqa: E402
from bgtui.core.model.config import PlanConfig  # noqa: E402
from bgtui.core.model.problem import PlanError, Problem  # noqa: E402
from bgtui.io.maps import load_document  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
PAPER_QUERIES = [(0, 15), (15, 255), (240, 255), (0, 240), (0, 255), (15, 240)]


def settings(args: list[str]) -> dict:
    out = {}
    for name, key in (("--clearance", "clearance"), ("--max-curvature", "max_curvature")):
        if name in args:
            out[key] = float(args[args.index(name) + 1])
    return out


def run_map(path: Path, queries, seeds: int, kw: dict, pooled: dict) -> str:
    """One map's line (and its failures); its runs are added to ``pooled``."""
    grid = load_document(path).grid
    ok = total = 0
    gaps, times, kinds, failures = [], [], set(), []
    for s, g in queries:
        for seed in range(seeds):
            t0 = time.perf_counter()
            total += 1
            try:
                r = Planner(Problem(grid, s, g), PlanConfig.for_algorithm(
                    "bgtui", seed=seed, **kw)).run_to_end()
            except PlanError as exc:
                failures.append(f"{s} -> {g}: {exc}")
                continue
            times.append(time.perf_counter() - t0)
            kinds.add("exact" if r.lower_bound_exact else "relaxed")
            if r.feasible:
                ok += 1
                gaps.append(r.gap)
            else:
                failures.append(f"{s} -> {g} seed {seed}: {r.certificate[:90]}")
    for key, value in (("ok", ok), ("total", total)):
        pooled[key] = pooled.get(key, 0) + value
    for key, values in (("gaps", gaps), ("times", times)):
        pooled.setdefault(key, []).extend(values)
    pooled.setdefault("kinds", set()).update(kinds)
    line = _line(path.name, ok, total, gaps, times, kinds)
    return "\n".join([line] + [f"    {f}" for f in failures[:6]])


def _line(name: str, ok: int, total: int, gaps: list[float], times: list[float],
          kinds: set[str]) -> str:
    med = f"{statistics.median(gaps):.2%}" if gaps else "-"
    worst = f"{max(gaps):.2%}" if gaps else "-"
    return (f"{name:22s} {ok:>3d}/{total:<3d} {med:>8s} {worst:>8s} "
            f"{statistics.median(times) if times else float('nan'):7.2f}s  bound "
            f"{'/'.join(sorted(kinds)) or '-'}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--queries", type=int, default=6)
    ap.add_argument("--maps", default="paper,maze,shared")
    args = ap.parse_args(argv)
    which = set(args.maps.split(","))
    cells10 = {"clearance": 2.0, "max_curvature": 0.1}
    print(f"{'map':22s} {'ok':>7s} {'gap med':>8s} {'gap max':>8s} {'t med':>8s}")
    pooled: dict = {}
    if "paper" in which:
        paper = ROOT / "maps" / "paper_fig2.map"
        grid = load_document(paper).grid
        qs = [(grid.cell(s), grid.cell(g)) for s, g in PAPER_QUERIES]
        print(run_map(paper, qs, args.seeds, cells10, pooled))
    if "maze" in which:
        maze = ROOT / "maps" / "maze.map"
        print(run_map(maze, far_queries(maze, args.queries, 2.0), args.seeds, cells10, pooled))
    if "shared" in which:
        maps = sorted(SHARED.glob("movingai/*.map")) + sorted(SHARED.glob("ros/*/*.yaml"))
        for m in maps:
            extra = robot_profile(m, load_document(m).grid.cell_size)
            kw = settings(extra)
            print(run_map(m, far_queries(m, args.queries, kw["clearance"]), args.seeds, kw, pooled))
    if pooled.get("total"):
        print(_line("all runs together", pooled["ok"], pooled["total"], pooled["gaps"],
                    pooled["times"], pooled["kinds"]))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
