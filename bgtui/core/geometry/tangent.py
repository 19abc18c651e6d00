"""Exact shortest paths keeping clearance R > 0 from the obstacles: the tangent graph (cell units).

A point is admissible iff its distance to the obstacles (occupied closed squares and the outside
of the map) is at least ``R``. The boundary of the admissible set is made of straight pieces and
circular arcs of radius ``R`` centred on convex corners; on each corner's circle only the quarter
in the corner's normal cone (opposite its occupied cell) is boundary. Shortest paths are tangent
segments and arcs on those quarters, found exactly (in floating point) by A* over the tangent
graph:

* nodes are tangent points on corner circles, start and goal;
* a segment edge is a common tangent of two corner circles (two outer, and two inner when the
  circles are at least ``2R`` apart) or a tangent from start/goal to a circle, kept when both
  tangent points lie on their circles' quarters and the whole segment keeps clearance ``R``;
* an arc edge joins consecutive tangent points on a circle when the arc between them keeps
  clearance ``R``.

A circle's tangents are built when A* first reaches it; a pair is screened first with the exact
clearance-0 visibility between the circle centres. Geometric decisions admit clearance
``R - 1e-9`` cell; the tolerance can only shorten the result, so it stays a lower bound. Every
expansion costs O(corners), so this is for small maps; big maps use the staircase relaxation of
:mod:`bgtui.core.geometry.inflate` on the rectangle mesh instead.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Generator
from itertools import pairwise

import numpy as np

from bgtui.core.geometry.obstacles import Obstacles
from bgtui.core.geometry.visibility import Visibility, convex_corners, exact_ends
from bgtui.core.model.grid import Grid
from bgtui.core.steps import finish

_EPS = 1e-9          # clearance tolerance in cell units
_EPS_ANGLE = 1e-9    # tolerance for a tangent point being on a quarter circle / free arc
_HALF_PI = math.pi / 2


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

    def __init__(self, grid: Grid, r: float, obstacles: Obstacles | None = None) -> None:
        self.occ = grid.occupied
        self.h, self.w = self.occ.shape
        self.r = r
        self.obstacles = obstacles if obstacles is not None else Obstacles(self.occ)
        x, y, ex, ey = convex_corners(self.occ)
        self.centre = np.stack([x, y], axis=1).astype(float)
        #: a corner's quarter circle spans angles [theta0, theta0 + pi/2], opposite its cell
        self.theta0 = np.arctan2(-ey, -ex) - math.pi / 4

    # -- admissibility ---------------------------------------------------------------------------
    def points_clear(self, p: np.ndarray) -> np.ndarray:
        """Points (n, 2) at distance r - eps or more from occupied cells and the map boundary
        (the obstacle model's exact distance)."""
        if not len(p):
            return np.zeros(0, dtype=bool)
        return self.obstacles.distance(np.asarray(p, dtype=float), cap=self.r)[0] >= (
            self.r - _EPS)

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


def corner_count(occ: np.ndarray) -> int:
    """The number of convex corners, on which the cost of :func:`shortest_clearance` depends."""
    return int(convex_corners(occ)[0].size)


Found = tuple[float, list[tuple[float, float]], list[tuple[float, float] | None]]


def shortest_clearance(occ: np.ndarray, start: tuple[float, float], goal: tuple[float, float],
                       r: float) -> Found | None:
    """(length, points, arcs) of the shortest path keeping clearance ``r`` (cell units).

    ``points`` are start, tangent points and goal; piece ``i`` joins ``points[i]`` to
    ``points[i + 1]``, straight when ``arcs[i]`` is None, else along the circle of radius ``r``
    about the corner ``arcs[i]``. None when start or goal is not admissible or the goal cannot
    be reached.
    """
    return finish(shortest_clearance_steps(occ, start, goal, r))


def shortest_clearance_steps(occ: np.ndarray, start: tuple[float, float],
                             goal: tuple[float, float], r: float,
                             obstacles: Obstacles | None = None
                             ) -> Generator[int, None, Found | None]:
    """:func:`shortest_clearance` as a generator: it yields (the circles expanded so far)
    after each piece of its set-up and each expansion, so that it can be reported and
    stopped (a 2000 x 2000 map of 1,182 corners took 0.95 s in one piece: the visibility
    tables 0.3 s, an expansion 40 ms); ``obstacles``, the model of ``occ`` if already built."""
    grid = Grid(occ, cell_size=1.0)
    geo = _Clearance(grid, r, obstacles)
    ends = np.array([start, goal], dtype=float)
    if not geo.points_clear(ends).all():
        return None
    yield 0
    exact = exact_ends(grid, start, goal)
    # A tangent keeping clearance r implies that the segment between the circle centres (or from
    # start/goal to the centre) is visible at clearance 0: an obstacle interior point on it would
    # be within r of the tangent. The exact clearance-0 test is cheap, so it screens pairs first.
    vis = yield from Visibility.build_steps(grid, exact)  # corners 0..n-1, start n, goal n+1
    yield 0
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
            yield int(expanded.sum())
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
    points = [tuple(ends[0])] + [node_xy[v] for v in chain[1:-1]] + [tuple(ends[1])]
    arcs: list[tuple[float, float] | None] = []
    for a, b in pairwise(chain):
        k = node_circle[a]
        arcs.append((float(geo.centre[k, 0]), float(geo.centre[k, 1]))
                    if k >= 0 and k == node_circle[b] else None)
    return math.fsum(costs), [(float(x), float(y)) for x, y in points], arcs
