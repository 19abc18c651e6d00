"""Map files: MovingAI ``.map``/``.scen``, ROS map_server ``.yaml`` + PGM, and bgtui ``.json``.

Every reader returns a :class:`~bgtui.core.model.grid.Grid` (``occupied[row, col]``, row 0 at the
bottom) and reports any problem with the content as a one-line :class:`MapError`. The ``read_*``
functions take text or bytes and name the line at fault (``line 3: expected 'height N'``); the
``load_*`` functions take a path and put it in front (``maps/x.map: line 3: ...``). Unreadable
files, directories, bytes that are not UTF-8 and unknown extensions are MapErrors as well.

MovingAI grid maps (``.map``, https://movingai.com/benchmarks/formats.html)::

    type octile
    height H
    width W
    map
    <H lines of W characters, the first line being the TOP row>

``.`` ``G`` ``S`` are free, ``@`` ``O`` ``T`` ``W`` are blocked (trees and water count as
obstacles: a wheeled robot can cross neither); any other character is an error. The four header
lines must come in this order. Text after the last row is ignored, because copies of the
benchmark often carry a citation there. The format has no cell size or origin, so a loaded map
gets the Grid defaults and :func:`write_movingai` keeps only the occupancy.

MovingAI scenarios (``.scen``): a ``version N`` line, then one query per line with nine fields
separated by tabs (or, for hand-written files without tabs, by spaces)::

    bucket  map  width  height  start-x  start-y  goal-x  goal-y  optimal-length

``y`` counts from the top row of the map, so it becomes ``row = height - 1 - y``. Blank lines are
ignored.

ROS map_server maps (``.yaml``, http://wiki.ros.org/map_server): a flat ``key: value`` YAML file
naming an image plus how to read it. Only that flat form is parsed (scalars, quoted strings, flow
lists like ``[-10.0, -10.0, 0.0]``, ``#`` comments); nested YAML is an error and unknown keys are
ignored. ``image`` is relative to the YAML's directory; if it is not there, the file of the same
base name beside the YAML is used (maps are often moved without editing the path). ``resolution``
becomes the cell size and ``origin[0:2]`` the origin; the yaw ``origin[2]`` is ignored, as the
map_server documentation says most of ROS does. ``negate`` defaults to 0, ``occupied_thresh`` to
0.65 and ``free_thresh`` to 0.196 (the values map_server's own map_saver writes). The image must be
a PGM, binary (P5, 8-bit, or 16-bit big-endian when maxval > 255) or ASCII (P2), with ``#``
comments allowed between header fields; the first image row is the TOP of the map. As in
map_server, a pixel ``v`` with maximum ``maxval`` has occupancy probability
``p = (maxval - v) / maxval`` (``p = v / maxval`` when ``negate`` is set); ``p > occupied_thresh``
is occupied, ``p < free_thresh`` is free and anything else is unknown. bgtui plans only through
known-free space, so unknown cells are OCCUPIED. map_server's ``scale`` and ``raw`` modes differ
from ``trinary`` only in how they grade the cells between the thresholds, which all become
occupied here; so all three modes use the threshold rule above.

bgtui JSON maps (``.json``), the one format that also stores a planning query::

    {"format": "bgtui.map/1", "name": str, "width": int, "height": int, "cell_size": float,
     "origin": [x, y], "rows": [str, ...], "start": [col, row] | null, "goal": [col, row] | null}

``rows`` are listed top row first, ``.`` free and ``@`` blocked. ``format``, ``width``,
``height`` and ``rows`` are required; a missing ``name`` is empty (the file stem when loaded from
a file), ``cell_size`` and ``origin`` default to the Grid defaults, ``start``/``goal`` to null.
Unknown keys are errors, so a typo is not silently dropped. :func:`write_json_map` is
deterministic (2-space indentation, fixed key order, one row per line, trailing newline, floats
written with ``repr`` so they read back exactly).

:func:`save_document` writes ``.json`` or ``.map`` atomically (see :mod:`bgtui.io.atomic`).
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import re
from collections.abc import Callable
from pathlib import Path
from typing import TypeVar

import numpy as np

from bgtui.core.model.grid import Grid, MapError
from bgtui.io.atomic import atomic_write_bytes, atomic_write_text

__all__ = [
    "MapDocument",
    "ScenQuery",
    "load_document",
    "load_map",
    "load_ros",
    "load_scen",
    "read_json_document",
    "read_json_map",
    "read_movingai",
    "read_pgm",
    "read_scen",
    "save_document",
    "write_json_map",
    "write_movingai",
    "write_ros",
]

Cell = tuple[int, int]
PathLike = str | os.PathLike[str]
T = TypeVar("T")

_INT = re.compile(r"[-+]?[0-9]{1,18}")
_FLOAT = re.compile(r"[-+]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][-+]?[0-9]+)?")


@dataclasses.dataclass(frozen=True)
class MapDocument:
    """A map with an optional planning query, as stored in a bgtui JSON map."""

    grid: Grid
    start: Cell | None = None
    goal: Cell | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "start", _check_cell(self.grid, self.start, "start"))
        object.__setattr__(self, "goal", _check_cell(self.grid, self.goal, "goal"))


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


# -- files ------------------------------------------------------------------------------------
def load_map(path: PathLike) -> Grid:
    """The grid of a ``.map``, ``.yaml``/``.yml`` or ``.json`` file."""
    return load_document(path).grid


def load_document(path: PathLike) -> MapDocument:
    """A map file of any supported format; start and goal are None unless the format has them."""
    ext = Path(path).suffix.lower()
    if ext == ".map":
        return MapDocument(_in_file(path, read_movingai, _read_text(path), Path(path).stem))
    if ext in (".yaml", ".yml"):
        return MapDocument(load_ros(path))
    if ext == ".json":
        return _in_file(path, read_json_document, _read_text(path), Path(path).stem)
    raise MapError(f"{path}: unknown map format {ext or '(no extension)'!r} "
                   f"(bgtui reads .map, .yaml, .yml and .json)")


def save_document(doc: MapDocument, path: PathLike) -> None:
    """Write ``doc`` as ``.json`` (keeps start and goal) or ``.map`` (occupancy only), atomically.

    On any failure the temporary file is removed and an existing file at ``path`` is unchanged.
    """
    ext = Path(path).suffix.lower()
    if ext == ".json":
        text = write_json_map(doc.grid, doc.start, doc.goal)
    elif ext == ".map":
        text = write_movingai(doc.grid)
    else:
        raise MapError(f"{path}: cannot save a map as {ext or '(no extension)'!r} "
                       f"(use .json or .map)")
    try:
        atomic_write_text(path, text)
    except OSError as exc:
        raise MapError(f"{path}: cannot write: {_os_reason(exc)}") from None


def load_scen(path: PathLike) -> list[ScenQuery]:
    """The queries of a MovingAI ``.scen`` file."""
    return _in_file(path, read_scen, _read_text(path))


def _read_bytes(path: PathLike) -> bytes:
    try:
        with open(path, "rb") as f:
            return f.read()
    except OSError as exc:
        raise MapError(f"{path}: cannot read: {_os_reason(exc)}") from None


def _read_text(path: PathLike) -> str:
    data = _read_bytes(path)
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise MapError(f"{path}: not a text file (byte {exc.start} is not UTF-8)") from None


def _os_reason(exc: OSError) -> str:
    if isinstance(exc, FileNotFoundError):
        return "no such file"
    if isinstance(exc, IsADirectoryError):
        return "it is a directory"
    if isinstance(exc, PermissionError):
        return "permission denied"
    return exc.strerror or str(exc)


def _in_file(path: PathLike, reader: Callable[..., T], *args: object) -> T:
    """``reader(*args)`` with any MapError prefixed by ``path``."""
    try:
        return reader(*args)
    except MapError as exc:
        raise MapError(f"{path}: {exc}") from None


# -- MovingAI .map ----------------------------------------------------------------------------
_MOVINGAI_FREE = ".GS"
_MOVINGAI_BLOCKED = "@OTW"
_MOVINGAI_CHARS = frozenset(_MOVINGAI_FREE + _MOVINGAI_BLOCKED)
_MOVINGAI_LUT = np.zeros(256, dtype=bool)
_MOVINGAI_LUT[[ord(c) for c in _MOVINGAI_BLOCKED]] = True


def read_movingai(text: str, name: str = "") -> Grid:
    """Parse a MovingAI grid map (see the module docstring)."""
    lines = [line.rstrip("\r") for line in text.split("\n")]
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
    rows = lines[4: 4 + height]
    if len(rows) < height:
        raise MapError(f"line {5 + len(rows)}: expected map row {len(rows) + 1} of {height}, "
                       f"found the end of the file")
    for i, row in enumerate(rows):
        number = 5 + i
        if len(row) != width:
            raise MapError(f"line {number}: row has {len(row)} cells, expected {width}")
        if not _MOVINGAI_CHARS.issuperset(row):
            col = next(j for j, ch in enumerate(row) if ch not in _MOVINGAI_CHARS)
            raise MapError(f"line {number}, column {col + 1}: unknown map character "
                           f"{row[col]!r} (free is . G S, blocked is @ O T W)")
    codes = np.frombuffer("".join(rows).encode("ascii"), dtype=np.uint8).reshape(height, width)
    return Grid(_MOVINGAI_LUT[codes][::-1], name=name)


def write_movingai(grid: Grid) -> str:
    """MovingAI text of ``grid`` ('.' free, '@' blocked); cell size, origin and name are lost."""
    body = "\n".join(grid.to_rows(free=".", blocked="@"))
    return f"type octile\nheight {grid.height}\nwidth {grid.width}\nmap\n{body}\n"


def _positive_int(token: str, what: str) -> int:
    if not _INT.fullmatch(token) or int(token) < 1:
        raise MapError(f"{what} must be a positive whole number, got {token!r}")
    return int(token)


# -- MovingAI .scen ---------------------------------------------------------------------------
def read_scen(text: str) -> list[ScenQuery]:
    """Parse a MovingAI scenario file (see the module docstring)."""
    queries: list[ScenQuery] = []
    seen_version = False
    for number, raw in enumerate(text.split("\n"), start=1):
        line = raw.strip()
        if not line:
            continue
        if not seen_version:
            words = line.split()
            if len(words) != 2 or words[0] != "version" or not _FLOAT.fullmatch(words[1]):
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
        if not _FLOAT.fullmatch(fields[8]):
            raise MapError(f"line {number}: optimal length must be a number, got {fields[8]!r}")
        optimal = float(fields[8])
        if not math.isfinite(optimal):
            raise MapError(f"line {number}: optimal length must be finite, got {fields[8]!r}")
        queries.append(ScenQuery(bucket, fields[1], width, height, ends[0], ends[1], optimal))
    if not seen_version:
        raise MapError("line 1: expected 'version N'")
    return queries


def _scen_int(token: str, what: str, number: int) -> int:
    if not _INT.fullmatch(token):
        raise MapError(f"line {number}: {what} must be a whole number, got {token!r}")
    return int(token)


# -- ROS map_server ---------------------------------------------------------------------------
_ROS_MODES = ("trinary", "scale", "raw")
_PLAIN_YAML = re.compile(r"[A-Za-z0-9_./-]+")


def load_ros(yaml_path: PathLike) -> Grid:
    """A ROS map_server map: the YAML at ``yaml_path`` and the PGM image it names."""
    yaml_path = Path(yaml_path)
    meta = _in_file(yaml_path, _parse_flat_yaml, _read_text(yaml_path))
    try:
        image = _image_path(yaml_path, meta)
        resolution = _yaml_number(meta, "resolution", None)
        if resolution <= 0:
            raise MapError(f"resolution must be positive, got {resolution!r}")
        origin = meta.get("origin")
        if (not isinstance(origin, list) or len(origin) not in (2, 3)
                or not all(_is_finite(v) for v in origin)):
            raise MapError("origin must be a list [x, y, yaw] of numbers")
        negate = meta.get("negate", 0)
        if not isinstance(negate, int) or negate not in (0, 1):
            raise MapError(f"negate must be 0 or 1, got {negate!r}")
        occupied_thresh = _yaml_number(meta, "occupied_thresh", 0.65)
        free_thresh = _yaml_number(meta, "free_thresh", 0.196)
        for key, value in (("occupied_thresh", occupied_thresh), ("free_thresh", free_thresh)):
            if not 0.0 <= value <= 1.0:
                raise MapError(f"{key} must be between 0 and 1, got {value!r}")
        mode = meta.get("mode", "trinary")
        if mode not in _ROS_MODES:
            raise MapError(f"mode must be one of {', '.join(_ROS_MODES)}, got {mode!r}")
    except MapError as exc:
        raise MapError(f"{yaml_path}: {exc}") from None
    pixels, maxval = _in_file(image, read_pgm, _read_bytes(image))
    value = pixels.astype(np.float64)
    p = value / maxval if negate else (maxval - value) / maxval
    free = (p < free_thresh) & ~(p > occupied_thresh)  # map_server tests "occupied" first
    return Grid(~free[::-1], cell_size=resolution, origin=(origin[0], origin[1]),
                name=yaml_path.stem)


def write_ros(grid: Grid, yaml_path: PathLike) -> None:
    """Write ``grid`` as ``<stem>.pgm`` (P5, free 254, occupied 0) plus the YAML that names it.

    The grid's name is not stored (a loaded ROS map is named after its YAML file).
    """
    yaml_path = Path(yaml_path)
    image = yaml_path.with_suffix(".pgm")
    header = f"P5\n{grid.width} {grid.height}\n255\n".encode("ascii")
    pixels = np.where(grid.occupied[::-1], 0, 254).astype(np.uint8)
    image_name = image.name if _PLAIN_YAML.fullmatch(image.name) else json.dumps(image.name)
    text = (f"image: {image_name}\n"
            f"mode: trinary\n"
            f"resolution: {grid.cell_size!r}\n"
            f"origin: [{grid.origin[0]!r}, {grid.origin[1]!r}, 0.0]\n"
            f"negate: 0\n"
            f"occupied_thresh: 0.65\n"
            f"free_thresh: 0.196\n")
    for path, write, data in ((image, atomic_write_bytes, header + pixels.tobytes()),
                              (yaml_path, atomic_write_text, text)):
        try:
            write(path, data)
        except OSError as exc:
            raise MapError(f"{path}: cannot write: {_os_reason(exc)}") from None


def _image_path(yaml_path: Path, meta: dict[str, object]) -> Path:
    image = meta.get("image")
    if not isinstance(image, str) or not image:
        raise MapError("'image' must name the map's image file")
    candidate = yaml_path.parent / image
    if candidate.is_file():
        return candidate
    beside = yaml_path.parent / Path(image).name
    if beside.is_file():
        return beside
    raise MapError(f"image {image!r} not found (looked for {candidate})")


def _is_finite(value: object) -> bool:
    """True for an int or float (not a bool) that is a finite float."""
    if not isinstance(value, (int, float)) or isinstance(value, bool):
        return False
    try:
        return math.isfinite(float(value))
    except OverflowError:
        return False


def _yaml_number(meta: dict[str, object], key: str, default: float | None) -> float:
    value = meta.get(key, default)
    if value is None:
        raise MapError(f"missing '{key}'")
    if not _is_finite(value):
        raise MapError(f"{key} must be a number, got {value!r}")
    return float(value)


def _parse_flat_yaml(text: str) -> dict[str, object]:
    """The ``key: value`` pairs of a flat YAML mapping (see the module docstring)."""
    result: dict[str, object] = {}
    for number, line in enumerate(text.split("\n"), start=1):
        stripped = line.strip()
        if not stripped or stripped.startswith("#"):
            continue
        if line[0] in " \t":
            raise MapError(f"line {number}: nested YAML is not supported (indented line)")
        match = re.fullmatch(r"([A-Za-z_][A-Za-z0-9_-]*)[ \t]*:(?:[ \t](.*))?", line.rstrip("\r"))
        if not match:
            raise MapError(f"line {number}: expected 'key: value'")
        key = match.group(1)
        if key in result:
            raise MapError(f"line {number}: duplicate key '{key}'")
        try:
            result[key] = _yaml_value(match.group(2) or "")
        except MapError as exc:
            raise MapError(f"line {number}: {key}: {exc}") from None
    return result


def _yaml_value(s: str) -> object:
    """A scalar or a flow list of scalars, followed by nothing but an optional comment."""
    i = _skip_blanks(s, 0)
    if i == len(s) or s[i] == "#":
        return None
    if s[i] == "{":
        raise MapError("nested YAML is not supported (flow mapping)")
    if s[i] == "[":
        items: list[object] = []
        i = _skip_blanks(s, i + 1)
        if s[i: i + 1] == "]":
            i += 1
        else:
            while True:
                item, i = _yaml_scalar(s, i, stop=",]")
                items.append(item)
                i = _skip_blanks(s, i)
                if i == len(s) or s[i] not in ",]":
                    raise MapError("unclosed list, expected ',' or ']'")
                i += 1
                if s[i - 1] == "]":
                    break
        value: object = items
    else:
        value, i = _yaml_scalar(s, i, stop="")
    i = _skip_blanks(s, i)
    if i < len(s) and s[i] != "#":
        raise MapError(f"unexpected text {s[i:].strip()!r}")
    return value


def _skip_blanks(s: str, i: int) -> int:
    while i < len(s) and s[i] in " \t\r":
        i += 1
    return i


def _yaml_scalar(s: str, i: int, stop: str) -> tuple[object, int]:
    """The scalar at ``s[i:]`` and the index after it; plain scalars end at ``stop`` or `` #``."""
    i = _skip_blanks(s, i)
    if s[i: i + 1] == "'":
        j = i + 1
        while True:
            j = s.find("'", j)
            if j < 0:
                raise MapError("unclosed single-quoted string")
            if s[j + 1: j + 2] != "'":
                return s[i + 1: j].replace("''", "'"), j + 1
            j += 2
    if s[i: i + 1] == '"':
        j = i + 1
        while j < len(s) and s[j] != '"':
            j += 2 if s[j] == "\\" else 1
        if j >= len(s):
            raise MapError("unclosed double-quoted string")
        try:
            return json.loads(s[i: j + 1]), j + 1
        except ValueError:
            raise MapError(f"bad double-quoted string {s[i: j + 1]}") from None
    j = i
    while j < len(s) and s[j] not in stop and not (s[j] == "#" and s[j - 1] in " \t"):
        j += 1
    token = s[i:j].rstrip()
    if not token:
        raise MapError("missing value")
    return _yaml_plain(token), j


