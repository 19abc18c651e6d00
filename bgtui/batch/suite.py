"""What a batch plans: one query, or a suite of MovingAI scenarios, as a stream of tasks.

A suite is every query of one or more ``.scen`` files (``--scen`` given once or more, or a
folder of maps with their scenarios). Before the first plan the scenario files are parsed (a
few milliseconds per thousand queries: the total is needed for the progress bar) and the maps
they name are loaded, each once; each query is validated, named and checked against the
inputs and the other outputs only when its turn comes, so the first plan starts at once.

Seeds. A single query's runs use ``seed, seed + 1, ...`` as always. In a suite each run gets
its own seed derived from the batch seed, the run, the query's cells and which repeat of that
query it is (:func:`suite_seed`), so every query draws its own random numbers and a result
depends on nothing but the task itself: not on the worker count, the order of completion or
the other queries. The record's ``seed`` reproduces a run alone with ``--start``/``--goal``.

A scenario's map is the one its queries name, next to the scenario file (MovingAI's layout);
``bgtui --batch MAP --scen FILE`` plans FILE's queries on MAP instead, as before.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from bgtui.batch.work import Job
from bgtui.exits import CliError, Exit
from bgtui.printable import printable
from bgtui.io.outputs import Namer, Output, PlanFiles, plan_files, safe_stem

__all__ = ["MapEntry", "Suite", "Task", "finished_export", "suite_seed"]


def suite_seed(seed: int, run: int, start: int, goal: int, repeat: int) -> int:
    """The seed of run ``run`` (0-based) of the ``repeat``-th (1-based) occurrence of the
    query ``start -> goal`` in a suite planned with ``--seed seed``: the first four bytes of
    BLAKE2b of ``bgtui-seed/{seed}/{run}/{start}-{goal}/{repeat}``, big-endian (0..2^32-1)."""
    import hashlib  # a single query never needs it (and it costs a few ms to import)

    text = f"bgtui-seed/{seed}/{run}/{start}-{goal}/{repeat}".encode()
    return int.from_bytes(hashlib.blake2b(text, digest_size=4).digest(), "big")


@dataclass(frozen=True)
class MapEntry:
    path: str
    doc: Any  # MapDocument
    stem: str  # the exports' name stem and the summary's label


@dataclass(frozen=True)
class Task:
    """One run, as the batch's own process sees it: the job for a worker, the files it
    will write, and where it came from (for messages)."""

    index: int
    map_key: int
    problem: Any  # Problem (its grid stays in this process; workers get ``job``)
    job: Job
    files: PlanFiles
    where: str = ""  # "FILE.scen: query 12: " in messages, "" for a single query

    @property
    def cells(self) -> tuple[int, int]:
        g = self.problem.grid
        return g.number(*self.problem.start), g.number(*self.problem.goal)


@dataclass
class Suite:
    """The scenario files' queries and their maps; :meth:`tasks` streams the runs."""

    maps: dict[int, MapEntry]
    scens: list[tuple[str, list, list[int]]]  # (path, queries, map key of each query)
    runs: int
    inputs: list[tuple[str, str]] = field(default_factory=list)

    @property
    def total(self) -> int:
        return self.runs * sum(len(queries) for _, queries, _ in self.scens)

    def tasks(self, config_for, seed: int, out: str, svg: str | None,
              out_folder: bool, svg_folder: bool,
              turn_radius: float | None = None) -> Iterator[Task]:
        """Every run in order; ``config_for(seed)`` gives the settings of a seed (and
        ``turn_radius`` the --min-turn-radius they were given with, if any)."""
        from bgtui.core.model.problem import Problem

        namer = Namer()
        repeats: dict[tuple[int, int, int], int] = {}
        index = 0
        for path, queries, keys in self.scens:
            for number, (q, key) in enumerate(zip(queries, keys), 1):
                entry = self.maps[key]
                grid = entry.doc.grid
                problem = Problem(grid, q.start, q.goal)
                start, goal = grid.number(*q.start), grid.number(*q.goal)
                repeat = repeats[key, start, goal] = repeats.get((key, start, goal), 0) + 1
                for run in range(self.runs):
                    s = suite_seed(seed, run, start, goal, repeat)
                    cfg = config_for(s)
                    name = namer.name(entry.stem, start, goal, s)
                    export = Output(Path(out) / name, "the export") if out_folder else \
                        Output(Path(out), "--out")
                    yield Task(index, key, problem, Job(key, (q.start, q.goal), cfg,
                                                        svg is not None, entry.doc.units,
                                                        turn_radius),
                               plan_files(export, svg, svg_folder), f"{path}: query {number}: ")
                    index += 1


