"""``bgtui --batch``: plan headless, export JSON (and SVG), report JSON Lines on stdout.

A single query (``--start``/``--goal``, with ``--runs`` seeds) is refused before its first plan
if anything about it can be refused, in this order, so a failure writes nothing: the arguments
and settings (exit 2), the map (3), the query (2 for a malformed cell, 4 for an impossible
one), the memory the settings would need (2), then every output path (5; see
:mod:`bgtui.io.outputs`).

A suite (``--scen``, several, or a folder of maps and scenarios: :mod:`bgtui.batch.suite`)
streams: the scenario files and maps are read and the output folders checked first, then each
query is validated, and its files checked, as its turn comes. An impossible query is that
query's result (a ``{"type": "impossible"}`` line saying why) and the batch goes on; it exits 4
at the end if any query was impossible. ``--strict`` refuses every query up front instead, as
a single query is refused, and stops at the first query the engine finds unreachable.

Runs are planned by :mod:`bgtui.batch.work` (this process, a process pool, or Dask); this
process writes each run's export (atomically), its SVGs, and only then its JSON line, in the
tasks' order, so an export named on stdout is complete and the output does not depend on the
worker count. An interrupted batch (Ctrl+C, SIGTERM, SIGHUP) stops its workers, prints the
summary of what it finished and exits 128 + the signal; ``--resume`` skips the runs whose
export is already there with the same settings. When stdout's reader goes away (``| head -1``)
the batch stops at once, quietly (exit 141); a full stdout is an output error (5).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import signal
import sys
from collections import deque
from pathlib import Path
from typing import Any

from bgtui.exits import CliError, Exit
from bgtui.io.atomic import temp_stem, temp_stem_of, write_target

RUNS_MAX = 100_000  # each run writes its own export; a million files is not a batch, it's a bug
WORKERS_MAX = 1024
FIGURES_BYTES = 200  # what one run keeps in memory for the --runs summary


def default_workers() -> int:
    """The cores this process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


def run(args: argparse.Namespace) -> int:
    """Plan every query of ``args`` (a parsed ``bgtui --batch`` command line)."""
    if args.runs is None:
        args.runs = 1
    _check_arguments(args)
    seed = 0 if args.seed is None else args.seed
    _config(args, seed)  # the settings are checked before any file is read
    is_suite = _is_suite(args)
    batch = _suite(args, seed) if is_suite else _single(args, seed)
    return _drive(args, batch, is_suite)


class _Batch:
    """The tasks of a batch and what it needs to run them."""

    def __init__(self, maps, stems, total, tasks, checker=None, folders=(), made=(),
                 refused: str | None = None) -> None:
        self.maps, self.stems, self.total, self.tasks = maps, stems, total, tasks
        self.checker, self.folders = checker, set(folders)
        self.made = list(made)     # the output folders this batch made (outermost first)
        self.refused = refused     # why a single query is impossible, found before planning


