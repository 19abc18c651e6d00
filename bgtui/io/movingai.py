"""MovingAI grid benchmarks: maps (``.map``) and scenarios (``.scen``).

Maps (https://movingai.com/benchmarks/formats.html)::

    type octile
    height H
    width W
    map
    <H lines of W characters, the first line being the TOP row>

``.`` ``G`` ``S`` are free, ``@`` ``O`` ``T`` ``W`` are blocked (trees and water count as
obstacles: a wheeled robot can cross neither); any other character is an error. The four header
lines must come in this order. Text after the last row is ignored, because copies of the
benchmark often carry a citation there; but when the lines right after the last row look like
more map rows (W map characters each), the header most likely counts too few rows, and the
reader says so in a warning instead of dropping them silently. The format has no cell size or
origin, so a loaded map gets the Grid defaults. :func:`read_movingai_terrain` also gives the
letters, and :func:`write_movingai` given them writes each cell's own letter back where the
cell is still free or blocked as that letter says (a tree stays ``T``, swamp ``S``), and
``.`` or ``@`` where it was edited: a saved game map keeps its terrain.

Scenarios: a ``version N`` line, then one query per line with nine fields separated by tabs (or,
for hand-written files without tabs, by spaces)::

    bucket  map  width  height  start-x  start-y  goal-x  goal-y  optimal-length

``y`` counts from the top row of the map, so it becomes ``row = height - 1 - y``. Blank lines are
ignored.
"""

from __future__ import annotations

import dataclasses
import math
import re

import numpy as np

from bgtui.core.model.grid import Grid, MapError
from bgtui.io.document import Cell
from bgtui.io.values import FLOAT, INT

__all__ = ["ScenQuery", "read_movingai", "read_movingai_terrain", "read_scen", "write_movingai"]

_FREE = ".GS"
_BLOCKED = "@OTW"
_CHARS = frozenset(_FREE + _BLOCKED)
_LUT = np.zeros(256, dtype=bool)
_LUT[[ord(c) for c in _BLOCKED]] = True


@dataclasses.dataclass(frozen=True)
class ScenQuery:
    """One query of a MovingAI ``.scen`` file; ``start``/``goal`` are (col, row), row 0 = bottom."""

    bucket: int
    map: str
    width: int
    height: int
    start: Cell
    goal: Cell
    optimal: float


def _lines(text: str) -> list[str]:
    """Lines ended by LF, by CRs and an LF (CRLF; CRCRLF, which some converters write, as
    one line end), or by a lone CR (old Mac files: one line, 'expected type octile', though
    the file began with it)."""
    return _LINE_END.split(text)


_LINE_END = re.compile("\r*\n|\r")


def read_movingai(text: str, name: str = "", warnings: list[str] | None = None) -> Grid:
    """Parse a MovingAI grid map (see the module docstring); notes go to ``warnings``."""
    return read_movingai_terrain(text, name, warnings)[0]


def read_movingai_terrain(text: str, name: str = "", warnings: list[str] | None = None
                          ) -> tuple[Grid, np.ndarray]:
    """:func:`read_movingai`, and the map's letters as ASCII codes (uint8, row 0 at the bottom
    as in the grid), for :func:`write_movingai` to keep."""
    lines = _lines(text)
    if lines[-1] == "":
        lines.pop()  # the end of the last line, not an empty line

    def header(index: int, key: str, expected: str) -> str:
        words = lines[index].split() if index < len(lines) else []
        if len(words) != 2 or words[0] != key:
            raise MapError(f"line {index + 1}: expected '{expected}'")
        return words[1]

    if header(0, "type", "type octile") != "octile":
        raise MapError("line 1: expected 'type octile' (the only MovingAI map type)")
    height = _positive_int(header(1, "height", "height N"), "line 2: height")
    width = _positive_int(header(2, "width", "width N"), "line 3: width")
    if len(lines) < 4 or lines[3].strip() != "map":
        raise MapError("line 4: expected 'map'")
    # blanks after a row are no cells (editors leave them, and the header lines take them)
    rows = [row.rstrip(" \t") for row in lines[4: 4 + height]]
    if len(rows) < height:
        raise MapError(f"line {5 + len(rows)}: expected map row {len(rows) + 1} of {height}, "
                       f"found the end of the file")
    for i, row in enumerate(rows):
        number = 5 + i
        if len(row) != width:
            raise MapError(f"line {number}: row has {len(row)} cells, expected {width}")
        if not _CHARS.issuperset(row):
            col = next(j for j, ch in enumerate(row) if ch not in _CHARS)
            raise MapError(f"line {number}, column {col + 1}: unknown map character "
                           f"{row[col]!r} (free is . G S, blocked is @ O T W)")
    extra = 0
    for line in lines[4 + height:]:
        line = line.rstrip(" \t")
        if len(line) != width or not _CHARS.issuperset(line):
            break
        extra += 1
    if extra and warnings is not None:
        rows_word = "a map row follows" if extra == 1 else f"{extra} more map rows follow"
        used = "only the first row is used" if height == 1 else \
            f"only the first {height} rows are used"
        warnings.append(f"line {5 + height}: the header says height {height}, but "
                        f"{rows_word}; {used}")
    codes = np.frombuffer("".join(rows).encode("ascii"), dtype=np.uint8).reshape(height, width)
    terrain = codes[::-1].copy()
    terrain.flags.writeable = False
    return Grid(_LUT[codes][::-1], name=name), terrain


