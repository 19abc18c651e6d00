"""bgtui's own JSON map (``.json``), the one format that also stores a planning query::

    {"format": "bgtui.map/1", "name": str, "width": int, "height": int, "cell_size": float,
     "origin": [x, y], "units": "m", "rows": [str, ...], "start": [col, row] | null,
     "goal": [col, row] | null, "start_heading": degrees | null, "goal_heading": degrees | null}

``rows`` are listed top row first, ``.`` free and ``@`` blocked. ``format``, ``width``,
``height`` and ``rows`` are required; a missing ``name`` is empty (the file stem when loaded from
a file), ``cell_size`` and ``origin`` default to the Grid defaults, ``start``/``goal`` and the
headings to null. A heading (degrees, map frame) needs its end: a ``start_heading`` without a
``start`` is an error. The writer writes a heading's key only when it has one, so a map without
headings is written as before. ``units`` is ``"m"`` for a map in metres (one saved from a ROS
map, so that it reopens in metres) and absent (or null) for map units; it is written only when
it is "m".
Unknown keys are errors, so a typo is not silently dropped. :func:`write_json_map` is
deterministic (2-space indentation, fixed key order, one row per line, trailing newline, floats
written with ``repr`` so they read back exactly).
"""

from __future__ import annotations

import dataclasses
import json

from bgtui.core.model.grid import Grid, MapError
from bgtui.io.document import UNITS, Cell, MapDocument, check_cell
from bgtui.io.values import is_finite, quoted

__all__ = ["JSON_FORMAT", "read_json_document", "read_json_map", "write_json_map"]

JSON_FORMAT = "bgtui.map/1"
_KEYS = ("format", "name", "width", "height", "cell_size", "origin", "units", "rows", "start",
         "goal", "start_heading", "goal_heading")
_REQUIRED = ("format", "width", "height", "rows")


class _Twice(Exception):
    def __init__(self, key: str) -> None:
        self.key = key


def _no_twice(pairs: list[tuple[str, object]]) -> dict[str, object]:
    """A JSON object whose keys are all different: json keeps the last of a key given twice,
    silently, where a map's second ``rows`` is a mistake to say (as unknown keys are)."""
    out: dict[str, object] = {}
    for key, value in pairs:
        if key in out:
            raise _Twice(key)
        out[key] = value
    return out


def read_json_map(text: str, name: str = "") -> Grid:
    """The grid of a bgtui JSON map; ``name`` is used when the file's own name is empty."""
    return read_json_document(text, name).grid