# -- before planning --------------------------------------------------------------------------
def _check_arguments(args: argparse.Namespace) -> None:
    if not args.map and not args.scen:
        raise CliError(Exit.USAGE, "--batch needs a MAP file (or --scen FILE, or a folder)")
    if not args.out:
        raise CliError(Exit.USAGE, "--batch needs --out FILE (or --out FOLDER/)")
    if args.svg == "":
        raise CliError(Exit.USAGE, "--svg needs a file name (or FOLDER/), got an empty one")
    for option, value in (("--out", args.out), ("--svg", args.svg)):
        if value == "-":     # (it wrote a file named '-', where most tools mean stdout)
            raise CliError(Exit.USAGE, f"{option} -: stdout carries the JSON lines, not the "
                                       f"files; give a file name (./- for one named '-')")
    if not 1 <= args.runs <= RUNS_MAX:
        raise CliError(Exit.USAGE, f"--runs must be an integer in 1..{RUNS_MAX} (each run "
                                   f"writes its own export), got {args.runs}")
    if args.workers is not None and not 1 <= args.workers <= WORKERS_MAX:
        raise CliError(Exit.USAGE, f"--workers must be an integer in 1..{WORKERS_MAX}, got "
                                   f"{args.workers}")
    if args.dask not in (None, "local") and args.workers is not None:
        raise CliError(Exit.USAGE, "--workers goes with --dask local; a scheduler at an "
                                   "address has its own workers")
    suite = bool(args.scen)
    if suite and (args.start or args.goal):
        raise CliError(Exit.USAGE, "give either --scen (or a folder) or --start/--goal, not "
                                   "both")
    if not _is_suite(args) and bool(args.start) != bool(args.goal):
        # (neither: the map's own start and goal, if it stores them: see _single)
        raise CliError(Exit.USAGE, "--batch needs --start and --goal (or --scen FILE)")
    if _is_suite(args) and (args.start_heading is not None or args.goal_heading is not None):
        # (a folder of maps too: its heading was dropped, silently)
        raise CliError(Exit.USAGE, "--start-heading and --goal-heading go with --start and "
                                   "--goal, not with --scen or a folder")
    from bgtui.core import algorithms
    from bgtui.core.model.config import DEFAULT_ALGORITHM, ConfigError

    try:
        algorithms.check_headings(args.algorithm or DEFAULT_ALGORITHM, args.start_heading,
                                  args.goal_heading)
    except ConfigError as exc:
        raise CliError(Exit.USAGE, str(exc))


def _is_suite(args: argparse.Namespace) -> bool:
    """--scen, or a folder of maps and scenarios as MAP (with --start/--goal a folder is a
    map that cannot be read)."""
    return bool(args.scen) or (os.path.isdir(args.map) and not (args.start or args.goal))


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
        if not math.isfinite(kmax):
            raise CliError(Exit.USAGE, f"--min-turn-radius {args.turn_radius!r} is too small: "
                                       f"its curvature limit, 1/R, is beyond a float")
    if args.robot_radius is not None:
        if clearance is not None:
            raise CliError(Exit.USAGE, "give --clearance or --robot-radius, not both")
        clearance = args.robot_radius
    try:
        return PlanConfig.for_algorithm(
            algorithm, seed=seed, population=args.population,
            generations=args.generations, stall_generations=args.stall_generations,
            crossover=args.crossover, mutation=args.mutation,
            penalty=args.penalty, control_points=args.control_points, samples=args.samples,
            curve=args.curve, max_curvature=kmax, clearance=clearance)
    except ConfigError as exc:
        message = str(exc)
        if args.robot_radius is not None:
            message = message.replace("--clearance", "--robot-radius")
        if args.turn_radius is not None and "--max-curvature" in message:
            message = (f"--min-turn-radius must be a number > 0, got {args.turn_radius!r}")
        raise CliError(Exit.USAGE, message)