def load_suite(map_arg: str | None, scen_args: list[str], runs: int) -> Suite:
    """Parse the scenario files and load their maps (see the module docstring)."""
    from bgtui.core.model.grid import MapError
    from bgtui.io.maps import load_scen

    scen_paths = []
    folder_map = map_arg is not None and os.path.isdir(map_arg)
    for arg in ([map_arg] if folder_map else []) + list(scen_args):
        if os.path.isdir(arg):
            found = sorted(str(p) for p in Path(arg).iterdir() if p.suffix.lower() == ".scen")
            if not found:
                raise CliError(Exit.INPUT, f"{arg}: no .scen files in the folder")
            scen_paths += found
        else:
            scen_paths.append(arg)
    maps: dict[int, MapEntry] = {}
    by_path: dict[str, int] = {}
    inputs: list[tuple[str, str]] = []

    def map_key(path: str) -> int:
        real = os.path.realpath(path)
        if real not in by_path:
            by_path[real] = len(maps)
            doc = load_map(path)
            maps[by_path[real]] = MapEntry(path, doc, safe_stem(doc.grid.name or Path(path).stem))
            roles = ["the map file"] + ["the map's image"] * (len(doc.sources) - 1)
            inputs.extend(zip(doc.sources or (path,), roles))
        return by_path[real]

    fixed = None if map_arg is None or folder_map else map_key(map_arg)
    scens = []
    try:
        for path in scen_paths:
            inputs.append((path, "the scenario file"))
            queries = load_scen(path)
            if not queries:
                raise CliError(Exit.INPUT, f"{path}: no queries in the scenario file")
            keys = []
            for number, q in enumerate(queries, 1):
                try:
                    key = fixed if fixed is not None else map_key(
                        str(Path(path).parent / q.map))
                except CliError as exc:   # which query named it (a '..' read the folder)
                    raise CliError(exc.code, f"{path}: query {number}: {exc}") from None
                grid = maps[key].doc.grid
                if (q.width, q.height) != (grid.width, grid.height):
                    raise CliError(Exit.INPUT, f"{path}: query {number} is for a "
                                   f"{q.width}x{q.height} map, {maps[key].path} is "
                                   f"{grid.width}x{grid.height}")
                keys.append(key)
            scens.append((path, queries, keys))
    except MapError as exc:
        raise CliError(Exit.INPUT, str(exc))
    stems: dict[str, str] = {}
    for entry in maps.values():
        other = stems.setdefault(entry.stem, entry.path)
        if other != entry.path:
            raise CliError(Exit.OUTPUT, f"{other} and {entry.path} would both name their "
                                        f"exports {entry.stem}_...; plan them in separate "
                                        f"batches or rename one")
    return Suite(maps, scens, runs, inputs)


def load_map(path: str):
    """A map document (exit 3 if it cannot be read); its warnings go to stderr."""
    import sys

    from bgtui.core.model.grid import MapError
    from bgtui.io.maps import load_document

    try:
        doc = load_document(path)
    except MapError as exc:
        raise CliError(Exit.INPUT, str(exc))
    for note in doc.warnings:
        print(f"bgtui: warning: {printable(note)}", file=sys.stderr)
    return doc


# -- --resume -------------------------------------------------------------------------------
def finished_export(task: Task) -> dict[str, Any] | None:
    """The export document of ``task`` if a complete one with the same settings is there
    already (and its SVGs, when asked for): an export is written atomically, so one that
    parses is complete; one from other settings, another map (other walls, cell size or
    origin: an export's ``feasible`` certifies the curve against its own walls) or query
    (headings too), or a cancelled run does not count. Nor does one without the walls'
    digest, from before exports had it."""
    from bgtui.core.algorithms import REVISIONS
    from bgtui.core.model.grid import MapError
    from bgtui.io.atomic import target_kind
    from bgtui.io.export import map_name, occupancy_digest
    from bgtui.io.reading import read_text

    path = task.files.export.path
    # (an SVG may go to a device, /dev/null: written into, it is there as much as it can be)
    if not os.path.isfile(path) or not all(target_kind(o.path) in ("file", "device")
                                           for o in task.files.svgs):
        return None
    try:
        doc = json.loads(read_text(path))
    except (MapError, ValueError, RecursionError):   # (a file of 100,000 nested lists)
        return None
    if not _readable(doc):
        return None
    try:
        grid, problem = task.problem.grid, task.problem
        algorithm = task.job.config.algorithm
        same = (doc["format"] == "bgtui.path/1"
                and doc["planner"].get("algorithm") == algorithm
                # an older planner's plan is planned again (see algorithms.REVISIONS)
                and doc["planner"].get("revision", 1) == REVISIONS[algorithm]
                and _same_settings(doc["planner"]["parameters"], task.job.config)
                and not doc["planner"]["cancelled"]
                and (doc["map"]["name"], doc["map"]["width"], doc["map"]["height"],
                     doc["map"]["cell_size"], doc["map"]["origin"])
                == (map_name(grid), grid.width, grid.height, grid.cell_size, list(grid.origin))
                and doc["map"].get("occupancy_sha256") == occupancy_digest(grid)
                and doc["map"].get("units") == task.job.units
                and (doc["start"]["cell"], doc["goal"]["cell"]) == task.cells
                and (doc["start"].get("heading"), doc["goal"].get("heading"))
                == (problem.start_heading, problem.goal_heading)
                and _same_point(doc["start"], problem.start_xy, grid.origin)
                and _same_point(doc["goal"], problem.goal_xy, grid.origin)
                and isinstance(doc["length"], float) and "timings" in doc["planner"])
    except (KeyError, TypeError, ValueError, OverflowError):  # an x of 10**400
        return None
    if same and not _pictures_of(doc, task):
        return None
    return doc if same else None


