"""Engine benchmark: prints figures, asserts nothing (CI machines are too noisy for timed tests).

    python benchmarks/bench_engine.py [--repeats 7]

1. GA time of the paper configuration (population 200, 100 generations) on the paper's map:
   bgtui's engine against a careful numpy implementation of the same GA (written below:
   vectorised over the population, the same operators, sampled-point rule and quadrature),
   and a straightforward per-individual Python one, side by side in one run: medians, ratios.
   Then the whole processes, side by side: ``bgtui --batch ... --algorithm paper`` against
   this file run as the reference's own process (``--reference-process``: numpy, read the map,
   the GA, the best curve's length, a JSON line), with where bgtui's time goes: the engine's
   phases (``planner.timings``) and the biggest imports (``python -X importtime``).
2. Generations per second of the paper configuration on 16x16, 64x64 and 256x256 maps, with the
   peak traced memory of a run.
3. Start-up of ``bgtui --batch`` as a process, and whether the batch path imports Textual.
4. The default (bgtui) algorithm's time to its result on the paper map and on a 64x64 map.
"""

from __future__ import annotations

import argparse
import json
import math
import random
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
# bgtui is imported inside the functions that use it, so that --reference-process is a
# process of numpy and the standard library only, like the reference it measures


# -- the careful numpy reference: the same GA, vectorised over the population -----------------
def read_movingai(path: str) -> np.ndarray:
    """Occupancy ``[row, col]`` (row 0 at the bottom) of a MovingAI map, blocked = @OTW."""
    lines = Path(path).read_text().splitlines()
    height, width = int(lines[1].split()[1]), int(lines[2].split()[1])
    rows = np.array([list(r[:width]) for r in lines[4:4 + height]])
    return np.isin(rows, list("@OTW"))[::-1]