def _single(args: argparse.Namespace, seed: int) -> _Batch:
    """One query over ``--runs`` seeds: everything checked before the first plan."""
    from bgtui.batch.suite import Task, load_map
    from bgtui.batch.work import Job
    from bgtui.core.model.config import SEED_MAX
    from bgtui.core.model.problem import PlanError, Problem, heading_radians
    from bgtui.io.outputs import OutputError, check, lay_out, safe_stem

    if 0 <= seed <= SEED_MAX < seed + args.runs - 1:
        raise CliError(Exit.USAGE, f"--seed {seed} with --runs {args.runs} needs seeds up to "
                                   f"{seed + args.runs - 1}, above the largest, {SEED_MAX}")
    configs = [_config(args, s) for s in range(seed, seed + args.runs)]
    if os.path.isdir(args.map):
        raise CliError(Exit.INPUT, f"{args.map}: is a folder; a folder of maps is planned "
                                   f"from its .scen files (bgtui --batch FOLDER --out FOLDER/, "
                                   f"without --start and --goal)")
    doc = load_map(args.map)
    grid = doc.grid
    start, goal = args.start, args.goal
    stored = (doc.start_heading, doc.goal_heading)
    if not (start and goal):        # the map's own query (a bgtui JSON map keeps one)
        if doc.start is None or doc.goal is None:
            missing = " and ".join(w for w, c in (("start", doc.start), ("goal", doc.goal))
                                   if c is None)
            raise CliError(Exit.USAGE, f"--batch needs --start and --goal (or --scen FILE): "
                                       f"{args.map} stores no {missing}")
        start, goal = (f"{c},{r}" for c, r in (doc.start, doc.goal))
    else:
        stored = (None, None)       # its headings belong to its own start and goal
    degrees = [h if h is not None else s
               for h, s in zip((args.start_heading, args.goal_heading), stored)]
    from_map = [w for w, h, s in zip(("start", "goal"), (args.start_heading, args.goal_heading),
                                     stored) if h is None and s is not None]
    if from_map:            # checked as the options' own are (see _check_arguments)
        from bgtui.core import algorithms
        from bgtui.core.model.config import DEFAULT_ALGORITHM, ConfigError

        try:
            algorithms.check_headings(args.algorithm or DEFAULT_ALGORITHM, *degrees)
        except ConfigError:
            raise CliError(Exit.USAGE, f"{args.map} stores a {' and a '.join(from_map)} "
                                       f"heading, which needs --algorithm bgtui: the paper's "
                                       f"GA cannot leave or arrive along a heading") from None
    heads = [None if h is None else heading_radians(h) for h in degrees]
    try:
        prob = Problem.parse(grid, start, goal, *heads, units=doc.units)
    except PlanError as exc:              # not a point of this map: a bad argument
        raise CliError(Exit.QUERY, str(exc))
    refused = None
    try:
        prob.validate()
    except PlanError as exc:
        # an impossible query is its runs' result, as in a suite and as when the engine
        # finds it (a robot too wide): an "impossible" line each, and exit 4; --strict
        # refuses it before anything is written
        if args.strict:
            raise CliError(Exit.QUERY, str(exc))
        refused = " ".join(str(exc).split())
    _check_memory(configs[0], [grid], args.runs, _workers(args, args.runs))
    stem = safe_stem(grid.name or Path(args.map).stem)
    cells = (grid.number(*prob.start), grid.number(*prob.goal))
    roles = ["the map file"] + ["the map's image"] * (len(doc.sources) - 1)
    try:
        layout = lay_out(args.out, args.svg, stem, [(*cells, c.seed) for c in configs])
        check(layout, list(zip(doc.sources or (args.map,), roles)), args.resume)
    except OutputError as exc:
        raise CliError(Exit.OUTPUT, str(exc))
    made = _open_outputs(layout)
    ends = (prob.start, prob.goal, prob.start_point, prob.goal_point, prob.start_heading,
            prob.goal_heading)
    tasks = [Task(i, 0, prob, Job(0, ends, cfg, args.svg is not None, doc.units,
                                  args.turn_radius), files)
             for i, (cfg, files) in enumerate(zip(configs, layout.plans))]
    folders = {Path(f).parent for task in tasks for f in _outputs(task)}
    return _Batch({0: grid}, {0: stem}, len(tasks), iter(tasks), folders=folders, made=made,
                  refused=refused)


