"""Engine benchmark: prints figures, asserts nothing (CI machines are too noisy for timed tests).

    python benchmarks/bench_engine.py [--repeats 7]

1. GA time of the paper configuration (population 200, 100 generations) on the paper's map,
   bgtui's vectorised engine against a straightforward per-individual Python implementation of
   the same GA (written below, same operators, same sampled-point rule), side by side in one run:
   medians and their ratio.
2. Generations per second of the paper configuration on 16x16, 64x64 and 256x256 maps, with the
   peak traced memory of a run.
3. Start-up of ``bgtui --batch`` as a process, and whether the batch path imports Textual.
4. The default (bgtui) algorithm's time to its result on the paper map and on a 64x64 map.
"""

from __future__ import annotations

import argparse
import math
import random
import statistics
import subprocess
import sys
import time
import tracemalloc
from pathlib import Path

import numpy as np

from bgtui.core.model.config import PlanConfig
from bgtui.core.engine import Planner
from bgtui.core.model.grid import Grid
from bgtui.core.model.problem import Problem
from bgtui.io.maps import load_map

ROOT = Path(__file__).resolve().parents[1]


# -- the reference: the same GA, one individual at a time, in plain Python ---------------------
def reference_ga(grid: Grid, start: tuple[int, int], goal: tuple[int, int], cfg: PlanConfig,
                 seed: int) -> float:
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


def ga_seconds(problem: Problem, cfg: PlanConfig) -> float:
    planner = Planner(problem, cfg)
    for _ in planner.run():
        pass
    return planner.ga_seconds


def random_map(side: int, density: float, seed: int) -> Grid:
    rng = np.random.default_rng(seed)
    occ = rng.random((side, side)) < density
    occ[0, 0] = occ[-1, -1] = False
    occ[0, :] = False  # a free bottom row and right column keep the corners connected
    occ[:, -1] = False
    return Grid(occ, name=f"random{side}")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--reference-repeats", type=int, default=3)
    args = ap.parse_args()

    paper = load_map(ROOT / "maps" / "paper_fig2.map")
    prob = Problem(paper, paper.cell(0), paper.cell(255))
    cfg = PlanConfig.for_algorithm("paper", seed=1)

    print("== 1. paper configuration (200 x 100) on paper_fig2, query 0 -> 255 ==")
    ga = [ga_seconds(prob, cfg) for _ in range(args.repeats)]
    ref = timed(lambda: reference_ga(paper, prob.start, prob.goal, cfg, 1),
                args.reference_repeats)
    whole = timed(lambda: Planner(prob, cfg).run_to_end(), args.repeats)
    print(f"bgtui engine, GA time:        median {statistics.median(ga) * 1000:8.1f} ms "
          f"(min {min(ga) * 1000:.1f}, max {max(ga) * 1000:.1f}, n={len(ga)})")
    print(f"bgtui engine, GA + certify + measure + bound: median "
          f"{statistics.median(whole) * 1000:8.1f} ms")
    print(f"per-individual Python GA:     median {statistics.median(ref) * 1000:8.1f} ms "
          f"(n={len(ref)})")
    print(f"speed-up (median / median):   {statistics.median(ref) / statistics.median(ga):8.1f}x")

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
