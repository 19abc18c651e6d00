"""Where the bundled maps live: installed as the ``bgtui.maps`` package data, or ``maps/`` of
a source checkout."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

_CHECKOUT = Path(__file__).resolve().parents[2] / "maps"


def maps_dir() -> Path:
    try:
        found = Path(str(resources.files("bgtui.maps")))
        if found.is_dir():
            return found
    except ModuleNotFoundError:
        pass
    return _CHECKOUT


def path_of(name: str) -> Path:
    return maps_dir() / name