def _pictures_of(doc: dict[str, Any], task: Task) -> bool:
    """Whether the SVGs asked for are the pictures of ``doc``'s plan: each names the plan it
    was drawn with. (They were only looked for: a run without --svg, or with other settings,
    planned again under the same names, left the pictures of another plan, which --resume
    then kept beside this export.) An SVG written to a device cannot be read back."""
    from bgtui.io.atomic import target_kind
    from bgtui.io.export import plan_digest
    from bgtui.io.svg import MARK_BYTES, mark_of

    if not task.files.svgs:
        return True
    try:
        digest = plan_digest(doc)
    except (KeyError, TypeError, AttributeError, ValueError):  # a hand edit: a NaN, a list
        return False
    for out in task.files.svgs:
        if target_kind(out.path) == "device":
            continue
        try:
            with open(out.path, "rb") as f:
                head = f.read(MARK_BYTES)
        except OSError:
            return False
        if mark_of(head) != digest:
            return False
    return True


def _readable(doc: Any) -> bool:
    """Whether an export holds what its report reads, of the types it has when bgtui writes
    it, and figures that agree: a hand-edited one without a gap, with a length of "x" or of
    NaN, ended the batch with an internal error, and one saying ``"feasible": "no"`` with a
    length below its lower bound was reported as a feasible best. Such an export is planned
    again."""
    def number(v: Any, none_ok: bool = False) -> bool:
        if v is None:
            return none_ok
        return isinstance(v, float) and math.isfinite(v)

    def integer(v: Any) -> bool:
        return isinstance(v, int) and not isinstance(v, bool)

    try:
        planner = doc["planner"]
        timings = planner["timings"]
        ok = (all(isinstance(doc[k], bool) for k in ("feasible", "collision_free",
                                                      "curvature_ok"))
              and number(doc["length"]) and number(doc["lower_bound"], True)
              and number(doc["gap"], True) and number(doc["max_curvature"], True)
              and isinstance(doc["certificate"], str)
              and integer(doc["start"]["cell"]) and integer(doc["goal"]["cell"])
              and isinstance(planner["algorithm"], str) and integer(planner["seed"])
              and integer(planner["generation_found"]) and isinstance(timings, dict)
              and number(timings.get("total", 0.0))
              and number(doc.get("curvature_limit"), True))
        if not ok:
            return False
        length, bound, gap = doc["length"], doc["lower_bound"], doc["gap"]
        if (length < 0 or timings.get("total", 0.0) < 0 or planner["generation_found"] < 0
                or (doc["max_curvature"] or 0.0) < 0 or (bound is not None and bound <= 0)):
            return False
        if doc["feasible"] and not (doc["collision_free"] and doc["curvature_ok"]):
            return False
        if gap is not None:
            # (a gap is written as 0 below 1e-9)
            if bound is None or not math.isclose(gap, length / bound - 1.0, rel_tol=1e-9,
                                                 abs_tol=1e-9):
                return False
            if doc["feasible"] and length < bound * (1.0 - 1e-9):   # shorter than possible
                return False
        return True
    except (KeyError, TypeError, AttributeError):
        return False


def _same_settings(saved: Any, config: Any) -> bool:
    """Whether an export's planner settings are ``config``, read as the planner reads them: a
    setting an older bgtui did not write has the value that reproduces what it did
    (``stall_generations`` 0), so such an export is not planned again for lacking it."""
    from bgtui.core.model.config import ConfigError, PlanConfig

    if saved == config.to_json():
        return True
    try:
        return PlanConfig.from_json(saved) == config
    except (ConfigError, TypeError, ValueError, OverflowError):  # 10**400 is not finite
        return False


def _same_point(end: dict[str, Any], xy, origin: tuple[float, float]) -> bool:
    return math.isclose(end["x"], float(xy[0]) + origin[0], abs_tol=1e-9) and \
        math.isclose(end["y"], float(xy[1]) + origin[1], abs_tol=1e-9)
