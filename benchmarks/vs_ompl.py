"""bgtui against OMPL, the library robotics engineers reach for, on the same robots and maps.

    pip install -e '.[compare]'
    python benchmarks/vs_ompl.py [--maps DIR] [--queries 3] [--budget 10] [--planners ...]

The robot is the benchmarks' robot profile (:func:`benchmarks.bench_maps.robot_profile`): a
radius R and a turning radius rho, on the shared real maps, between far-apart cells that keep
the radius (:func:`benchmarks.bench_maps.far_queries`). OMPL plans for the same robot: a Dubins
state space of turning radius rho (forward only, like bgtui's curves), a state valid when its
distance to the occupied squares and the border exceeds R, the same start and goal and, since a
Dubins state has a heading, the same headings for both planners: those of the first and last
legs of the shortest path, which bgtui is given as ``--start-heading`` / ``--goal-heading``.

Each OMPL planner gets two budgets: bgtui's whole-process wall time on that query, and
``--budget`` seconds; its solution is then simplified (shortcuts, as a user would), and the
simplification counts in its time. Its path is judged here, not by OMPL: each Dubins motion is
sampled at arc-length steps h, and the path is *certified* when every sample is farther than
R + h/2 from the obstacles (distance is 1-Lipschitz, and every point of the motion is within h/2
of a sample); OMPL's own checks ask for a hundredth of a cell more than R (see MARGIN).
bgtui's paths are certified by bgtui's own exact checks (its export's ``feasible``). Gaps are
to the lower bound in bgtui's export, the same number for both.

OMPL's planners run in C++ but call the validity check here in Python (a cell lookup, exact
distance only near obstacles), so its iterations are slower than with a checker in C++; the
second budget is there to show what more time buys. Time-bounded planners are not reproducible
run to run; OMPL's random seed is fixed (``--seed``) all the same.
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

if __package__ in (None, ""):          # run as a script: make ``benchmarks`` importable
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from benchmarks.bench_maps import SHARED, clearance_of, far_queries, robot_profile, run_batch
from bgtui.core.geometry import shortest
from bgtui.core.geometry.obstacles import Obstacles
from bgtui.io.maps import load_document

#: arc length (cells) between the samples that judge an OMPL path
STEP = 0.004
#: OMPL's own motion checks (cells between states checked): half the robots' 0.2-cell radius
#: (OMPL's default, 1 % of the map's extent, is cells apart on these maps); between checks a
#: motion can pass up to ~0.006 cell nearer a corner than they saw, so they ask for MARGIN more
#: than the radius, as a careful user would
RESOLUTION = 0.1
MARGIN = 0.01
PLANNERS = ("BITstar", "RRTstar")


class Clearance:
    """OMPL's state validity check in cell units: inside the map and farther than ``radius``
    (the robot's, plus any margin) from every occupied square and from the border. A cell whose
    centre is farther than ``radius`` plus half its diagonal keeps the clearance at all its
    points (no distance to compute); an occupied cell keeps none; elsewhere the distance is
    computed exactly."""

    def __init__(self, occupied: np.ndarray, radius: float) -> None:
        self.obstacles = Obstacles(occupied)
        self.radius = radius
        self.occ = occupied
        self.height, self.width = occupied.shape
        rows, cols = np.mgrid[0 : self.height, 0 : self.width]
        centres = np.column_stack([cols.ravel() + 0.5, rows.ravel() + 0.5])
        d = self.obstacles.distance(centres, cap=radius + 1.0)[0]
        self.clear = (d > radius + math.sqrt(0.5)).reshape(occupied.shape)
        self.calls = 0

    def __call__(self, state) -> bool:
        self.calls += 1
        x, y = state.getX(), state.getY()
        if not (0.0 < x < self.width and 0.0 < y < self.height):
            return False
        c, r = int(x), int(y)
        if self.clear[r, c]:
            return True
        if self.occ[r, c]:
            return False
        return bool(self.obstacles.distance(np.array([[x, y]]), cap=self.radius + 1.0)[0][0]
                    > self.radius)


def judge(space, states: list, obstacles: Obstacles, radius: float, step: float = STEP
          ) -> tuple[bool, float, float]:
    """(certified, length, least sampled clearance) of the path through ``states`` (cells):
    each motion ``a -> b`` is the Dubins path OMPL validated, of length ``space.distance``,
    sampled at steps of at most ``step`` along it."""
    pts, slack, total = [], 0.0, 0.0
    out = space.allocState()
    for a, b in zip(states[:-1], states[1:]):
        length = space.distance(a, b)
        total += length
        k = max(1, math.ceil(length / step))
        slack = max(slack, length / k / 2.0)
        for j in range(k + 1):
            space.interpolate(a, b, j / k, out)
            pts.append((out.getX(), out.getY()))
    d = obstacles.distance(np.array(pts), cap=radius + 1.0)[0]
    least = float(d.min())
    return least - slack > radius, total, least


def ompl_plan(ompl, occupied: np.ndarray, clearance: Clearance, radius: float, rho: float,
              start, goal, planner: str, budget: float) -> dict:
    """One OMPL plan (cells): solve within ``budget`` s, simplify, judge for ``radius``."""
    ob, og = ompl
    space = ob.DubinsStateSpace(rho)
    bounds = ob.RealVectorBounds(2)
    bounds.setLow(0, 0.0)
    bounds.setHigh(0, float(occupied.shape[1]))
    bounds.setLow(1, 0.0)
    bounds.setHigh(1, float(occupied.shape[0]))
    space.setBounds(bounds)
    ss = og.SimpleSetup(space)
    ss.setStateValidityChecker(clearance)
    ends = []
    for (x, y, yaw) in (start, goal):
        s = space.allocState()
        s.setX(x)
        s.setY(y)
        s.setYaw(yaw)
        ends.append(s)
    ss.setStartAndGoalStates(ends[0], ends[1])
    si = ss.getSpaceInformation()
    si.setStateValidityCheckingResolution(RESOLUTION / space.getMaximumExtent())
    ss.setPlanner(getattr(og, planner)(si))
    ss.setOptimizationObjective(ob.PathLengthOptimizationObjective(si))
    t0 = time.perf_counter()
    ss.solve(budget)
    found = ss.haveExactSolutionPath()
    if found:
        ss.simplifySolution(max(0.1 * budget, 0.1))
    wall = time.perf_counter() - t0
    if not found:
        return {"found": False, "certified": False, "length": math.nan, "wall": wall}
    path = ss.getSolutionPath()
    states = [path.getState(i) for i in range(path.getStateCount())]
    ok, length, least = judge(space, states, clearance.obstacles, radius)
    return {"found": True, "certified": ok, "length": length, "wall": wall, "least": least}


def headings(grid, start, goal, radius: float) -> tuple[float, float]:
    """Directions (radians, map frame) of the first and last legs of the shortest path."""
    cs = grid.cell_size
    s = ((start[0] + 0.5) * cs, (start[1] + 0.5) * cs)
    g = ((goal[0] + 0.5) * cs, (goal[1] + 0.5) * cs)
    pts = shortest.shortest_path(grid, s, g, radius).points
    (x0, y0), (x1, y1) = pts[0], pts[1]
    (x2, y2), (x3, y3) = pts[-2], pts[-1]
    return math.atan2(y1 - y0, x1 - x0), math.atan2(y3 - y2, x3 - x2)


def _median(values: list[float]) -> str:
    return f"{statistics.median(values):.2%}" if values else "-"


def one_map(ompl, path: Path, count: int, budget: float, planners: tuple[str, ...]) -> None:
    doc = load_document(path)
    grid = doc.grid
    cs = grid.cell_size
    extra = robot_profile(path, cs)
    radius = clearance_of(extra)
    kmax = float(extra[extra.index("--max-curvature") + 1])
    rho = 1.0 / kmax / cs                         # cells
    clearance = Clearance(grid.occupied, radius / cs + MARGIN)
    rows: dict[str, dict[str, list]] = {}
    for start, goal in far_queries(path, count, radius):
        h0, h1 = headings(grid, start, goal, radius)
        run = run_batch(path, start, goal, extra + ["--start-heading", f"{math.degrees(h0):.6f}",
                                                    "--goal-heading", f"{math.degrees(h1):.6f}"])
        d = run["doc"]
        if d is None:
            print(f"  {path.name} {start} -> {goal}: bgtui exit {run['code']} "
                  f"{(run['stderr'] or [''])[0][:100]}")
            continue
        bound = d["lower_bound"] / cs
        cell = rows.setdefault("bgtui", {"ok": [], "gap": [], "wall": []})
        cell["ok"].append(bool(d["feasible"]))
        if d["feasible"]:
            cell["gap"].append(d["gap"])
        cell["wall"].append(run["wall"])
        s = ((start[0] + 0.5), (start[1] + 0.5), h0)
        g = ((goal[0] + 0.5), (goal[1] + 0.5), h1)
        for planner in planners:
            for label, b in (("same time", run["wall"]), (f"{budget:g} s", budget)):
                r = ompl_plan(ompl, grid.occupied, clearance, radius / cs, rho, s, g, planner, b)
                cell = rows.setdefault(f"OMPL {planner}, {label}",
                                       {"ok": [], "found": [], "gap": [], "wall": []})
                cell["found"].append(r["found"])
                cell["ok"].append(r["certified"])
                if r["certified"]:
                    cell["gap"].append(r["length"] / bound - 1.0)
                cell["wall"].append(r["wall"])
    for name, cell in rows.items():
        found = f"{sum(cell['found'])}/{len(cell['ok'])}" if "found" in cell else "-"
        print(f"{path.name:22s} {name:30s} {found:>6s} {sum(cell['ok']):>3d}/{len(cell['ok']):<3d}"
              f" {_median(cell['gap']):>9s} {statistics.median(cell['wall']):8.2f}s")
    sys.stdout.flush()


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--maps", type=Path, default=SHARED)
    ap.add_argument("--queries", type=int, default=3)
    ap.add_argument("--budget", type=float, default=10.0)
    ap.add_argument("--planners", default=",".join(PLANNERS))
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args(argv)
    try:
        from ompl import base as ob
        from ompl import geometric as og
        from ompl import util as ou
    except ImportError:
        print("vs_ompl: needs OMPL's Python bindings: pip install -e '.[compare]'",
              file=sys.stderr)
        return 2
    ou.setLogLevel(ou.LOG_ERROR)
    ou.RNG.setSeed(args.seed)
    planners = tuple(p for p in args.planners.split(",") if p)
    unknown = [p for p in planners if not hasattr(og, p)]
    if unknown:
        print(f"vs_ompl: OMPL has no planner {unknown[0]!r}", file=sys.stderr)
        return 2
    maps = sorted(args.maps.glob("movingai/*.map")) + sorted(args.maps.glob("ros/*/*.yaml"))
    if not maps:
        print(f"vs_ompl: no movingai/*.map or ros/*/*.yaml under {args.maps}", file=sys.stderr)
        return 2
    print(f"{'map':22s} {'planner':30s} {'found':>6s} {'ok':>7s} {'gap med':>9s} {'wall med':>9s}")
    for m in maps:
        one_map((ob, og), m, args.queries, args.budget, planners)
    return 0


if __name__ == "__main__":
    code = main()
    sys.stdout.flush()
    sys.stderr.flush()
    # OMPL's bindings (nanobind) list their "leaked" objects at interpreter exit, which reads
    # like an error after a clean run: leave without the interpreter's teardown instead
    os._exit(code)
