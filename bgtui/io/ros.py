"""ROS map_server maps: a YAML file (read with PyYAML's safe loader) naming a PGM or PNG image.

The YAML (http://wiki.ros.org/map_server) is a mapping; unknown keys are ignored, a key given
twice is an error. ``image`` is relative to the YAML's directory; if nothing is there, the file
of the same base name beside the YAML is used (maps are often moved without editing the path),
with a warning naming it (map_server itself would fail).
``resolution`` becomes the cell size and ``origin[0:2]`` the origin; the yaw ``origin[2]`` is
ignored, as the map_server documentation says most of ROS does. ``negate`` defaults to 0 (YAML
1.1 booleans are accepted), ``occupied_thresh`` to 0.65 and ``free_thresh`` to 0.196 (what
map_saver writes), ``mode`` to ``trinary``. Numbers may be written as YAML 1.1 reads them or
in plain exponent form (``5e-2``, which PyYAML alone would read as a string).

How a pixel becomes a cell. map_server averages a pixel's colour channels into a shade on a
scale of ``0..maxval`` and publishes a value per cell:

* ``trinary`` (with any alpha averaged in) and ``scale``: the occupancy probability is
  ``p = (maxval - shade) / maxval`` (``shade / maxval`` with ``negate``); ``p >
  occupied_thresh`` is occupied (100), ``p < free_thresh`` is free (0), anything else is
  unknown (trinary) or a grade 1..99 (scale; a pixel that is not opaque is unknown);
* ``raw``: the value published is the shade itself on 0..255, no thresholds and no negate
  (0..100 an occupancy percentage, anything else unknown).

bgtui plans only through known-free space: a cell is FREE exactly when map_server would
publish 0 for it, and every other cell (occupied, unknown, or a grade above 0) is an obstacle.
"""

from __future__ import annotations

import functools
import json
import os
import re
from pathlib import Path
from typing import Any

import numpy as np

from bgtui.core.model.grid import Grid, MapError
from bgtui.io.atomic import atomic_write_all
from bgtui.io.document import MapDocument
from bgtui.io.images import Raster, read_image
from bgtui.io.reading import os_reason, read_bytes, read_text
from bgtui.io.values import FLOAT, is_finite

__all__ = ["MODES", "load_ros", "load_ros_document", "occupancy", "read_ros_yaml",
           "write_ros"]

MODES = ("trinary", "scale", "raw")
_PLAIN_YAML = re.compile(r"[A-Za-z0-9_./-]+")


def load_ros(yaml_path: str | os.PathLike[str]) -> Grid:
    """The grid of a ROS map_server map: the YAML at ``yaml_path`` and the image it names."""
    return load_ros_document(yaml_path).grid


def load_ros_document(yaml_path: str | os.PathLike[str]) -> MapDocument:
    """:func:`load_ros` as a document whose ``sources`` are the YAML and the image."""
    yaml_path = Path(yaml_path)
    text = read_text(yaml_path)  # errors reading a file name the file already
    try:
        settings = _settings(yaml_path, read_ros_yaml(text))
    except MapError as exc:
        raise MapError(f"{yaml_path}: {exc}") from None
    image = settings["image"]
    try:       # (the YAML named too: an image that is a folder did not say whose it was)
        data = read_bytes(image)
    except MapError as exc:
        raise MapError(f"{yaml_path}: its image {exc}") from None
    try:
        raster = read_image(data)
    except MapError as exc:
        raise MapError(f"{yaml_path}: its image {image}: {exc}") from None
    occupied = occupancy(raster, settings["mode"], settings["negate"],
                         settings["occupied_thresh"], settings["free_thresh"])
    origin = settings["origin"]
    try:
        grid = Grid(occupied[::-1], cell_size=settings["resolution"],
                    origin=(origin[0], origin[1]), name=yaml_path.stem)
    except MapError as exc:       # the resolution or origin the YAML gives: name the YAML
        raise MapError(f"{yaml_path}: {exc}") from None
    notes: tuple[str, ...] = ()
    named = yaml_path.parent / settings["image_named"]
    if image != named:                         # the fallback: said, not done silently
        notes += (f"{yaml_path}: image {settings['image_named']!r} is not at {named}; "
                  f"using {image}, the file of that name beside the YAML",)
    if len(origin) == 3 and origin[2] != 0:    # said, not done silently
        notes += (f"{yaml_path}: origin yaw {origin[2]:g} rad is ignored, as map_server's "
                  f"users mostly do: the map is not rotated, and its coordinates (@x,y, "
                  f"exports) are in the unrotated frame",)
    return MapDocument(grid, warnings=notes, sources=(str(yaml_path), str(image)), units="m")


def occupancy(raster: Raster, mode: str, negate: bool, occupied_thresh: float,
              free_thresh: float) -> np.ndarray:
    """Occupied pixels ``(H, W)``, first row = top: every pixel map_server would not publish as
    0 (free); see the module docstring."""
    colour = raster.colour.astype(np.int64)
    full = raster.channels * raster.maxval
    if mode == "raw":
        # published value round(mean * 255 / maxval) is 0 exactly when mean * 255 / maxval < 1/2
        return 2 * 255 * colour >= full
    num, den = colour, full
    if mode == "trinary" and raster.alpha is not None:
        num, den = colour + raster.alpha, full + raster.maxval
    p = num / den if negate else (den - num) / den
    free = (p < free_thresh) & ~(p > occupied_thresh)  # map_server tests "occupied" first
    if mode == "scale" and raster.alpha is not None:
        free &= raster.alpha == raster.maxval
    return ~free