def _yaml_plain(token: str) -> object:
    if _INT.fullmatch(token):
        return int(token)
    if _FLOAT.fullmatch(token):
        return float(token)
    lowered = token.lower()
    if lowered in ("true", "false"):
        return lowered == "true"
    if lowered in ("null", "~"):
        return None
    return token


_PGM_SPACE = b" \t\r\n\v\f"


def read_pgm(data: bytes) -> tuple[np.ndarray, int]:
    """Pixels ``(height, width)`` (first row = top of the image) and maxval of a P5 or P2 PGM."""
    magic = data[:2]
    if magic not in (b"P5", b"P2"):
        raise MapError("not a PGM image (expected 'P5' or 'P2'; bgtui reads PGM images only)")
    pos = 2
    fields = []
    for what in ("width", "height", "maxval"):
        if pos < len(data) and data[pos] not in _PGM_SPACE + b"#":
            raise MapError(f"bad PGM header before {what}")
        while True:  # whitespace and comment lines between header fields
            while pos < len(data) and data[pos] in _PGM_SPACE:
                pos += 1
            if data[pos: pos + 1] != b"#":
                break
            while pos < len(data) and data[pos] not in b"\r\n":
                pos += 1
        start = pos
        while pos < len(data) and 0x30 <= data[pos] <= 0x39:
            pos += 1
        if pos == start or pos - start > 9:
            raise MapError(f"bad PGM header: {what} is not a number")
        fields.append(int(data[start:pos]))
    width, height, maxval = fields
    if width < 1 or height < 1:
        raise MapError(f"bad PGM header: image size {width}x{height}")
    if not 1 <= maxval <= 65535:
        raise MapError(f"bad PGM header: maxval {maxval} is not in 1..65535")
    if pos >= len(data) or data[pos] not in _PGM_SPACE:
        raise MapError("bad PGM header: expected whitespace after maxval")
    count = width * height
    if magic == b"P5":
        dtype = np.dtype(">u2") if maxval > 255 else np.dtype(np.uint8)
        body = data[pos + 1:]
        if len(body) < count * dtype.itemsize:
            raise MapError(f"truncated PGM: {len(body)} bytes of pixel data, "
                           f"expected {count * dtype.itemsize}")
        pixels = np.frombuffer(body, dtype=dtype, count=count).astype(np.int64)
    else:
        tokens = re.sub(rb"#[^\r\n]*", b" ", data[pos:]).split()
        if len(tokens) < count:
            raise MapError(f"truncated PGM: {len(tokens)} pixel values, expected {count}")
        if not all(t.isdigit() and len(t) <= 9 for t in tokens[:count]):
            raise MapError("bad PGM: pixel values must be whole numbers")
        pixels = np.array([int(t) for t in tokens[:count]], dtype=np.int64)
    if int(pixels.max()) > maxval:
        raise MapError(f"bad PGM: pixel value {int(pixels.max())} exceeds maxval {maxval}")
    return pixels.reshape(height, width), maxval


