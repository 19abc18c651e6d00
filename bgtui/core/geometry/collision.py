"""Collision tests for paths on a grid workspace: a fast sampled test for the GA, exact
point clearances, and an exact certifier for a final path.

Obstacle set
------------
For a :class:`~bgtui.core.model.grid.Grid` of ``W x H`` cells of side ``cs`` the workspace is the
*open* rectangle ``(0, W cs) x (0, H cs)`` in the local frame. The obstacle set is::

    O = (union of the CLOSED occupied squares [c cs, (c+1) cs] x [r cs, (r+1) cs])
        U (the complement of the open workspace)

so the padding cells of :meth:`Grid.padded` (outside the map) and the map's own border count as
obstacle, and *touching* an occupied square or the border is a collision. The clearance of a
point is ``dist(p, O)`` (Euclidean; 0 on or in ``O``) and a path with clearance requirement
``R >= 0`` is feasible iff ``dist(curve, O) > R`` (strictly; for ``R = 0`` this is "the curve
never touches O").

What is here
------------
* :func:`sampled_hits` -- the GA's cheap test: count sampled points that fall in an occupied
  cell of the padded square (eq. 8 cell lookup) or outside it. :class:`ClearanceField` is the
  same test against a precomputed sub-cell raster of the points within ``R`` of ``O``.
* :func:`point_clearance` -- exact ``dist(p, O)`` for many points.
* :func:`certify` -- decides feasibility of a :class:`~bgtui.core.curves.bezier.Path` on the curve
  itself (not on samples) by branch and bound over de Casteljau subdivisions, and brackets the
  curve's clearance.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from bgtui.core.curves.bezier import Path, split
from bgtui.core.model.grid import Grid

# Subdivision limits of the certifier: parameter intervals never get shorter than 2^-MAX_DEPTH,
# and a level holding more sub-curves than MAX_LEAVES is not refined further (the answer is then
# "undecided").
MAX_DEPTH = 40
MAX_LEAVES = 20000
# The certifier cuts every curved segment into 2^_FIRST_CUT pieces to start with and then each
# unsettled piece into 2^_STEP_CUT per level (a few halvings per level saves numpy overhead).
_FIRST_CUT = 4
_STEP_CUT = 3
# Points per block in the sampled tests.
_HIT_BLOCK = 8192


# ---------------------------------------------------------------------------------------------
# Sampled tests for the GA
# ---------------------------------------------------------------------------------------------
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


# ---------------------------------------------------------------------------------------------
# Per-grid geometry (cached)
# ---------------------------------------------------------------------------------------------
class _Geometry:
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

    def __init__(self, grid: Grid) -> None:
        occ = grid.occupied
        self.width, self.height = grid.width, grid.height
        self.cs = grid.cell_size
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
        reach = 1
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
def _geometry(grid: Grid) -> _Geometry:
    return _Geometry(grid)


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
    return _geometry(grid).distance(flat)[0].reshape(pts.shape[:-1])


class ClearanceField:
    """A sub-cell raster of the points within ``clearance`` of ``O``, for the GA's sampled test.

    The padded square ``[0, side cs)^2`` is cut into ``(side resolution)^2`` pixels of side
    ``pixel = cs / resolution``; ``blocked[i, j]`` (row ``i`` from the bottom) is True when the
    closed pixel ``[j pixel, (j+1) pixel] x [i pixel, (i+1) pixel]`` comes within ``clearance``
    of ``O``, i.e. its box-to-box distance to some occupied square or to the border is
    ``<= clearance``. Pixels in the padding are blocked.

    :meth:`hits` is therefore conservative: every point with ``dist(p, O) <= clearance`` is
    counted (its pixel contains it), and so may be a point up to one pixel diagonal
    (``pixel * sqrt(2)``) farther than that.
    With ``clearance = 0`` the blocked pixels are the ones touching an occupied square or the
    border, one pixel ring more than :func:`sampled_hits` marks.
    """

    def __init__(self, grid: Grid, clearance: float, resolution: int = 4) -> None:
        if not (np.isfinite(clearance) and clearance >= 0):
            raise ValueError(f"clearance must be a finite number >= 0, got {clearance!r}")
        if int(resolution) != resolution or resolution < 1:
            raise ValueError(f"resolution must be a positive whole number, got {resolution!r}")
        geo = _geometry(grid)
        self.clearance = float(clearance)
        self.resolution = int(resolution)
        self.pixel = grid.cell_size / self.resolution
        res, cs, h = self.resolution, geo.cs, self.pixel
        nx, ny = geo.width * res, geo.height * res
        px0, py0 = np.arange(nx) * h, np.arange(ny) * h
        px1, py1 = px0 + h, py0 + h
        pcol, prow = np.arange(nx) // res, np.arange(ny) // res
        # squared box distance from each map pixel to O, starting with the border
        border = np.minimum(np.minimum(px0, geo.extent[0] - px1)[None, :],
                            np.minimum(py0, geo.extent[1] - py1)[:, None])
        d2 = np.clip(border, 0.0, None) ** 2
        # per cell row r': the x gap from pixel column j to the nearest occupied square of r'
        dxl = np.maximum(px0[None, :] - (geo.left[:, pcol] + 1.0) * cs, 0.0)
        dxr = np.maximum(geo.right[:, pcol] * cs - px1[None, :], 0.0)
        dx2 = np.minimum(dxl, dxr) ** 2                       # (H, nx)
        reach = int(min(np.ceil(self.clearance / cs) + 1, geo.height))
        for dr in range(-reach, reach + 1):
            rows = prow + dr
            ok = (rows >= 0) & (rows < geo.height)
            rr = rows[ok]
            dy = np.maximum(np.maximum(rr * cs - py1[ok], py0[ok] - (rr + 1) * cs), 0.0)
            d2[ok] = np.minimum(d2[ok], dx2[rr] + (dy * dy)[:, None])
        side = grid.side * res
        blocked = np.ones((side, side), dtype=bool)
        slack = 1e-12 * max(geo.extent)                       # rounding goes the safe way
        blocked[:ny, :nx] = d2 <= (self.clearance + slack) ** 2
        blocked.flags.writeable = False
        self.blocked = blocked

    def hits(self, points: np.ndarray) -> np.ndarray:
        """Per-curve count of points in blocked pixels or outside the padded square.

        ``points`` ``(P, m, 2)`` -> ``(P,)`` ints, pixel of a point by
        ``(floor(x / pixel), floor(y / pixel))`` as in :func:`sampled_hits`.
        """
        return _raster_hits(np.asarray(points, dtype=float), self.blocked, self.pixel)


# ---------------------------------------------------------------------------------------------
# Exact certification
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Certificate:
    """The certifier's verdict on a path.

    * ``feasible`` -- True only with a proof that ``dist(curve, O) > R``.
    * ``reason`` -- one line: ``"clear"``, or what went wrong and where, e.g.
      ``"segment 2 enters occupied cell (5, 7) near (55, 72.1)"`` (segments are numbered from
      0 as in ``Path.segments``, cells are map ``(col, row)``, points are local coordinates).
    * ``witness`` -- a point on the curve that comes within ``R`` (+ the tolerance ``eps``) of
      ``O``, or where an undecided search stopped; None when feasible.
    * ``min_clearance`` -- a lower bound ``L`` on ``dist(curve, O)``; see :func:`certify`.
    """

    feasible: bool
    reason: str
    witness: tuple[float, float] | None
    min_clearance: float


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


def _lower_bounds(geo: _Geometry, ctrl: np.ndarray, reach: float) -> np.ndarray:
    """``LB_k <= dist(hull(ctrl[k]), O)`` for sub-curves ``ctrl`` ``(K, m, 2)``, each LB capped
    at ``reach`` and clipped at 0, exact below the cap when positive.

    ``LB = max(0, min(reach, border gap, gaps to the edge squares within reach of the box))``.
    The border gap ``min over control points of min(x, X - x, y, Y - y)`` is exact for the
    hull (a convex set meets a half-plane first at a vertex). Only edge squares are needed
    because every sub-curve handled here has an end point outside the occupied union (see
    :class:`_Geometry`). Squares whose box-to-box distance to the sub-curve's bounding box is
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


