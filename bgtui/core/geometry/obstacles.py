"""The obstacle model: one definition of the obstacles and every distance to them.

For an occupancy grid of ``W x H`` cells of side ``cs`` the workspace is the *open* rectangle
``(0, W cs) x (0, H cs)``. The obstacle set is::

    O = (union of the CLOSED occupied squares [c cs, (c+1) cs] x [r cs, (r+1) cs])
        U (the complement of the open workspace)

so touching an occupied square or the border is a collision, and the clearance of a point is
``dist(p, O)`` (Euclidean; 0 on or in ``O``). The engine works in cell units (``cs = 1``).

* :class:`Obstacles` -- exact ``dist(p, O)`` for many points with the square that realises it,
  the edge squares near boxes, and (:func:`hull_lower_bounds`) exact distances from convex
  hulls of control points, which the certifier bounds sub-curves with;
* :class:`LocalDistance` -- the optimiser's view: *signed* distance (negative inside a square)
  within a reach of a few cells, with its gradient, computed from the same squares;
* :func:`sampled_hits` -- the paper's sampled test (eq. 8 cell lookup on the padded square).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from bgtui.core.model.grid import Grid

# Points per block in the sampled tests.
_HIT_BLOCK = 8192


def _raster_hits(points: np.ndarray, raster: np.ndarray, pixel: float) -> np.ndarray:
    """Count points in blocked pixels of a square boolean raster or outside it.

    ``raster[i, j]`` covers ``[j pixel, (j+1) pixel) x [i pixel, (i+1) pixel)``; a point lands in
    pixel ``(floor(x / pixel), floor(y / pixel))``. Points outside ``[0, n pixel)^2`` (and NaN
    coordinates) count as hits. Counts are over the second-to-last axis of ``points``.

    Work goes in blocks of ``_HIT_BLOCK`` points so that the temporaries stay small enough to be
    reused by the allocator instead of being mapped afresh (page faults were half the time).
    """
    n = raster.shape[0]
    bordered = np.ones((n + 2, n + 2), dtype=bool)
    bordered[1:-1, 1:-1] = raster
    cells = bordered.ravel()
    flat_pts = points.reshape(-1, 2)
    hit = np.empty(len(flat_pts), dtype=bool)
    weights = np.array([1.0, n + 2.0])            # (col, row) -> col + row * (n + 2)
    for s in range(0, len(flat_pts), _HIT_BLOCK):
        ij = np.divide(flat_pts[s:s + _HIT_BLOCK], pixel)
        np.floor(ij, out=ij)
        np.fmin(ij, float(n), out=ij)             # fmin / fmax send NaN to the border as well
        np.fmax(ij, -1.0, out=ij)
        index = ij @ weights
        index += float(n + 3)                     # (+1, +1) into the bordered raster
        np.take(cells, index.astype(np.intp), out=hit[s:s + _HIT_BLOCK])
    return hit.reshape(points.shape[:-1]).sum(axis=-1)


def sampled_hits(points: np.ndarray, occ_padded: np.ndarray, cell_size: float) -> np.ndarray:
    """Number of infeasible sample points per curve: the GA's collision count.

    ``points`` has shape ``(P, m, 2)`` (P curves of m samples; any leading axes work, the count
    runs over the second-to-last axis) and ``occ_padded`` is the ``side x side`` occupancy of
    :meth:`Grid.padded` (``[row, col]``, row 0 at the bottom). A point ``(x, y)`` is in cell
    ``col = floor(x / cell_size)``, ``row = floor(y / cell_size)`` (eq. 8), so a point exactly on
    a cell boundary belongs to the cell above / to the right. It is infeasible when that cell is
    occupied (padding included) or lies outside the padded square, i.e. the point is outside
    ``[0, side * cell_size)^2``; NaN points are infeasible too. Returns int counts of shape
    ``(P,)``.

    This is a sampled test on cells: it does not see the boundary of a free cell touching an
    occupied one, nor what happens between samples. :func:`certify` is the exact test.
    """
    return _raster_hits(np.asarray(points, dtype=float), np.asarray(occ_padded, dtype=bool),
                        float(cell_size))


class Obstacles:
    """Precomputed look-ups for distances to ``O`` on one grid.

    * ``left[r, c]`` / ``right[r, c]``: the nearest occupied column ``<= c`` / ``>= c`` in row
      ``r`` (``-inf`` / ``+inf`` if none). For a point whose x lies in column ``c`` the nearest
      occupied square of row ``r`` is one of these two, which makes exact point and pixel
      distances a scan over rows only.
    * ``edge_keys``: sorted ``row * W + col`` of the occupied cells with a free 4-neighbour in
      the map. Every point of the boundary of the occupied union inside the open workspace
      lies in such a square, so for a connected set with a point outside the union the
      distance to the union is the distance to these squares.
    """

    def __init__(self, occupied: np.ndarray, cell_size: float = 1.0) -> None:
        occ = np.asarray(occupied, dtype=bool)
        self.height, self.width = occ.shape
        self.cs = float(cell_size)
        self.extent = (self.width * self.cs, self.height * self.cs)
        self.occ = occ
        cols = np.arange(self.width, dtype=float)
        self.left = np.maximum.accumulate(np.where(occ, cols, -np.inf), axis=1)
        self.right = np.minimum.accumulate(np.where(occ, cols, np.inf)[:, ::-1], axis=1)[:, ::-1]
        free = ~occ
        near_free = np.zeros_like(occ)
        near_free[1:, :] |= free[:-1, :]
        near_free[:-1, :] |= free[1:, :]
        near_free[:, 1:] |= free[:, :-1]
        near_free[:, :-1] |= free[:, 1:]
        self.edge_keys = np.flatnonzero(occ & near_free).astype(np.int64)

    def boundary(self, xy: np.ndarray) -> np.ndarray:
        """Signed distance to the workspace border, ``min(x, X - x, y, Y - y)`` (< 0 outside)."""
        x, y = xy[..., 0], xy[..., 1]
        return np.minimum(np.minimum(x, self.extent[0] - x), np.minimum(y, self.extent[1] - y))

    def distance(self, xy: np.ndarray, cap: float = np.inf
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(min(dist(p, O), cap'), col, row)`` for points ``xy`` of shape ``(N, 2)``.

        ``cap'`` is ``cap`` or the point's border distance, whichever is smaller, so the value
        is exact whenever it is below ``cap``. ``col, row`` is the occupied cell realising the
        distance, or ``(-1, -1)`` when the border (or the cap) is nearest.

        For a point in free cell ``(c, r)`` the distance to the squares of row ``r'`` is
        ``hypot(dx, dy)`` with ``dy = max(r' cs - y, y - (r'+1) cs, 0)`` and ``dx`` from the
        row's nearest occupied columns ``left[r', c]`` and ``right[r', c]``. Rows are scanned in
        windows ``|r' - r| <= k`` for ``k = 1, 4, 16, ...``; a point is settled once its
        distance is ``<= k cs``, as every row outside the window is at least that far.
        """
        cs = self.cs
        x, y = xy[:, 0], xy[:, 1]
        n = len(xy)
        dist = np.clip(np.minimum(self.boundary(xy), cap), 0.0, None)
        col = np.full(n, -1, dtype=np.int64)
        row = np.full(n, -1, dtype=np.int64)
        inside = dist > 0
        c = np.clip(np.floor(x / cs), 0, self.width - 1).astype(np.int64)
        r = np.clip(np.floor(y / cs), 0, self.height - 1).astype(np.int64)
        own = inside & self.occ[r, c]
        dist[own] = 0.0
        col[own], row[own] = c[own], r[own]
        todo = np.flatnonzero(inside & ~own)
        # a finite cap settles every point within its rows: scan them at once
        reach = max(1, min(int(np.ceil(cap / cs)), self.height)) if np.isfinite(cap) else 1
        while len(todo):
            self._scan_rows(todo, reach, c, r, x, y, dist, col, row)
            settled = dist[todo] <= reach * cs
            todo = todo[~settled]
            if reach >= self.height:
                break
            reach = min(4 * reach, self.height)
        return dist, col, row

    def _scan_rows(self, todo: np.ndarray, reach: int, c: np.ndarray, r: np.ndarray,
                   x: np.ndarray, y: np.ndarray, dist: np.ndarray, col: np.ndarray,
                   row: np.ndarray) -> None:
        """Lower ``dist[todo]`` (and set ``col, row``) to the nearest occupied square among the
        rows ``r - reach .. r + reach`` of each point, in place."""
        cs = self.cs
        offsets = np.arange(-reach, reach + 1)
        chunk = max(1, (1 << 18) // len(offsets))
        for s in range(0, len(todo), chunk):
            idx = todo[s:s + chunk]
            px, py, pc = x[idx, None], y[idx, None], c[idx, None]
            rows = r[idx, None] + offsets
            valid = (rows >= 0) & (rows < self.height)
            rows = np.clip(rows, 0, self.height - 1)
            dy = np.maximum(np.maximum(rows * cs - py, py - (rows + 1) * cs), 0.0)
            cl, cr = self.left[rows, pc], self.right[rows, pc]
            dxl = np.maximum(px - (cl + 1.0) * cs, 0.0)
            dxr = np.maximum(cr * cs - px, 0.0)
            right_nearer = dxr < dxl
            dx = np.where(right_nearer, dxr, dxl)
            d2 = np.where(valid, dx * dx + dy * dy, np.inf)
            k = np.argmin(d2, axis=1)
            lane = np.arange(len(idx))
            best = np.sqrt(d2[lane, k])
            better = best < dist[idx]
            hit, lane, k = idx[better], lane[better], k[better]
            dist[hit] = best[better]
            row[hit] = rows[lane, k]
            col[hit] = np.where(right_nearer[lane, k], cr[lane, k], cl[lane, k]).astype(np.int64)

    def signed(self, xy: np.ndarray, cap: float) -> tuple[np.ndarray, np.ndarray]:
        """Signed distance to ``O`` capped at ``cap`` (negative inside a square or outside the
        workspace: minus the depth) and its gradient, the unit vector away from the nearest
        obstacle point (zero where the cap is reached)."""
        cs = self.cs
        xy = np.asarray(xy, dtype=float)
        d, col, row = self.distance(xy, cap=cap)
        x, y = xy[:, 0], xy[:, 1]
        g = np.zeros_like(xy)
        out = d.copy()
        sq = col >= 0
        if sq.any():
            x0, y0 = col[sq] * cs, row[sq] * cs
            nx = np.clip(x[sq], x0, x0 + cs)
            ny = np.clip(y[sq], y0, y0 + cs)
            vx, vy = x[sq] - nx, y[sq] - ny
            n = np.hypot(vx, vy)
            ok = n > 0
            gs = np.zeros((int(sq.sum()), 2))
            gs[ok, 0], gs[ok, 1] = vx[ok] / n[ok], vy[ok] / n[ok]
            inside = ~ok                                     # in (or on) the square
            if inside.any():
                depth = np.stack([x[sq][inside] - x0[inside], x0[inside] + cs - x[sq][inside],
                                  y[sq][inside] - y0[inside], y0[inside] + cs - y[sq][inside]],
                                 axis=1)
                side = np.argmin(depth, axis=1)
                normals = np.array([[-1.0, 0.0], [1.0, 0.0], [0.0, -1.0], [0.0, 1.0]])
                gs[inside] = normals[side]
                idx = np.flatnonzero(sq)[inside]
                out[idx] = -depth[np.arange(len(side)), side]
            g[sq] = gs
        border = ~sq & (d < cap)
        if border.any():
            w_, h_ = self.extent
            b = np.stack([x[border], w_ - x[border], y[border], h_ - y[border]], axis=1)
            side = np.argmin(b, axis=1)
            inward = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
            g[border] = inward[side]
            out[border] = b[np.arange(len(side)), side]
        return np.minimum(out, cap), g

    def local(self, reach: int) -> "LocalDistance":
        """The optimiser's signed distance within ``reach`` cells (see :class:`LocalDistance`)."""
        return LocalDistance(self.occ, self.cs, reach, self)

    def pairs(self, lo: np.ndarray, hi: np.ndarray, reach: float
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Edge squares near boxes: ``(box index, col, row)`` for every edge square meeting the
        closed box ``[lo - reach, hi + reach]`` (``lo``, ``hi`` of shape ``(K, 2)``), grouped by
        box in increasing order. Squares not listed are farther than ``reach`` from the box."""
        cs, w, h = self.cs, self.width, self.height
        c0 = np.maximum(np.ceil((lo[:, 0] - reach) / cs) - 1, 0).astype(np.int64)
        c1 = np.minimum(np.floor((hi[:, 0] + reach) / cs), w - 1).astype(np.int64)
        r0 = np.maximum(np.ceil((lo[:, 1] - reach) / cs) - 1, 0).astype(np.int64)
        r1 = np.minimum(np.floor((hi[:, 1] + reach) / cs), h - 1).astype(np.int64)
        nrows = np.where(c1 >= c0, np.maximum(r1 - r0 + 1, 0), 0)
        box = np.repeat(np.arange(len(lo)), nrows)
        starts = np.cumsum(nrows) - nrows
        rows = r0[box] + (np.arange(len(box)) - starts[box])
        first = np.searchsorted(self.edge_keys, rows * w + c0[box], side="left")
        last = np.searchsorted(self.edge_keys, rows * w + c1[box], side="right")
        count = last - first
        box = np.repeat(box, count)
        begin = np.cumsum(count) - count
        keys = self.edge_keys[np.repeat(first - begin, count) + np.arange(len(box))]
        return box, keys % w, keys // w


@lru_cache(maxsize=16)
def of_grid(grid: Grid) -> Obstacles:
    """The obstacle model of a grid in its own units (for callers outside the engine)."""
    return Obstacles(grid.occupied, grid.cell_size)


def point_clearance(grid: Grid, xy: np.ndarray) -> np.ndarray:
    """Exact clearance ``dist(p, O)`` of points ``xy`` (shape ``(..., 2)``), shape ``(...)``.

    ``O`` is the union of the closed occupied squares and the outside of the open workspace
    ``(0, W cs) x (0, H cs)``, so the value is 0 for a point in or on an occupied square and
    for a point on or outside the border, and otherwise ``min(distance to the nearest occupied
    square, x, W cs - x, y, H cs - y)``. Only the rows of cells within that bound are scanned,
    and per row only the nearest occupied column on either side, so the cost per point is
    ``O(rows within reach)``.
    """
    pts = np.asarray(xy, dtype=float)
    flat = pts.reshape(-1, 2)
    return of_grid(grid).distance(flat)[0].reshape(pts.shape[:-1])


def _hull_gaps(ctrl: np.ndarray, normals: np.ndarray, qmin: np.ndarray, qmax: np.ndarray,
               box: np.ndarray, corner: np.ndarray, cs: float) -> np.ndarray:
    """Lower bounds, exact when positive, on ``dist(hull(ctrl[box]), square)`` per pair.

    ``corner`` ``(Np, 2)`` is each square's lower-left corner. For every unit axis ``u`` the gap
    ``max(min_S u.s - max_Q u.q, min_Q u.q - max_S u.s)`` is at most the distance of the two
    convex sets; the largest over the axes below equals it when they are disjoint, since the
    direction of a closest pair is then among them:

    * normals of all control point pairs ``Q_i Q_j`` (they include the hull's edge normals),
      projections precomputed per sub-curve in ``qmin`` / ``qmax``;
    * for each control point ``Q_i`` the direction to its nearest point ``s_i`` of the square
      (covers vertex-to-corner and vertex-to-edge closest pairs), with gap
      ``|s_i - Q_i| - max_j u_i.(Q_j - Q_i)``.

    When the sets intersect every gap is ``<= 0``.
    """
    q = ctrl[box]                                                   # (Np, m, 2)
    near = np.clip(q, corner[:, None, :], corner[:, None, :] + cs)
    d = near - q
    length = np.hypot(d[..., 0], d[..., 1])
    with np.errstate(invalid="ignore", divide="ignore"):
        u = np.where(length[..., None] > 0, d / length[..., None], 0.0)
    proj = (u[..., 0][:, :, None] * q[..., 0][:, None, :]          # proj[p, i, j] = u_i . Q_j
            + u[..., 1][:, :, None] * q[..., 1][:, None, :])
    own = np.einsum("pii->pi", proj)
    gap = (length + own - proj.max(axis=2)).max(axis=1)
    nx, ny = normals[box, :, 0], normals[box, :, 1]                 # (Np, A)
    base = nx * corner[:, 0:1] + ny * corner[:, 1:2]
    smin = base + cs * (np.minimum(nx, 0.0) + np.minimum(ny, 0.0))
    smax = base + cs * (np.maximum(nx, 0.0) + np.maximum(ny, 0.0))
    edge = np.maximum(smin - qmax[box], qmin[box] - smax).max(axis=1)
    return np.maximum(gap, edge)


def hull_lower_bounds(geo: Obstacles, ctrl: np.ndarray, reach: float) -> np.ndarray:
    """``LB_k <= dist(hull(ctrl[k]), O)`` for sub-curves ``ctrl`` ``(K, m, 2)``, each LB capped
    at ``reach`` and clipped at 0, exact below the cap when positive.

    ``LB = max(0, min(reach, border gap, gaps to the edge squares within reach of the box))``.
    The border gap ``min over control points of min(x, X - x, y, Y - y)`` is exact for the
    hull (a convex set meets a half-plane first at a vertex). Only edge squares are needed
    because every sub-curve handled here has an end point outside the occupied union (see
    :class:`Obstacles`). Squares whose box-to-box distance to the sub-curve's bounding box is
    ``>= reach`` are dropped without computing their gap.
    """
    m = ctrl.shape[1]
    lb = np.minimum(geo.boundary(ctrl).min(axis=1), reach)
    lo, hi = ctrl.min(axis=1), ctrl.max(axis=1)
    box, col, row = geo.pairs(lo, hi, reach)
    if len(box):
        cs = geo.cs
        corner = np.stack([col * cs, row * cs], axis=1).astype(float)
        gx = np.maximum(np.maximum(corner[:, 0] - hi[box, 0], lo[box, 0] - corner[:, 0] - cs), 0.0)
        gy = np.maximum(np.maximum(corner[:, 1] - hi[box, 1], lo[box, 1] - corner[:, 1] - cs), 0.0)
        keep = gx * gx + gy * gy < reach * reach
        box, corner = box[keep], corner[keep]
    if len(box):
        i, j = np.triu_indices(m, 1)
        e = ctrl[:, j, :] - ctrl[:, i, :]
        norm = np.hypot(e[..., 0], e[..., 1])
        with np.errstate(invalid="ignore", divide="ignore"):
            normals = np.where(norm[..., None] > 0,
                               np.stack([-e[..., 1], e[..., 0]], axis=-1) / norm[..., None], 0.0)
        proj = np.einsum("kad,kjd->kaj", normals, ctrl)
        gaps = _hull_gaps(ctrl, normals, proj.min(axis=2), proj.max(axis=2), box, corner, geo.cs)
        starts = np.concatenate([[0], np.flatnonzero(np.diff(box)) + 1])
        which = box[starts]
        lb[which] = np.minimum(lb[which], np.minimum.reduceat(gaps, starts))
    return np.maximum(lb, 0.0)


def segment_nearest(geo: Obstacles, a: np.ndarray, b: np.ndarray, reach: float
                     ) -> np.ndarray:
    """The point of segment ``ab`` nearest to ``O`` (up to ``reach``): for a clipped overlap
    with a square its middle (inside the square); otherwise the best of ``a``, ``b`` and the
    projections of the nearby squares' corners onto the segment (a closest pair of a segment
    and a box always involves one of these)."""
    lo, hi = np.minimum(a, b)[None, :], np.maximum(a, b)[None, :]
    _, col, row = geo.pairs(lo, hi, reach)
    cands = [a, b]
    if len(col):
        cs, d = geo.cs, b - a
        sq0 = np.stack([col * cs, row * cs], axis=1).astype(float)
        sq1 = sq0 + cs
        with np.errstate(divide="ignore", invalid="ignore"):
            t0 = (sq0 - a) / d
            t1 = (sq1 - a) / d
        flat = d == 0
        inside_axis = (a >= sq0) & (a <= sq1)
        enter = np.where(flat, np.where(inside_axis, -np.inf, np.inf), np.minimum(t0, t1))
        leave = np.where(flat, np.where(inside_axis, np.inf, -np.inf), np.maximum(t0, t1))
        t_in = np.maximum(enter.max(axis=1), 0.0)
        t_out = np.minimum(leave.min(axis=1), 1.0)
        cross = t_in <= t_out
        if cross.any():
            k = int(np.flatnonzero(cross)[0])
            return a + 0.5 * (t_in[k] + t_out[k]) * d
        dd = float(d @ d)
        if dd > 0:
            corners = np.concatenate([sq0, sq1, np.stack([sq0[:, 0], sq1[:, 1]], axis=1),
                                      np.stack([sq1[:, 0], sq0[:, 1]], axis=1)])
            t = np.clip((corners - a) @ d / dd, 0.0, 1.0)
            cands.extend(a + t[:, None] * d)
    pts = np.array(cands)
    dist, _, _ = geo.distance(pts)
    return pts[int(np.argmin(dist))]


class LocalDistance:
    """Signed distance from points to the nearest occupied closed square within reach.

    Cells outside the map count as occupied, so the boundary is an obstacle too. Only squares
    within ``reach`` cells of a point's cell are examined, so distances above
    ``reach * cell_size`` are reported as that cap; inside a square the value is minus the
    depth to its nearest edge. The gradient is the unit vector away from the nearest obstacle
    point (the outward edge normal inside a square).

    With ``reach == 1`` (clearance plus margin within one cell) the eight neighbours of a
    point's cell are all that matter, and the distance is the least of up to four edge
    distances and four corner distances, picked with a precomputed 8-neighbour mask per cell:
    exact, and several times faster than the general search used for larger reach.
    """

    # neighbour order: left, right, below, above, bottom-left, bottom-right, top-left, top-right
    _NEIGHBOURS = ((-1, 0), (1, 0), (0, -1), (0, 1), (-1, -1), (1, -1), (-1, 1), (1, 1))

    def __init__(self, occupied: np.ndarray, cell_size: float, reach: int,
                 model: "Obstacles | None" = None) -> None:
        h, w = occupied.shape
        self.k = reach
        self.cs = cell_size
        self.model = model if model is not None else Obstacles(occupied, cell_size)
        pad = np.ones((h + 2 * reach + 2, w + 2 * reach + 2), dtype=bool)
        pad[reach + 1 : reach + 1 + h, reach + 1 : reach + 1 + w] = occupied
        self.pad = pad
        self.shape = (h, w)
        r = np.arange(-reach, reach + 1)
        self.offsets = np.stack(np.meshgrid(r, r, indexing="ij"), axis=-1).reshape(-1, 2)
        if reach == 1:
            # per cell (including a ring outside the map): self-occupied flag and 8 neighbours
            o = reach + 1
            core = pad[o - 1 : o + h + 1, o - 1 : o + w + 1]  # rows -1..h, cols -1..w
            big = np.ones((h + 4, w + 4), dtype=bool)
            big[1:-1, 1:-1] = core
            # one byte per cell: bit j set when neighbour j is free (a cell's 8 flags in 1 byte
            # keep the table small on big maps; the float offsets are made per query)
            bits = np.zeros((h + 2, w + 2), dtype=np.uint8)
            for j, (dc, dr) in enumerate(self._NEIGHBOURS):
                bits |= (~big[1 + dr : h + 3 + dr, 1 + dc : w + 3 + dc]).astype(np.uint8) << j
            self.free_bits = bits.ravel()
            self.self_occ_flat = core.ravel()

    def __call__(self, pts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Distances (S,) and unit gradients (S, 2) at every point."""
        d, active, g = self.active(pts, np.inf)
        full = np.zeros((len(pts), 2))
        full[active] = g
        return d, full

    def active(self, pts: np.ndarray,
               below: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Distances (S,), the indices where the distance is below ``below`` (at most the cap),
        and the gradients (A, 2) at just those points -- the only ones a hinge penalty sees."""
        if self.k == 1:
            return self._eight(pts, below)
        d, g = self._general(pts)
        act = np.flatnonzero(d < np.minimum(below, self.k * self.cs))
        return d, act, g[act]

    _SHIFTS = np.arange(8, dtype=np.uint8)[:, None]
    _EDGE_GRAD = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
    _CORNER_SIGN = np.array([[1.0, 1.0], [-1.0, 1.0], [1.0, -1.0], [-1.0, -1.0]])

    def _eight(self, pts: np.ndarray,
               below: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        cs = self.cs
        h, w = self.shape
        col = np.floor(np.clip(pts[:, 0] / cs, -1.0, w + 0.999999)).astype(np.int64)
        row = np.floor(np.clip(pts[:, 1] / cs, -1.0, h + 0.999999)).astype(np.int64)
        cell = (row + 1) * (w + 2) + (col + 1)
        free = np.take(self.free_bits, cell)
        inside_all = np.take(self.self_occ_flat, cell)
        d = np.full(len(pts), cs)
        # a free cell whose eight neighbours are free is a cell (the cap) from any obstacle:
        # only the others need the distances (in open maps, few of them)
        ix = np.flatnonzero((free != 255) | inside_all)
        if not len(ix):
            return d, ix, np.empty((0, 2))
        free, inside = free[ix], inside_all[ix]
        lx = pts[ix, 0] - col[ix] * cs
        by = pts[ix, 1] - row[ix] * cs
        rx = cs - lx
        ty = cs - by
        lx2, rx2, by2, ty2 = lx * lx, rx * rx, by * by, ty * ty
        # laid out (8, S): numpy reduces across 8 long rows far faster than along short ones
        cand = np.empty((8, len(ix)))
        cand[0], cand[1], cand[2], cand[3] = lx, rx, by, ty
        np.sqrt(lx2 + by2, out=cand[4])
        np.sqrt(rx2 + by2, out=cand[5])
        np.sqrt(lx2 + ty2, out=cand[6])
        np.sqrt(rx2 + ty2, out=cand[7])
        # 0 for an occupied neighbour, one cell (the cap) for a free one
        cand += ((free[None, :] >> self._SHIFTS) & 1) * cs
        dd = np.minimum(np.minimum.reduce(cand, axis=0), cs)
        if inside.any():
            dd[inside] = -np.minimum(np.minimum(lx, rx), np.minimum(by, ty))[inside]
        d[ix] = dd
        below_ix = below[ix] if np.ndim(below) else below
        sub = np.flatnonzero(dd < np.minimum(below_ix, cs))
        act = ix[sub]
        g = np.empty((len(sub), 2))
        if len(sub):
            a_in = inside[sub]
            j = np.argmin(cand[:, sub], axis=0)
            edge = (j < 4) & ~a_in
            g[edge] = self._EDGE_GRAD[j[edge]]
            corner = (j >= 4) & ~a_in
            if corner.any():
                ai, jc = sub[corner], j[corner] - 4
                sx = self._CORNER_SIGN[jc, 0]
                sy = self._CORNER_SIGN[jc, 1]
                vx = np.where(sx > 0, lx[ai], rx[ai]) * sx
                vy = np.where(sy > 0, by[ai], ty[ai]) * sy
                n = np.maximum(np.hypot(vx, vy), 1e-300)
                g[corner, 0], g[corner, 1] = vx / n, vy / n
            if a_in.any():
                ai = sub[a_in]
                depth = np.stack([lx[ai], rx[ai], by[ai], ty[ai]], axis=1)
                g[a_in] = -self._EDGE_GRAD[np.argmin(depth, axis=1)]
        return d, act, g

    def _general(self, pts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Signed distance, capped at the reach, and its gradient, from the row scan of
        :meth:`Obstacles.distance` (cost per point: the rows within reach, not their squares)."""
        return self.model.signed(pts, self.k * self.cs)
