"""The shortest collision-free path between two points of a grid map: the yardstick and the seed.

A plan of length ``L`` is reported as ``gap = L / lower_bound - 1``, where the lower bound is
the length of a path no plan can beat, computed for the query actually asked:

* **clearance 0** -- exact: Polyanya (:mod:`bgtui.core.geometry.polyanya`) on the rectangle mesh
  of the free cells. Obstacles are closed squares, so a path may run along walls and graze
  corners but never cross a pinch (two occupied cells meeting only at a corner).
* **clearance R > 0, small maps** -- exact: the tangent graph of segments and radius-R arcs
  (:mod:`bgtui.core.geometry.tangent`), whose cost grows with the number of convex corners.
* **clearance R > 0, other maps** -- a relaxation that is still a true lower bound: Polyanya on
  the obstacles grown by a staircase inscribed in the robot's disk
  (:mod:`bgtui.core.geometry.inflate`), which gives the robot slightly more room than it has.

The result says which (``kind``, ``exact``), so an export can tell its reader. The *seed* of the
default planner is the shortest path around the obstacles grown by a square around the disk,
which keeps the clearance everywhere (:func:`conservative_path`).

Everything is in cell units; :func:`shortest_path` is the convenience for map units.
"""

from __future__ import annotations

import math
from collections.abc import Generator
from dataclasses import dataclass, replace

import numpy as np

from bgtui.core.geometry import inflate, polyanya, tangent
from bgtui.core.geometry.mesh import RectMesh, build_mesh_steps
from bgtui.core.geometry.workspace import Workspace
from bgtui.core.model.grid import Grid
from bgtui.core.steps import finish, relay

#: smaller clearances (cell units) are computed as clearance 0, a bound within O(clearance)
MIN_CLEARANCE = 1e-7
#: the exact tangent graph is used up to this many convex corners
EXACT_CORNERS = 1500

Point = tuple[float, float]


@dataclass(frozen=True)
class ShortestPath:
    """A shortest path: ``points`` are start, turning points and goal.

    Piece ``i`` joins ``points[i]`` to ``points[i + 1]``; ``arcs[i]`` is None for a straight piece
    or the centre of the circle of radius clearance it runs along (exact clearance only).
    """

    length: float
    points: tuple[Point, ...]
    arcs: tuple[Point | None, ...]
    kind: str  # how it was computed, for the record
    exact: bool  # the true shortest length for this query, not a relaxation
    #: a search paused at :data:`SEARCH_NODES` nodes, and weighted A* got there first: the
    #: bound proved on the way, at most ``length``, which is then the length of weighted
    #: A*'s near-shortest path (see :func:`_search_ladder`)
    proven: float | None = None

    @property
    def lower_bound(self) -> float:
        """The length no path of the query is shorter than."""
        return self.length if self.proven is None else self.proven

    def shifted(self, dx: float, dy: float) -> "ShortestPath":
        pts = tuple((x + dx, y + dy) for x, y in self.points)
        arcs = tuple(None if a is None else (a[0] + dx, a[1] + dy) for a in self.arcs)
        return ShortestPath(self.length, pts, arcs, self.kind, self.exact, self.proven)

    def scaled(self, factor: float) -> "ShortestPath":
        pts = tuple((x * factor, y * factor) for x, y in self.points)
        arcs = tuple(None if a is None else (a[0] * factor, a[1] * factor) for a in self.arcs)
        return ShortestPath(self.length * factor, pts, arcs, self.kind, self.exact,
                            None if self.proven is None else self.proven * factor)


#: nodes a Polyanya search expands before it tries for less (about a second): the shared
#: maps' far queries take up to 67,000 for a bound and 105,000 for a seed's path, a diagonal
#: across a 1000 x 1000 map of random single cells 2 million at 2 % clutter, and more than 40
#: million at 5 % (not done in 300 s)
SEARCH_NODES = 150_000
#: weighted A* (f = g + w h) for a path when the exact search reaches SEARCH_NODES: the
#: weights tried in turn, each for at most LADDER_NODES nodes; if none gets there, the exact
#: search goes on to its end. A search at a given weight either ends in a few thousand nodes or
#: runs away: across a 512 x 512 map of random cells, 1.01 ended in 865 nodes at 10 % clutter
#: and ran past 2 million at 20 %, 1.03 ended in 1,694 there and ran away at 30 %, where 1.1
#: ended in 2,300 (a path 4 % longer than the bound); the bigger the weight, the longer the
#: path (1.5: 15 %); in a maze scattered with cells every weight ran away. At 30-35 % clutter
#: only 1.3 got there, once in 17,284 nodes; 2.0 is the last resort before the exact search
#: goes on (which took 20 million nodes, 199 s, on a 256 x 256 map at 35 %)
PATH_WEIGHTS = (1.001, 1.01, 1.03, 1.1, 1.3, 2.0)
LADDER_NODES = 20_000


