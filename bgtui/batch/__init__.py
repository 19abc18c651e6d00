"""``bgtui --batch``: plan headless, export JSON (and SVG), report JSON Lines on stdout.

Everything that can be refused is refused before the first plan starts, in this order, so a
failure writes nothing: the arguments and settings (exit 2), the map and scenario files (3), the
queries (2 for a malformed cell, 4 for an impossible query), the memory the settings would need
(2), then every output path (5; see :mod:`bgtui.io.outputs`). Then each plan runs, its export
is written (atomically), its SVGs, and only then its JSON line, so an export named on stdout is
complete. When stdout's reader goes away (``| head -1``) the batch stops at once, quietly, with
every export written so far complete (exit 141); a full stdout is an output error (5).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from bgtui.exits import CliError, Exit

RUNS_MAX = 100_000  # each run writes its own export; a million files is not a batch, it's a bug
FIGURES_BYTES = 200  # what one run keeps in memory for the --runs summary


def run(args: argparse.Namespace) -> int:
    """Plan every query of ``args`` (a parsed ``bgtui --batch`` command line)."""
    from bgtui.io.outputs import OutputError, check, create_folders, lay_out, safe_stem

    if args.runs is None:
        args.runs = 1
    _check_arguments(args)
    seeds = _seeds(args)
    base = _config(args, seeds[0])
    _config(args, seeds[-1])
    doc = _load_map(args.map)
    grid = doc.grid
    problems, inputs = _problems(args, doc)
    _check_memory(base, grid.width, grid.height, len(seeds))
    keys = [(grid.number(*p.start), grid.number(*p.goal), s) for p in problems for s in seeds]
    try:
        layout = lay_out(args.out, args.svg, safe_stem(grid.name or Path(args.map).stem), keys)
        check(layout, inputs)
    except OutputError as exc:
        raise CliError(Exit.OUTPUT, str(exc))
    if not _stdout_open():
        raise CliError(Exit.OUTPUT, "stdout is closed; --batch writes a JSON line there for "
                                    "each plan")
    try:
        create_folders(layout)
    except OutputError as exc:
        raise CliError(Exit.OUTPUT, str(exc))

    summary = Summary(quiet=args.quiet)
    files = iter(layout.plans)
    failures: list[tuple[Any, str]] = []
    total = 0
    for prob in problems:
        figures: list[Figures] = []
        for seed in seeds:
            plan = next(files)
            result = _plan_one(prob, base if seed == seeds[0] else _config(args, seed), plan)
            total += 1
            if not result.feasible:
                failures.append((result, failure_reason(result)))
            emit({"type": "run", "out": str(plan.export.path), **run_record(result)})
            summary.run(result, plan.export.path)
            figures.append(Figures.of(result))
        if len(figures) > 1:
            stats = run_statistics(figures)
            emit({"type": "summary", "start": grid.number(*prob.start),
                  "goal": grid.number(*prob.goal), **stats})
            summary.stats(prob, stats)
    if args.strict and failures:
        result, reason = failures[0]
        g = result.problem.grid
        print(f"bgtui: --strict: {len(failures)} of {total} plans not certified feasible; "
              f"first {g.number(*result.problem.start)} -> {g.number(*result.problem.goal)} "
              f"seed {result.config.seed}: {reason}", file=sys.stderr)
        return int(Exit.INFEASIBLE)
    return int(Exit.OK)


# -- before planning --------------------------------------------------------------------------
def _check_arguments(args: argparse.Namespace) -> None:
    if not args.map:
        raise CliError(Exit.USAGE, "--batch needs a MAP file")
    if not args.out:
        raise CliError(Exit.USAGE, "--batch needs --out FILE (or --out FOLDER/)")
    if not 1 <= args.runs <= RUNS_MAX:
        raise CliError(Exit.USAGE, f"--runs must be an integer in 1..{RUNS_MAX} (each run "
                                   f"writes its own export), got {args.runs}")
    if args.scen and (args.start or args.goal):
        raise CliError(Exit.USAGE, "give either --scen or --start/--goal, not both")
    if not args.scen and not (args.start and args.goal):
        raise CliError(Exit.USAGE, "--batch needs --start and --goal (or --scen FILE)")
    if args.scen and (args.start_heading is not None or args.goal_heading is not None):
        raise CliError(Exit.USAGE, "--start-heading and --goal-heading go with --start and "
                                   "--goal, not with --scen")


def _seeds(args: argparse.Namespace) -> range:
    from bgtui.core.model.config import SEED_MAX

    base = 0 if args.seed is None else args.seed
    if 0 <= base <= SEED_MAX < base + args.runs - 1:
        raise CliError(Exit.USAGE, f"--seed {base} with --runs {args.runs} needs seeds up to "
                                   f"{base + args.runs - 1}, above the largest, {SEED_MAX}")
    return range(base, base + args.runs)


def _config(args: argparse.Namespace, seed: int):
    from bgtui.core.model.config import DEFAULT_ALGORITHM, ConfigError, PlanConfig

    algorithm = DEFAULT_ALGORITHM if args.algorithm is None else args.algorithm
    kmax, clearance = args.max_curvature, args.clearance
    if args.turn_radius is not None:
        if kmax is not None:
            raise CliError(Exit.USAGE, "give --max-curvature or --min-turn-radius, not both")
        if args.turn_radius <= 0:
            raise CliError(Exit.USAGE, f"--min-turn-radius must be a number > 0, got "
                                       f"{args.turn_radius!r}")
        kmax = 1.0 / args.turn_radius
    if args.robot_radius is not None:
        if clearance is not None:
            raise CliError(Exit.USAGE, "give --clearance or --robot-radius, not both")
        clearance = args.robot_radius
    try:
        return PlanConfig.for_algorithm(
            algorithm, seed=seed, population=args.population,
            generations=args.generations, crossover=args.crossover, mutation=args.mutation,
            penalty=args.penalty, control_points=args.control_points, samples=args.samples,
            curve=args.curve, max_curvature=kmax, clearance=clearance)
    except ConfigError as exc:
        message = str(exc)
        if args.robot_radius is not None:
            message = message.replace("--clearance", "--robot-radius")
        if args.turn_radius is not None and "--max-curvature" in message:
            message = (f"--min-turn-radius must be a number > 0, got {args.turn_radius!r}")
        raise CliError(Exit.USAGE, message)


def _load_map(path: str):
    from bgtui.core.model.grid import MapError
    from bgtui.io.maps import load_document

    try:
        doc = load_document(path)
    except MapError as exc:
        raise CliError(Exit.INPUT, str(exc))
    for note in doc.warnings:
        print(f"bgtui: warning: {note}", file=sys.stderr)
    return doc


def _problems(args: argparse.Namespace, doc) -> tuple[list, list[tuple[str, str]]]:
    """The queries to plan, each checked, and the input files (path, role) they came from."""
    from bgtui.core.model.grid import MapError
    from bgtui.core.model.problem import PlanError, Problem
    from bgtui.io.maps import load_scen

    grid = doc.grid
    roles = ["the map file"] + ["the map's image"] * (len(doc.sources) - 1)
    inputs = list(zip(doc.sources or (args.map,), roles))
    try:
        if args.scen:
            inputs.append((args.scen, "the scenario file"))
            queries = load_scen(args.scen)
            if not queries:
                raise CliError(Exit.INPUT, f"{args.scen}: no queries in the scenario file")
            problems = []
            for i, q in enumerate(queries, 1):
                if (q.width, q.height) != (grid.width, grid.height):
                    raise CliError(Exit.INPUT, f"{args.scen}: query {i} is for a "
                                   f"{q.width}x{q.height} map, {args.map} is "
                                   f"{grid.width}x{grid.height}")
                problems.append(Problem(grid, q.start, q.goal))
        else:
            heads = [None if h is None else math.radians(h)
                     for h in (args.start_heading, args.goal_heading)]
            problems = [Problem.parse(grid, args.start, args.goal, *heads)]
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
    return problems, inputs


def _stdout_open() -> bool:
    """False when there is no stdout at all (started with ``>&-``) or its descriptor is gone."""
    if sys.stdout is None:
        return False
    try:
        os.fstat(sys.stdout.fileno())
    except (AttributeError, ValueError):  # not a file (a test's capture): it can be written
        return True
    except OSError:
        return False
    return True


def physical_memory() -> int | None:
    """Bytes of RAM on this machine, or None where the platform does not say."""
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (AttributeError, ValueError, OSError):
        return None


def _check_memory(config, width: int, height: int, runs: int) -> None:
    """Refuse settings whose estimated peak memory exceeds this machine's RAM."""
    need = config.memory_estimate(width, height) + FIGURES_BYTES * runs
    have = physical_memory()
    if have is not None and need > have:
        raise CliError(Exit.USAGE, f"these settings need about {_gib(need)} of memory "
                                   f"(--algorithm {config.algorithm} --population "
                                   f"{config.population} --samples {config.samples} on a "
                                   f"{width}x{height} map), more than this machine's "
                                   f"{_gib(have)}; lower --population or --samples")


