"""Exact any-angle shortest paths on a rectangle mesh: Polyanya (Cui, Harabor, Grastien, 2017).

A search node is an interval ``[xa, xb]`` of a horizontal mesh edge (the only edges a path can
cross, see :mod:`bgtui.core.geometry.mesh`) together with a *root*: the last turning point of a
path (the start, or a mesh vertex where the path bends around an obstacle) from which every
point of the interval is visible. ``g`` is the length of the path to the root and the node's
``f`` adds the exact distance from the root through the interval to the goal (reflecting the goal
across the edge when it lies on the root's side), so A* pops nodes in order of a lower bound of
the length of any path they stand for.

Expanding a node projects its interval through the rectangle beyond it:

* the far side's edges inside the cone from the root through the interval keep the root
  (*observable* successors);
* where an interval end is a corner vertex, the far side outside the cone and the rectangle's
  own entry-side edges beyond that end are reached by turning there (*non-observable*
  successors); a turn on the entry line continues along the line to the edge's near end.

A node whose root lies on its own interval's line (after turning onto the line, or a start on
a mesh line) sees the whole rectangle beyond: it is expanded like a start inside it.

Root-level pruning: a vertex reached as a root with a smaller ``g`` before dominates later
arrivals, except at pinches, where the two free quadrants are different places.

When a node's next rectangle holds the goal, the node is replaced by the goal itself at the exact
cost of its best completion (straight inside the convex rectangle); the first goal popped is the
shortest path. Coordinates are lattice coordinates (cell units).

Two ways to spend less than a whole search, for maps where it is long (in open space scattered
with single cells every corner near the line to the goal is a root whose cone goes on row by
row: a diagonal across a 1000 x 1000 map at 2 % clutter expanded 2 million nodes, 12 s):

* a ``pause`` after so many expansions: the search yields an :class:`Unfinished` there with the
  least ``f`` on its open list, which no path is shorter than (``f`` never overstates a path
  through its node, and some open node stands for every shortest path), and goes on to the end
  if it is driven on; on that map the bound was within 0.003 % of the shortest length after
  50,000 nodes (at high clutter it is weaker: 9.4 % below on a 256 x 256 map at 35 %);
* a ``weight`` on the heuristic (weighted A*, ``f = g + weight * h``): a path at most
  ``weight`` times the shortest, found greedily (1,537 nodes there at 1.001, 0.016 % longer).
  It either ends in a few thousand nodes or runs away: on a 512 x 512 map at 10 % clutter
  1.001 was past 2 million nodes where 1.01 ended in 865, and in a maze scattered with cells
  even 2.0 took 5.6 million where the exact search ends in 632,000.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Generator
from dataclasses import dataclass

from bgtui.core.geometry.mesh import RectMesh
from bgtui.core.steps import finish

_GOAL = -2
_EPS = 1e-12
#: a cone boundary this close (relative) to a vertex passes through it
_SNAP = 1e-9


@dataclass(frozen=True)
class AnyAnglePath:
    length: float
    points: tuple[tuple[float, float], ...]  # start, turning vertices, goal (lattice units)
    expanded: int  # search nodes expanded


@dataclass(frozen=True)
class Unfinished:
    """A search at its pause. ``bound`` is the least ``f`` on its open list over the weight,
    less a relative 1e-12 for the rounding of the sums it is made of: no path is shorter
    (``g + h >= (g + weight * h) / weight``)."""
    bound: float
    expanded: int


#: the share of a least f (or a length over its weight) reported as a bound: the sums
#: they are made of are rounded (see Unfinished)
ROUNDING = 1.0 - 1e-12


def shortest_path(mesh: RectMesh, start: tuple[float, float], goal: tuple[float, float]
                  ) -> AnyAnglePath | None:
    """Run :func:`search` to the end."""
    return finish(search(mesh, start, goal))


def until_pause(gen: Generator[int | Unfinished, None, AnyAnglePath | None]
                ) -> Generator[int, None, AnyAnglePath | Unfinished | None]:
    """Drive a :func:`search` on, passing its ticks through, to its pause (its
    :class:`Unfinished`) or its end (its result); driven again, it goes on from there."""
    while True:
        try:
            tick = next(gen)
        except StopIteration as stop:
            return stop.value
        if isinstance(tick, Unfinished):
            return tick
        yield tick


def search(mesh: RectMesh, start: tuple[float, float], goal: tuple[float, float],
           tick: int = 1000, pause: int | None = None, weight: float = 1.0
           ) -> Generator[int | Unfinished, None, AnyAnglePath | None]:
    """The shortest path from ``start`` to ``goal`` inside the mesh, or None if there is none.

    With ``pause``, a search that reaches that many expansions yields an :class:`Unfinished`
    there, once (:func:`until_pause` drives it to there); with ``weight`` above 1 the path is at
    most that factor longer than the shortest (see the module docstring).

    A generator: it yields the number of nodes expanded so far every ``tick`` expansions, so a
    driver can report progress and stop it; its return value (``StopIteration.value``) is the
    result.
    """
    if not 1.0 <= weight < math.inf:
        raise ValueError(f"weight must be at least 1 and finite, got {weight!r}")
    if pause is not None and pause < 1:
        raise ValueError(f"a pause comes after one node at least, got {pause!r}")
    sx, sy = float(start[0]), float(start[1])
    tx, ty = float(goal[0]), float(goal[1])
    s_rects = mesh.rects_at(sx, sy)
    t_rects = set(mesh.rects_at(tx, ty))
    if not s_rects or not t_rects:
        return None
    if t_rects.intersection(s_rects):
        return AnyAnglePath(math.hypot(tx - sx, ty - sy), ((sx, sy), (tx, ty)), 0)

    xs, ys = mesh.xs, mesh.ys
    x0s, x1s, y0s, y1s = mesh.x0, mesh.x1, mesh.y0, mesh.y1
    tops, bottoms = mesh.top, mesh.bottom
    nx = len(xs)
    corner = mesh.corner.ravel()   # numpy item access: only the few vertices touched are read
    pinch = mesh.pinch.ravel()
    hypot = math.hypot
    heap: list[tuple] = []
    push_heap = heapq.heappush
    best_root: dict[int, float] = {}
    on_line: dict[tuple[int, int], float] = {}   # (root, rectangle) entered from its line
    seq = 0

    def allow_root(v: int, g: float) -> bool:
        if pinch[v]:
            return True
        old = best_root.get(v)
        if old is not None and old < g - _EPS * (1.0 + g):
            return False
        if old is None or g < old:
            best_root[v] = g
        return True

    def push(g: float, rx: float, ry: float, rv: int, rec: tuple, j: int, xa: float, xb: float,
             ia: int, ib: int, poly: int, d: int) -> None:
        nonlocal seq
        y = ys[j]
        if poly in t_rects:
            # the goal is in this convex rectangle: the best completion through [xa, xb]
            if ry == y:
                cost, rec2 = g + hypot(tx - rx, ty - ry), rec
            elif ty == y and not xa <= tx <= xb:       # on the line, beside the interval
                cx = xa if tx < xa else xb
                cost, rec2 = g + hypot(cx - rx, y - ry) + abs(tx - cx), (cx, y, rec)
            else:
                k = (ty - ry) / (y - ry)
                if rx + (xa - rx) * k > tx:             # left of the cone: round xa
                    cost = g + hypot(xa - rx, y - ry) + hypot(tx - xa, ty - y)
                    rec2 = (xa, y, rec)
                elif rx + (xb - rx) * k < tx:           # right of the cone: round xb
                    cost = g + hypot(xb - rx, y - ry) + hypot(tx - xb, ty - y)
                    rec2 = (xb, y, rec)
                else:
                    cost, rec2 = g + hypot(tx - rx, ty - ry), rec
            seq += 1
            push_heap(heap, (cost, seq, cost, tx, ty, -1, rec2, j, 0.0, 0.0, -1, -1, _GOAL, 0))
            return
        if ry == y:
            h = hypot(tx - rx, ty - ry)
        else:
            ty2 = 2.0 * y - ty if (ty - y) * (ry - y) > 0 else ty
            if ty2 == ry:
                h = hypot(tx - rx, ty - ry)
            else:
                x = rx + (tx - rx) * (y - ry) / (ty2 - ry)
                if xa <= x <= xb:
                    h = hypot(tx - rx, ty2 - ry)
                elif x < xa:
                    h = hypot(xa - rx, y - ry) + hypot(tx - xa, ty - y)
                else:
                    h = hypot(xb - rx, y - ry) + hypot(tx - xb, ty - y)
        seq += 1
        push_heap(heap, (g + weight * h, seq, g, rx, ry, rv, rec, j, xa, xb, ia, ib, poly, d))

    def along_line(g: float, rx: float, ry: float, rv: int, rec: tuple, j: int,
                   edges: list[tuple[int, int, int]], skip_a: float, skip_b: float, d: int,
                   side: int) -> None:
        """Edges on line j beyond the root (side -1: left of rx, +1: right, 0: both), reached
        along the line; each is entered from its end nearest the root, on the side ``d``."""
        for ea_i, eb_i, nb in edges:
            ea, eb = xs[ea_i], xs[eb_i]
            if ea < skip_b and eb > skip_a:       # the edge we arrived through
                continue
            if eb <= rx and side <= 0:
                near, near_i = eb, eb_i
            elif ea >= rx and side >= 0:
                near, near_i = ea, ea_i
            else:
                continue
            v = j * nx + near_i
            if near == rx:
                gv, rvv, recv = g, rv, rec
            else:
                gv = g + abs(rx - near)
                if not allow_root(v, gv):
                    continue
                rvv, recv = v, (near, ry, rec)
            key = (rvv, nb)
            if on_line.get(key, math.inf) <= gv:
                continue
            on_line[key] = gv
            push(gv, near, ry, rvv, recv, j, ea, eb, ea_i, eb_i, nb, d)

    # the start: every edge of every rectangle holding it
    rec0 = (sx, sy, None)
    for q in s_rects:
        for j, edges, d in ((y0s[q], bottoms[q], -1), (y1s[q], tops[q], 1)):
            if ys[j] == sy:
                along_line(0.0, sx, sy, -1, rec0, j, edges, sx, sx, d, 0)
                continue
            for ea_i, eb_i, nb in edges:
                push(0.0, sx, sy, -1, rec0, j, xs[ea_i], xs[eb_i], ea_i, eb_i, nb, d)

    expanded = 0
    while heap:
        node = heapq.heappop(heap)
        _, _, g, rx, ry, rv, rec, j, xa, xb, ia, ib, p, d = node
        if p == _GOAL:
            pts = []
            r = rec
            while r is not None:
                pts.append((r[0], r[1]))
                r = r[2]
            pts.reverse()
            pts.append((tx, ty))
            length = math.fsum(hypot(b[0] - a[0], b[1] - a[1]) for a, b in zip(pts, pts[1:]))
            return AnyAnglePath(length, tuple(pts), expanded)
        if rv >= 0 and not pinch[rv] and best_root.get(rv, g) < g - _EPS * (1.0 + g):
            continue                                  # a better arrival at this root since
        if expanded == pause:
            yield Unfinished(node[0] / weight * ROUNDING, expanded)
        expanded += 1
        if expanded % tick == 0:
            yield expanded
        y = ys[j]
        if d > 0:
            far_j, far, entry = y1s[p], tops[p], bottoms[p]
        else:
            far_j, far, entry = y0s[p], bottoms[p], tops[p]
        if ry == y:
            # the root is on the entry line: the whole rectangle is visible from it
            for ea_i, eb_i, nb in far:
                push(g, rx, ry, rv, rec, far_j, xs[ea_i], xs[eb_i], ea_i, eb_i, nb, d)
            along_line(g, rx, ry, rv, rec, j, entry, xa, xb, -d, 0)
            continue
        yf = ys[far_j]
        k = (yf - ry) / (y - ry)
        xl = rx + (xa - rx) * k
        xr = rx + (xb - rx) * k
        tol = _SNAP * (1.0 + abs(xl) + abs(xr))
        for ea_i, eb_i, nb in far:
            ea, eb = xs[ea_i], xs[eb_i]
            if eb < xl - tol or ea > xr + tol:
                continue
            # a cone edge through a vertex (collinear corners, common on a 45-degree
            # staircase) keeps the vertex as the interval's end, so the path can turn there
            lo, lo_i = (ea, ea_i) if ea >= xl - tol else (xl, -1)
            hi, hi_i = (eb, eb_i) if eb <= xr + tol else (xr, -1)
            if hi > lo or (hi == lo and (lo_i >= 0 or hi_i >= 0)):
                push(g, rx, ry, rv, rec, far_j, lo, hi, lo_i, hi_i, nb, d)
        if ia >= 0 and corner[j * nx + ia]:
            va = j * nx + ia
            ga = g + hypot(xa - rx, y - ry)
            if allow_root(va, ga):
                reca = (xa, y, rec)
                if xl > xs[x0s[p]]:
                    for ea_i, eb_i, nb in far:
                        ea, eb = xs[ea_i], xs[eb_i]
                        if ea >= xl:
                            break
                        hi, hi_i = (eb, eb_i) if eb <= xl else (xl, -1)
                        if hi > ea:
                            push(ga, xa, y, va, reca, far_j, ea, hi, ea_i, hi_i, nb, d)
                along_line(ga, xa, y, va, reca, j, entry, xa, xb, -d, -1)
        if ib >= 0 and corner[j * nx + ib]:
            vb = j * nx + ib
            gb = g + hypot(xb - rx, y - ry)
            if allow_root(vb, gb):
                recb = (xb, y, rec)
                if xr < xs[x1s[p]]:
                    for ea_i, eb_i, nb in far:
                        ea, eb = xs[ea_i], xs[eb_i]
                        if eb <= xr:
                            continue
                        lo, lo_i = (ea, ea_i) if ea >= xr else (xr, -1)
                        if eb > lo:
                            push(gb, xb, y, vb, recb, far_j, lo, eb, lo_i, eb_i, nb, d)
                along_line(gb, xb, y, vb, recb, j, entry, xa, xb, -d, 1)
    return None
