"""Real-map benchmark: whole ``bgtui --batch`` processes on the shared MovingAI and ROS maps.

    python benchmarks/bench_maps.py [--queries 6] [--maps DIR] [--profile default|robot|both]

For every map in ``../shared/maps`` (their sources are in that folder's README) it plans
far-apart queries -- the highest buckets of the map's ``.scen`` file, or for a map without
one, pairs of far-apart points of the largest region the robot fits in -- each as a separate
``bgtui --batch`` process, as a user runs it, and prints per map: the medians of the process's
wall time and peak RSS, the per-phase times from the export's ``planner.timings``, how many
plans were certified feasible, and the median and worst gap to the lower bound (which says
whether it is exact or a relaxation). Figures, not assertions: CI machines are too noisy.

The processes run with compiled bytecode, as an installed bgtui has it (pip compiles it on
install, an editable install writes it at the first import): with PYTHONDONTWRITEBYTECODE=1,
which some machines set, every process would compile bgtui's modules again. The bytecode goes
to a temporary PYTHONPYCACHEPREFIX, out of the tree; the first line printed says what
compiling every time would add to each process.

Profiles: ``default`` is bgtui's defaults (a turning radius of one cell); ``robot`` is a robot
with a radius and a turning radius: ``--clearance 2 --max-curvature 0.1`` on the 10-unit cells
of MovingAI maps, the TurtleBot3 Burger (radius 0.105 m, turning radius 0.2 m) on the
TurtleBot3 maps, and a warehouse robot (radius 0.3 m, turning radius 0.5 m) on the warehouse.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from bgtui.core.geometry.workspace import Workspace
from bgtui.io.maps import load_document, load_scen

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared" / "maps"
PHASES = ("reach", "lower bound", "seed", "GA", "polish", "certify", "measure")


def robot_profile(map_path: Path, cell_size: float) -> list[str]:
    name = map_path.name
    if "warehouse" in name:
        return ["--clearance", "0.3", "--max-curvature", "2"]
    if map_path.suffix == ".yaml":
        return ["--clearance", "0.105", "--max-curvature", "5"]
    return ["--clearance", "2", "--max-curvature", "0.1"]


def clearance_of(args: list[str]) -> float:
    return float(args[args.index("--clearance") + 1]) if "--clearance" in args else 0.0


def far_queries(map_path: Path, count: int, radius: float, seed: int = 0
                ) -> list[tuple[tuple[int, int], tuple[int, int]]]:
    """Far-apart queries whose start and goal keep ``radius`` (map units) from obstacles."""
    doc = load_document(map_path)
    grid = doc.grid
    cs = grid.cell_size
    ws = Workspace(grid.occupied)
    need = radius / cs + 0.05
    scen = map_path.with_name(map_path.stem + "-random-1.scen")
    if scen.exists():
        qs = sorted(load_scen(scen), key=lambda q: -q.optimal)
        out = []
        for q in qs:
            ends = np.array([[q.start[0] + 0.5, q.start[1] + 0.5],
                             [q.goal[0] + 0.5, q.goal[1] + 0.5]])
            if (ws.obstacles.distance(ends)[0] > need).all():
                out.append((q.start, q.goal))
            if len(out) == count:
                break
        return out
    rng = np.random.default_rng(seed)
    rows, cols = np.nonzero(~grid.occupied)
    pick = rng.choice(len(rows), min(len(rows), 20000), replace=False)
    cells = np.stack([cols[pick], rows[pick]], axis=1)
    centres = cells + 0.5
    ok = ws.obstacles.distance(centres)[0] > need
    cells, centres = cells[ok], centres[ok]
    if radius > 0:
        _, mesh = ws.grown("relaxed", radius / cs)
    else:
        mesh = ws.mesh()
    labels = ws.components(mesh)
    comp = np.array([min((labels[k] for k in mesh.rects_at(*c)), default=-1) for c in centres])
    big = np.bincount(comp[comp >= 0]).argmax()
    cells, centres = cells[comp == big], centres[comp == big]
    out = []
    for _ in range(count):
        a = int(rng.integers(len(cells)))
        b = int(np.argmax(np.hypot(*(centres - centres[a]).T)))      # far from a random cell
        a = int(rng.choice(np.argsort(-np.hypot(*(centres - centres[b]).T))[:50]))
        out.append((tuple(int(v) for v in cells[a]), tuple(int(v) for v in cells[b])))
    return out


def compiled_env(cache: str) -> dict[str, str]:
    """This environment, with bytecode written to and read from ``cache``."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    env["PYTHONPYCACHEPREFIX"] = cache
    return env