def _search_ladder(mesh: RectMesh, start: Point, goal: Point, kind: str, exact: bool
                   ) -> Generator[int, None, tuple[ShortestPath | None, float | None, str]]:
    """(path, bound, what the bound is). The shortest path and None, or if its search reaches
    :data:`SEARCH_NODES` nodes, a path of weighted A* at the first of :data:`PATH_WEIGHTS`
    that gets there (``exact`` then False, the kind saying how it was found) and the better of
    two bounds: the exact search's least f there, and the path's length over its weight. If no
    weight gets there, the exact search goes on to its end."""
    full = polyanya.search(mesh, start, goal, pause=SEARCH_NODES)
    quick = None
    try:          # closed here, even when this is (escape, Ctrl+C): each holds its open list
        found = yield from polyanya.until_pause(full)
        proven, what = None, ""
        if isinstance(found, polyanya.Unfinished):
            least = found.bound
            for weight in PATH_WEIGHTS:
                quick = polyanya.search(mesh, start, goal, weight=weight, pause=LADDER_NODES)
                found = yield from polyanya.until_pause(quick)
                quick.close()
                if not isinstance(found, polyanya.Unfinished):
                    break
            if isinstance(found, polyanya.Unfinished):
                found = yield from polyanya.until_pause(full)     # to its end, after all
            else:
                kind, exact = f"{kind}, by weighted A* (at most {weight - 1:.1%} longer)", False
                if found is not None:
                    over = found.length / weight * polyanya.ROUNDING
                    proven, what = (
                        (least, "the least f on its open list") if least >= over else
                        (over, f"then weighted A*'s path, at most {weight:g} times the "
                               f"shortest: its length over {weight:g}"))
    finally:
        full.close()
        if quick is not None:
            quick.close()
    if not isinstance(found, polyanya.AnyAnglePath):
        return None, None, ""
    return ShortestPath(found.length, found.points, (None,) * (len(found.points) - 1), kind,
                        exact), proven, what


def _path(mesh: RectMesh, start: Point, goal: Point, kind: str, exact: bool
          ) -> Generator[int, None, ShortestPath | None]:
    """A seed's guide: the shortest path, or a near one (see :func:`_search_ladder`)."""
    path, _, _ = yield from _search_ladder(mesh, start, goal, kind, exact)
    return path


def _bound_search(mesh: RectMesh, start: Point, goal: Point, kind: str, exact: bool
                  ) -> Generator[int, None, ShortestPath | None]:
    """Polyanya for a lower bound: the shortest path, or if its search reaches
    :data:`SEARCH_NODES` nodes and weighted A* gets there sooner, the bound proved on the way
    (``proven``, the kind saying so) with that near-shortest path for the seed to follow
    (:func:`_search_ladder`)."""
    path, proven, what = yield from _search_ladder(mesh, start, goal, kind, exact)
    if path is None or proven is None:
        return path
    nodes = f"{SEARCH_NODES:,} node{'s' if SEARCH_NODES != 1 else ''}"
    return replace(path, kind=f"a bound from the search for the {kind}, stopped after {nodes} "
                              f"({what})", proven=min(proven, path.length))


def lower_bound_path(ws: Workspace, start: Point, goal: Point, radius: float
                     ) -> Generator[int, None, ShortestPath | None]:
    """The bound's path for clearance ``radius`` (cell units); None if there is no path.
    Its ``lower_bound`` is the bound: its length, unless its search reached
    :data:`SEARCH_NODES` nodes and weighted A* got there first (see :func:`_bound_search`).

    A generator (yields now and then, for progress and cancelling); the path is its return
    value.
    """
    if radius < MIN_CLEARANCE:
        return (yield from _bound_search(ws.mesh(), start, goal, "exact shortest path", True))
    if ws.corner_count() <= EXACT_CORNERS:
        yield 0
        found = yield from tangent.shortest_clearance_steps(ws.occ, start, goal, radius,
                                                            ws.obstacles)
        if found is None:
            return None
        length, points, arcs = found
        return ShortestPath(length, tuple(points), tuple(arcs),
                            "exact shortest path keeping the clearance", True)
    lattice, mesh = yield from relay(ws.grown_steps("relaxed", radius), 0)
    return (yield from _bound_search(
        mesh, start, goal, f"shortest path around obstacles grown by a {lattice.kind}", False))


def conservative_path(ws: Workspace, start: Point, goal: Point, radius: float,
                      near: np.ndarray | None = None
                      ) -> Generator[int, None, ShortestPath | None]:
    """A shortest path around the obstacles grown by the square around the robot's disk: it
    keeps the clearance everywhere. None when that growth closes every route (the true clearance
    may still allow one: squares are fatter than disks).

    With ``near`` (a polyline: the lower bound's path) the search first keeps to a tube of
    :data:`TUBE` cells (and four radii) either side of it, the rest of the map walled off, so
    that its cost grows with the path, not with the map; only if no route keeps to the tube is
    the whole map searched. (A seed two cells long on a 2000 x 2000 grid of pillars grew the
    obstacles of all 4 million cells: 3.7 s.)"""
    if radius < MIN_CLEARANCE:
        return (yield from _path(ws.mesh(), start, goal, "exact shortest path", True))
    found_in = tube(ws.occ, np.asarray(near, dtype=float), TUBE + math.ceil(4.0 * radius)) \
        if near is not None else None
    if found_in is not None:      # (None too when the tube is the whole map: search it once)
        (c0, r0), window = found_in
        lattice = yield from relay(inflate.conservative_steps(window, radius), 0)
        yield 0
        mesh = yield from relay(build_mesh_steps(lattice.free, lattice.xs, lattice.ys), 0)
        found = yield from _path(mesh, (start[0] - c0, start[1] - r0),
                                 (goal[0] - c0, goal[1] - r0),
                                 f"shortest path around obstacles grown by a {lattice.kind}",
                                 False)
        if found is not None:
            return found.shifted(c0, r0)
    lattice, mesh = yield from relay(ws.grown_steps("conservative", radius), 0)
    return (yield from _path(mesh, start, goal,
                             f"shortest path around obstacles grown by a {lattice.kind}", False))