def _gib(n: int) -> str:
    return f"{n / 2**30:,.0f} GiB" if n >= 10 * 2**30 else f"{n / 2**30:.1f} GiB"


# -- planning and writing ---------------------------------------------------------------------
def _plan_one(prob, cfg, plan):
    from bgtui.core.engine import Planner
    from bgtui.core.model.problem import PlanError
    from bgtui.io import export, svg

    try:                # reachability and the robot's room are the engine's first phase
        result = Planner(prob, cfg).run_to_end()
    except PlanError as exc:
        raise CliError(Exit.QUERY, str(exc))
    try:
        export.write(result, str(plan.export.path))
    except OSError as exc:
        raise CliError(Exit.OUTPUT, f"{plan.export.path}: cannot write the export: "
                                    f"{exc.strerror or exc}")
    if plan.svgs:
        texts = (svg.plan_svg(result), svg.convergence_svg(result), svg.curvature_svg(result))
        for out, text in zip(plan.svgs, texts):
            try:
                svg.write_svg(text, str(out.path))
            except OSError as exc:
                raise CliError(Exit.OUTPUT, f"{out.path}: cannot write the SVG: "
                                            f"{exc.strerror or exc}")
    return result


def emit(record: dict[str, Any]) -> None:
    """One JSON line on stdout. A reader that went away raises BrokenPipeError (the CLI exits
    quietly); any other failure is an output error."""
    try:
        sys.stdout.write(json.dumps(record, allow_nan=False) + "\n")
        sys.stdout.flush()
    except BrokenPipeError:
        silence_stdout()
        raise
    except OSError as exc:
        silence_stdout()
        raise CliError(Exit.OUTPUT, f"stdout: cannot write the JSON lines: "
                                    f"{exc.strerror or exc}")


