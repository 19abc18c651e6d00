"""The ``bgtui.path/1`` JSON export of a plan.

Coordinates are workspace units in the map's frame: origin at the bottom-left corner of cell 0
plus the map's ``origin`` (0, 0 unless a ROS map says otherwise), x right, y up. Fields:

``format``      "bgtui.path/1"
``map``         {name, width, height, cell_size, origin[, units], occupancy_sha256}; ``units``
                is "m" on a map in metres (a ROS map, or a JSON map saved from one) and absent
                in map units; the digest is of the occupied cells (one byte a cell, row 0
                first), so an export can be matched to the walls it was planned on
                (``--resume`` does)
``start/goal``  {cell, col, row, x, y[, heading]}; ``cell`` = col + row * width (eq. 8
                generalised); ``x, y`` the point itself; ``heading`` radians, if one was asked
``segments``    the Bezier pieces, each a list of [x, y] control points (degree = len - 1)
``control_points``  the points the algorithm chose (the paper's Fig. 3 circles)
``samples``     [{s, x, y, heading, curvature}] about a quarter cell apart in arc length;
                heading in radians, curvature signed (eq. 5), left turns positive
``length``, ``max_curvature``  of the exported curve (adaptive quadrature; refined maximum)
``feasible``    the exact certifiers' verdict: collision-free with the clearance, and within
                ``curvature_limit`` (1/unit; null: none) if one applies
``collision_free``, ``curvature_ok``, ``certificate``  the parts of that verdict, and its
                one-line reason
``curvature_limit_source``  where the limit comes from (the option, the one-cell default, or
                1 / clearance: the radius of the shortest path's arcs)
``lower_bound``, ``gap``  the shortest length any plan can have, for this query (with the
                clearance), and ``length / lower_bound - 1``
``lower_bound_kind``, ``lower_bound_exact``  how the bound was computed: exact, or a
                relaxation that gives the robot a little more room, or one proved by a
                search cut short at its budget of nodes: the least f of its open list, or
                weighted A*'s path length over its weight (still a true bound)
``metrics``     OMPL-style: length, smoothness, max_curvature, min/mean clearance, ...;
                the min clearance is the certifier's lower bound on the least distance, below
                it by at most its tolerance (a billionth of the map's extent)
``planner``     {algorithm, revision (raised when the planner would plan the same settings
                 otherwise), parameters, seed, generation_found, generations_run, cancelled,
                 history: [{generation, best, population_best, mean, feasible_share}]
                 (best: the best-ranked candidate's objective so far; ranked feasible first,
                 it can be above population_best, the least objective of the generation),
                 timings: seconds per phase (reach, lower bound, seed, GA, polish, certify,
                 measure) and their total}

Non-finite numbers (an unreachable bound, the curvature at a cusp) are written as ``null``.
"""

from __future__ import annotations

import hashlib
import json
import math
import re
from typing import Any

import numpy as np

from bgtui.core.algorithms import REVISIONS
from bgtui.core.model.grid import Grid
from bgtui.core.model.result import PlanResult
from bgtui.io.atomic import atomic_write_text

FORMAT = "bgtui.path/1"


def _num(v: float) -> float | None:
    v = float(v)
    return v if math.isfinite(v) else None


def _finite_values(row: dict[str, Any]) -> dict[str, Any]:
    """``row`` with its non-finite floats (an overflowing objective) as None."""
    return {k: None if isinstance(v, float) and not math.isfinite(v) else v
            for k, v in row.items()}


def _xy(grid_origin: tuple[float, float], pts: np.ndarray) -> list[list[float]]:
    ox, oy = grid_origin
    return [[float(x) + ox, float(y) + oy] for x, y in np.asarray(pts, dtype=float)]


def _endpoint(result: PlanResult, which: str) -> dict[str, Any]:
    prob = result.problem
    g = prob.grid
    cell = prob.start if which == "start" else prob.goal
    x, y = prob.start_xy if which == "start" else prob.goal_xy
    heading = prob.start_heading if which == "start" else prob.goal_heading
    out = {"cell": g.number(*cell), "col": cell[0], "row": cell[1],
           "x": float(x) + g.origin[0], "y": float(y) + g.origin[1]}
    if heading is not None:
        out["heading"] = float(heading)
    return out


def occupancy_digest(grid: Grid) -> str:
    """SHA-256 of the grid's occupied cells, one byte a cell, row 0 (the bottom) first."""
    import hashlib

    return hashlib.sha256(np.ascontiguousarray(grid.occupied, dtype=np.uint8).tobytes()
                          ).hexdigest()


