"""The exact shortest collision-free path between two points of a grid map: the yardstick.

A plan of length ``L`` is reported as ``gap = L / lower_bound - 1``; :func:`lower_bound` is the
length of the shortest path that any plan could possibly have, so the gap is never negative.

Geometry, clearance 0
---------------------
Work in cell units (cell (c, r) is the square ``[c, c+1] x [r, r+1]``). The obstacle set ``O`` is
the union of the occupied cells as *closed* squares plus everything outside the *open* workspace
rectangle ``(0, W) x (0, H)``. A plan must lie in the open free space ``F`` (the complement of
``O``), so the shortest length is an infimum over paths in ``F``; it is attained in the limit by
paths that touch square edges and corners and run along walls and the map boundary.

The limit may *not* cross a pinch. Where two occupied squares meet only at a corner, that vertex
belongs to both closed squares and the two free quadrants beside it are disjoint near the vertex,
so every free path between them goes around: passing diagonally through the single shared point
is blocked. The same holds for a path running along a grid line that would have to switch from
one side of the line to the other at such a vertex.

Hence the infimum is the shortest path in the closure of ``F`` with pinches cut. It is a polyline
whose inner vertices are reflex vertices of that domain, i.e. *convex corners of the obstacle
union*: grid vertices where exactly one of the four incident cells is occupied, counting cells
outside the map as occupied. No other vertex can be a bend: with two occupied cells side by side
the free side is a straight wall (180 degrees), a pinch leaves two 90-degree wedges, three
occupied cells leave one, and a vertex on the map boundary always has two outside cells beside it
(so it is a straight boundary piece or a 90-degree pocket). The corner waypoints are the convex
corners on the shortest path.

Visibility of a segment (both ends in the closure of ``F``) is decided exactly. Points are
converted to cell units as exact fractions and scaled by a common denominator to integers; the
segment is walked column by column (per column one prefix-sum query over the rows it covers), and
every grid vertex it passes through is checked for a pinch. A segment is visible iff

* no open piece of it lies in the interior of an occupied cell,
* a piece running along a grid line has a free cell on at least one side (outside counts as
  occupied, so the map boundary can be followed along free cells), and
* at every grid vertex it passes through, the free cells it touches just before and just after
  the vertex are joined around the vertex by free cells (equivalently, it does not cross a pinch;
  grazing a convex corner is fine).

Shortest paths are found by A* (Euclidean heuristic) over start, goal and convex corners, with the
visible neighbours of each expanded node computed in one vectorised batch. Only bitangent edges
are tried: a line through a convex corner whose occupied cell lies towards ``(ex, ey)`` can be
part of a shortest path only if it does not enter that cell on either side of the corner, i.e. its
direction ``(dx, dy)`` has ``dx * dy * ex * ey <= 0``. (A taut path bending at a corner wraps the
occupied cell, so both of its pieces there are tangent; a path going straight through a corner
is tangent as well.)

Geometry, clearance R > 0
-------------------------
A point is admissible iff its distance to ``O`` is at least ``R`` (closed semantics: a plan that
keeps clearance exactly ``R`` counts). The grown obstacles are squares swept by a disk of radius
``R`` and the workspace shrinks to ``[R, W-R] x [R, H-R]``. The boundary of the admissible set is
made of straight pieces and circular arcs of radius ``R`` centred on convex corners; on each
corner's circle only the quarter in the corner's normal cone (the quadrant opposite the occupied
cell) is boundary, the rest of the circle is within ``R`` of the corner's own square. Shortest
paths are therefore tangent segments and arcs on those quarters, and the result is computed
exactly (in floating point) as the shortest path in the tangent graph:

* nodes are tangent points on corner circles, start and goal;
* a segment edge is a common tangent of two corner circles (two outer, and two inner when the
  circles are at least ``2R`` apart) or a tangent from start/goal to a circle, kept when both
  tangent points lie on their circles' quarters and the whole segment keeps clearance ``R``;
* an arc edge joins consecutive tangent points on a circle when the arc between them keeps
  clearance ``R`` (every circle's admissible sub-arcs are found exactly from the angles where it
  crosses the offset lines and corner circles of nearby cells and the shrunk boundary).

A circle's tangents are built when A* first reaches the circle. A pair of circles is screened
first with the exact clearance-0 test between their centres (or from start/goal to the centre):
an obstacle interior point on that segment would lie within ``R`` of every tangent of the pair.
Geometric decisions admit clearance ``R - 1e-9`` cell; the tolerance can only shorten the result,
so it stays a valid lower bound, and otherwise the result is exact up to rounding. Grown obstacles
that merely touch (a gap of exactly ``2R``) are passable under closed semantics. As ``R``
decreases to 0 the result tends to the clearance-0 length (a pinch is closed for every ``R > 0``).

Start or goal outside the admissible set (clearance 0: not in the closure of ``F``, e.g. inside an
occupied cell or outside the map; clearance ``R``: nearer than ``R`` to an obstacle or the map
boundary) gives ``None`` / ``inf``, as does a goal that cannot be reached. Both searches first
check that start and goal are joined by free cells sharing edges, which is exactly clearance-0
connectivity, so a walled-off goal is reported at once.
"""

