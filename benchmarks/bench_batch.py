"""Batch benchmark: queries per second of a 500-query suite, sequential, on 2 workers and on
``--dask local``; prints figures, asserts nothing.

    python benchmarks/bench_batch.py [--per-map 125] [--population 40] [--generations 20]

The suite is the first ``--per-map`` queries of each shipped real map's scenario
(``../shared/maps/movingai/*.scen``: den312d, maze-128-128-1, Berlin_1_256, brc202d; 4 x 125 =
500), planned with ``--algorithm paper`` at modest settings (population 40, 20 generations) so
that the whole benchmark takes a few minutes on two cores: the exact certifier, the lower bound
and the measurements still run in full for every query. Each run is a whole ``bgtui --batch``
process (start-up, and for Dask the cluster's start, included), and the three runs must give
identical records apart from their times, which the script checks and says.
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MAPS = ROOT.parent / "shared" / "maps" / "movingai"


def make_suite(folder: Path, per_map: int) -> int:
    """A folder of maps and their scenarios, cut to ``per_map`` queries each."""
    total = 0
    for scen in sorted(MAPS.glob("*.scen")):
        lines = scen.read_text().splitlines()
        (folder / scen.name).write_text("\n".join(lines[: per_map + 1]) + "\n")
        total += len(lines[1: per_map + 1])
        name = lines[1].split("\t")[1]
        (folder / name).symlink_to(MAPS / name)
    return total


def run(folder: Path, out: Path, settings: list[str], *how: str) -> tuple[float, list[dict]]:
    cmd = [sys.executable, "-m", "bgtui", "--batch", str(folder), *settings, *how,
           "--out", str(out), "--quiet"]
    t0 = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True)
    seconds = time.perf_counter() - t0
    if p.returncode not in (0, 4):
        raise SystemExit(f"{' '.join(cmd)} failed ({p.returncode}): {p.stderr.strip()}")
    records = [json.loads(line) for line in p.stdout.splitlines()]
    return seconds, [{k: v for k, v in r.items() if k not in ("time", "out")} for r in records]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--per-map", type=int, default=125)
    ap.add_argument("--population", type=int, default=40)
    ap.add_argument("--generations", type=int, default=20)
    args = ap.parse_args()
    settings = ["--algorithm", "paper", "--population", str(args.population),
                "--generations", str(args.generations)]
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp) / "suite"
        folder.mkdir()
        total = make_suite(folder, args.per_map)
        print(f"suite: {total} queries from {', '.join(p.stem for p in MAPS.glob('*.scen'))}; "
              f"{' '.join(settings)}")
        results = {}
        for label, how in (("1 worker", ["--workers", "1"]), ("2 workers", ["--workers", "2"]),
                           ("dask local (2)", ["--dask", "local", "--workers", "2"])):
            out = Path(tmp) / label.split()[0]
            try:
                results[label] = run(folder, out, settings, *how)
            finally:
                shutil.rmtree(out, ignore_errors=True)
        base = results["1 worker"][0]
        for label, (seconds, _) in results.items():
            print(f"{label:15s} {seconds:7.1f} s  {total / seconds:6.2f} queries/s  "
                  f"speed-up {base / seconds:4.2f}x")
        same = all(recs == results["1 worker"][1] for _, recs in results.values())
        print(f"records identical apart from times: {'yes' if same else 'NO'}")


if __name__ == "__main__":
    main()