# -- bgtui JSON map ---------------------------------------------------------------------------
JSON_FORMAT = "bgtui.map/1"
_JSON_KEYS = ("format", "name", "width", "height", "cell_size", "origin", "rows", "start", "goal")
_JSON_REQUIRED = ("format", "width", "height", "rows")


def read_json_map(text: str, name: str = "") -> Grid:
    """The grid of a bgtui JSON map; ``name`` is used when the file's own name is empty."""
    return read_json_document(text, name).grid


def read_json_document(text: str, name: str = "") -> MapDocument:
    """A bgtui JSON map with its start and goal (see the module docstring)."""
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise MapError(f"line {exc.lineno}: not valid JSON: {exc.msg}") from None
    except (ValueError, RecursionError):
        raise MapError("not valid JSON") from None
    if not isinstance(data, dict):
        raise MapError("a bgtui map must be a JSON object")
    unknown = sorted(set(data) - set(_JSON_KEYS))
    if unknown:
        raise MapError(f"unknown key {unknown[0]!r} in bgtui map")
    for key in _JSON_REQUIRED:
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
    if not (_is_finite(cell_size) and cell_size > 0):
        raise MapError(f"cell_size must be a positive number, got {cell_size!r}")
    origin = data.get("origin", list(Grid.origin))
    if not (isinstance(origin, list) and len(origin) == 2
            and all(_is_finite(v) for v in origin)):
        raise MapError(f"origin must be [x, y] with finite numbers, got {origin!r}")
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
    return MapDocument(grid, ends[0], ends[1])