def silence_stdout() -> None:
    """Point stdout's file descriptor at the null device, so the data still buffered there
    cannot fail again when Python flushes it on exit (Python's own advice for SIGPIPE)."""
    try:
        fd = sys.stdout.fileno()
    except (AttributeError, OSError, ValueError):
        return
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, fd)
    finally:
        os.close(devnull)


def _finite(v: float) -> float | None:
    return v if math.isfinite(v) else None


def run_record(r) -> dict[str, Any]:
    g = r.problem.grid
    return {"start": g.number(*r.problem.start), "goal": g.number(*r.problem.goal),
            "algorithm": r.config.algorithm, "seed": r.config.seed, "feasible": r.feasible,
            "length": r.length, "lower_bound": _finite(r.lower_bound), "gap": _finite(r.gap),
            "max_curvature": _finite(r.max_curvature), "generation_found": r.generation_found,
            "time": r.timings.get("total", 0.0)}


def failure_reason(r) -> str:
    """Why a plan is not feasible: the collision certifier's reason, the curvature, or both."""
    reasons = []
    if not r.collision_free:
        reasons.append(r.certificate)
    if not r.curvature_ok:
        limit = r.config.curvature_limit(r.problem.grid.cell_size)
        reasons.append(f"max |curvature| {r.max_curvature:.4f} is over the limit {limit:g}")
    return "; ".join(reasons) or "not certified"


