"""Command line: ``bgtui [MAP]`` opens the app; ``bgtui --batch MAP ...`` plans headless.

The headless CLI is an API. stdout carries data only: one JSON object per line (JSON Lines),
``{"type": "run", ...}`` for each plan and ``{"type": "summary", ...}`` per query when
``--runs`` > 1. The human summary and every error go to stderr. Exit codes are :class:`Exit`.
Textual is imported only when the app is opened, so ``--batch`` starts fast.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
from enum import IntEnum
from pathlib import Path as FsPath
from typing import Any, Sequence

from bgtui import __version__


class Exit(IntEnum):
    """Process exit codes (documented in the README)."""

    OK = 0
    FAILURE = 1  # an unexpected internal error (please report it)
    USAGE = 2  # bad command-line arguments or planner settings
    INPUT = 3  # a map or scenario file is missing, unreadable or malformed
    QUERY = 4  # start/goal outside the map, occupied, equal, or the goal unreachable
    OUTPUT = 5  # an output file could not be written
    INFEASIBLE = 6  # --strict, and some plan was not certified feasible
    INTERRUPTED = 130  # Ctrl-C


class CliError(Exception):
    def __init__(self, code: Exit, message: str) -> None:
        super().__init__(message)
        self.code = code


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, not usage + error
        raise CliError(Exit.USAGE, f"{message} (see bgtui --help)")


def bundled_map(name: str = "paper_fig2.map") -> FsPath:
    from bgtui.io.bundled import path_of

    return path_of(name)


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog="bgtui",
        description="Smooth collision-free path planning for mobile robots on grid maps with a "
        "genetic algorithm over Bezier control points (Song, Wang, Sheng).",
        epilog="Without --batch the terminal app opens on MAP (default: the paper's Fig. 2 map). "
        "stdout of --batch is JSON Lines; the summary and errors go to stderr. Exit codes: "
        "0 ok, 1 internal error, 2 usage, 3 bad input file, 4 impossible query, "
        "5 cannot write output, 6 --strict and a plan not certified feasible.",
    )
    p.add_argument("map", nargs="?", help="map file: MovingAI .map, ROS .yaml, bgtui .json")
    p.add_argument("--version", action="version", version=f"bgtui {__version__}")
    p.add_argument("--batch", action="store_true", help="plan headless and export JSON")
    q = p.add_argument_group("query")
    q.add_argument("--start", help="start cell: a cell number (col + row*width) or col,row")
    q.add_argument("--goal", help="goal cell: a cell number or col,row")
    q.add_argument("--scen", help="MovingAI .scen file: plan every query in it")
    q.add_argument("--out", help="export file (a folder when there are several plans)")
    q.add_argument("--svg", help="also write an SVG picture (map, control points, hull, path) "
                   "and its .convergence.svg and .curvature.svg plots; a folder when there "
                   "are several plans")
    q.add_argument("--strict", action="store_true",
                   help="exit 6 if any plan is not certified feasible")
    q.add_argument("--quiet", action="store_true", help="no summary on stderr")
    g = p.add_argument_group("planner (defaults are the algorithm's own)")
    g.add_argument("--algorithm", default=None,
                   help="bgtui (default: smooth, certified, near-shortest) or paper (the "
                   "paper's GA, faithfully)")
    g.add_argument("--seed", type=_int("--seed"), default=None, help="random seed (default 0)")
    g.add_argument("--runs", type=_int("--runs"), default=1,
                   help="seeds per query: seed, seed+1, ...")
    g.add_argument("--population", type=_int("--population"))
    g.add_argument("--generations", type=_int("--generations"))
    g.add_argument("--crossover", type=_float("--crossover"), help="crossover probability")
    g.add_argument("--mutation", type=_float("--mutation"), help="mutation probability")
    g.add_argument("--penalty", type=_float("--penalty"), help="penalty per infeasible sample")
    g.add_argument("--control-points", type=_int("--control-points"), dest="control_points")
    g.add_argument("--samples", type=_int("--samples"), help="sampled points per curve")
    g.add_argument("--curve", choices=("bezier", "polyline"), default=None)
    g.add_argument("--max-curvature", type=_float("--max-curvature"), dest="max_curvature",
                   help="robot's curvature limit (1 / minimum turning radius)")
    g.add_argument("--clearance", type=_float("--clearance"),
                   help="keep at least this distance from obstacles and the boundary")
    return p


def _int(option: str):
    def conv(text: str) -> int:
        try:
            return int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{option} must be an integer, got {text!r}")
    return conv


def _float(option: str):
    def conv(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            v = math.nan
        if not math.isfinite(v):
            raise argparse.ArgumentTypeError(f"{option} must be a number, got {text!r}")
        return v
    return conv


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        if argv[:1] == ["reproduce"]:
            from bgtui.reproduce import main as reproduce_main

            return int(reproduce_main(argv[1:]))
        args = build_parser().parse_args(argv)
        if not args.batch:
            return _open_app(args)
        return _batch(args)
    except CliError as exc:
        print(f"bgtui: error: {exc}", file=sys.stderr)
        return int(exc.code)
    except KeyboardInterrupt:
        print("bgtui: interrupted", file=sys.stderr)
        return int(Exit.INTERRUPTED)


def _open_app(args: argparse.Namespace) -> int:
    from bgtui.io.maps import load_document
    from bgtui.core.model.grid import MapError

    path = args.map or str(bundled_map())
    try:
        doc = load_document(path)
    except MapError as exc:
        raise CliError(Exit.INPUT, str(exc))
    from bgtui.tui.app import make_app

    make_app(doc, path).run()
    return int(Exit.OK)


def _config(args: argparse.Namespace, seed: int):
    from bgtui.core.model.config import DEFAULT_ALGORITHM, ConfigError, PlanConfig

    try:
        return PlanConfig.for_algorithm(
            args.algorithm or DEFAULT_ALGORITHM, seed=seed, population=args.population,
            generations=args.generations, crossover=args.crossover, mutation=args.mutation,
            penalty=args.penalty, control_points=args.control_points, samples=args.samples,
            curve=args.curve, max_curvature=args.max_curvature, clearance=args.clearance)
    except ConfigError as exc:
        raise CliError(Exit.USAGE, str(exc))


def _batch(args: argparse.Namespace) -> int:
    from bgtui.core.model.grid import MapError
    from bgtui.core.model.problem import PlanError, Problem
    from bgtui.io.maps import load_document, load_scen

    if not args.map:
        raise CliError(Exit.USAGE, "--batch needs a MAP file")
    if not args.out:
        raise CliError(Exit.USAGE, "--batch needs --out FILE")
    if args.runs < 1:
        raise CliError(Exit.USAGE, f"--runs must be >= 1, got {args.runs}")
    if args.scen and (args.start or args.goal):
        raise CliError(Exit.USAGE, "give either --scen or --start/--goal, not both")
    if not args.scen and not (args.start and args.goal):
        raise CliError(Exit.USAGE, "--batch needs --start and --goal (or --scen FILE)")
    base_seed = 0 if args.seed is None else args.seed
    seeds = [base_seed + i for i in range(args.runs)]
    configs = [_config(args, s) for s in seeds]
    try:
        doc = load_document(args.map)
    except MapError as exc:
        raise CliError(Exit.INPUT, str(exc))
    grid = doc.grid
    problems: list[Problem] = []
    try:
        if args.scen:
            queries = load_scen(args.scen)
            if not queries:
                raise CliError(Exit.INPUT, f"{args.scen}: no queries in the scenario file")
            for i, q in enumerate(queries, 1):
                if (q.width, q.height) != (grid.width, grid.height):
                    raise CliError(Exit.INPUT, f"{args.scen}: query {i} is for a "
                                   f"{q.width}x{q.height} map, {args.map} is "
                                   f"{grid.width}x{grid.height}")
                problems.append(Problem(grid, q.start, q.goal))
        else:
            problems.append(Problem.parse(grid, args.start, args.goal))
    except MapError as exc:
        raise CliError(Exit.INPUT, str(exc))
    except PlanError as exc:
        raise CliError(Exit.QUERY, str(exc))
    for i, prob in enumerate(problems, 1):
        try:
            prob.validate()
        except PlanError as exc:
            where = f"{args.scen}: query {i}: " if args.scen else ""
            raise CliError(Exit.QUERY, f"{where}{exc}")

    many = len(problems) * len(seeds) > 1
    outdir = FsPath(args.out)
    if many:
        try:
            outdir.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise CliError(Exit.OUTPUT, f"{args.out}: cannot create the output folder: "
                           f"{exc.strerror or exc}")
        if args.svg:
            try:
                FsPath(args.svg).mkdir(parents=True, exist_ok=True)
            except OSError as exc:
                raise CliError(Exit.OUTPUT, f"{args.svg}: cannot create the SVG folder: "
                               f"{exc.strerror or exc}")
    elif outdir.is_dir():
        raise CliError(Exit.OUTPUT, f"{args.out}: is a folder; give a file name for --out")
    ui = _Summary(quiet=args.quiet)
    all_feasible = True
    for prob in problems:
        results = []
        for cfg in configs:
            target = _target(outdir, grid.name or FsPath(args.map).stem, prob, cfg.seed, many)
            result = _plan_one(prob, cfg, target)
            if args.svg:
                svg = FsPath(args.svg) / (target.stem + ".svg") if many else FsPath(args.svg)
                _write_svgs(result, svg)
            results.append(result)
            all_feasible &= result.feasible
            _emit({"type": "run", "out": str(target), **_run_record(result)})
            ui.run(result, target)
        if len(results) > 1:
            stats = run_statistics(results)
            _emit({"type": "summary", "start": grid.number(*prob.start),
                   "goal": grid.number(*prob.goal), **stats})
            ui.stats(prob, stats)
    if args.strict and not all_feasible:
        return int(Exit.INFEASIBLE)
    return int(Exit.OK)


def _target(outdir: FsPath, stem: str, prob, seed: int, many: bool) -> FsPath:
    if not many:
        return outdir
    g = prob.grid
    return outdir / f"{stem}_{g.number(*prob.start)}-{g.number(*prob.goal)}_s{seed}.json"


def _plan_one(prob, cfg, target: FsPath):
    from bgtui.core.engine import Planner
    from bgtui.io import export

    result = Planner(prob, cfg).run_to_end()
    try:
        export.write(result, str(target))
    except OSError as exc:
        raise CliError(Exit.OUTPUT, f"{target}: cannot write the export: {exc.strerror or exc}")
    return result


def _write_svgs(result, target: FsPath) -> None:
    """The plan picture at ``target`` and its two plots beside it."""
    from bgtui.io import svg

    base = target.with_suffix("") if target.suffix.lower() == ".svg" else target
    for name, text in ((target, svg.plan_svg(result)),
                       (base.with_name(base.name + ".convergence.svg"),
                        svg.convergence_svg(result)),
                       (base.with_name(base.name + ".curvature.svg"),
                        svg.curvature_svg(result))):
        try:
            svg.write_svg(text, str(name))
        except OSError as exc:
            raise CliError(Exit.OUTPUT, f"{name}: cannot write the SVG: {exc.strerror or exc}")


def _finite(v: float) -> float | None:
    return v if math.isfinite(v) else None


def _run_record(r) -> dict[str, Any]:
    g = r.problem.grid
    return {"start": g.number(*r.problem.start), "goal": g.number(*r.problem.goal),
            "algorithm": r.config.algorithm, "seed": r.config.seed, "feasible": r.feasible,
            "length": r.length, "lower_bound": _finite(r.lower_bound), "gap": _finite(r.gap),
            "max_curvature": _finite(r.max_curvature), "generation_found": r.generation_found,
            "time": r.timings["ga"]}


def run_statistics(results: list) -> dict[str, Any]:
    """Best, median, mean and standard deviation of length over runs, as GA papers report."""
    lengths = [r.length for r in results]
    feas = [r.length for r in results if r.feasible]
    out: dict[str, Any] = {
        "runs": len(results),
        "feasible_rate": len(feas) / len(results),
        "length_best": min(lengths), "length_median": statistics.median(lengths),
        "length_mean": statistics.fmean(lengths),
        "length_std": statistics.stdev(lengths) if len(lengths) > 1 else 0.0,
        "feasible_length_best": min(feas) if feas else None,
        "feasible_length_median": statistics.median(feas) if feas else None,
        "generations_median": statistics.median(r.generation_found for r in results),
        "time_median": statistics.median(r.timings["ga"] for r in results),
        "lower_bound": _finite(results[0].lower_bound),
    }
    gaps = [r.gap for r in results if math.isfinite(r.gap)]
    out["gap_median"] = statistics.median(gaps) if gaps else None
    return out


def _emit(record: dict[str, Any]) -> None:
    sys.stdout.write(json.dumps(record, allow_nan=False) + "\n")
    sys.stdout.flush()


class _Summary:
    """The human summary on stderr (rich); silent with --quiet."""

    def __init__(self, quiet: bool) -> None:
        self.console = None
        if not quiet:
            from rich.console import Console

            self.console = Console(stderr=True, highlight=False)

    def run(self, r, target: FsPath) -> None:
        if self.console is None:
            return
        g = r.problem.grid
        verdict = "[green]feasible[/]" if r.feasible else "[red]NOT feasible[/]"
        gap = f", gap {r.gap * 100:.2f}% over {r.lower_bound:.2f}" if math.isfinite(r.gap) else ""
        self.console.print(
            f"{g.number(*r.problem.start)} -> {g.number(*r.problem.goal)} "
            f"[{r.config.algorithm}, seed {r.config.seed}]: {verdict} "
            f"({r.certificate}); length {r.length:.4f}{gap}; max |curvature| "
            f"{r.max_curvature:.4f}; best at generation {r.generation_found}; "
            f"GA {r.timings['ga'] * 1000:.0f} ms -> {target}")

    def stats(self, prob, s: dict[str, Any]) -> None:
        if self.console is None:
            return
        g = prob.grid
        self.console.print(
            f"{g.number(*prob.start)} -> {g.number(*prob.goal)} over {s['runs']} runs: "
            f"feasible {s['feasible_rate'] * 100:.0f}%, length best {s['length_best']:.4f} "
            f"median {s['length_median']:.4f} mean {s['length_mean']:.4f} "
            f"sd {s['length_std']:.4f}")


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
