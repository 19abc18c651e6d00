"""Where the bundled maps live: installed as the ``bgtui.maps`` package data, or ``maps/`` of
a source checkout."""

from __future__ import annotations

from importlib.util import find_spec
from pathlib import Path

_CHECKOUT = Path(__file__).resolve().parents[2] / "maps"


def maps_dir() -> Path:
    """The folder of bundled maps. ``bgtui.maps`` is a data-only (namespace) package, so its
    folder is found through the import system's search locations rather than a module file."""
    try:
        spec = find_spec("bgtui.maps")
    except ModuleNotFoundError:
        spec = None
    for location in (spec.submodule_search_locations or []) if spec else []:
        found = Path(location)
        if (found / "paper_fig2.map").is_file():
            return found
    return _CHECKOUT


def path_of(name: str) -> Path:
    return maps_dir() / name