@dataclass(frozen=True)
class Figures:
    """What the --runs summary needs of one run (a result itself holds its whole history)."""

    length: float
    feasible: bool
    generation: int
    time: float
    gap: float
    lower_bound: float

    @classmethod
    def of(cls, r) -> "Figures":
        return cls(r.length, r.feasible, r.generation_found, r.timings.get("total", 0.0), r.gap,
                   r.lower_bound)


def run_statistics(runs: list[Figures]) -> dict[str, Any]:
    """Best, median, mean and standard deviation of length over runs, as GA papers report."""
    lengths = [r.length for r in runs]
    feas = [r.length for r in runs if r.feasible]
    out: dict[str, Any] = {
        "runs": len(runs),
        "feasible_rate": len(feas) / len(runs),
        "length_best": min(lengths), "length_median": statistics.median(lengths),
        "length_mean": statistics.fmean(lengths),
        "length_std": statistics.stdev(lengths) if len(lengths) > 1 else 0.0,
        "feasible_length_best": min(feas) if feas else None,
        "feasible_length_median": statistics.median(feas) if feas else None,
        "generations_median": statistics.median(r.generation for r in runs),
        "time_median": statistics.median(r.time for r in runs),
        "lower_bound": _finite(runs[0].lower_bound),
    }
    gaps = [r.gap for r in runs if math.isfinite(r.gap)]
    out["gap_median"] = statistics.median(gaps) if gaps else None
    return out


class Summary:
    """The human summary on stderr; silent with --quiet. File names and labels are printed
    literally (rich Text, never markup), one line per plan however narrow the terminal."""

    def __init__(self, quiet: bool) -> None:
        self.console = None
        if not quiet:
            from rich.console import Console

            self.console = Console(stderr=True, highlight=False)

    def _print(self, *parts: str | tuple[str, str]) -> None:
        from rich.text import Text

        assert self.console is not None
        self.console.print(Text.assemble(*parts), soft_wrap=True)

    def run(self, r, target: Path) -> None:
        if self.console is None:
            return
        g = r.problem.grid
        if r.feasible:
            verdict: tuple[str, str] = ("feasible", "green")
            why = r.certificate
        else:
            verdict, why = ("NOT feasible", "red"), failure_reason(r)
        gap = f", gap {r.gap * 100:.2f}% over {r.lower_bound:.2f}" if math.isfinite(r.gap) else ""
        self._print(
            f"{g.number(*r.problem.start)} -> {g.number(*r.problem.goal)} "
            f"[{r.config.algorithm}, seed {r.config.seed}]: ", verdict,
            f" ({why}); length {r.length:.4f}{gap}; max |curvature| {r.max_curvature:.4f}; "
            f"best at generation {r.generation_found}; "
            f"{r.timings.get('total', 0.0) * 1000:.0f} ms -> ",
            str(target))

    def stats(self, prob, s: dict[str, Any]) -> None:
        if self.console is None:
            return
        g = prob.grid
        self._print(
            f"{g.number(*prob.start)} -> {g.number(*prob.goal)} over {s['runs']} runs: "
            f"feasible {s['feasible_rate'] * 100:.0f}%, length best {s['length_best']:.4f} "
            f"median {s['length_median']:.4f} mean {s['length_mean']:.4f} "
            f"sd {s['length_std']:.4f}")