def _segment_nearest(geo: _Geometry, a: np.ndarray, b: np.ndarray, reach: float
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


@lru_cache(maxsize=64)
def _cut_matrix(m: int, halvings: int) -> np.ndarray:
    """The ``(2^halvings m, m)`` matrix of repeated de Casteljau halving at ``t = 1/2``: rows
    ``j m .. (j+1) m - 1`` map ``m`` control points to those of the piece over
    ``[j, j + 1] / 2^halvings`` (the halvings applied to the identity, so all weights are
    ``>= 0`` and exact dyadic fractions for the degrees used)."""
    mats = np.eye(m)[None]
    for _ in range(halvings):
        left, right = split(mats, 0.5)
        mats = np.stack([left, right], axis=1).reshape(-1, m, m)
    out = mats.reshape(-1, m)
    out.flags.writeable = False
    return out


def _cut(ctrl: np.ndarray, seg_of: np.ndarray, halvings: int
         ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Cut sub-curves ``(K, m, 2)`` into ``2^halvings`` pieces each, in parameter order.

    Returns the pieces ``(K 2^h, m, 2)``, their segment numbers, and the new interior cut
    points (points on the curve, shared end points of consecutive pieces) with theirs."""
    k, m = ctrl.shape[0], ctrl.shape[1]
    n = 1 << halvings
    pieces = (_cut_matrix(m, halvings) @ ctrl).reshape(k, n, m, 2)
    cuts = pieces[:, :-1, -1, :].reshape(-1, 2)
    return (pieces.reshape(k * n, m, 2), np.repeat(seg_of, n), cuts, np.repeat(seg_of, n - 1))


def _fmt(v: float) -> str:
    return f"{v:.6g}"


def _describe(geo: _Geometry, seg: int, p: np.ndarray, dist: float, col: int, row: int,
              clearance: float, eps: float) -> str:
    """The one-line reason for a witness ``p`` of segment ``seg`` at clearance ``dist``."""
    where = f"near ({_fmt(p[0])}, {_fmt(p[1])})"
    if col < 0:
        b = float(geo.boundary(p))
        if b < -eps:
            return f"segment {seg} leaves the workspace {where}"
        if dist <= eps:
            return f"segment {seg} touches the workspace border {where}"
        return (f"segment {seg} comes within {_fmt(clearance)} of the workspace border "
                f"(distance {_fmt(dist)}) {where}")
    cs = geo.cs
    depth = min(p[0] - col * cs, (col + 1) * cs - p[0], p[1] - row * cs, (row + 1) * cs - p[1])
    if depth > eps:
        return f"segment {seg} enters occupied cell ({col}, {row}) {where}"
    if dist <= eps:
        return f"segment {seg} touches occupied cell ({col}, {row}) {where}"
    return (f"segment {seg} comes within {_fmt(clearance)} of occupied cell ({col}, {row}) "
            f"(distance {_fmt(dist)}) {where}")


def certify(path: Path, grid: Grid, clearance: float = 0.0) -> Certificate:
    """Decide exactly whether ``dist(path, O) > clearance``, on the curve itself.

    Let ``R = clearance`` and ``eps = 1e-9 * max(W cs, H cs, max |control coordinate|)``; ``eps``
    exceeds the floating-point error of the subdivisions and distance formulas by orders of
    magnitude.

    **Semantics.** ``feasible=True`` is a proof that ``dist(curve, O) > R + eps``, hence that
    the path never touches an occupied (closed) square, stays strictly inside the workspace and
    keeps a clearance strictly greater than ``R``. ``feasible=False`` means either

    * a point of the curve with clearance ``<= R + eps`` was found -- the ``witness``; with
      ``R = 0`` it lies in, on, or within ``eps`` of ``O`` (a near-touch counts as touching), or
    * the search hit its limits (sub-curves of parameter length ``2^-MAX_DEPTH``, or more than
      ``MAX_LEAVES`` in a level) without deciding: "undecided ... treated as infeasible".

    So the only possible error is rejecting a curve whose clearance is within ``eps`` above
    ``R`` (or that the search could not settle); an accepted curve is always safe.

    **Method.** Branch and bound over de Casteljau subdivisions of every segment:

    * the upper bound ``U`` of the clearance is the least exact point clearance of points on
      the curve: the end points of the 16 equal-parameter pieces of every segment, then every
      new cut point (end points of sub-curves lie on the curve);
    * a sub-curve's lower bound ``LB`` is the exact distance from the convex hull of its control
      points (which contains it) to ``O``, capped at ``U + eps`` (:func:`_lower_bounds`);
    * with ``tol = max(1e-6 min(cs, U), eps)`` a sub-curve is settled when ``LB > T``, where
      ``T = max(U - tol, R + eps)`` while no witness is known and ``T = U - tol`` after;
      otherwise it is cut into 8 equal-parameter pieces (three de Casteljau halvings);
    * a degree-1 piece is its own hull, so its ``LB`` is its exact clearance: it is settled at
      once and its nearest point to ``O`` joins ``U``;
    * once ``U <= R + eps`` the path is infeasible and the witness is the point realising
      ``U``; the search goes on only to sharpen ``min_clearance``, and stops when ``U = 0``.

    ``min_clearance`` is the least ``LB`` over all settled or abandoned sub-curves, or ``U`` if
    smaller: a proven lower bound on ``dist(curve, O)`` and, when the search finishes, within
    ``tol`` of it. It is ``> R + eps`` when ``feasible`` and ``<= R + eps`` when a witness was
    found.
    """
    R = float(clearance)
    if not (np.isfinite(R) and R >= 0):
        raise ValueError(f"clearance must be a finite number >= 0, got {clearance!r}")
    for k, seg in enumerate(path.segments):
        if not np.all(np.isfinite(seg)):
            return Certificate(False, f"segment {k} has a non-finite control point", None, 0.0)
    geo = _geometry(grid)
    scale = max(geo.extent[0], geo.extent[1],
                max(float(np.abs(s).max()) for s in path.segments))
    eps = 1e-9 * scale

    U, wit, wit_seg = np.inf, np.zeros(2), -1           # upper bound and where it is attained

    def offer(points: np.ndarray, segs: np.ndarray) -> None:
        nonlocal U, wit, wit_seg
        d = geo.distance(points, cap=U)[0]
        i = int(np.argmin(d))
        if d[i] < U:
            U, wit, wit_seg = float(d[i]), points[i], int(segs[i])

    # live sub-curves grouped by number of control points: {m: (ctrl (K, m, 2), segment (K,))}
    groups: dict[int, tuple[np.ndarray, np.ndarray]] = {}
    for m in sorted({len(seg) for seg in path.segments}):
        seg_of = np.array([k for k, seg in enumerate(path.segments) if len(seg) == m])
        ctrl = np.stack([path.segments[k] for k in seg_of])
        pieces, piece_seg, _, _ = _cut(ctrl, seg_of, _FIRST_CUT)
        starts = pieces[:, 0].reshape(len(ctrl), -1, 2)
        seeds = np.concatenate([starts, ctrl[:, -1:]], axis=1)   # per segment, in path order
        offer(seeds.reshape(-1, 2), np.repeat(seg_of, seeds.shape[1]))
        groups[m] = (pieces, piece_seg) if m > 2 else (ctrl, seg_of)   # lines stay whole

    low = np.inf
    depth = _FIRST_CUT                                   # halvings behind the curved pieces
    abandoned: tuple[float, np.ndarray, int] | None = None   # worst unsettled sub-curve
    while groups and U > 0:
        found = U <= R + eps
        tol = max(1e-6 * min(geo.cs, U), eps)
        T = U - tol if found else max(U - tol, R + eps)
        reach = U + eps
        nxt: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        for m, (ctrl, seg_of) in groups.items():
            lb = _lower_bounds(geo, ctrl, reach)
            done = lb > T
            if done.any():
                low = min(low, float(lb[done].min()))
            open_ = np.flatnonzero(~done)
            if m == 2:                                  # straight pieces: LB is exact
                for k in open_:
                    p = _segment_nearest(geo, ctrl[k, 0], ctrl[k, 1], reach)
                    d_line = min(float(geo.distance(p[None])[0][0]), float(lb[k]))
                    low = min(low, float(lb[k]))
                    if d_line < U:
                        U, wit, wit_seg = d_line, p, int(seg_of[k])
                continue
            if len(open_) == 0:
                continue
            ctrl, seg_of, lb = ctrl[open_], seg_of[open_], lb[open_]
            if depth + _STEP_CUT > MAX_DEPTH or len(ctrl) << _STEP_CUT > MAX_LEAVES:
                k = int(np.argmin(lb))
                low = min(low, float(lb[k]))
                if abandoned is None or lb[k] < abandoned[0]:
                    abandoned = (float(lb[k]), ctrl[k, 0], int(seg_of[k]))
                continue
            ctrl, seg_of, cuts, cut_seg = _cut(ctrl, seg_of, _STEP_CUT)
            offer(cuts, cut_seg)
            nxt[m] = (ctrl, seg_of)
        groups = nxt
        depth += _STEP_CUT

    min_clear = 0.0 if U <= 0 else float(max(0.0, min(low, U)))
    if U > R + eps and abandoned is not None:
        _, p, k = abandoned
        return Certificate(False, f"segment {k} undecided within subdivision limit near "
                           f"({_fmt(p[0])}, {_fmt(p[1])}): treated as infeasible",
                           (float(p[0]), float(p[1])), min_clear)
    if U > R + eps:
        return Certificate(True, "clear", None, min_clear)
    dist, col, row = geo.distance(wit[None])
    reason = _describe(geo, wit_seg, wit, float(dist[0]), int(col[0]), int(row[0]), R, eps)
    return Certificate(False, reason, (float(wit[0]), float(wit[1])), min_clear)