def write_json_map(grid: Grid, start: Cell | None = None, goal: Cell | None = None) -> str:
    """The bgtui JSON text of ``grid`` and an optional query; deterministic, exact round trip."""
    start = _check_cell(grid, start, "start")
    goal = _check_cell(grid, goal, "goal")
    rows = ",\n".join(f"    {json.dumps(r)}" for r in grid.to_rows(free=".", blocked="@"))
    values = {
        "format": json.dumps(JSON_FORMAT),
        "name": json.dumps(grid.name),
        "width": str(grid.width),
        "height": str(grid.height),
        "cell_size": json.dumps(grid.cell_size),
        "origin": json.dumps(list(grid.origin)),
        "rows": f"[\n{rows}\n  ]",
        "start": json.dumps(None if start is None else list(start)),
        "goal": json.dumps(None if goal is None else list(goal)),
    }
    body = ",\n".join(f"  {json.dumps(key)}: {values[key]}" for key in _JSON_KEYS)
    return "{\n" + body + "\n}\n"


def _check_cell(grid: Grid, cell: Cell | None, what: str) -> Cell | None:
    """``cell`` as a (col, row) tuple of ints, or MapError if it is not a cell of ``grid``."""
    if cell is None:
        return None
    col, row = (int(v) for v in cell)
    if not grid.in_bounds(col, row):
        raise MapError(f"{what} ({col}, {row}) is outside the {grid.width}x{grid.height} map")
    return col, row