from __future__ import annotations

import heapq
import math
from collections import deque
from dataclasses import dataclass
from fractions import Fraction
from functools import lru_cache
from itertools import pairwise

import numpy as np

from bgtui.core.model.grid import Grid

_EPS = 1e-9          # clearance tolerance in cell units (clearance > 0 only)
_MIN_CLEARANCE = 1e-7  # smaller clearances (cell units) are computed as clearance 0
_EPS_ANGLE = 1e-9    # tolerance for a tangent point being on a quarter circle / free arc
_INT64_LIMIT = 2**30  # scaled coordinates below this keep every product exact in int64
_HALF_PI = math.pi / 2


@dataclass(frozen=True)
class ShortestPath:
    """A shortest path in local workspace units.

    ``points`` are start, waypoints and goal. Piece ``i`` joins ``points[i]`` to ``points[i+1]``;
    ``arcs[i]`` is ``None`` for a straight piece or the centre of the circle of radius clearance
    the piece runs along (clearance > 0 only; the arc is the shorter one, at most a quarter).
    """

    length: float
    points: tuple[tuple[float, float], ...]
    arcs: tuple[tuple[float, float] | None, ...]


def shortest_path(grid: Grid, start_xy: tuple[float, float], goal_xy: tuple[float, float],
                  clearance: float = 0.0) -> ShortestPath | None:
    """The shortest collision-free path from ``start_xy`` to ``goal_xy`` (local units).

    ``clearance`` is the required distance to every occupied cell and to the map boundary, in
    local units. None when start or goal is not admissible or the goal is unreachable. A
    clearance below ``1e-7`` cell is computed as clearance 0 (a lower bound within O(clearance)),
    because the tolerance of the clearance geometry would dominate it.

    Results are memoised per (grid, start, goal, clearance): a plan asks twice, once to seed
    the default planner and once for the lower bound of its result, and big maps take seconds.
    """
    return _memo(grid, (float(start_xy[0]), float(start_xy[1])),
                 (float(goal_xy[0]), float(goal_xy[1])), float(clearance))


@lru_cache(maxsize=32)
def _memo(grid: Grid, start_xy: tuple[float, float], goal_xy: tuple[float, float],
          clearance: float) -> ShortestPath | None:
    points = [(float(start_xy[0]), float(start_xy[1])), (float(goal_xy[0]), float(goal_xy[1]))]
    if not all(math.isfinite(v) for p in points for v in p):
        raise ValueError("start and goal must be finite points")
    clearance = float(clearance)
    if not (math.isfinite(clearance) and clearance >= 0.0):
        raise ValueError(f"clearance must be a non-negative number, got {clearance!r}")
    radius = clearance / grid.cell_size
    if radius < _MIN_CLEARANCE:
        return _shortest_exact(grid, points[0], points[1])
    return _shortest_clearance(grid, points[0], points[1], radius)


def lower_bound(grid: Grid, start_xy: tuple[float, float], goal_xy: tuple[float, float],
                clearance: float = 0.0) -> float:
    """Length of :func:`shortest_path`, ``inf`` when there is none."""
    path = shortest_path(grid, start_xy, goal_xy, clearance)
    return math.inf if path is None else path.length


# -- grid tables -----------------------------------------------------------------------------------
def _padded(occ: np.ndarray) -> np.ndarray:
    """Occupancy with a ring of occupied cells around it: ``pad[r + 1, c + 1] = occ[r, c]``."""
    pad = np.ones((occ.shape[0] + 2, occ.shape[1] + 2), dtype=bool)
    pad[1:-1, 1:-1] = occ
    return pad


