"""What the app remembers between sessions, in small JSON files under the user's config folder.

``$XDG_CONFIG_HOME/bgtui/`` (``~/.config/bgtui/`` when the variable is unset or not absolute):

* ``config.json`` -- ``{"theme": "textual-light"}``: the theme chosen last (ctrl+p, Theme);
* ``queries.json`` -- the start and goal (and their headings, in degrees) last set on each map
  file whose format cannot hold them (a MovingAI ``.map``, a ROS ``.yaml``), keyed by the file's
  resolved path, with the map's size so a query is never put on a different map; the most
  recent :data:`QUERIES_KEPT`.

A start and goal are a query, not an edit of the map: on such a file setting them asks no save
question, and they are back the next time the file is opened. Files are written atomically
(:func:`bgtui.io.atomic.atomic_write_text`). Reading never fails: a missing file is empty, and a
file that is not what it should be is ignored with a one-line note the app shows the user, and
is never written over: the first write keeps it aside as ``<name>.bad`` (a half-edited file
of the user's is not lost).
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from bgtui.core.model.grid import MapError
from bgtui.io.atomic import ReadOnlyFileError, atomic_write_text
from bgtui.io.reading import read_text

QUERIES_KEPT = 200
Cell = tuple[int, int]


def config_dir() -> Path:
    base = os.environ.get("XDG_CONFIG_HOME", "")
    root = Path(base) if base and os.path.isabs(base) else Path.home() / ".config"
    return root / "bgtui"


#: the most a settings file may hold (they are a few kilobytes)
_MAX_BYTES = 16 * 1024 * 1024


def _read(name: str) -> tuple[dict[str, Any], str]:
    """The JSON object in ``name``, and a note for the user if the file was unusable (read
    as a regular file only: a FIFO there must not hang the app)."""
    path = config_dir() / name
    if not os.path.lexists(path):
        return {}, ""
    try:
        text = read_text(path, _MAX_BYTES)
    except MapError as exc:
        return {}, f"{exc}; using the defaults"
    try:
        data = json.loads(text)
    except ValueError:
        return {}, f"{path}: not valid JSON; using the defaults"
    if not isinstance(data, dict):
        return {}, f"{path}: not a JSON object; using the defaults"
    return data, ""


def _write(name: str, data: dict[str, Any]) -> str:
    """Write ``data`` to ``name`` atomically; a note for the user if that failed, or if an
    unusable file there was first kept aside (never written over: it may be the user's, half
    edited), else ''."""
    folder = config_dir()
    target = folder / name
    note = ""
    try:
        folder.mkdir(parents=True, exist_ok=True)
        if os.path.isfile(target) and _read(name)[1]:
            kept = _aside(target)
            note = f"{target} could not be used: kept as {kept.name}, and a new one written"
        atomic_write_text(target, json.dumps(data, indent=1, sort_keys=True) + "\n")
    except ReadOnlyFileError as exc:
        # made read-only on purpose, most likely: said once, not at every s or g (a review)
        if str(target) in _READ_ONLY:
            return ""
        _READ_ONLY.add(str(target))
        return f"{target}: not written: {exc.strerror} (said once)"
    except OSError as exc:
        return f"{target}: cannot write: {exc.strerror or exc}"
    return note


#: the settings files found read-only this session (see _write)
_READ_ONLY: set[str] = set()


def _aside(path: Path) -> Path:
    """Rename ``path`` to the first free ``<name>.bad``, ``<name>.bad.1``, ...; the new name."""
    for i in range(1000):
        kept = path.with_name(path.name + (".bad" if i == 0 else f".bad.{i}"))
        if not os.path.lexists(kept):
            os.rename(path, kept)
            return kept
    raise OSError(f"no free name to keep {path.name} under")


def load_theme() -> tuple[str | None, str]:
    """The remembered theme name (None if none), and a note if config.json was unusable."""
    data, note = _read("config.json")
    theme = data.get("theme")
    return (theme if isinstance(theme, str) else None), note


def save_theme(theme: str) -> str:
    data, _ = _read("config.json")
    if data.get("theme") == theme:
        return ""
    data["theme"] = theme
    return _write("config.json", data)


def _key(path: str | os.PathLike[str]) -> str:
    try:
        return str(Path(path).resolve())
    except (OSError, RuntimeError):
        return str(Path(path).absolute())


def _cell(value: Any) -> Cell | None:
    if (isinstance(value, list) and len(value) == 2
            and all(isinstance(v, int) and not isinstance(v, bool) for v in value)):
        return value[0], value[1]
    return None


def _degrees(value: Any) -> float | None:
    if isinstance(value, (int, float)) and not isinstance(value, bool) \
            and math.isfinite(value):
        return float(value)
    return None


@dataclass(frozen=True)
class Recalled:
    """A remembered query: cells, and headings in degrees (None where there is none)."""

    start: Cell | None
    goal: Cell | None
    start_heading: float | None = None
    goal_heading: float | None = None


@dataclass
class Queries:
    """The remembered queries (see the module docstring); ``note`` is '' or one line about
    a queries.json that could not be used."""

    entries: dict[str, dict[str, Any]] = field(default_factory=dict)
    note: str = ""

    @classmethod
    def load(cls) -> "Queries":
        data, note = _read("queries.json")
        return cls({k: v for k, v in data.items() if isinstance(v, dict)}, note)

    def recall(self, path: str | os.PathLike[str], size: tuple[int, int]) -> Recalled | None:
        """The query remembered for ``path``, if it was set on a map of ``size`` (a heading
        only with its end)."""
        entry = self.entries.get(_key(path))
        if entry is None or _cell(entry.get("size")) != size:
            return None
        start, goal = _cell(entry.get("start")), _cell(entry.get("goal"))
        return Recalled(start, goal,
                        _degrees(entry.get("start_heading")) if start else None,
                        _degrees(entry.get("goal_heading")) if goal else None)

    def remember(self, path: str | os.PathLike[str], size: tuple[int, int],
                 start: Cell | None, goal: Cell | None, start_heading: float | None = None,
                 goal_heading: float | None = None) -> str:
        """Keep this query for ``path`` (forget it when both ends are None); returns a note if
        the file could not be written, else ''."""
        key = _key(path)
        entry = {"size": list(size), "start": list(start) if start else None,
                 "goal": list(goal) if goal else None}
        for name, value, end in (("start_heading", start_heading, start),
                                 ("goal_heading", goal_heading, goal)):
            if value is not None and end is not None:
                entry[name] = float(value)
        if self.entries.get(key) == entry:
            return ""
        fresh = Queries.load()  # another bgtui may have written since: keep its queries too
        if not fresh.note:
            self.entries = {**fresh.entries, **{k: v for k, v in self.entries.items()
                                                 if k not in fresh.entries}}
        self.entries.pop(key, None)
        if start is not None or goal is not None:
            self.entries[key] = entry  # the most recent last
        while len(self.entries) > QUERIES_KEPT:
            self.entries.pop(next(iter(self.entries)))
        return _write("queries.json", self.entries)