#: cells either side of the lower bound's path that a seed's search keeps to (see
#: :func:`conservative_path`)
TUBE = 16


def tube(occ: np.ndarray, points: np.ndarray, margin: int
         ) -> tuple[tuple[int, int], np.ndarray] | None:
    """The part of ``occ`` (rows from the bottom) around the polyline ``points`` (cell units):
    the box of the cells within ``margin`` cells (Chebyshev) of it, and in that box every cell
    further away marked occupied. Returns the box's first (column, row) and the window, or
    None when that is the whole map. Its arrays are the box's size, whatever the margin (a
    clearance of 6000 cells padded them by 24,000 cells each side: 4.6 s and 1.2 GB)."""
    h, w = occ.shape
    margin = min(margin, max(h, w))
    seg = np.diff(points, axis=0)
    steps = np.maximum(np.ceil(np.hypot(seg[:, 0], seg[:, 1]) / 0.5), 1).astype(np.int64)
    t = (np.arange(steps.sum()) - np.repeat(np.cumsum(steps) - steps, steps)) / np.repeat(
        steps, steps)
    pts = np.vstack([np.repeat(points[:-1], steps, axis=0) + t[:, None]
                     * np.repeat(seg, steps, axis=0), points[-1:]])
    cx = np.clip(np.floor(pts[:, 0]).astype(np.int64), 0, w - 1)
    cy = np.clip(np.floor(pts[:, 1]).astype(np.int64), 0, h - 1)
    c0, c1 = max(0, int(cx.min()) - margin), min(w, int(cx.max()) + margin + 1)
    r0, r1 = max(0, int(cy.min()) - margin), min(h, int(cy.max()) + margin + 1)
    # every cell within the margin of a sampled cell: a box painted per distinct cell of the
    # path (a few thousand slices; a summed-area table's cumulative sums down the rows took
    # 0.1 s on the warehouse's 1640 x 1006 box)
    if (r1 - r0, c1 - c0) == (h, w) and margin >= max(h, w):
        return None                  # every cell is within it
    near = np.zeros((r1 - r0, c1 - c0), dtype=bool)
    # consecutive samples are at most a cell apart: with a wide margin every k-th cell, its
    # box widened by k, covers at least the same (a clearance of 100 cells painted 3000
    # boxes of 433 x 433 cells, a second's work in one step)
    k = 1 if margin <= 32 else margin // 8
    keep = np.r_[True, (np.diff(cx) != 0) | (np.diff(cy) != 0)]
    rows, cols = cy[keep] - r0, cx[keep] - c0
    reach = margin + (k if k > 1 else 0)
    for r, c in zip(np.r_[rows[::k], rows[-1:]].tolist(), np.r_[cols[::k], cols[-1:]].tolist()):
        near[max(r - reach, 0):r + reach + 1, max(c - reach, 0):c + reach + 1] = True
    if near.all() and (r1 - r0, c1 - c0) == (h, w):
        return None
    return (c0, r0), occ[r0:r1, c0:c1] | ~near


def run(gen: Generator[int, None, ShortestPath | None]) -> ShortestPath | None:
    """Drive one of the generators above to its result."""
    return finish(gen)


def shortest_path(grid: Grid, start_xy: Point, goal_xy: Point,
                  clearance: float = 0.0) -> ShortestPath | None:
    """The lower bound's path in the grid's own units (local frame), or None."""
    cs = grid.cell_size
    values = (*start_xy, *goal_xy, clearance)
    if not all(math.isfinite(float(v)) for v in values):
        raise ValueError("start, goal and clearance must be finite")
    if clearance < 0:
        raise ValueError(f"clearance must be >= 0, got {clearance!r}")
    ws = Workspace(grid.occupied)
    s = (float(start_xy[0]) / cs, float(start_xy[1]) / cs)
    t = (float(goal_xy[0]) / cs, float(goal_xy[1]) / cs)
    path = run(lower_bound_path(ws, s, t, float(clearance) / cs))
    return None if path is None else path.scaled(cs)


def lower_bound(grid: Grid, start_xy: Point, goal_xy: Point, clearance: float = 0.0) -> float:
    """The lower bound of :func:`shortest_path` (its length, unless its search was cut short),
    ``inf`` when there is none."""
    path = shortest_path(grid, start_xy, goal_xy, clearance)
    return math.inf if path is None else path.lower_bound