def _suite(args: argparse.Namespace, seed: int) -> _Batch:
    """Scenario files: read and checked as a whole only where that is cheap (see the module
    docstring); each query is validated and its files checked when its turn comes."""
    from bgtui.batch.suite import load_suite
    from bgtui.core.model.problem import PlanError, Problem
    from bgtui.io.outputs import Checker, Layout, OutputError, check_folders, wants_folder

    suite = load_suite(args.map if args.map else None, list(args.scen or []), args.runs)
    grids = [e.doc.grid for e in suite.maps.values()]
    _check_memory(_config(args, seed), grids, suite.runs, _workers(args, suite.total))
    if args.strict:  # refuse-all: every query checked before the first plan
        for path, queries, keys in suite.scens:
            for number, (q, key) in enumerate(zip(queries, keys), 1):
                try:
                    Problem(suite.maps[key].doc.grid, q.start, q.goal).validate()
                except PlanError as exc:
                    raise CliError(Exit.QUERY, f"{path}: query {number}: {exc}")
    many = suite.total > 1
    out_folder = many or wants_folder(args.out)
    svg_folder = args.svg is not None and (many or wants_folder(args.svg))
    folders = [(Path(args.out), "--out")] if out_folder else []
    if svg_folder:
        folders.append((Path(args.svg), "--svg"))
    layout = Layout([], folders)
    try:
        check_folders(layout)
    except OutputError as exc:
        raise CliError(Exit.OUTPUT, str(exc))
    made = _open_outputs(layout)
    tasks = suite.tasks(lambda s: _config(args, s), seed, args.out, args.svg, out_folder,
                        svg_folder, args.turn_radius)
    return _Batch({k: e.doc.grid for k, e in suite.maps.items()},
                  {k: e.stem for k, e in suite.maps.items()}, suite.total, tasks,
                  Checker(suite.inputs, args.resume), [f for f, _ in folders], made)


def _open_outputs(layout) -> list[Path]:
    """stdout must be there, and the output folders are made: the last step before planning.
    Returns the folders made."""
    from bgtui.io.outputs import OutputError, create_folders

    if not _stdout_open():
        raise CliError(Exit.OUTPUT, "stdout is closed; --batch writes a JSON line there for "
                                    "each plan")
    try:
        return create_folders(layout)
    except OutputError as exc:
        raise CliError(Exit.OUTPUT, str(exc))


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


def _workers(args: argparse.Namespace, total: int) -> int:
    """Plans at once on this machine: 1 with a remote --dask scheduler or a single task."""
    if args.dask not in (None, "local"):
        return 1
    return max(1, min(args.workers or default_workers(), total))


def _check_memory(config, grids, runs: int, workers: int) -> None:
    """Refuse settings whose estimated peak memory exceeds this machine's RAM."""
    from bgtui.core.model.config import gib as _gib, physical_memory

    grid = max(grids, key=lambda g: config.memory_estimate(g.width, g.height))
    need = config.memory_estimate(grid.width, grid.height) * workers + FIGURES_BYTES * runs
    have = physical_memory()
    if have is not None and need > have:
        each = f" ({workers} plans at once)" if workers > 1 else ""
        raise CliError(Exit.USAGE, f"these settings need about {_gib(need)} of memory{each} "
                                   f"(--algorithm {config.algorithm} --population "
                                   f"{config.population} --samples {config.samples} on a "
                                   f"{grid.width}x{grid.height} map), more than this "
                                   f"machine's {_gib(have)}; lower --population or --samples")


# -- planning and writing ---------------------------------------------------------------------
def _drive(args: argparse.Namespace, batch: _Batch, is_suite: bool) -> int:
    from bgtui.batch.progress import Progress
    from bgtui.batch.writer import Writer
    from bgtui.signals import raise_if_received

    leftovers = _Leftovers() if args.resume else None
    writer = Writer(args, batch, is_suite)
    runner = None
    pending: deque = deque()
    ok = False
    try:
        # (inside: a signal while the pool starts still stops what has started of it)
        runner = _runner(args, batch)
        with Progress(writer.console, batch.total) as progress:
            writer.progress = progress
            # after each run written: a signal whose exception was lost (in a __del__ or a
            # GC callback, where Python only reports it) ends the batch here
            for task in batch.tasks:
                if leftovers is not None:
                    leftovers.remove(task)
                pending.append((task, _handle(args, batch, task, runner)))
                while len(pending) >= runner.window:
                    writer.finish(*pending.popleft())
                    raise_if_received()
            while pending:
                writer.finish(*pending.popleft())
                raise_if_received()
            raise_if_received()
        ok = True
    except BrokenPipeError:
        raise
    except BaseException as exc:
        from bgtui.signals import Terminated, received

        late = received()
        if late is not None and not isinstance(exc, (KeyboardInterrupt, Terminated)):
            # the signal's exception was lost (raised in a __del__ or a GC callback, which
            # Python only reports), and the batch failed of what it did to its helpers
            # (Dask's workers, killed by it): end as the signal would have
            exc = KeyboardInterrupt() if late == signal.SIGINT else Terminated(late)
        signalled = isinstance(exc, (KeyboardInterrupt, Terminated))
        if signalled:
            writer.recover()
        # (an error's own line follows the table: the table says only that it stopped)
        writer.close(interrupted=True, why="interrupted" if signalled else "stopped")
        if not signalled:
            # an error: the folders made for it hold nothing (--dask with a bad address, or
            # a plan refused); an interrupted batch keeps its folder for --resume
            _remove_empty(batch.made)
        if exc is not sys.exc_info()[1]:
            raise exc from None
        raise
    finally:
        if runner is not None:
            runner.close(abort=not ok)
    _remove_empty(batch.made)       # every query impossible: nothing went in them
    return writer.close(interrupted=False)


