"""The registry of planners: a name maps to an implementation; an unknown name is an error."""

from __future__ import annotations

from typing import Callable

from bgtui.core.context import Context
from bgtui.core.model.config import ALGORITHMS, ConfigError
from bgtui.core.records import Algorithm


def _paper(ctx: Context) -> Algorithm:
    from bgtui.core.algorithms.paper import PaperGA

    return PaperGA(ctx)


def _bgtui(ctx: Context) -> Algorithm:
    from bgtui.core.algorithms.smooth import SmoothGA

    return SmoothGA(ctx)


REGISTRY: dict[str, Callable[[Context], Algorithm]] = {"paper": _paper, "bgtui": _bgtui}
assert tuple(sorted(REGISTRY)) == tuple(sorted(ALGORITHMS))


def lookup(name: str) -> Callable[[Context], Algorithm]:
    try:
        return REGISTRY[name]
    except KeyError:
        raise ConfigError(f"--algorithm must be one of {', '.join(ALGORITHMS)}, got {name!r}")