def read_json_document(text: str, name: str = "") -> MapDocument:
    """A bgtui JSON map with its start and goal (see the module docstring)."""
    try:
        data = json.loads(text, object_pairs_hook=_no_twice)
    except _Twice as twice:
        raise MapError(f"key {twice.key!r} is given twice in bgtui map") from None
    except json.JSONDecodeError as exc:
        raise MapError(f"line {exc.lineno}: not valid JSON: {exc.msg}") from None
    except (ValueError, RecursionError):
        raise MapError("not valid JSON") from None
    if not isinstance(data, dict):
        raise MapError("a bgtui map must be a JSON object")
    fmt = data.get("format")
    if isinstance(fmt, str) and fmt.startswith("bgtui.path/"):
        planned = data.get("map", {}).get("name") if isinstance(data.get("map"), dict) else None
        on = (f" (planned on the map {quoted(planned)})"
              if isinstance(planned, str) and planned else "")
        raise MapError(f"this is a bgtui path export ({quoted(fmt)}), not a map{on}: open the "
                       f"map it was planned on")
    unknown = sorted(set(data) - set(_KEYS))
    if unknown:
        raise MapError(f"unknown key {unknown[0]!r} in bgtui map")
    for key in _REQUIRED:
        if key not in data:
            raise MapError(f"missing key {key!r}")
    fmt = data["format"]
    if not isinstance(fmt, str) or not fmt.startswith("bgtui.map/"):
        raise MapError(f"not a bgtui map (format is {fmt!r}, expected {JSON_FORMAT!r})")
    if fmt != JSON_FORMAT:
        raise MapError(f"unsupported bgtui map version {fmt[len('bgtui.map/'):]!r} "
                       f"(this bgtui reads {JSON_FORMAT!r})")
    width, height = data["width"], data["height"]
    for key, value in (("width", width), ("height", height)):
        if not (isinstance(value, int) and not isinstance(value, bool) and value >= 1):
            raise MapError(f"{key} must be a positive whole number, got {value!r}")
    rows = data["rows"]
    if not isinstance(rows, list) or not all(isinstance(r, str) for r in rows):
        raise MapError("rows must be a list of strings")
    if len(rows) != height:
        raise MapError(f"rows has {len(rows)} rows, expected height {height}")
    for i, row in enumerate(rows):
        if len(row) != width:
            raise MapError(f"row {i + 1} has {len(row)} cells, expected width {width}")
        if not {".", "@"}.issuperset(row):
            col = next(j for j, ch in enumerate(row) if ch not in ".@")
            raise MapError(f"row {i + 1}, column {col + 1}: unknown map character {row[col]!r} "
                           f"(free is '.', blocked is '@')")
    file_name = data.get("name", "")
    if not isinstance(file_name, str):
        raise MapError(f"name must be a string, got {file_name!r}")
    cell_size = data.get("cell_size", Grid.cell_size)
    if not (is_finite(cell_size) and cell_size > 0):
        raise MapError(f"cell_size must be a positive number, got {cell_size!r}")
    origin = data.get("origin", list(Grid.origin))
    if not (isinstance(origin, list) and len(origin) == 2
            and all(is_finite(v) for v in origin)):
        raise MapError(f"origin must be [x, y] with finite numbers, got {origin!r}")
    units = data.get("units")
    if units not in UNITS:
        raise MapError(f"units must be \"m\" (metres) or absent (map units), got {units!r}")
    grid = dataclasses.replace(Grid.from_rows(rows, cell_size=cell_size, name=file_name or name),
                               origin=(origin[0], origin[1]))
    ends = []
    for key in ("start", "goal"):
        value = data.get(key)
        if value is not None and not (
                isinstance(value, list) and len(value) == 2
                and all(isinstance(v, int) and not isinstance(v, bool) for v in value)):
            raise MapError(f"{key} must be [col, row] or null, got {value!r}")
        ends.append(None if value is None else (value[0], value[1]))
    heads = []
    for key, end in (("start_heading", ends[0]), ("goal_heading", ends[1])):
        value = data.get(key)
        if value is not None and not is_finite(value):
            raise MapError(f"{key} must be a number of degrees or null, got {value!r}")
        if value is not None and end is None:
            raise MapError(f"{key} is given but {key.split('_')[0]} is null")
        heads.append(None if value is None else float(value))
    return MapDocument(grid, ends[0], ends[1], start_heading=heads[0], goal_heading=heads[1],
                       units=units)


def write_json_map(grid: Grid, start: Cell | None = None, goal: Cell | None = None,
                   start_heading: float | None = None, goal_heading: float | None = None,
                   units: str | None = None) -> str:
    """The bgtui JSON text of ``grid`` and an optional query; deterministic, exact round trip."""
    if units not in UNITS:
        raise MapError(f"units must be 'm' (metres) or None (map units), got {units!r}")
    start = check_cell(grid, start, "start")
    goal = check_cell(grid, goal, "goal")
    heads = {"start_heading": start_heading, "goal_heading": goal_heading}
    for key, end in (("start_heading", start), ("goal_heading", goal)):
        if heads[key] is not None and (end is None or not is_finite(heads[key])):
            raise MapError(f"{key} {heads[key]!r} needs a finite value and its "
                           f"{key.split('_')[0]}")
    rows = ",\n".join(f"    {json.dumps(r)}" for r in grid.to_rows(free=".", blocked="@"))
    values = {
        "format": json.dumps(JSON_FORMAT),
        "name": json.dumps(grid.name),
        "width": str(grid.width),
        "height": str(grid.height),
        "cell_size": json.dumps(grid.cell_size),
        "origin": json.dumps(list(grid.origin)),
        **({"units": json.dumps(units)} if units is not None else {}),
        "rows": f"[\n{rows}\n  ]",
        "start": json.dumps(None if start is None else list(start)),
        "goal": json.dumps(None if goal is None else list(goal)),
        **{key: json.dumps(float(v)) for key, v in heads.items() if v is not None},
    }
    body = ",\n".join(f"  {json.dumps(key)}: {values[key]}" for key in _KEYS if key in values)
    return "{\n" + body + "\n}\n"