def run_batch(map_path: Path, start, goal, extra: list[str],
              env: dict[str, str] | None = None) -> dict:
    """One ``bgtui --batch`` process: wall seconds, peak RSS (MB) and the export."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "p.json"
        cmd = [sys.executable, "-m", "bgtui", "--batch", str(Path(map_path).resolve()),
               "--start", f"{start[0]},{start[1]}", "--goal", f"{goal[0]},{goal[1]}", "--out",
               str(out), "--quiet", *extra]
        t0 = time.perf_counter()
        # run in the temporary folder: `python -m` puts the current folder before PYTHONPATH,
        # so from the repository an A/B with PYTHONPATH=OLD ran the repository's bgtui twice
        proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env,
                                cwd=tmp)
        _, status, usage = os.wait4(proc.pid, 0)
        wall = time.perf_counter() - t0
        stdout, stderr = proc.stdout.read().decode(), proc.stderr.read().decode()
        proc.stdout.close()
        proc.stderr.close()
        code = os.waitstatus_to_exitcode(status)
        doc = json.loads(out.read_text()) if out.exists() else None
    return {"wall": wall, "rss": usage.ru_maxrss / 1024.0, "code": code, "doc": doc,
            "stderr": stderr.strip().splitlines()[:1], "stdout": stdout}


def inputs_in_a_child(map_path: Path, count: int, profile: str):
    """The map's size, the profile's options and far-apart queries, worked out in a process of
    their own: a process started by this one reports a peak RSS of at least this one's size at
    the fork (Linux counts the copied pages), so this one never loads a map itself."""
    out = subprocess.run([sys.executable, __file__, "--inputs", str(map_path), str(count),
                          profile], capture_output=True, text=True, check=True).stdout
    size, extra, queries = json.loads(out)
    return tuple(size), extra, [(tuple(s), tuple(g)) for s, g in queries]


def _print_inputs(map_path: Path, count: int, profile: str) -> None:
    grid = load_document(map_path).grid
    extra = robot_profile(map_path, grid.cell_size) if profile == "robot" else []
    queries = far_queries(map_path, count, clearance_of(extra))
    print(json.dumps([[grid.width, grid.height], extra, queries]))


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["--inputs"]:
        _print_inputs(Path(argv[1]), int(argv[2]), argv[3])
        return 0
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--queries", type=int, default=6)
    ap.add_argument("--maps", type=Path, default=SHARED)
    ap.add_argument("--profile", choices=("default", "robot", "both"), default="both")
    args = ap.parse_args(argv)
    maps = sorted(args.maps.glob("movingai/*.map")) + sorted(args.maps.glob("ros/*/*.yaml"))
    profiles = ("default", "robot") if args.profile == "both" else (args.profile,)
    if not maps:
        print(f"bench_maps: no movingai/*.map or ros/*/*.yaml under {args.maps}",
              file=sys.stderr)
        return 2
    with tempfile.TemporaryDirectory(prefix="bgtui-pyc-") as cache:
        env = compiled_env(cache)
        _overhead(maps[0], env)
        print(f"{'map':22s} {'cells':>11s} {'profile':8s} {'ok':>5s} {'gap med':>8s} "
              f"{'gap max':>8s} {'wall med':>8s} {'wall max':>8s} {'RSS med':>7s}  "
              "phases (median s): " + " ".join(PHASES))
        for m in maps:
            for prof in profiles:
                _one_map(m, prof, args.queries, env)
    return 0


def _overhead(map_path: Path, env: dict[str, str]) -> None:
    """The first map's farthest query as a whole process, with compiled bytecode and as this
    environment runs it: what compiling at every start costs."""
    _, _, queries = inputs_in_a_child(map_path, 1, "default")
    if not queries:
        return
    start, goal = queries[0]
    walls = {}
    for label, environ in (("compiled", env), ("this environment", None)):
        run_batch(map_path, start, goal, [], environ)                 # warm-up
        walls[label] = statistics.median(run_batch(map_path, start, goal, [], environ)["wall"]
                                         for _ in range(3))
    print(f"{map_path.name} {start} -> {goal}, whole process: {walls['compiled']:.2f} s with "
          f"compiled bytecode (as below), {walls['this environment']:.2f} s as this "
          f"environment runs it (PYTHONDONTWRITEBYTECODE="
          f"{os.environ.get('PYTHONDONTWRITEBYTECODE', '')!r}; medians of 3)")


def _one_map(m: Path, prof: str, count: int, env: dict[str, str]) -> None:
    (width, height), extra, queries = inputs_in_a_child(m, count, prof)
    runs = [run_batch(m, s, g, extra, env) for s, g in queries]
    docs = [r["doc"] for r in runs if r["doc"] is not None]
    ok = sum(bool(d["feasible"]) for d in docs)
    gaps = [d["gap"] for d in docs if d["feasible"] and d["gap"] is not None]
    walls = [r["wall"] for r in runs]
    phases = [statistics.median(d["planner"]["timings"].get(p, 0.0) for d in docs)
              if docs else math.nan for p in PHASES]
    kind = docs[0]["lower_bound_kind"] if docs else "-"
    med = f"{statistics.median(gaps):.2%}" if gaps else "-"
    worst = f"{max(gaps):.2%}" if gaps else "-"
    print(f"{m.name:22s} {width:>5d}x{height:<5d} {prof:8s} "
          f"{ok:>2d}/{len(runs):<2d} {med:>8s} {worst:>8s} "
          f"{statistics.median(walls):7.2f}s {max(walls):7.2f}s "
          f"{statistics.median(r['rss'] for r in runs):6.0f}M  "
          + " ".join(f"{v:.2f}" for v in phases) + f"   [{kind}]")
    for r, (s, g) in zip(runs, queries):
        if r["doc"] is None or not r["doc"]["feasible"]:
            why = r["doc"]["certificate"] if r["doc"] else (r["stderr"] or ["?"])[0]
            print(f"    {s} -> {g}: exit {r['code']}: {why[:110]}")


if __name__ == "__main__":
    raise SystemExit(main())