def _remove_empty(folders: list[Path]) -> None:
    """The output folders this batch made, innermost first, while they are empty."""
    for folder in reversed(folders):
        try:
            os.rmdir(folder)             # (only an empty one: nothing is lost)
        except OSError:
            break


def _handle(args: argparse.Namespace, batch: _Batch, task, runner):
    """What will give ``task``'s outcome: already known (an impossible query, or a run an
    earlier batch finished, with --resume), or a job given to the runner."""
    from bgtui.batch.suite import finished_export
    from bgtui.batch.work import Outcome
    from bgtui.core.model.problem import PlanError
    from bgtui.io.outputs import OutputError

    if batch.checker is not None:  # a suite: this task's files and query, now
        try:
            batch.checker.plan(task.files, batch.folders)
        except OutputError as exc:
            raise CliError(Exit.OUTPUT, str(exc))
        try:
            task.problem.validate()
        except PlanError as exc:
            outcome = Outcome(None, error=" ".join(str(exc).split()))
            return lambda: outcome
    if batch.refused is not None:
        outcome = Outcome(None, error=batch.refused)
        return lambda: outcome
    if args.resume:
        doc = finished_export(task)
        if doc is not None:
            return lambda: doc
    return runner.submit(task.job)


def _runner(args: argparse.Namespace, batch: _Batch):
    from bgtui.batch.work import DaskRunner, Inline, PoolRunner

    if args.dask is not None:
        return DaskRunner(batch.maps, args.dask, args.workers or default_workers())
    workers = _workers(args, batch.total)
    return PoolRunner(batch.maps, workers) if workers > 1 else Inline(batch.maps)


class _Leftovers:
    """--resume: the temporary files of exports and SVGs a killed batch was writing. A
    leftover is removed when the task that writes its file comes, and only then, and only
    one named as bgtui names it (:func:`~bgtui.io.atomic.temp_stem`): a file that merely
    looks like one (``.notes.json.bak.tmp``) is the user's, and was removed by the old
    pattern. It lies beside the file the write replaces -- a symbolic link's target, not the
    link -- so that folder is the one looked in, each folder once."""

    def __init__(self) -> None:
        self._index: dict[str, dict[str, list[str]]] = {}   # folder -> stem -> names

    def _stems(self, folder: Path) -> dict[str, list[str]]:
        key = os.path.abspath(folder)
        if key not in self._index:
            stems: dict[str, list[str]] = {}
            try:
                entries = list(os.scandir(folder))
            except OSError:
                entries = []
            for entry in entries:
                stem = temp_stem_of(entry.name)
                if stem is not None and entry.is_file(follow_symlinks=False):
                    stems.setdefault(stem, []).append(entry.name)
            self._index[key] = stems
        return self._index[key]

    def remove(self, task) -> None:
        for f in _outputs(task):
            target = write_target(f)
            for name in self._stems(target.parent).pop(temp_stem(target), []):
                try:
                    os.unlink(target.parent / name)
                except OSError:
                    pass


def _outputs(task) -> list[str]:
    """The files ``task`` writes: its export and its SVGs."""
    return [task.files.export.path, *(o.path for o in task.files.svgs)]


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