def read_ros_yaml(text: str) -> dict[Any, Any]:
    """The mapping of a map_server YAML file; MapError naming the line for bad YAML."""
    import yaml

    try:
        data = yaml.load(text, Loader=_loader())  # noqa: S506 - a SafeLoader subclass
    except yaml.MarkedYAMLError as exc:
        raise MapError(_yaml_message(exc)) from None
    except yaml.YAMLError as exc:
        raise MapError(f"not valid YAML: {' '.join(str(exc).split())}") from None
    except RecursionError:
        raise MapError("not valid YAML: nested too deeply") from None
    if data is None:
        raise MapError("empty YAML: expected 'key: value' lines naming the image, "
                       "resolution and origin")
    if not isinstance(data, dict):
        raise MapError(f"expected 'key: value' lines (a YAML mapping), found "
                       f"{_yaml_kind(data)}")
    return data


@functools.cache
def _loader() -> type:
    """PyYAML's safe loader, refusing a key given twice (PyYAML keeps the last silently)."""
    import yaml

    class StrictSafeLoader(yaml.SafeLoader):
        def construct_mapping(self, node: Any, deep: bool = False) -> dict[Any, Any]:
            seen: set[Any] = set()
            for key_node, _ in node.value:
                key = self.construct_object(key_node, deep=deep)
                try:
                    duplicate = key in seen
                    seen.add(key)
                except TypeError:  # unhashable: the base class reports it
                    continue
                if duplicate:
                    raise MapError(f"line {key_node.start_mark.line + 1}: duplicate key "
                                   f"{key!r}")
            return super().construct_mapping(node, deep=deep)

    return StrictSafeLoader


_YAML_TOKENS = (("'<stream end>'", "the end of the file"), ("end of stream", "end of the file"),
                ("'<scalar>'", "a value"), ("<block end>", "the end of a mapping"))


def _yaml_message(exc: Any) -> str:
    """One line from a PyYAML error: where, what, and where the construct it was in began."""
    def at(mark: Any) -> str:
        return f"line {mark.line + 1}, column {mark.column + 1}"

    problem = " ".join(str(exc.problem or exc.context or "").split())
    for token, words in _YAML_TOKENS:
        problem = problem.replace(token, words)
    context = " ".join(str(exc.context or "").split())
    mark = exc.problem_mark or exc.context_mark
    if exc.problem and context and problem.startswith("but "):
        problem, context = f"{context}, {problem}", ""
    text = f"{at(mark)}: not valid YAML: {problem}" if mark else f"not valid YAML: {problem}"
    if exc.problem and context and exc.context_mark:
        text += f" ({context} that starts at {at(exc.context_mark)})"
    return text


def _yaml_kind(value: object) -> str:
    kinds = {list: "a list", str: "plain text", bool: "a boolean", int: "a number",
             float: "a number"}
    return kinds.get(type(value), f"a {type(value).__name__}")


def _settings(yaml_path: Path, meta: dict[Any, Any]) -> dict[str, Any]:
    """The values map_server reads from the YAML, checked; MapError naming the key."""
    out: dict[str, Any] = {"image": _image_path(yaml_path, meta), "image_named": meta["image"]}
    resolution = _number(meta, "resolution", None)
    if resolution <= 0:
        raise MapError(f"resolution must be positive, got {meta['resolution']!r}")
    out["resolution"] = resolution
    origin = meta.get("origin")
    if not isinstance(origin, list) or len(origin) not in (2, 3):
        raise MapError("origin must be a list [x, y, yaw] of numbers")
    out["origin"] = [_as_number(v, "origin must be a list [x, y, yaw] of numbers")
                     for v in origin]
    negate = meta.get("negate", 0)
    if isinstance(negate, bool):
        negate = int(negate)
    if not isinstance(negate, int) or negate not in (0, 1):
        raise MapError(f"negate must be 0 or 1, got {negate!r}")
    out["negate"] = bool(negate)
    for key, default in (("occupied_thresh", 0.65), ("free_thresh", 0.196)):
        value = _number(meta, key, default)
        if not 0.0 <= value <= 1.0:
            raise MapError(f"{key} must be between 0 and 1, got {meta[key]!r}")
        out[key] = value
    mode = meta.get("mode", "trinary")
    if mode not in MODES:
        raise MapError(f"mode must be one of {', '.join(MODES)}, got {mode!r}")
    out["mode"] = mode
    return out


def _image_path(yaml_path: Path, meta: dict[Any, Any]) -> Path:
    image = meta.get("image")
    if not isinstance(image, str) or not image.strip():
        raise MapError("'image' must name the map's image file")
    candidate = yaml_path.parent / image
    if os.path.lexists(candidate):  # a folder or device here is reported as what it is
        return candidate
    beside = yaml_path.parent / Path(image).name
    if Path(image).name and os.path.lexists(beside):
        return beside
    raise MapError(f"image {image!r} not found (looked for {candidate})")


def _as_number(value: object, message: str) -> float:
    """A finite number, also from exponent text like '5e-2' that PyYAML leaves a string."""
    if isinstance(value, str) and FLOAT.fullmatch(value.strip()):
        value = float(value)
    if not is_finite(value):
        raise MapError(message)
    return float(value)  # type: ignore[arg-type]


def _number(meta: dict[Any, Any], key: str, default: float | None) -> float:
    value = meta.get(key, default)
    if value is None:
        raise MapError(f"missing '{key}'")
    return _as_number(value, f"{key} must be a number, got {value!r}")


def write_ros(grid: Grid, yaml_path: str | os.PathLike[str]) -> None:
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
    try:                 # both or neither (one after the other left a new image, old YAML)
        atomic_write_all([(image, header + pixels.tobytes()), (yaml_path, text.encode())])
    except OSError as exc:
        raise MapError(f"{exc.filename}: cannot write: {os_reason(exc)}") from None