def write_movingai(grid: Grid, terrain: np.ndarray | None = None) -> str:
    """MovingAI text of ``grid``: '.' free, '@' blocked, or where ``terrain`` (the letters the
    map was read with, :func:`read_movingai_terrain`) agrees with the cell, its letter; cell
    size, origin and name are lost."""
    blocked = grid.occupied
    codes = np.where(blocked, np.uint8(ord("@")), np.uint8(ord(".")))
    if terrain is not None and terrain.shape == blocked.shape:
        codes = np.where(_LUT[terrain] == blocked, terrain, codes)
    body = "\n".join(row.tobytes().decode("ascii") for row in codes[::-1])
    return f"type octile\nheight {grid.height}\nwidth {grid.width}\nmap\n{body}\n"


def _positive_int(token: str, what: str) -> int:
    if not INT.fullmatch(token) or int(token) < 1:
        raise MapError(f"{what} must be a positive whole number, got {token!r}")
    return int(token)


def read_scen(text: str) -> list[ScenQuery]:
    """Parse a MovingAI scenario file (see the module docstring)."""
    queries: list[ScenQuery] = []
    seen_version = False
    for number, raw in enumerate(_lines(text), start=1):
        line = raw.strip()
        if not line:
            continue
        if not seen_version:
            words = line.split()
            if len(words) != 2 or words[0] != "version" or not FLOAT.fullmatch(words[1]):
                raise MapError(f"line {number}: expected 'version N'")
            seen_version = True
            continue
        fields = line.split("\t") if "\t" in line else line.split()
        fields = [f.strip() for f in fields]
        if len(fields) != 9:
            raise MapError(f"line {number}: expected 9 tab-separated fields, got {len(fields)}")
        bucket = _scen_int(fields[0], "bucket", number)
        width = _scen_int(fields[2], "width", number)
        height = _scen_int(fields[3], "height", number)
        if width < 1 or height < 1:
            raise MapError(f"line {number}: map size {width}x{height} must be at least 1x1")
        ends = []
        for what, xs, ys in (("start", fields[4], fields[5]), ("goal", fields[6], fields[7])):
            x, y = _scen_int(xs, f"{what} x", number), _scen_int(ys, f"{what} y", number)
            if not (0 <= x < width and 0 <= y < height):
                raise MapError(f"line {number}: {what} ({x}, {y}) is outside the "
                               f"{width}x{height} map")
            ends.append((x, height - 1 - y))
        if not FLOAT.fullmatch(fields[8]):
            raise MapError(f"line {number}: optimal length must be a number, got {fields[8]!r}")
        optimal = float(fields[8])
        if not math.isfinite(optimal):
            raise MapError(f"line {number}: optimal length must be finite, got {fields[8]!r}")
        if "\0" in fields[1]:             # no file has it in its name
            raise MapError(f"line {number}: the map name has a NUL character")
        if not fields[1]:                 # (it was read as the scenario's own folder)
            raise MapError(f"line {number}: the map name (the second field) is empty")
        queries.append(ScenQuery(bucket, fields[1], width, height, ends[0], ends[1], optimal))
    if not seen_version:
        raise MapError("line 1: expected 'version N'")
    return queries


def _scen_int(token: str, what: str, number: int) -> int:
    if not INT.fullmatch(token):
        raise MapError(f"line {number}: {what} must be a whole number, got {token!r}")
    return int(token)