def to_document(result: PlanResult, units: str | None = None) -> dict[str, Any]:
    """The export of ``result``; ``units`` "m" for a map in metres (a ROS map), written as
    the map's ``units`` (None: map units, and no key, as exports were before it)."""
    g = result.problem.grid
    samples = result.samples()
    ox, oy = g.origin
    cfg = result.config
    return {
        "format": FORMAT,
        "map": {"name": map_name(g), "width": g.width, "height": g.height,
                "cell_size": g.cell_size, "origin": [ox, oy],
                **({"units": units} if units is not None else {}),
                "occupancy_sha256": occupancy_digest(g)},
        "start": _endpoint(result, "start"),
        "goal": _endpoint(result, "goal"),
        "segments": [_xy(g.origin, seg) for seg in result.path.segments],
        "control_points": _xy(g.origin, result.control_points),
        "samples": [
            {"s": float(s), "x": float(x) + ox, "y": float(y) + oy, "heading": float(h),
             "curvature": _num(k)}
            for s, x, y, h, k in zip(samples["s"], samples["x"], samples["y"],
                                     samples["heading"], samples["curvature"])
        ],
        "length": result.length,
        "max_curvature": _num(result.max_curvature),
        "feasible": result.feasible,
        "collision_free": result.collision_free,
        "curvature_ok": result.curvature_ok,
        "certificate": result.certificate,
        "curvature_limit": _num(result.curvature_limit) if result.curvature_limit else None,
        "curvature_limit_source": result.curvature_limit_source,
        "lower_bound": _num(result.lower_bound),
        "lower_bound_kind": result.lower_bound_kind,
        "lower_bound_exact": result.lower_bound_exact,
        "gap": _num(result.gap),
        "metrics": metrics(result),
        "planner": {
            "algorithm": cfg.algorithm,
            "revision": REVISIONS[cfg.algorithm],
            "parameters": cfg.to_json(),
            "seed": cfg.seed,
            "generation_found": result.generation_found,
            "generations_run": result.generations_run,
            "cancelled": result.cancelled,
            "objective": _num(result.objective),
            "sampled_hits": result.sampled_hits,
            "history": [_finite_values(row.to_json()) for row in result.history],
            "timings": dict(result.timings),
        },
    }


def metrics(result: PlanResult) -> dict[str, Any]:
    """Per-run metrics, named like OMPL's benchmark properties where they match."""
    return {
        "length": result.length,
        "smoothness": result.smoothness,
        "max_curvature": _num(result.max_curvature),
        "clearance": _num(result.min_clearance),
        "mean_clearance": _num(result.mean_clearance),
        "feasible": result.feasible,
        "lower_bound": _num(result.lower_bound),
        "gap": _num(result.gap),
        "generations": result.generation_found,
        "seed": result.config.seed,
        "time": result.timings.get("total", 0.0),
    }


def dumps(result: PlanResult, units: str | None = None) -> str:
    """The export as text: indented, with every flat list or object (a point, a sample, a
    history row) on one line, so a 2,000-sample export stays readable and diffable."""
    return document_text(to_document(result, units))


def document_text(doc: dict[str, Any]) -> str:
    """:func:`dumps` of a document :func:`to_document` made."""
    return _format(doc, 0) + "\n"


#: one encoder for every flat value (``json.dumps`` with an option builds a new one per call,
#: which was most of the time of a 2,000-piece export)
_FLAT = json.JSONEncoder(allow_nan=False).encode


def _format(obj: Any, level: int) -> str:
    flat = lambda v: not isinstance(v, (dict, list))  # noqa: E731
    if isinstance(obj, dict) and obj and not all(flat(v) for v in obj.values()):
        pad = "  " * (level + 1)
        items = [f"{pad}{json.dumps(k)}: {_format(v, level + 1)}" for k, v in obj.items()]
        return "{\n" + ",\n".join(items) + "\n" + "  " * level + "}"
    if isinstance(obj, list) and obj and not all(flat(v) for v in obj):
        pad = "  " * (level + 1)
        items = [pad + _format(v, level + 1) for v in obj]
        return "[\n" + ",\n".join(items) + "\n" + "  " * level + "]"
    return _FLAT(obj)


def plan_digest(doc: dict[str, Any]) -> str:
    """SHA-256 of an export document but for what measures time (``planner.timings`` and
    ``metrics.time``, which alone differ from run to run of the same plan): the plan an SVG
    drawn with it names, so that ``--resume`` can tell the pictures of this plan from those
    of another written under the same names: the same for the document :func:`to_document`
    makes as for that document written and read back. ValueError for a document no export
    holds (a NaN)."""
    planner = {k: v for k, v in doc["planner"].items() if k != "timings"}
    metrics = {k: v for k, v in doc["metrics"].items() if k != "time"}
    text = json.dumps(dict(doc, planner=planner, metrics=metrics), sort_keys=True,
                      allow_nan=False)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


_SURROGATES = re.compile("[\ud800-\udfff]")


def map_name(grid: Grid) -> str:
    """The map's name as an export holds it: valid Unicode, a lone surrogate (how Python
    reads a byte of a file name that is not UTF-8) as U+FFFD (a review: a map named
    ``n\\udce9`` in an export, which jq and node read as U+FFFD and Python could not
    encode). ``--resume`` compares an export's name with this."""
    return _SURROGATES.sub("\ufffd", grid.name)


def write(result: PlanResult, path: str, units: str | None = None) -> None:
    """Write the export atomically (temp file in the same folder, then rename)."""
    atomic_write_text(path, dumps(result, units))