def numpy_ga(occ: np.ndarray, cs: float, start: tuple[int, int], goal: tuple[int, int],
             population: int = 200, generations: int = 100, crossover: float = 0.5,
             mutation: float = 0.1, penalty: float = 10.0, k: int = 8, samples: int = 100,
             seed: int = 1) -> tuple[float, np.ndarray]:
    """The paper's GA as a careful numpy programmer would write it in one function: the best
    objective and its control points (map units). Same reading of the paper as bgtui's
    (one Bezier curve of degree K+1, eq. 8 sampled hits, 16-point Gauss-Legendre on 4 pieces,
    roulette, single-point crossover, one-bit mutation, no elitism) and the same draws."""
    side = 1
    while side < max(occ.shape):
        side *= 2
    padded = np.ones((side + 2, side + 2), dtype=bool)  # a border of blocked cells outside
    padded[1:occ.shape[0] + 1, 1:occ.shape[1] + 1] = occ
    flat = padded.ravel()
    bits = 2 * (side.bit_length() - 1)
    n = k + 1
    t = np.linspace(0.0, 1.0, samples)[:, None]
    i = np.arange(n + 1)
    comb = np.array([math.comb(n, j) for j in i], dtype=float)
    x, w = np.polynomial.legendre.leggauss(16)
    u = ((np.arange(4)[:, None] + (x[None, :] + 1) / 2) / 4).ravel()[:, None]
    wl = np.tile(w / 8, 4)
    j = np.arange(n)
    low = np.array([math.comb(n - 1, m) for m in j]) * u**j * (1 - u) ** (n - 1 - j)
    deriv = np.zeros((len(u), n + 1))
    deriv[:, :-1] -= n * low
    deriv[:, 1:] += n * low
    basis = np.vstack([comb * t**i * (1 - t) ** (n - i), deriv]).T.copy()  # (n + 1, S + 64)
    weights = 1 << np.arange(bits - 1, -1, -1)
    rng = np.random.default_rng(seed)
    pop = rng.integers(0, 2, size=(population, k * bits), dtype=np.uint8)
    sx, sy = (start[0] + 0.5) * cs, (start[1] + 0.5) * cs
    gx, gy = (goal[0] + 0.5) * cs, (goal[1] + 0.5) * cs
    best, best_points = math.inf, None
    for gen in range(generations + 1):
        genes = pop.reshape(population, k, bits) @ weights
        px = np.empty((population, n + 1))
        py = np.empty((population, n + 1))
        px[:, 0], px[:, -1], py[:, 0], py[:, -1] = sx, gx, sy, gy
        px[:, 1:-1] = (genes % side + 0.5) * cs
        py[:, 1:-1] = (genes // side + 0.5) * cs
        cx, cy = px @ basis, py @ basis
        length = np.sqrt(cx[:, samples:] ** 2 + cy[:, samples:] ** 2) @ wl
        col = np.clip(np.floor(cx[:, :samples] / cs), -1, side) + 1
        row = np.clip(np.floor(cy[:, :samples] / cs), -1, side) + 1
        hits = flat[(row * (side + 2) + col).astype(np.intp)].sum(axis=1)
        objective = length + penalty * hits
        b = int(np.argmin(objective))
        if objective[b] < best:
            best, best_points = float(objective[b]), np.column_stack([px[b], py[b]])
        if gen == generations:
            break
        cum = np.cumsum(1.0 / objective)
        picks = np.minimum(np.searchsorted(cum, rng.random(population) * cum[-1], "right"),
                           population - 1)
        parents = pop[picks]
        pairs, nb = population // 2, pop.shape[1]
        crossing = rng.random(pairs) < crossover
        cut = rng.integers(1, nb, size=pairs)
        tail = (np.arange(nb)[None, :] >= cut[:, None]) & crossing[:, None]
        a, bb = parents[0:2 * pairs:2], parents[1:2 * pairs:2]
        pop = parents.copy()
        pop[0:2 * pairs:2] = np.where(tail, bb, a)
        pop[1:2 * pairs:2] = np.where(tail, a, bb)
        hit = np.flatnonzero(rng.random(population) < mutation)
        pop[hit, rng.integers(0, nb, size=len(hit))] ^= 1
    return best, best_points


def reference_process(argv: list[str]) -> None:
    """The reference's whole process: read the map, run the GA, print the best as JSON."""
    path, start, goal, seed, out = argv
    occ = read_movingai(path)
    w = occ.shape[1]
    s, g = int(start), int(goal)
    best, points = numpy_ga(occ, 10.0, (s % w, s // w), (g % w, g // w), seed=int(seed))
    Path(out).write_text(json.dumps({"objective": best, "control_points": points.tolist()}))


# -- the reference: the same GA, one individual at a time, in plain Python ---------------------
def reference_ga(grid, start: tuple[int, int], goal: tuple[int, int], cfg, seed: int) -> float:
    rnd = random.Random(seed)
    side, bits, k, cs = grid.side, grid.bits, cfg.control_points, grid.cell_size
    occ = grid.padded().tolist()
    sx, sy = grid.center(*start)
    gx, gy = grid.center(*goal)
    n = k + 1
    binom = [math.comb(n, i) for i in range(n + 1)]
    ts = [i / (cfg.samples - 1) for i in range(cfg.samples)]
    gl_x, gl_w = np.polynomial.legendre.leggauss(16)
    nodes = [(p + (x + 1) / 2) / 4 for p in range(4) for x in gl_x]
    weights = [w / 8 for _ in range(4) for w in gl_w]

    def point(px, py, t):
        x = y = 0.0
        for i in range(n + 1):
            b = binom[i] * t**i * (1 - t) ** (n - i)
            x += b * px[i]
            y += b * py[i]
        return x, y

    def objective(chrom):
        px, py = [sx], [sy]
        for g in range(k):
            v = 0
            for bit in chrom[g * bits:(g + 1) * bits]:
                v = 2 * v + bit
            px.append((v % side + 0.5) * cs)
            py.append((v // side + 0.5) * cs)
        px.append(gx)
        py.append(gy)
        hx = [n * (px[i + 1] - px[i]) for i in range(n)]
        hy = [n * (py[i + 1] - py[i]) for i in range(n)]
        length = 0.0
        for t, w in zip(nodes, weights):
            dx = dy = 0.0
            for i in range(n):
                b = math.comb(n - 1, i) * t**i * (1 - t) ** (n - 1 - i)
                dx += b * hx[i]
                dy += b * hy[i]
            length += w * math.hypot(dx, dy)
        hits = 0
        for t in ts:
            x, y = point(px, py, t)
            c, r = math.floor(x / cs), math.floor(y / cs)
            if not (0 <= c < side and 0 <= r < side) or occ[r][c]:
                hits += 1
        return length + cfg.penalty * hits

    nb = k * bits
    pop = [[rnd.randrange(2) for _ in range(nb)] for _ in range(cfg.population)]
    objs = [objective(c) for c in pop]
    best = min(objs)
    for _ in range(cfg.generations):
        fit = [1.0 / o for o in objs]
        total = sum(fit)
        parents = []
        for _ in range(cfg.population):
            pick, acc, chosen = rnd.random() * total, 0.0, len(fit) - 1
            for j, f in enumerate(fit):
                acc += f
                if acc > pick:
                    chosen = j
                    break
            parents.append(list(pop[chosen]))
        for j in range(0, cfg.population - 1, 2):
            if rnd.random() < cfg.crossover:
                cut = rnd.randrange(1, nb)
                a, b = parents[j], parents[j + 1]
                a[cut:], b[cut:] = b[cut:], a[cut:]
        for c in parents:
            if rnd.random() < cfg.mutation:
                c[rnd.randrange(nb)] ^= 1
        pop = parents
        objs = [objective(c) for c in pop]
        best = min(best, min(objs))
    return best


def timed(fn, repeats: int) -> list[float]:
    out = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return out


def ga_seconds(problem, cfg) -> float:
    from bgtui.core.engine import Planner

    planner = Planner(problem, cfg)
    for _ in planner.run():
        pass
    return planner.timings["GA"]


def random_map(side: int, density: float, seed: int):
    from bgtui.core.model.grid import Grid

    rng = np.random.default_rng(seed)
    occ = rng.random((side, side)) < density
    occ[0, 0] = occ[-1, -1] = False
    occ[0, :] = False  # a free bottom row and right column keep the corners connected
    occ[:, -1] = False
    return Grid(occ, name=f"random{side}")


def whole_processes(repeats: int) -> None:
    """bgtui --batch and the reference's process, alternated, so that both see the same
    machine; then where bgtui's time goes."""
    out = ROOT / "benchmarks" / ".bench_out.json"
    paper = str(ROOT / "maps" / "paper_fig2.map")
    bgtui = [sys.executable, "-m", "bgtui", "--batch", paper, "--start", "0", "--goal", "255",
             "--algorithm", "paper", "--seed", "1", "--out", str(out), "--quiet"]
    ref = [sys.executable, str(Path(__file__).resolve()), "--reference-process", paper, "0",
           "255", "1", str(out)]
    # bytecode as an installed bgtui has it (pip compiles it; PYTHONDONTWRITEBYTECODE=1, set on
    # some machines, would make every run compile bgtui's 60 modules again), kept out of the tree
    import os
    import tempfile

    cache = tempfile.mkdtemp(prefix="bgtui-pyc-")
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    env["PYTHONPYCACHEPREFIX"] = cache
    for label, environ in (("compiled bytecode", env), ("this environment", None)):
        times: dict[str, list[float]] = {"bgtui": [], "reference": []}
        for cmd in (bgtui, ref):  # warm-up: the bytecode cache, the file cache
            subprocess.run(cmd, check=True, capture_output=True, env=environ)
        for _ in range(repeats):
            for name, cmd in (("bgtui", bgtui), ("reference", ref)):
                t0 = time.perf_counter()
                subprocess.run(cmd, check=True, capture_output=True, env=environ)
                times[name].append(time.perf_counter() - t0)
        b, r = statistics.median(times["bgtui"]), statistics.median(times["reference"])
        print(f"[{label}] whole process, bgtui --batch (paper, 0 -> 255): median "
              f"{b * 1000:4.0f} ms; numpy reference: {r * 1000:4.0f} ms; ratio {b / r:4.2f} "
              f"(target <= 1.10)")
    bare = statistics.median(timed(lambda: subprocess.run([sys.executable, "-c", "pass"]),
                                   repeats))
    numpy_only = statistics.median(timed(lambda: subprocess.run(
        [sys.executable, "-c", "import numpy"]), repeats))
    print(f"  of which python itself {bare * 1000:.0f} ms, python + import numpy "
          f"{numpy_only * 1000:.0f} ms")
    # where bgtui's time goes: imports (self time of each top-level package, -X importtime)
    p = subprocess.run([sys.executable, "-X", "importtime", "-c",
                        "import bgtui.cli, bgtui.batch, bgtui.batch.work, bgtui.batch.writer"],
                       capture_output=True, text=True, check=True, env=env)
    by_package: dict[str, int] = {}
    for line in p.stderr.splitlines():
        parts = line.split("|")
        if len(parts) != 3 or not parts[0].strip().split()[-1].isdigit():
            continue
        name = parts[2].strip()
        top = name.split(".")[0] if not name.startswith("bgtui") else ".".join(
            name.split(".")[:2])
        by_package[top] = by_package.get(top, 0) + int(parts[0].split()[-1])
    ranked = sorted(by_package.items(), key=lambda kv: -kv[1])[:10]
    print("  imports of the batch path (self time, us): " + ", ".join(
        f"{name} {us / 1000:.1f} ms" for name, us in ranked))
    out.unlink(missing_ok=True)
    import shutil

    shutil.rmtree(cache, ignore_errors=True)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--reference-repeats", type=int, default=3)
    ap.add_argument("--reference-process", nargs=5, metavar=("MAP", "START", "GOAL", "SEED",
                                                             "OUT"))
    args = ap.parse_args()
    if args.reference_process:
        reference_process(args.reference_process)
        return
    import tracemalloc

    from bgtui.core.engine import Planner
    from bgtui.core.model.config import PlanConfig
    from bgtui.core.model.problem import Problem
    from bgtui.io.maps import load_map

    paper = load_map(ROOT / "maps" / "paper_fig2.map")
    prob = Problem(paper, paper.cell(0), paper.cell(255))
    cfg = PlanConfig.for_algorithm("paper", seed=1)
    occ = read_movingai(str(ROOT / "maps" / "paper_fig2.map"))

    print("== 1. paper configuration (200 x 100) on paper_fig2, query 0 -> 255 ==")
    ga, npy, phases = [], [], []
    for _ in range(args.repeats):  # alternated, so that both see the same machine
        planner = Planner(prob, cfg)
        planner.run_to_end()
        ga.append(planner.timings["GA"])
        phases.append(dict(planner.timings))
        t0 = time.perf_counter()
        best, _ = numpy_ga(occ, paper.cell_size, prob.start, prob.goal, seed=1)
        npy.append(time.perf_counter() - t0)
    ref = timed(lambda: reference_ga(paper, prob.start, prob.goal, cfg, 1),
                args.reference_repeats)
    ours = planner.result().objective
    print(f"bgtui engine, GA time:        median {statistics.median(ga) * 1000:8.1f} ms "
          f"(min {min(ga) * 1000:.1f}, max {max(ga) * 1000:.1f}, n={len(ga)}; target < 30)")
    print(f"careful numpy reference GA:   median {statistics.median(npy) * 1000:8.1f} ms "
          f"(best objective {best:.6f}, bgtui's {ours:.6f})")
    print(f"ratio GA / numpy reference:   {statistics.median(ga) / statistics.median(npy):8.2f}")
    print("bgtui phases (median ms): " + ", ".join(
        f"{k} {statistics.median(p[k] for p in phases) * 1000:.2f}" for k in phases[0]))
    print(f"per-individual Python GA:     median {statistics.median(ref) * 1000:8.1f} ms "
          f"(n={len(ref)}; {statistics.median(ref) / statistics.median(ga):.0f}x bgtui's GA)")
    whole_processes(args.repeats)

    print("\n== 2. generations per second, paper configuration, random maps (20% blocked) ==")
    for side in (16, 64, 256):
        g = random_map(side, 0.2, side)
        p = Problem(g, (0, 0), (side - 1, side - 1))
        c = PlanConfig.for_algorithm("paper", seed=1, generations=30)
        tracemalloc.start()
        secs = [ga_seconds(p, c) for _ in range(3)]
        _, peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
        gps = (c.generations + 1) / statistics.median(secs)
        print(f"{side:4d}x{side:<4d} ({g.bits:2d}-bit genes): {gps:8.0f} generations/s, "
              f"peak traced memory {peak / 2**20:6.1f} MiB")

    import resource

    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"peak resident memory of this whole benchmark process so far: {rss:.0f} MiB")

    print("\n== 3. bgtui --batch as a process ==")
    out = ROOT / "benchmarks" / ".bench_out.json"
    cmd = [sys.executable, "-m", "bgtui", "--batch", str(ROOT / "maps" / "paper_fig2.map"),
           "--start", "0", "--goal", "15", "--algorithm", "paper", "--seed", "1",
           "--out", str(out), "--quiet"]
    walls = timed(lambda: subprocess.run(cmd, check=True, capture_output=True), 3)
    out.unlink(missing_ok=True)
    print(f"whole process, paper mode 0 -> 15: median {statistics.median(walls) * 1000:.0f} ms")
    probe = subprocess.run(
        [sys.executable, "-c", "import sys, bgtui.cli, bgtui.core.engine, bgtui.io.export; "
         "print(sorted(m for m in sys.modules if m.split('.')[0] in "
         "('textual', 'plotext', 'textual_plotext')))"],
        capture_output=True, text=True, check=True)
    print(f"UI modules imported by the batch path: {probe.stdout.strip()}")

    print("\n== 4. default algorithm (bgtui), time to result ==")
    for name, s, gl in (("paper_fig2", 0, 255), ("paper_fig2", 15, 240)):
        g = load_map(ROOT / "maps" / f"{name}.map")
        p = Problem(g, g.cell(s), g.cell(gl))
        c = PlanConfig.for_algorithm("bgtui", seed=1)
        secs = timed(lambda: Planner(p, c).run_to_end(), 3)
        print(f"{name} {s} -> {gl}: median {statistics.median(secs) * 1000:.0f} ms")
    g = load_map(ROOT / "maps" / "cluttered64.map")
    p = Problem(g, (0, 0), (g.width - 1, g.height - 1))
    c = PlanConfig.for_algorithm("bgtui", seed=1)
    secs = timed(lambda: Planner(p, c).run_to_end(), 3)
    print(f"cluttered64 corner to corner: median {statistics.median(secs) * 1000:.0f} ms")


if __name__ == "__main__":
    main()
