"""``bgtui reproduce``: the paper's Table I beside our own figures, measured live.

For each query on the paper's Fig. 2 map (Table I's four rows, plus the two diagonals of
Fig. 3) and each of ``--seeds`` seeds, runs the paper's GA with its own settings on the polyline
(the non-smooth baseline) and on the Bezier curve, then bgtui's planner with its curvature limit
lifted (``--max-curvature none``) and with ``--max-curvature`` (default 0.1: the paper's Fig. 5
level, and bgtui's own default of one turn per cell on this map). Prints three tables to
stdout -- the paper's GA beside Table I, bgtui beside the exact shortest length, and Fig. 5's
claim counted over the runs (``--json`` prints the figures as one JSON document instead);
progress goes to stderr.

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
from bgtui.signals import raise_if_received
from bgtui.core.model.problem import PlanError, Problem
from bgtui.io.bundled import path_of
from bgtui.io.maps import load_map
from bgtui.io.values import FLOAT, WHOLE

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
                # (a Ctrl+C an import's machinery swallowed stops it at its next step)
                results.append(Planner(prob, cfg).run_to_end(raise_if_received))
                if progress:
                    progress(f"{s} -> {g} {key} seed {seed}")
            row["lower_bound"] = results[0].lower_bound
            row[key] = _summary(results)
        rows.append(row)
    return rows


#: Fig. 5's claim: "the maximal curvature is lower than 0.1 according to the coordinates of the
#: workspace"
FIG5_LEVEL = 0.1


def _summary(results) -> dict[str, Any]:
    """The figures of one cell of the tables; ``results`` are in seed order (seed i at i)."""
    feas = [r for r in results if r.feasible]
    lengths = [r.length for r in feas]
    # the run Figs. 3-5 are drawn from: the lower median by objective (an actual run)
    by_objective = sorted(range(len(results)), key=lambda i: (results[i].objective, i))
    return {
        "median_run_seed": by_objective[(len(results) - 1) // 2],
        "max_curvature_median": statistics.median(r.max_curvature for r in results),
        "curvature_below_fig5": sum(r.max_curvature < FIG5_LEVEL for r in results),
        "certified_below_fig5": sum(r.max_curvature < FIG5_LEVEL for r in feas),
        "certified": len(feas),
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
    """The form ``--batch`` takes (ASCII digits, no ``1_0``: int() takes both, and ``٣``)."""
    pattern, what = (WHOLE, "an integer") if kind is int else (FLOAT, "a number")

    def conv(text: str):
        if not pattern.fullmatch(text.strip()):
            raise argparse.ArgumentTypeError(f"{option} must be {what}, got {text!r}")
        return kind(text)
    return conv


def _finite(value: Any) -> Any:
    """``value`` with every non-finite float in it as None: the export format's rule, and what
    JSON can hold (``Infinity``, a feasible polyline's curvature, is refused by strict
    parsers: JavaScript's, Go's, Rust's)."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_finite(v) for v in value]
    return value


def _f(v: float | None, fmt: str = "{:.2f}") -> str:
    return "-" if v is None or (isinstance(v, float) and not math.isfinite(v)) else fmt.format(v)


def render(rows: list[dict[str, Any]], seeds: int, kmax: float, console=None) -> None:
    """Three tables that each fit 80 columns whole (no number is ever cut to ``190.…``): the
    paper's GA beside Table I, bgtui beside the exact shortest length, and Fig. 5's claim."""
    from rich import box
    from rich.console import Console
    from rich.table import Table

    console = console or Console(highlight=False)

    def table(title: str, columns: Sequence[str]) -> Table:
        t = Table(title=title, box=box.SIMPLE_HEAD, padding=(0, 0, 0, 1), pad_edge=False,
                  title_justify="left")
        for i, col in enumerate(columns):
            t.add_column(col, justify="left" if i == 0 else "right", no_wrap=True)
        return t

    # ("medians of 1 seeds" read oddly: one seed is its own figure); the seeds are named, so
    # that any figure can be planned again
    over = f"medians over seeds 0-{seeds - 1}" if seeds > 1 else "seed 0"
    paper = table(f"The paper's GA (ours, faithful) beside Table I: objective and, below it, "
                  f"the minimal generation; {over}; feas. = the share of exported curves "
                  f"(after Remark 3's reduction) the exact certifier proves collision-free",
                  ("query", "Table I\nnon-smooth", "ours\npolyline", "feas.", "Table I\nsmooth",
                   "ours\nBezier", "feas."))
    ours = table(f"bgtui: certified length, gap to the exact shortest length, feasible share; "
                 f"{over}, without a curvature limit and with k <= {kmax:g}",
                 ("query", "shortest", "length", "gap", "feas.", f"length\nk<={kmax:g}", "gap",
                  "feas.", "vs Table I\nsmooth"))

    fig5 = table(f"Fig. 5 (the paper's GA, Bezier): max |curvature|, {over}; the runs whose "
                 f"maximum is below {FIG5_LEVEL:g}, of all and of the certified; the seed of "
                 f"the median run (by objective)",
                 ("query", "max |k|\nmedian", f"< {FIG5_LEVEL:g}\nall runs",
                  f"< {FIG5_LEVEL:g}\ncertified", "median\nrun's seed"))
    below: list[float] = []

    def gen(obj: float, generation: float, bound: float | None = None) -> str:
        # an objective below the shortest clear length is a curve through walls (its
        # penalty cheaper than the detour, or the walls between its samples)
        mark = "*" if bound is not None and obj < bound else ""
        if mark:
            below.append(obj)
        return f"{obj:.2f}{mark}\n({generation:.0f})"

    def share(x: dict[str, Any]) -> str:
        return f"{x['feasible_rate'] * 100:.0f}%"

    for r in rows:
        ti = r["table_i"]
        pp, pb, b, bk = r["paper_polyline"], r["paper_bezier"], r["bgtui"], r["bgtui_kmax"]
        query = f"{r['start']} -> {r['goal']}"
        bound = r["lower_bound"]
        paper.add_row(query, gen(ti[1], ti[0]) if ti else "-",
                      gen(pp["objective_median"], pp["generation_median"], bound), share(pp),
                      gen(ti[3], ti[2]) if ti else "-",
                      gen(pb["objective_median"], pb["generation_median"], bound), share(pb))
        fig5.add_row(query, _f(pb["max_curvature_median"], "{:.3f}"),
                     f"{pb['curvature_below_fig5']}/{seeds}",
                     f"{pb['certified_below_fig5']}/{pb['certified']}",
                     str(pb["median_run_seed"]))
        vs = "-"
        if ti and bk["length_median"] is not None:
            vs = f"{bk['length_median'] / ti[3] - 1:+.1%}"
        ours.add_row(query, f"{r['lower_bound']:.2f}", _f(b["length_median"]),
                     _f(b["gap_median"], "{:.2%}"), share(b), _f(bk["length_median"]),
                     _f(bk["gap_median"], "{:.2%}"), share(bk), vs)
    if below:
        paper.caption = ("* below the shortest clear length (the next table's 'shortest'): "
                         "that median is a curve through walls")
        paper.caption_justify = "left"
    fig5.caption = ("Figs. 3-5 of a run: bgtui --batch MAP --algorithm paper --start S "
                    "--goal G --seed N --out run.json --svg run.svg (its picture, "
                    "run.convergence.svg and run.curvature.svg)")
    fig5.caption_justify = "left"
    console.print(paper)
    console.print(ours)
    console.print(fig5)


SEEDS_MAX = 1000


def main(argv: Sequence[str]) -> int:
    """``bgtui reproduce``; bad arguments raise a one-line CliError (exit 2)."""
    # (the docstring's first paragraph, without its reST quotes: --help showed ``bgtui``)
    ap = OneLineParser(prog="bgtui reproduce",
                       description=__doc__.split("\n\n")[0].replace("``", ""))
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

    try:        # a limit no robot turns with fails every bgtui row: say so before any runs
        grid = load_map(path_of("paper_fig2.map"))
        Planner(Problem(grid, grid.cell(0), grid.cell(15)),
                PlanConfig.for_algorithm("bgtui", max_curvature=args.kmax)
                ).check_turning_radius()
    except PlanError as exc:
        raise CliError(Exit.USAGE, f"--max-curvature {args.kmax:g}: {exc}") from None

    def progress(msg: str) -> None:
        print(f"\r{msg:60s}", end="", file=sys.stderr, flush=True)

    rows = measure(args.seeds, args.kmax, progress if sys.stderr.isatty() else None)
    if sys.stderr.isatty():
        print("\r" + " " * 60 + "\r", end="", file=sys.stderr)
    if args.json:
        print(json.dumps(_finite({"seeds": args.seeds, "max_curvature": args.kmax,
                                  "rows": rows}), indent=2, allow_nan=False))
    else:
        render(rows, args.seeds, args.kmax)
    return 0