def _quadrants(occ: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Occupancy of the NE, NW, SW and SE cell of every grid vertex, each indexed ``[Y, X]``."""
    pad = _padded(occ)
    return pad[1:, 1:], pad[1:, :-1], pad[:-1, :-1], pad[:-1, 1:]


def _convex_corners(occ: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Vertices ``X, Y`` with exactly one occupied cell, which lies towards ``(ex, ey)``."""
    ne, nw, sw, se = _quadrants(occ)
    count = ne.astype(np.int8) + nw + sw + se
    y, x = np.nonzero(count == 1)
    ex = np.where(ne[y, x] | se[y, x], 1, -1)
    ey = np.where(ne[y, x] | nw[y, x], 1, -1)
    return x.astype(np.int64), y.astype(np.int64), ex, ey


def _prefix(a: np.ndarray) -> np.ndarray:
    """Prefix sums along axis 1 with a leading zero column."""
    out = np.zeros((a.shape[0], a.shape[1] + 1), dtype=np.int32)
    np.cumsum(a, axis=1, out=out[:, 1:])
    return out


class _Tables:
    """Prefix sums that answer the visibility tests of steep segments on one orientation."""

    def __init__(self, occ: np.ndarray) -> None:
        pad = _padded(occ)
        ne, nw, sw, se = _quadrants(occ)
        #: ``cells[c, r]``: occupied cells of column c below row r.
        self.cells = _prefix(occ.T)
        #: ``lines[X, r]``: unit pieces of grid line x = X below row r with both sides occupied.
        self.lines = _prefix((pad[1:-1, :-1] & pad[1:-1, 1:]).T)
        #: ``pinch[0, Y, X]`` blocks crossing vertex (X, Y) along a rising diagonal (NW and SE
        #: occupied), ``pinch[1]`` along a falling one (NE and SW occupied).
        self.pinch = np.stack([nw & se, ne & sw])
        #: ``pinches[X, Y]``: vertices of grid line x = X below Y that a straight run along the
        #: line cannot pass (a pinch of either kind).
        self.pinches = _prefix((self.pinch[0] | self.pinch[1]).T)


# -- exact visibility (clearance 0) ----------------------------------------------------------------
def _blocked(tables: tuple[_Tables, _Tables], p: np.ndarray, q: np.ndarray, s: int) -> np.ndarray:
    """Which segments ``p[i] -> q[i]`` are not visible; integer coordinates in units of 1/s cell.

    Steep segments are walked by columns, shallow ones by rows (on the transposed tables), so a
    segment costs one row-range query per column it crosses along its shorter extent.
    """
    steep = np.abs(q[:, 1] - p[:, 1]) >= np.abs(q[:, 0] - p[:, 0])
    out = np.empty(len(p), dtype=bool)
    out[steep] = _blocked_steep(tables[0], p[steep, 0], p[steep, 1], q[steep, 0], q[steep, 1], s)
    flat = ~steep
    out[flat] = _blocked_steep(tables[1], p[flat, 1], p[flat, 0], q[flat, 1], q[flat, 0], s)
    return out


def _blocked_steep(t: _Tables, px: np.ndarray, py: np.ndarray, qx: np.ndarray, qy: np.ndarray,
                   s: int) -> np.ndarray:
    """:func:`_blocked` for segments with ``|dy| >= |dx|`` (vertical ones included)."""
    swap = px > qx
    px, qx = np.where(swap, qx, px), np.where(swap, px, qx)
    py, qy = np.where(swap, qy, py), np.where(swap, py, qy)
    out = np.empty(px.shape, dtype=bool)
    vertical = px == qx
    out[vertical] = _blocked_vertical(t, px[vertical], np.minimum(py, qy)[vertical],
                                      np.maximum(py, qy)[vertical], s)
    rest = ~vertical
    out[rest] = _blocked_columns(t, px[rest], py[rest], qx[rest], qy[rest], s)
    return out


def _blocked_vertical(t: _Tables, x: np.ndarray, ylo: np.ndarray, yhi: np.ndarray,
                      s: int) -> np.ndarray:
    """Vertical segments x = const from ylo to yhi: inside a column, or along a grid line."""
    r0 = (ylo // s).astype(np.int64)                  # first row touched
    r1 = (-(-yhi // s)).astype(np.int64) - 1          # last row touched
    col = (x // s).astype(np.int64)
    on_line = (x % s == 0).astype(bool)
    out = np.empty(x.shape, dtype=bool)
    off = ~on_line
    c = col[off]
    out[off] = t.cells[c, r1[off] + 1] - t.cells[c, r0[off]] > 0
    c, a, b = col[on_line], r0[on_line], r1[on_line]
    # the pieces of the line need a free side; the inner vertices a+1..b must not be pinches
    out[on_line] = ((t.lines[c, b + 1] - t.lines[c, a] > 0)
                    | (t.pinches[c, np.maximum(a, b) + 1] - t.pinches[c, a + 1] > 0))
    return out


def _blocked_columns(t: _Tables, px: np.ndarray, py: np.ndarray, qx: np.ndarray, qy: np.ndarray,
                     s: int) -> np.ndarray:
    """Segments with ``px < qx`` and ``|dy| >= |dx|``, walked column by column.

    In column c the open segment covers y in (lo, hi) (exact fractions with denominator
    ``dx * s``), so it passes through the interiors of rows floor(lo) .. ceil(hi) - 1; where it
    crosses the column's left grid line at an integer y it passes through a vertex. Columns are
    processed in growing chunks and a segment is dropped once blocked (most are, early).
    """
    dx, dy = qx - px, qy - py
    den = dx * s
    c0 = (px // s).astype(np.int64)
    ncol = (-(-qx // s)).astype(np.int64) - c0
    sel = (dy < 0).astype(np.intp)
    out = np.zeros(px.shape, dtype=bool)
    alive = np.arange(px.size)
    k0, step = 0, 4
    while alive.size:
        k = np.arange(k0, k0 + step)
        a = alive
        c = c0[a, None] + k
        valid = k < ncol[a, None]
        cs = c.astype(px.dtype) * s
        x0, y0, x1, ddx, ddy, dd = (v[a, None] for v in (px, py, qx, dx, dy, den))
        ya = y0 * ddx + ddy * (np.maximum(x0, cs) - x0)
        yb = y0 * ddx + ddy * (np.minimum(x1, cs + s) - x0)
        lo, hi = np.minimum(ya, yb), np.maximum(ya, yb)
        r0 = np.where(valid, lo // dd, 0).astype(np.int64)
        r1 = np.where(valid, -(-hi // dd) - 1, -1).astype(np.int64)
        ci = np.where(valid, c, 0)
        hit = t.cells[ci, r1 + 1] - t.cells[ci, r0] > 0
        # for k >= 1, ya is the segment's height on the column's left grid line x = c
        vertex = (valid & (k >= 1) & (ya % dd == 0)).astype(bool)
        yv = np.where(vertex, ya // dd, 0).astype(np.int64)
        hit |= vertex & t.pinch[sel[a, None], yv, ci]
        blocked = hit.any(axis=1)
        out[a[blocked]] = True
        alive = a[~blocked & (ncol[a] > k0 + step)]
        k0, step = k0 + step, step * 2
    return out


def _free_cells_at(grid: Grid, x: Fraction, y: Fraction) -> list[tuple[int, int]]:
    """The free cells whose closed squares hold the point (cell units); empty if none.

    The point is in the closure of the free space iff the list is not empty.
    """
    if not (0 <= x <= grid.width and 0 <= y <= grid.height):
        return []
    cols = (x.numerator - 1, x.numerator) if x.denominator == 1 else (math.floor(x),)
    rows = (y.numerator - 1, y.numerator) if y.denominator == 1 else (math.floor(y),)
    return [(c, r) for c in cols for r in rows if grid.is_free(c, r)]


def _connected(grid: Grid, sources: list[tuple[int, int]], targets: list[tuple[int, int]]) -> bool:
    """Do free cells joined through shared edges lead from a source cell to a target cell?

    Free cells meeting only at a corner are a pinch, which no path crosses, so this is exactly
    the connectivity of the clearance-0 domain (start and goal join the cells they lie on). A
    path with clearance R > 0 is also a clearance-0 path, so disconnection means unreachable.
    """
    goal = set(targets)
    seen = set(sources)
    todo = deque(sources)
    while todo:
        c, r = todo.popleft()
        if (c, r) in goal:
            return True
        for nb in ((c + 1, r), (c - 1, r), (c, r + 1), (c, r - 1)):
            if nb not in seen and grid.is_free(*nb):
                seen.add(nb)
                todo.append(nb)
    return False


class _Visibility:
    """Exact visibility among convex corners (nodes 0..n-1), start (node n) and goal (node n+1).

    Coordinates are exact integers: corners at scale 1 and all nodes at scale s, the least common
    denominator of start and goal in cell units. That scale uses int64 when every product stays
    below 2^63, else Python integers (object arrays), and then corner-to-corner tests still run in
    int64 at scale 1.
    """

    def __init__(self, grid: Grid, ends: list[tuple[Fraction, Fraction]]) -> None:
        occ = grid.occupied
        self.tables = (_Tables(occ), _Tables(occ.T))
        cx, cy, ex, ey = _convex_corners(occ)
        self.n = n = cx.size
        self.s = math.lcm(*(v.denominator for e in ends for v in e))
        self.fast = (max(grid.width, grid.height) + 1) * self.s < _INT64_LIMIT
        self.corners = np.stack([cx, cy], axis=1)
        self.scaled = np.empty((n + 2, 2), dtype=np.int64 if self.fast else object)
        self.scaled[:n] = self.corners.astype(self.scaled.dtype) * self.s
        self.scaled[n:] = [[int(v * self.s) for v in e] for e in ends]
        #: ``ex * ey`` of each corner's occupied cell (0 for start and goal)
        self.tangency = np.zeros(n + 2, dtype=np.int8)
        self.tangency[:n] = ex * ey

    def blocked(self, u: int, cand: np.ndarray) -> np.ndarray:
        """Which segments from node u to nodes cand are not visible."""
        if self.fast or u >= self.n:
            groups = [(np.ones(cand.size, dtype=bool), self.scaled, self.s)]
        else:
            corner = cand < self.n
            groups = [(corner, self.corners, 1), (~corner, self.scaled, self.s)]
        out = np.empty(cand.size, dtype=bool)
        for mask, coords, s in groups:
            idx = np.flatnonzero(mask)
            out[idx] = _blocked(self.tables, np.broadcast_to(coords[u], (idx.size, 2)),
                                coords[cand[idx]], s)
        return out


def _exact_ends(grid: Grid, start: tuple[float, float],
                goal: tuple[float, float]) -> list[tuple[Fraction, Fraction]]:
    """Start and goal in cell units, as exact fractions of the given floats."""
    cs = Fraction(grid.cell_size)
    return [(Fraction(p[0]) / cs, Fraction(p[1]) / cs) for p in (start, goal)]


def _shortest_exact(grid: Grid, start: tuple[float, float],
                    goal: tuple[float, float]) -> ShortestPath | None:
    ends = _exact_ends(grid, start, goal)
    if not _connected(grid, _free_cells_at(grid, *ends[0]), _free_cells_at(grid, *ends[1])):
        return None
    vis = _Visibility(grid, ends)
    n = vis.n
    src, dst = n, n + 1
    cell = np.empty((n + 2, 2))
    cell[:n] = vis.corners
    cell[n:] = [[float(v) for v in e] for e in ends]
    pos = np.empty((n + 2, 2))
    pos[:n] = vis.corners * grid.cell_size
    pos[n:] = (start, goal)
    # bitangent filter: a piece with direction (dx, dy) at a corner needs sign(dx) sign(dy)
    # ex ey <= 0. Signs of float cell coordinates are exact or 0 (rounding is monotone and
    # corners are integers), so the filter never drops a needed edge.
    tang = vis.tangency
    heur = np.hypot(pos[:, 0] - goal[0], pos[:, 1] - goal[1])
    g = np.full(n + 2, np.inf)
    g[src] = 0.0
    parent = np.full(n + 2, -1, dtype=np.int64)
    closed = np.zeros(n + 2, dtype=bool)
    heap = [(heur[src], src)]
    while heap:
        _, u = heapq.heappop(heap)
        if closed[u]:
            continue
        closed[u] = True
        if u == dst:
            break
        d = cell - cell[u]
        sign = np.sign(d[:, 0]) * np.sign(d[:, 1])
        through = g[u] + np.hypot(pos[:, 0] - pos[u, 0], pos[:, 1] - pos[u, 1])
        cand = np.flatnonzero(~closed & (through < g) & (sign * tang <= 0) & (sign * tang[u] <= 0))
        if cand.size:
            cand = cand[~vis.blocked(u, cand)]
        g[cand] = through[cand]
        parent[cand] = u
        for v in cand.tolist():
            heapq.heappush(heap, (through[v] + heur[v], v))
    if not closed[dst]:
        return None
    chain = [dst]
    while chain[-1] != src:
        chain.append(int(parent[chain[-1]]))
    corners = tuple((float(pos[i, 0]), float(pos[i, 1])) for i in chain[-2:0:-1])
    points = (start, *corners, goal)
    length = math.fsum(math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in pairwise(points))
    return ShortestPath(length, points, (None,) * (len(points) - 1))


# -- clearance R > 0 (floating point, cell units) --------------------------------------------------
def _occupied_at(occ: np.ndarray, c: np.ndarray, r: np.ndarray) -> np.ndarray:
    """occ[r, c] with False outside the map (the boundary is handled separately)."""
    h, w = occ.shape
    inside = (c >= 0) & (c < w) & (r >= 0) & (r < h)
    return inside & occ[np.clip(r, 0, h - 1), np.clip(c, 0, w - 1)]


def _point_box_dist2(x: np.ndarray, y: np.ndarray, bx: np.ndarray, by: np.ndarray) -> np.ndarray:
    """Squared distance from points to the unit squares with lower-left corners (bx, by)."""
    ddx = np.maximum(np.maximum(bx - x, 0.0), x - bx - 1.0)
    ddy = np.maximum(np.maximum(by - y, 0.0), y - by - 1.0)
    return ddx * ddx + ddy * ddy


def _seg_box_dist2(px: np.ndarray, py: np.ndarray, qx: np.ndarray, qy: np.ndarray,
                   bx: np.ndarray, by: np.ndarray) -> np.ndarray:
    """Squared distance from segments p -> q to unit squares with lower-left corners (bx, by)."""
    dx, dy = qx - px, qy - py
    lo, hi = np.zeros_like(px), np.ones_like(px)
    for p0, d, b in ((px, dx, bx), (py, dy, by)):        # clip the segment to the square's slabs
        moving = d != 0
        safe = np.where(moving, d, 1.0)
        t1, t2 = (b - p0) / safe, (b + 1.0 - p0) / safe
        inside = (p0 >= b) & (p0 <= b + 1.0)
        lo = np.maximum(lo, np.where(moving, np.minimum(t1, t2), np.where(inside, -np.inf, np.inf)))
        hi = np.minimum(hi, np.where(moving, np.maximum(t1, t2), np.where(inside, np.inf, -np.inf)))
    # disjoint convex sets: the closest pair has a segment end or a square corner in it
    best = np.minimum(_point_box_dist2(px, py, bx, by), _point_box_dist2(qx, qy, bx, by))
    len2 = dx * dx + dy * dy
    safe = np.where(len2 > 0, len2, 1.0)
    for ox, oy in ((0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)):
        vx, vy = bx + ox - px, by + oy - py
        t = np.minimum(np.maximum((vx * dx + vy * dy) / safe, 0.0), 1.0)
        best = np.minimum(best, (vx - t * dx) ** 2 + (vy - t * dy) ** 2)
    return np.where(lo <= hi, 0.0, best)


def _clear_shallow(occ: np.ndarray, p: np.ndarray, q: np.ndarray, r: float) -> np.ndarray:
    """Segments with ``|dy| <= |dx|`` that keep distance ``r - eps`` to every occupied cell.

    Column c can hold a cell within r of the segment only for the segment's part with x in
    [c - r, c + 1 + r], and then only in rows floor(ymin - r) .. ceil(ymax + r) - 1; those cells'
    exact distances decide. Columns go in growing chunks, dropping blocked segments.
    """
    swap = p[:, 0] > q[:, 0]
    a = np.where(swap[:, None], q, p)
    b = np.where(swap[:, None], p, q)
    px, py, qx, qy = a[:, 0], a[:, 1], b[:, 0], b[:, 1]
    dx = qx - px
    slope = np.divide(qy - py, dx, out=np.zeros_like(dx), where=dx > 0)
    c0 = np.floor(px - r).astype(np.int64)
    ncol = np.ceil(qx + r).astype(np.int64) - c0
    j = np.arange(math.ceil(np.abs(slope).max(initial=0.0) * (1 + 2 * r) + 2 * r) + 3)
    limit = (r - _EPS) ** 2
    out = np.ones(px.size, dtype=bool)
    alive = np.arange(px.size)
    k0, step = 0, 4
    while alive.size:
        k = np.arange(k0, k0 + step)
        al = alive
        c = c0[al, None] + k
        valid = k < ncol[al, None]
        x0, y0, x1, m = px[al, None], py[al, None], qx[al, None], slope[al, None]
        ya = y0 + m * (np.minimum(np.maximum(c - r, x0), x1) - x0)
        yb = y0 + m * (np.minimum(np.maximum(c + 1 + r, x0), x1) - x0)
        r0 = np.floor(np.minimum(ya, yb) - r).astype(np.int64)
        r1 = np.ceil(np.maximum(ya, yb) + r).astype(np.int64) - 1
        rows = r0[..., None] + j
        cand = valid[..., None] & (rows <= r1[..., None]) & _occupied_at(occ, c[..., None], rows)
        mi, ki, ji = np.nonzero(cand)
        seg = al[mi]
        d2 = _seg_box_dist2(px[seg], py[seg], qx[seg], qy[seg],
                            c[mi, ki].astype(float), rows[mi, ki, ji].astype(float))
        out[seg[d2 < limit]] = False
        alive = al[out[al] & (ncol[al] > k0 + step)]
        k0, step = k0 + step, step * 2
    return out


class _Clearance:
    """Tangent-graph shortest paths with clearance ``r`` (cell units); see the module docstring."""

    def __init__(self, grid: Grid, r: float) -> None:
        self.occ = grid.occupied
        self.h, self.w = self.occ.shape
        self.r = r
        x, y, ex, ey = _convex_corners(self.occ)
        self.centre = np.stack([x, y], axis=1).astype(float)
        #: a corner's quarter circle spans angles [theta0, theta0 + pi/2], opposite its cell
        self.theta0 = np.arctan2(-ey, -ex) - math.pi / 4

    # -- admissibility ---------------------------------------------------------------------------
    def points_clear(self, p: np.ndarray) -> np.ndarray:
        """Points (n, 2) at distance r - eps or more from occupied cells and the map boundary."""
        r = self.r
        x, y = p[:, 0], p[:, 1]
        ok = (x >= r - _EPS) & (x <= self.w - r + _EPS) & (y >= r - _EPS) & (y <= self.h - r + _EPS)
        k = np.arange(math.ceil(2 * r) + 2)
        c = np.floor(x - r).astype(np.int64)[:, None, None] + k[None, :, None]
        rows = np.floor(y - r).astype(np.int64)[:, None, None] + k[None, None, :]
        d2 = _point_box_dist2(x[:, None, None], y[:, None, None], c, rows)
        near = _occupied_at(self.occ, c, rows) & (d2 < (r - _EPS) ** 2)
        return ok & ~near.any(axis=(1, 2))

    def segments_clear(self, p: np.ndarray, q: np.ndarray) -> np.ndarray:
        """Segments keeping clearance; their end points must already be admissible."""
        steep = np.abs(q[:, 1] - p[:, 1]) > np.abs(q[:, 0] - p[:, 0])
        out = np.empty(len(p), dtype=bool)
        out[~steep] = _clear_shallow(self.occ, p[~steep], q[~steep], self.r)
        out[steep] = _clear_shallow(self.occ.T, p[steep][:, ::-1], q[steep][:, ::-1], self.r)
        return out

    def quarter_angle(self, k: np.ndarray, p: np.ndarray) -> np.ndarray:
        """Angle of points p on circles k from the start of their quarter, NaN when outside it."""
        ang = np.arctan2(p[:, 1] - self.centre[k, 1], p[:, 0] - self.centre[k, 0])
        t = np.mod(ang - self.theta0[k] + _EPS_ANGLE, 2 * math.pi) - _EPS_ANGLE
        return np.where(t <= _HALF_PI + _EPS_ANGLE, np.clip(t, 0.0, _HALF_PI), np.nan)

    def free_arcs(self, j: int) -> list[tuple[float, float]]:
        """Admissible closed sub-arcs of circle j's quarter, as angle intervals from theta0.

        The circle can enter or leave the grown obstacles only where it crosses an offset line
        (x = a - r, x = a + 1 + r, y = b - r, y = b + 1 + r of an occupied cell (a, b), or a side
        of the shrunk workspace) or a circle of radius r around a cell corner. Between two such
        angles admissibility is constant and is read off at the midpoint.
        """
        r = self.r
        cx, cy = self.centre[j]
        t0 = float(self.theta0[j])
        m = math.ceil(2 * r) + 2
        cols, rows = np.meshgrid(np.arange(int(cx) - m, int(cx) + m),
                                 np.arange(int(cy) - m, int(cy) + m))
        occupied = _occupied_at(self.occ, cols, rows)
        a, b = cols[occupied].astype(float), rows[occupied].astype(float)
        angles = []
        v = (np.concatenate([a - r, a + 1 + r, [r, self.w - r]]) - cx) / r
        v = v[np.abs(v) <= 1]
        angles += [np.arccos(v), -np.arccos(v)]
        v = (np.concatenate([b - r, b + 1 + r, [r, self.h - r]]) - cy) / r
        v = v[np.abs(v) <= 1]
        angles += [np.arcsin(v), math.pi - np.arcsin(v)]
        vx = np.concatenate([a, a + 1, a, a + 1]) - cx
        vy = np.concatenate([b, b, b + 1, b + 1]) - cy
        d = np.hypot(vx, vy)
        meet = (d > 0) & (d <= 2 * r)
        base, half = np.arctan2(vy[meet], vx[meet]), np.arccos(d[meet] / (2 * r))
        angles += [base + half, base - half]
        t = np.mod(np.concatenate(angles) - t0, 2 * math.pi)
        ts = np.unique(np.concatenate([[0.0, _HALF_PI], t[(t > 0) & (t < _HALF_PI)]]))
        samples = np.concatenate([ts, (ts[:-1] + ts[1:]) / 2]) + t0
        ok = self.points_clear(np.stack([cx + r * np.cos(samples), cy + r * np.sin(samples)], 1))
        at, between = ok[:ts.size], ok[ts.size:]
        arcs: list[tuple[float, float]] = []
        for i, ti in enumerate(ts.tolist()):
            left = i > 0 and bool(between[i - 1])
            if left:                         # the interval holding ts[i - 1] reaches ts[i]
                arcs[-1] = (arcs[-1][0], ti)
            elif at[i] or (i < between.size and between[i]):
                arcs.append((ti, ti))
        return arcs

    # -- tangents ----------------------------------------------------------------------------------
    def circle_tangents(self, j: int, ks: np.ndarray
                        ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Common tangents of circle j and circles ks: (k, point on j, point on k, length)."""
        r = self.r
        cj, ck = self.centre[j], self.centre[ks]
        dist = np.hypot(ck[:, 0] - cj[0], ck[:, 1] - cj[1])
        u = (ck - cj) / dist[:, None]
        nrm = np.stack([-u[:, 1], u[:, 0]], axis=1)
        kk, pj, pk, length = [], [], [], []
        for sgn in (1.0, -1.0):                            # outer tangents
            kk.append(ks)
            pj.append(cj + sgn * r * nrm)
            pk.append(ck + sgn * r * nrm)
            length.append(dist)
        inner = dist >= 2 * r - _EPS                       # inner tangents cross between them
        cb = np.minimum(2 * r / dist[inner], 1.0)
        sb = np.sqrt(1.0 - cb * cb)
        ui = u[inner]
        for sgn in (1.0, -1.0):
            rot = np.stack([ui[:, 0] * cb - sgn * ui[:, 1] * sb,
                            ui[:, 1] * cb + sgn * ui[:, 0] * sb], axis=1)
            kk.append(ks[inner])
            pj.append(cj + r * rot)
            pk.append(ck[inner] - r * rot)
            length.append(np.sqrt(np.maximum(dist[inner] ** 2 - 4 * r * r, 0.0)))
        return (np.concatenate(kk), np.concatenate(pj), np.concatenate(pk),
                np.concatenate(length))

    def point_tangents(self, p: tuple[float, float], ks: np.ndarray
                       ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Tangents from point p to circles ks: (k, point on k, length)."""
        r = self.r
        ck = self.centre[ks]
        vx, vy = p[0] - ck[:, 0], p[1] - ck[:, 1]
        dist = np.hypot(vx, vy)
        keep = dist >= r - _EPS
        ks, ck, vx, vy, dist = ks[keep], ck[keep], vx[keep], vy[keep], dist[keep]
        wx, wy = vx / dist, vy / dist
        cg = np.minimum(r / dist, 1.0)
        sg = np.sqrt(1.0 - cg * cg)
        length = np.sqrt(np.maximum(dist * dist - r * r, 0.0))
        kk, pk, ll = [], [], []
        for sgn in (1.0, -1.0):
            kk.append(ks)
            pk.append(ck + r * np.stack([wx * cg - sgn * wy * sg, wy * cg + sgn * wx * sg], 1))
            ll.append(length)
        return np.concatenate(kk), np.concatenate(pk), np.concatenate(ll)


def _shortest_clearance(grid: Grid, start: tuple[float, float], goal: tuple[float, float],
                        r: float) -> ShortestPath | None:
    cs = grid.cell_size
    geo = _Clearance(grid, r)
    ends = np.array([start, goal]) / cs
    if not geo.points_clear(ends).all():
        return None
    exact = _exact_ends(grid, start, goal)
    if not _connected(grid, _free_cells_at(grid, *exact[0]), _free_cells_at(grid, *exact[1])):
        return None
    # A tangent keeping clearance r implies that the segment between the circle centres (or from
    # start/goal to the centre) is visible at clearance 0: an obstacle interior point on it would
    # be within r of the tangent. The exact clearance-0 test is cheap, so it screens pairs first.
    vis = _Visibility(grid, exact)       # its nodes: corners 0..n-1, start n, goal n+1
    gx, gy = float(ends[1, 0]), float(ends[1, 1])
    n = geo.centre.shape[0]
    # dynamic graph: node 0 start, node 1 goal, then tangent points
    node_xy: list[tuple[float, float]] = [tuple(ends[0]), tuple(ends[1])]
    node_circle: list[int] = [-1, -1]
    node_angle: list[float] = [0.0, 0.0]
    adj: list[list[tuple[int, float]]] = [[], []]
    on_circle: list[list[int]] = [[] for _ in range(n)]
    g: list[float] = [0.0, math.inf]
    parent: list[tuple[int, float]] = [(-1, 0.0), (-1, 0.0)]
    expanded = np.zeros(n, dtype=bool)
    heap: list[tuple[float, int]] = [(math.hypot(ends[0, 0] - gx, ends[0, 1] - gy), 0)]

    def new_node(k: int, xy: np.ndarray, angle: float) -> int:
        node_xy.append((float(xy[0]), float(xy[1])))
        node_circle.append(k)
        node_angle.append(angle)
        adj.append([])
        g.append(math.inf)
        parent.append((-1, 0.0))
        on_circle[k].append(len(node_xy) - 1)
        return len(node_xy) - 1

    def link(a: int, b: int, cost: float) -> None:
        adj[a].append((b, cost))
        adj[b].append((a, cost))

    def attach_point(node: int, p: tuple[float, float], ks: np.ndarray) -> None:
        """Tangents from start or goal (node) to the circles ks."""
        kk, pk, length = geo.point_tangents(p, ks)
        ang = geo.quarter_angle(kk, pk)
        ok = ~np.isnan(ang)
        ok[ok] = geo.points_clear(pk[ok])
        idx = np.flatnonzero(ok)
        origin = np.broadcast_to(np.array(p), (idx.size, 2))
        idx = idx[geo.segments_clear(origin, pk[idx])]
        for i in idx.tolist():
            link(node, new_node(int(kk[i]), pk[i], float(ang[i])), float(length[i]))

    def expand(j: int) -> None:
        """Tangents of circle j to every circle not yet expanded and to the goal, then arcs."""
        others = np.flatnonzero(~expanded)
        kk, pj, pk, length = geo.circle_tangents(j, others[others != j])
        aj = geo.quarter_angle(np.full(kk.size, j), pj)
        ak = geo.quarter_angle(kk, pk)
        ok = ~np.isnan(aj) & ~np.isnan(ak)
        cand = np.append(np.unique(kk[ok]), n + 1)
        seen = cand[~vis.blocked(j, cand)]
        goal_seen = seen.size > 0 and seen[-1] == n + 1
        idx = np.flatnonzero(ok & np.isin(kk, seen))
        idx = idx[geo.points_clear(pj[idx]) & geo.points_clear(pk[idx])]
        idx = idx[geo.segments_clear(pj[idx], pk[idx])]
        for i in idx.tolist():
            link(new_node(j, pj[i], float(aj[i])), new_node(int(kk[i]), pk[i], float(ak[i])),
                 float(length[i]))
        if goal_seen:
            attach_point(1, (gx, gy), np.array([j]))
        expanded[j] = True
        nodes = sorted(on_circle[j], key=node_angle.__getitem__)
        arcs = geo.free_arcs(j)
        where = []
        for v in nodes:
            t = node_angle[v]
            where.append(next((i for i, (lo, hi) in enumerate(arcs)
                               if lo - _EPS_ANGLE <= t <= hi + _EPS_ANGLE), -1))
        for (a, wa), (b, wb) in zip(zip(nodes, where), zip(nodes[1:], where[1:])):
            if wa == wb >= 0:
                link(a, b, r * (node_angle[b] - node_angle[a]))

    closed: set[int] = set()
    while heap:
        _, u = heapq.heappop(heap)
        if u in closed:
            continue
        closed.add(u)
        if u == 1:
            break
        if u == 0:
            seen = np.append(np.arange(n), n + 1)         # every corner and the goal
            seen = seen[~vis.blocked(n, seen)]
            attach_point(0, node_xy[0], seen[seen < n])
            sx, sy = node_xy[0]
            if seen.size and seen[-1] == n + 1 and geo.segments_clear(ends[:1], ends[1:]).all():
                link(0, 1, math.hypot(gx - sx, gy - sy))
        elif not expanded[node_circle[u]]:
            expand(node_circle[u])
        for v, cost in adj[u]:
            if v not in closed and g[u] + cost < g[v]:
                g[v] = g[u] + cost
                parent[v] = (u, cost)
                x, y = node_xy[v]
                heapq.heappush(heap, (g[v] + math.hypot(x - gx, y - gy), v))
    if 1 not in closed:
        return None
    chain, costs = [1], []
    while chain[-1] != 0:
        prev, cost = parent[chain[-1]]
        chain.append(prev)
        costs.append(cost)
    chain.reverse()
    points = [start] + [(node_xy[v][0] * cs, node_xy[v][1] * cs) for v in chain[1:-1]] + [goal]
    arcs = []
    for a, b in pairwise(chain):
        k = node_circle[a]
        arcs.append((float(geo.centre[k, 0] * cs), float(geo.centre[k, 1] * cs))
                    if k >= 0 and k == node_circle[b] else None)
    return ShortestPath(math.fsum(costs) * cs, tuple(points), tuple(arcs))
