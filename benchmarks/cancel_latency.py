"""How fast a plan stops: the engine's longest step, and Ctrl+C on a running batch.

    python benchmarks/cancel_latency.py [--map MAP --start S --goal G] [--signals 12]

1. **Engine steps.** The app's worker checks for cancel between two engine steps, so the
   longest step is the worst wait after escape. One plan is driven in-process and the time
   between consecutive Progress records is measured; the longest few are printed with their
   phase.
2. **Ctrl+C in a batch.** ``bgtui --batch`` is started as a process and sent SIGINT at random
   moments of its run (seeded); the time from the signal to the process's exit is printed
   (median and worst), with the exit codes (130 expected).

Default: the biggest shared map, the nav2 warehouse (1006 x 1674 cells of 3 cm), corner to
corner. Figures, not assertions.
"""

from __future__ import annotations

import argparse
import collections
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from bgtui.core.engine import Planner
from bgtui.core.model.config import PlanConfig
from bgtui.core.model.problem import Problem
from bgtui.io.maps import load_document

sys.path.insert(0, str(Path(__file__).resolve().parent))

ROOT = Path(__file__).resolve().parents[1]
WAREHOUSE = ROOT.parent / "shared" / "maps" / "ros" / "nav2" / "warehouse.yaml"


def engine_steps(map_path: Path, start: str, goal: str, extra: dict) -> list[tuple[float, str]]:
    grid = load_document(map_path).grid
    planner = Planner(Problem.parse(grid, start, goal), PlanConfig.for_algorithm("bgtui", **extra))
    steps = []
    last = time.perf_counter()
    label = "start"
    for p in planner.run():
        now = time.perf_counter()
        steps.append((now - last, f"{label} -> {p.phase}: {p.detail}"))
        last, label = now, f"{p.phase}: {p.detail}"
    planner.result()
    return steps


#: the exit code recorded for a run that had finished before its signal was due
FINISHED = -1000


def batch_signals(map_path: Path, start: str, goal: str, count: int, seed: int,
                  extra: list[str]) -> list[tuple[float, float, int]]:
    """(moment of the signal, seconds to exit, exit code) per run."""
    rng = np.random.default_rng(seed)
    out = []
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [sys.executable, "-m", "bgtui", "--batch", str(Path(map_path).resolve()),
               "--start", start, "--goal", goal, "--out", str(Path(tmp) / "p.json"), "--quiet",
               *extra]
        t0 = time.perf_counter()
        # (in the temporary folder: `python -m` puts the current folder before PYTHONPATH)
        subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=False,
                       cwd=tmp)
        whole = time.perf_counter() - t0
        for _ in range(count):
            moment = float(rng.uniform(0.05, 0.95 * whole))
            proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                    cwd=tmp)
            time.sleep(moment)
            if proc.poll() is not None:    # finished before the signal (a faster run)
                out.append((moment, 0.0, FINISHED))
                continue
            sent = time.perf_counter()
            proc.send_signal(signal.SIGINT)
            code = proc.wait()
            out.append((moment, time.perf_counter() - sent, code))
            for leftover in Path(tmp).glob("*.tmp"):
                out[-1] = (moment, out[-1][1], -999)          # a temp file left behind
                os.unlink(leftover)
    return out


def main(argv: list[str] | None = None) -> int:
    # Started in the background of a non-interactive shell (`nohup ... &`), this process and
    # every child inherit SIGINT ignored, and a program keeps an ignored SIGINT ignored, as it
    # should: the batch would then never see the Ctrl+C this measures. Children get SIGINT's
    # default once this process has a handler (exec resets handlers, not ignores).
    signal.signal(signal.SIGINT, signal.default_int_handler)
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--map", type=Path, default=WAREHOUSE)
    ap.add_argument("--start", default=None, help="col,row (default: a far-apart query the "
                    "robot fits at, as benchmarks/bench_maps.py picks them)")
    ap.add_argument("--goal", default=None)
    ap.add_argument("--signals", type=int, default=12)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--clearance", type=float, default=None)
    args = ap.parse_args(argv)
    if args.start is None or args.goal is None:
        from bench_maps import far_queries

        (s, g), = far_queries(args.map, 1, args.clearance or 0.0)
        args.start, args.goal = f"{s[0]},{s[1]}", f"{g[0]},{g[1]}"
    print(f"{args.map.name}: {args.start} -> {args.goal}"
          + (f", clearance {args.clearance:g}" if args.clearance else ""))
    extra = {} if args.clearance is None else {"clearance": args.clearance}
    cli_extra = [] if args.clearance is None else ["--clearance", str(args.clearance)]
    steps = engine_steps(args.map, args.start, args.goal, extra)
    total = sum(s for s, _ in steps)
    print(f"engine: {len(steps)} steps in {total:.2f} s; longest:")
    for dt, label in sorted(steps, reverse=True)[:5]:
        print(f"  {dt * 1000:7.1f} ms  {label}")
    print(f"  median step {statistics.median(s for s, _ in steps) * 1000:.1f} ms")
    runs = batch_signals(args.map, args.start, args.goal, args.signals, args.seed, cli_extra)
    if not runs:
        return 0
    lat = [dt for _, dt, c in runs if c != FINISHED] or [0.0]
    codes = collections.Counter(c for _, _, c in runs if c != FINISHED)
    done = sum(c == FINISHED for _, _, c in runs)
    print(f"batch Ctrl+C: {len(runs) - done} signals at random moments; exit after a median "
          f"{statistics.median(lat) * 1000:.0f} ms, worst {max(lat) * 1000:.0f} ms; exit codes "
          f"{dict(sorted(codes.items()))}" + (f"; {done} runs had finished before their moment"
                                              if done else ""))
    early = sorted(m for m, _, c in runs if c not in (130, FINISHED))
    if early:      # (before the launcher's handler: Python's own start-up, or a .pth's)
        print(f"  not 130: signals at {', '.join(f'{m:.3f}' for m in early)} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
