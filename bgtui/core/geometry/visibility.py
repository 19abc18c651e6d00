"""Exact visibility of segments on a grid map (clearance 0), in cell units.

A segment is visible iff no open piece of it lies in the interior of an occupied cell, a piece
running along a grid line has a free cell on at least one side (cells outside the map count as
occupied), and at every grid vertex it passes through it does not cross a pinch (two occupied
cells meeting only at that corner). Points are exact fractions scaled by a common denominator to
integers, and the segment is walked column by column with one prefix-sum query per column, so
every decision is exact.

Used by :mod:`bgtui.core.geometry.tangent` to screen pairs of corners cheaply and by the tests as
the reference of what "visible" means.
"""

from __future__ import annotations

import math
from collections.abc import Generator
from typing import TYPE_CHECKING

import numpy as np

from bgtui.core.model.grid import Grid

if TYPE_CHECKING:
    from fractions import Fraction  # imported where it is used: only a few queries need it

_INT64_LIMIT = 2**30  # scaled coordinates below this keep every product exact in int64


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


def convex_corners(occ: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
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


def free_cells_at(grid: Grid, x: Fraction, y: Fraction) -> list[tuple[int, int]]:
    """The free cells whose closed squares hold the point (cell units); empty if none.

    The point is in the closure of the free space iff the list is not empty.
    """
    if not (0 <= x <= grid.width and 0 <= y <= grid.height):
        return []
    cols = (x.numerator - 1, x.numerator) if x.denominator == 1 else (math.floor(x),)
    rows = (y.numerator - 1, y.numerator) if y.denominator == 1 else (math.floor(y),)
    return [(c, r) for c in cols for r in rows if grid.is_free(c, r)]


class Visibility:
    """Exact visibility among convex corners (nodes 0..n-1), start (node n) and goal (node n+1).

    Coordinates are exact integers: corners at scale 1 and all nodes at scale s, the least common
    denominator of start and goal in cell units. That scale uses int64 when every product stays
    below 2^63, else Python integers (object arrays), and then corner-to-corner tests still run in
    int64 at scale 1.
    """

    def __init__(self, grid: Grid, ends: list[tuple[Fraction, Fraction]],
                 tables: tuple["_Tables", "_Tables"] | None = None) -> None:
        occ = grid.occupied
        self.tables = tables if tables is not None else (_Tables(occ), _Tables(occ.T))
        cx, cy, ex, ey = convex_corners(occ)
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

    @classmethod
    def build_steps(cls, grid: Grid, ends: list[tuple[Fraction, Fraction]]
                    ) -> Generator[int, None, "Visibility"]:
        """The same, as a generator that yields between its two tables (each a few prefix
        sums over the whole map: 0.15 s on a 2000 x 2000 map); returns it."""
        first = _Tables(grid.occupied)
        yield 0
        second = _Tables(grid.occupied.T)
        yield 0
        return cls(grid, ends, (first, second))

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


def exact_ends(grid: Grid, start: tuple[float, float],
                goal: tuple[float, float]) -> list[tuple[Fraction, Fraction]]:
    """Start and goal in cell units, as exact fractions of the given floats."""
    from fractions import Fraction

    cs = Fraction(grid.cell_size)
    return [(Fraction(p[0]) / cs, Fraction(p[1]) / cs) for p in (start, goal)]


