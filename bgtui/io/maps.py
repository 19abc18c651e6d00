"""Map files of every supported format, behind one call: :func:`load_document`.

The formats live in their own modules, each with its full description:

* :mod:`bgtui.io.movingai` -- MovingAI ``.map`` grids and ``.scen`` scenarios;
* :mod:`bgtui.io.ros` -- ROS map_server ``.yaml`` naming a PGM or PNG image
  (:mod:`bgtui.io.images`);
* :mod:`bgtui.io.jsonmap` -- bgtui's own ``.json``, the one format that also stores a query.

Every reader returns a :class:`~bgtui.core.model.grid.Grid` (``occupied[row, col]``, row 0 at the
bottom) and reports any problem with the content as a one-line :class:`MapError`. The ``read_*``
functions take text or bytes and name the line at fault (``line 3: expected 'height N'``); the
``load_*`` functions take a path and put it in front (``maps/x.map: line 3: ...``). Files are
read through :mod:`bgtui.io.reading`: regular files only, at most 64 MiB, so a FIFO, a device
or a directory is a MapError too, as are bytes that are not UTF-8 and unknown extensions.

:func:`save_document` writes ``.json`` or ``.map`` atomically (see :mod:`bgtui.io.atomic`).
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Callable
from pathlib import Path
from typing import TypeVar

from bgtui.core.model.grid import Grid, MapError
from bgtui.io.atomic import atomic_write_text
from bgtui.io.document import MapDocument
from bgtui.io.images import read_pgm
from bgtui.io.jsonmap import JSON_FORMAT, read_json_document, read_json_map, write_json_map
from bgtui.io.movingai import (ScenQuery, read_movingai, read_movingai_terrain, read_scen,
                              write_movingai)
from bgtui.io.reading import os_reason, read_text, refuse_non_regular
from bgtui.io.ros import load_ros, load_ros_document, write_ros

__all__ = [
    "JSON_FORMAT",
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

PathLike = str | os.PathLike[str]
T = TypeVar("T")


def load_map(path: PathLike) -> Grid:
    """The grid of a ``.map``, ``.yaml``/``.yml`` or ``.json`` file."""
    return load_document(path).grid


def load_document(path: PathLike) -> MapDocument:
    """A map file of any supported format; start and goal are None unless the format has them.

    The document's ``warnings`` start with the path; its ``sources`` are the files it read.
    """
    ext = Path(path).suffix.lower()
    stem = Path(path).stem
    if ext == ".map":
        notes: list[str] = []
        grid, terrain = _in_file(path, read_movingai_terrain, read_text(path), stem, notes)
        return MapDocument(grid, warnings=tuple(f"{path}: {n}" for n in notes),
                           sources=(str(path),), terrain=terrain)
    if ext in (".yaml", ".yml"):
        return load_ros_document(path)
    if ext == ".json":
        doc = _in_file(path, read_json_document, read_text(path), stem)
        return dataclasses.replace(doc, sources=(str(path),))
    refuse_non_regular(path)
    raise MapError(f"{path}: unknown map format {ext or '(no extension)'!r} "
                   f"(bgtui reads .map, .yaml, .yml and .json)")


def _crlf(path: PathLike) -> bool:
    """Whether the regular file at ``path`` ends its first line with CRLF: a save that
    replaces it keeps its line ends (two edited cells of a MovingAI map rewrote all 1,050
    lines from CRLF to LF: a review)."""
    try:
        if not os.path.isfile(path):
            return False
        with open(path, "rb") as f:
            head = f.read(4096)
    except OSError:
        return False
    end = head.find(b"\n")
    return end > 0 and head[end - 1:end] == b"\r"


def save_document(doc: MapDocument, path: PathLike) -> None:
    """Write ``doc`` as ``.json`` (keeps start and goal) or ``.map`` (occupancy only), atomically.

    On any failure the temporary file is removed and an existing file at ``path`` is unchanged.
    """
    ext = Path(path).suffix.lower()
    if ext == ".json":
        text = write_json_map(doc.grid, doc.start, doc.goal, doc.start_heading,
                              doc.goal_heading, doc.units)
    elif ext == ".map":
        text = write_movingai(doc.grid, doc.terrain)
        if _crlf(path):        # as the file it replaces has them (MovingAI's own maps do)
            text = text.replace("\n", "\r\n")
    else:
        raise MapError(f"{path}: cannot save a map as {ext or '(no extension)'!r} "
                       f"(use .json or .map)")
    try:
        atomic_write_text(path, text)
    except OSError as exc:
        raise MapError(f"{path}: cannot write: {os_reason(exc)}") from None


def load_scen(path: PathLike) -> list[ScenQuery]:
    """The queries of a MovingAI ``.scen`` file."""
    return _in_file(path, read_scen, read_text(path))


def _in_file(path: PathLike, reader: Callable[..., T], *args: object) -> T:
    """``reader(*args)`` with any MapError prefixed by ``path``."""
    try:
        return reader(*args)
    except MapError as exc:
        raise MapError(f"{path}: {exc}") from None
