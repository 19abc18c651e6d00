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
#: each planner's revision, written into its exports: raised when the same settings and seed
#: would plan otherwise, so that --resume plans again what an older planner made (an export
#: without one is revision 1). bgtui 2: its GA's constraint weight grows by 1.25 a generation,
#: not 2 (2026-12-24). bgtui 3: a curvature limit the user gives is not capped at 1 / clearance,
#: nor is any limit when a heading is pinned (2026-12-25)
REVISIONS: dict[str, int] = {"paper": 1, "bgtui": 3}
assert REVISIONS.keys() == REGISTRY.keys()
#: the planners that can leave and arrive along a heading (the paper's one Bezier curve through
#: cell-centre control points has no point to pin to a heading's ray)
WITH_HEADINGS = frozenset({"bgtui"})


def check_headings(name: str, start_heading: float | None, goal_heading: float | None) -> None:
    """ConfigError if the query has a heading that planner ``name`` cannot keep."""
    if name in WITH_HEADINGS or (start_heading is None and goal_heading is None):
        return
    given = [w for w, h in (("--start-heading", start_heading),
                            ("--goal-heading", goal_heading)) if h is not None]
    raise ConfigError(f"{' and '.join(given)} {'needs' if len(given) == 1 else 'need'} "
                      f"--algorithm bgtui: the paper's GA cannot leave or arrive along a "
                      f"heading (its curve would ignore it)")


def lookup(name: str) -> Callable[[Context], Algorithm]:
    try:
        return REGISTRY[name]
    except KeyError:
        raise ConfigError(f"--algorithm must be one of {', '.join(ALGORITHMS)}, got {name!r}")
