"""``bgtui reproduce``: the paper's Table I beside our own figures, measured live.

For each query on the paper's Fig. 2 map (Table I's four rows, plus the two diagonals of
Fig. 3) and each of ``--seeds`` seeds, runs the paper's GA with its own settings on the polyline
(the non-smooth baseline) and on the Bezier curve, then bgtui's planner with its curvature limit
lifted (``--max-curvature none``) and with ``--max-curvature`` (default 0.1: the paper's Fig. 5
level, and bgtui's own default of one turn per cell on this map). Prints one table to stdout
(``--json`` prints the figures as one JSON document instead); progress goes to stderr.

Paper mode figures are the GA's objective (length + penalty, what Table I reports) and the
certified share of feasible results; bgtui figures are certified lengths and their gap to the
exact shortest length.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
from typing import Any, Sequence

from bgtui.core.model.config import PlanConfig
from bgtui.core.engine import Planner
from bgtui.exits import CliError, Exit, OneLineParser
from bgtui.core.model.problem import Problem
from bgtui.io.bundled import path_of
from bgtui.io.maps import load_map

# Table I: (start, goal) -> (min generation non-smooth, objective non-smooth,
#                            min generation smooth, objective smooth)
TABLE_I = {
    (0, 15): (26, 225.4982, 49, 221.0383),
    (15, 255): (88, 211.2393, 67, 218.5059),
    (240, 255): (76, 178.3131, 47, 195.3404),
    (0, 240): (69, 244.9847, 73, 247.8467),
}
QUERIES = list(TABLE_I) + [(0, 255), (15, 240)]


def measure(seeds: int, kmax: float, progress=None) -> list[dict[str, Any]]:
    grid = load_map(path_of("paper_fig2.map"))
    rows = []
    for s, g in QUERIES:
        prob = Problem(grid, grid.cell(s), grid.cell(g))
        row: dict[str, Any] = {"start": s, "goal": g, "table_i": TABLE_I.get((s, g))}
        for key, algo, extra in (("paper_polyline", "paper", {"curve": "polyline"}),
                                 ("paper_bezier", "paper", {}),
                                 ("bgtui", "bgtui", {"max_curvature": "none"}),
                                 ("bgtui_kmax", "bgtui", {"max_curvature": kmax})):
            results = []
            for seed in range(seeds):
                cfg = PlanConfig.for_algorithm(algo, seed=seed, **extra)
                results.append(Planner(prob, cfg).run_to_end())
                if progress:
                    progress(f"{s} -> {g} {key} seed {seed}")
            row["lower_bound"] = results[0].lower_bound
            row[key] = _summary(results)
        rows.append(row)
    return rows


def _summary(results) -> dict[str, Any]:
    feas = [r for r in results if r.feasible]
    lengths = [r.length for r in feas]
    return {
        "objective_median": statistics.median(r.objective for r in results),
        "objective_best": min(r.objective for r in results),
        "generation_median": statistics.median(r.generation_found for r in results),
        "feasible_rate": len(feas) / len(results),
        "length_best": min(lengths) if lengths else None,
        "length_median": statistics.median(lengths) if lengths else None,
        "gap_median": statistics.median(r.gap for r in feas) if feas else None,
        "gap_max": max(r.gap for r in feas) if feas else None,
        "max_curvature_max": max(r.max_curvature for r in feas) if feas else None,
        "time_median": statistics.median(r.timings.get("GA", 0.0) for r in results),
    }


def _number(kind: type, option: str):
    def conv(text: str):
        try:
            return kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{option} must be a number, got {text!r}")
    return conv


def _f(v: float | None, fmt: str = "{:.2f}") -> str:
    return "-" if v is None or (isinstance(v, float) and not math.isfinite(v)) else fmt.format(v)


def render(rows: list[dict[str, Any]], seeds: int, kmax: float) -> None:
    from rich.console import Console
    from rich.table import Table

    t = Table(title=f"Paper Fig. 2 map: Table I beside bgtui, {seeds} seeds per cell "
                    "(medians; feasible = certified collision-free share)",
              show_lines=True)
    for col in ("query", "Table I\nnon-smooth\nobj (gen)", "Table I\nsmooth\nobj (gen)",
                "lower\nbound", "paper GA\npolyline\nobj (gen) feas",
                "paper GA\nBezier\nobj (gen) feas", "bgtui, no\ncurv. limit\nlength gap feas",
                f"bgtui k<={kmax:g}\nlength gap feas", "bgtui vs\nTable I\nsmooth"):
        t.add_column(col, justify="right")
    for r in rows:
        ti = r["table_i"]
        pp, pb, b, bk = r["paper_polyline"], r["paper_bezier"], r["bgtui"], r["bgtui_kmax"]

        def paper(x: dict[str, Any]) -> str:
            return (f"{x['objective_median']:.2f} ({x['generation_median']:.0f})\n"
                    f"{x['feasible_rate'] * 100:.0f}%")

        def ours(x: dict[str, Any]) -> str:
            return (f"{_f(x['length_median'])}\n{_f(x['gap_median'], '{:.2%}')}"
                    f" {x['feasible_rate'] * 100:.0f}%")

        vs = "-"
        if ti and bk["length_median"] is not None:
            vs = f"{bk['length_median'] / ti[3] - 1:+.1%}"
        t.add_row(f"{r['start']} -> {r['goal']}",
                  f"{ti[1]:.2f} ({ti[0]})" if ti else "-",
                  f"{ti[3]:.2f} ({ti[2]})" if ti else "-",
                  f"{r['lower_bound']:.2f}", paper(pp), paper(pb), ours(b), ours(bk), vs)
    Console(highlight=False).print(t)


SEEDS_MAX = 1000


def main(argv: Sequence[str]) -> int:
    """``bgtui reproduce``; bad arguments raise a one-line CliError (exit 2)."""
    ap = OneLineParser(prog="bgtui reproduce", description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=_number(int, "--seeds"), default=10,
                    help=f"seeds per cell, 1..{SEEDS_MAX} (default 10)")
    ap.add_argument("--max-curvature", type=_number(float, "--max-curvature"), default=0.1,
                    dest="kmax", help="the curvature limit of the last column (default 0.1)")
    ap.add_argument("--json", action="store_true", help="print the figures as JSON")
    args = ap.parse_args(list(argv))
    if not 1 <= args.seeds <= SEEDS_MAX:
        raise CliError(Exit.USAGE, f"--seeds must be an integer in 1..{SEEDS_MAX}, "
                                   f"got {args.seeds}")
    if not (math.isfinite(args.kmax) and args.kmax > 0):
        raise CliError(Exit.USAGE, f"--max-curvature must be a number > 0, got {args.kmax!r}")

    def progress(msg: str) -> None:
        print(f"\r{msg:60s}", end="", file=sys.stderr, flush=True)

    rows = measure(args.seeds, args.kmax, progress if sys.stderr.isatty() else None)
    if sys.stderr.isatty():
        print("\r" + " " * 60 + "\r", end="", file=sys.stderr)
    if args.json:
        print(json.dumps({"seeds": args.seeds, "max_curvature": args.kmax, "rows": rows},
                         indent=2))
    else:
        render(rows, args.seeds, args.kmax)
    return 0
