"""The ``bgtui.path/1`` JSON export of a plan.

Coordinates are workspace units in the map's frame: origin at the bottom-left corner of cell 0
plus the map's ``origin`` (0, 0 unless a ROS map says otherwise), x right, y up. Fields:

``format``      "bgtui.path/1"
``map``         {name, width, height, cell_size, origin}
``start/goal``  {cell, col, row, x, y}; ``cell`` = col + row * width (eq. 8 generalised)
``segments``    the Bezier pieces, each a list of [x, y] control points (degree = len - 1)
``control_points``  the points the algorithm chose (the paper's Fig. 3 circles)
``samples``     [{s, x, y, heading, curvature}] about a quarter cell apart in arc length;
                heading in radians, curvature signed (eq. 5), left turns positive
``length``, ``max_curvature``  of the exported curve (adaptive quadrature; refined maximum)
``feasible``    the exact certifier's verdict, and the curvature limit if one was set
``collision_free``, ``curvature_ok``, ``certificate``  the parts of that verdict
``lower_bound``, ``gap``  exact shortest free-space length and ``length / lower_bound - 1``
``metrics``     OMPL-style: length, smoothness, max_curvature, min/mean clearance, ...
``planner``     {algorithm, parameters, seed, generation_found, generations_run, cancelled,
                 history: [{generation, best, population_best, mean, feasible_share}],
                 timings: {ga, certify, measure, lower_bound} in seconds}

Non-finite numbers (an unreachable bound, the curvature at a cusp) are written as ``null``.
"""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np

from bgtui.core.model.result import PlanResult
from bgtui.io.atomic import atomic_write_text

FORMAT = "bgtui.path/1"


def _num(v: float) -> float | None:
    v = float(v)
    return v if math.isfinite(v) else None


def _xy(grid_origin: tuple[float, float], pts: np.ndarray) -> list[list[float]]:
    ox, oy = grid_origin
    return [[float(x) + ox, float(y) + oy] for x, y in np.asarray(pts, dtype=float)]


def _endpoint(result: PlanResult, cell: tuple[int, int]) -> dict[str, Any]:
    g = result.problem.grid
    x, y = g.center(*cell)
    return {"cell": g.number(*cell), "col": cell[0], "row": cell[1],
            "x": x + g.origin[0], "y": y + g.origin[1]}


def to_document(result: PlanResult) -> dict[str, Any]:
    g = result.problem.grid
    samples = result.samples()
    ox, oy = g.origin
    cfg = result.config
    return {
        "format": FORMAT,
        "map": {"name": g.name, "width": g.width, "height": g.height,
                "cell_size": g.cell_size, "origin": [ox, oy]},
        "start": _endpoint(result, result.problem.start),
        "goal": _endpoint(result, result.problem.goal),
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
        "lower_bound": _num(result.lower_bound),
        "gap": _num(result.gap),
        "metrics": metrics(result),
        "planner": {
            "algorithm": cfg.algorithm,
            "parameters": cfg.to_json(),
            "seed": cfg.seed,
            "generation_found": result.generation_found,
            "generations_run": result.generations_run,
            "cancelled": result.cancelled,
            "objective": result.objective,
            "sampled_hits": result.sampled_hits,
            "history": [row.to_json() for row in result.history],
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
        "time": result.timings.get("ga", 0.0),
    }


def dumps(result: PlanResult) -> str:
    """The export as text: indented, with every flat list or object (a point, a sample, a
    history row) on one line, so a 2,000-sample export stays readable and diffable."""
    return _format(to_document(result), 0) + "\n"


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
    return json.dumps(obj, allow_nan=False)


def write(result: PlanResult, path: str) -> None:
    """Write the export atomically (temp file in the same folder, then rename)."""
    atomic_write_text(path, dumps(result))
