"""The obstacle model: one definition of the obstacles and every distance to them.

For an occupancy grid of ``W x H`` cells of side ``cs`` the workspace is the *open* rectangle
``(0, W cs) x (0, H cs)``. The obstacle set is::

    O = (union of the CLOSED occupied squares [c cs, (c+1) cs] x [r cs, (r+1) cs])
        U (the complement of the open workspace)

so touching an occupied square or the border is a collision, and the clearance of a point is
``dist(p, O)`` (Euclidean; 0 on or in ``O``). The engine works in cell units (``cs = 1``).

* :class:`Obstacles` -- exact ``dist(p, O)`` for many points with the square that realises it,
  its signed version with gradient, and the edge squares near boxes;
* :mod:`bgtui.core.geometry.hulls` -- exact distances from convex hulls of control points and
  from segments, which the certifier bounds sub-curves with;
* :mod:`bgtui.core.geometry.nearby` -- the optimiser's view: signed distance within a reach of
  a cell or a few, with its gradient, from the same squares (a fast path for one cell);
* :func:`sampled_hits` -- the paper's sampled test (eq. 8 cell lookup on the padded square).
"""

from __future__ import annotations

from collections.abc import Generator
from functools import lru_cache
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from bgtui.core.model.grid import Grid

if TYPE_CHECKING:
    from bgtui.core.geometry.nearby import LocalDistance


class RasterHits:
    """Count points in blocked pixels of a square boolean raster or outside it.

    ``raster[i, j]`` covers ``[j pixel, (j+1) pixel) x [i pixel, (i+1) pixel)``; a point lands in
    pixel ``(floor(x / pixel), floor(y / pixel))``. Points outside ``[0, n pixel)^2`` (and NaN
    coordinates) count as hits. Made once per raster (the GA asks every generation), called
    with points of any leading shape; counts are over the second-to-last axis.
    """

    def __init__(self, raster: np.ndarray, pixel: float) -> None:
        n = raster.shape[0]
        bordered = np.ones((n + 2, n + 2), dtype=bool)
        bordered[1:-1, 1:-1] = raster
        self.cells = bordered.ravel()
        self.n = n
        self.pixel = float(pixel)
        self.stride = float(n + 2)                    # (col, row) -> col + row * (n + 2)

    def of_xy(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """The counts for points given as coordinate arrays ``x`` and ``y`` of one shape,
        over their last axis: the same as calling with the points stacked."""
        n, pixel = self.n, self.pixel
        # x / 1.0 is x exactly: the cell-unit GA skips the division
        col = np.floor(x) if pixel == 1.0 else np.floor(np.divide(x, pixel))
        row = np.floor(y) if pixel == 1.0 else np.floor(np.divide(y, pixel))
        np.fmin(col, float(n), out=col)               # fmin / fmax send NaN to the border too
        np.fmax(col, -1.0, out=col)
        np.fmin(row, float(n), out=row)
        np.fmax(row, -1.0, out=row)
        row *= self.stride
        col += row                                    # col + row * (n + 2), exact in floats
        col += float(n + 3)                           # (+1, +1) into the bordered raster
        return np.count_nonzero(np.take(self.cells, col.astype(np.intp)), axis=-1)

    def __call__(self, points: np.ndarray) -> np.ndarray:
        return self.of_xy(points[..., 0], points[..., 1])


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
    return RasterHits(np.asarray(occ_padded, dtype=bool), cell_size)(
        np.asarray(points, dtype=float))


#: rows a step of :meth:`Obstacles.build_steps` takes (256 rows of 8000 cells: ~50 ms)
BUILD_ROWS = 256
#: cells a side of the blocks of :attr:`Obstacles.block_floor`
BLOCK = 16
#: growth steps of the blocks' distances a step of :meth:`Obstacles.build_steps` takes
BLOCK_STEPS = 32
#: places in the candidate lists :meth:`Obstacles.distance` keeps per cell for capped calls
#: (38 bytes each, a cell two more), all caps together, before it forgets them and starts again
CELL_CANDIDATES = 1 << 19
#: candidates a cell may keep; one with more is left to the row scan (it saves little there,
#: and every list is padded to the longest)
_MOST_CANDIDATES = 8
#: slack (cells) in the tests that drop a cell's candidate: far above rounding, far below a cell
_PRUNE_SLACK = 1e-6
#: what adding cells to the kept lists costs, in the row scan's unit (a point weighed against a
#: row, about 45 ns): about 20,000 whatever the size (a merge is some thirty numpy calls, about
#: 1 ms), 5 for each cell already held (their lists are copied) and 4 for each place of a new
#: cell's scan (``4 reach + 2`` candidates are weighed). Cells asked about again wait until the
#: row scans spent on the waiting cells since the last merge cost as much: a search's many
#: small checks had merged at nearly every call, at 0.55-1.5 ms each, for scans of 0.1 ms
MERGE_ROWS = 20_000
MERGE_ROWS_PER_HELD = 5
MERGE_ROWS_PER_PLACE = 4
#: cells that may wait for a list, all reaches together; past it the cells the growing reach
#: has no room for are forgotten (they are asked about again if they are worth it), so a
#: stream of cells asked about twice keeps no growing record
MOST_WAITING = 4096
#: a capped call whose row scan weighs this many point-rows or fewer scans them and keeps no
#: record: the lists' book-keeping (look-ups, the cells asked about, those waiting) costs about
#: 0.15 ms a call, what such a scan costs (the tangent graph checks 7 points at a time, a
#: median over 388 calls on cluttered64)
FEW_ROWS = 4_000


class _Lists(NamedTuple):
    """The candidate lists of one reach (see :meth:`Obstacles._merge`)."""
    keys: np.ndarray    # sorted cell keys row * W + col
    count: np.ndarray   # candidates per cell; -1: more than _MOST_CANDIDATES, left to the scan
    col: np.ndarray     # (places, cells) from here on, each row contiguous
    row: np.ndarray
    pair: np.ndarray    # the right square of the row whose left square is the place before
    edge: np.ndarray    # the scan's floats: the x of the square's edge facing the cell,
    left: np.ndarray    # whether it is left of the cell,
    below: np.ndarray   # its bottom y
    above: np.ndarray   # and its top y

    def size(self) -> int:
        """What it holds against :data:`CELL_CANDIDATES`: its places and two per cell."""
        return self.col.size + 2 * len(self.keys)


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
    * ``block_floor[r // BLOCK, c // BLOCK]``: a lower bound on the distance from any point of
      cell ``(c, r)`` to ``O``: ``(k - 1) * BLOCK`` cells for the nearest block holding an
      occupied cell ``k`` blocks away (Chebyshev), ``inf`` when none does. A point whose border
      (or cap) is nearer than that is settled without a scan of the rows within it, which is
      what a point hundreds of cells from anything costs.

    A capped call (the optimiser's) asks about the same few thousand cells hundreds of
    thousands of times, so it keeps, per cell and reach, the squares of the row scan that can be
    nearest to some point of the cell (:meth:`_merge`): none to four on the nav2 warehouse at a
    0.3 m radius, of the 46 its scan of 23 rows weighs. A cell asked about a second time (a
    byte per cell of the map records the first) waits for its list until the row scans of the
    waiting cells have cost what making their lists does (see :meth:`_scan_cells`).
    """

    def __init__(self, occupied: np.ndarray, cell_size: float = 1.0) -> None:
        for _ in self._build(occupied, cell_size):
            pass

    @classmethod
    def build_steps(cls, occupied: np.ndarray,
                    cell_size: float = 1.0) -> Generator[None, None, "Obstacles"]:
        """The model built as a generator that yields between bands of :data:`BUILD_ROWS`
        rows (the row tables are a pass over every cell: 1.7 s on an 8000 x 8000 map, which
        no Ctrl+C or escape could cut short); returns it."""
        model = cls.__new__(cls)
        yield from model._build(occupied, cell_size)
        return model

    def _build(self, occupied: np.ndarray, cell_size: float) -> Generator[None, None, None]:
        occ = np.asarray(occupied, dtype=bool)
        self.height, self.width = occ.shape
        self.cs = float(cell_size)
        self.extent = (self.width * self.cs, self.height * self.cs)
        self.occ = occ
        cols = np.arange(self.width, dtype=float)
        self.left = np.empty(occ.shape)
        self.right = np.empty(occ.shape)
        for r0 in range(0, self.height, BUILD_ROWS):       # rows are independent
            band = occ[r0 : r0 + BUILD_ROWS]
            self.left[r0 : r0 + BUILD_ROWS] = np.maximum.accumulate(
                np.where(band, cols, -np.inf), axis=1)
            self.right[r0 : r0 + BUILD_ROWS] = np.minimum.accumulate(
                np.where(band, cols, np.inf)[:, ::-1], axis=1)[:, ::-1]
            yield
        free = ~occ
        near_free = np.zeros_like(occ)
        near_free[1:, :] |= free[:-1, :]
        near_free[:-1, :] |= free[1:, :]
        near_free[:, 1:] |= free[:, :-1]
        near_free[:, :-1] |= free[:, 1:]
        self.edge_keys = np.flatnonzero(occ & near_free).astype(np.int64)
        # reach -> sorted cell keys and their candidate squares (see _merge); the cells a
        # capped call asked about before (a byte a cell, made at the first such call); and,
        # per reach, the cells asked about again that wait for a list, with the row scans
        # spent on them since (see _scan_cells)
        self._cells: dict[int, _Lists] = {}
        self._seen: np.ndarray | None = None
        self._waiting: dict[int, tuple[np.ndarray, int]] = {}
        yield
        yield from self._build_blocks()

    def _build_blocks(self) -> Generator[None, None, None]:
        b = BLOCK
        hb, wb = -(-self.height // b), -(-self.width // b)
        padded = np.zeros((hb * b, wb * b), dtype=bool)
        padded[: self.height, : self.width] = self.occ
        reached = padded.reshape(hb, b, wb, b).any(axis=(1, 3))
        ring = np.where(reached, 0.0, np.inf)
        k = 0
        while reached.any() and not reached.all():   # grown a block at a time (Chebyshev)
            k += 1
            grown = reached.copy()
            grown[1:] |= reached[:-1]
            grown[:-1] |= reached[1:]
            wide = grown.copy()
            wide[:, 1:] |= grown[:, :-1]
            wide[:, :-1] |= grown[:, 1:]
            ring[wide & ~reached] = k
            reached = wide
            if k % BLOCK_STEPS == 0:
                yield
        self.block_floor = np.maximum(ring - 1.0, 0.0) * (b * self.cs)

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
        if len(todo):     # nearer the border (or the cap) than any occupied block can be
            floor = self.block_floor[r[todo] // BLOCK, c[todo] // BLOCK]
            todo = todo[floor < dist[todo]]
        # a finite cap settles every point within its rows: scan them at once
        reach = max(1, min(int(np.ceil(cap / cs)), self.height)) if np.isfinite(cap) else 1
        if np.isfinite(cap) and len(todo):   # one pass settles them all: from the cells' lists
            self._scan_cells(todo, reach, c, r, x, y, dist, col, row)
            return dist, col, row
        done = -1                        # rows |r' - r| <= done are scanned already
        while len(todo):
            self._scan_rows(todo, done, reach, c, r, x, y, dist, col, row)
            settled = dist[todo] <= reach * cs
            todo = todo[~settled]
            if reach >= self.height:
                break
            done, reach = reach, min(4 * reach, self.height)
        return dist, col, row

    def _scan_rows(self, todo: np.ndarray, done: int, reach: int, c: np.ndarray,
                   r: np.ndarray, x: np.ndarray, y: np.ndarray, dist: np.ndarray,
                   col: np.ndarray, row: np.ndarray) -> None:
        """Lower ``dist[todo]`` (and set ``col, row``) to the nearest occupied square among the
        rows ``done < |r' - r| <= reach`` of each point, in place."""
        cs = self.cs
        ring = np.arange(done + 1, reach + 1)
        offsets = np.concatenate([-ring[::-1], ring[ring > 0]])
        chunk = max(1, (1 << 18) // len(offsets))
        for s in range(0, len(todo), chunk):
            idx = todo[s:s + chunk]
            px, py, pc = x[idx, None], y[idx, None], c[idx, None]
            rows = r[idx, None] + offsets
            valid = (rows >= 0) & (rows < self.height)
            rows = np.clip(rows, 0, self.height - 1)
            dy = np.maximum(np.maximum(rows * cs - py, py - (rows + 1) * cs), 0.0)
            flat = rows * self.width + pc        # np.take: three times faster than [rows, pc]
            cl, cr = np.take(self.left, flat), np.take(self.right, flat)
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

    def _scan_cells(self, todo: np.ndarray, reach: int, c: np.ndarray, r: np.ndarray,
                    x: np.ndarray, y: np.ndarray, dist: np.ndarray, col: np.ndarray,
                    row: np.ndarray) -> None:
        """What ``_scan_rows(todo, -1, reach, ...)`` does, bit for bit, from the candidate
        squares of the points' cells (:meth:`_merge`): the same distances to the same squares,
        chosen as the scan chooses (within a row by the x distance, between rows the first
        least), without the squares no point of the cell can have nearest.

        Points of a cell without a list are scanned row by row, so a check of points never
        asked about again costs what it did. A cell asked about a second time waits for its
        list, with the others of its reach; they get theirs together once the row scans of
        their points since the last merge (this call's included) reach what the merge costs
        (:data:`MERGE_ROWS`), so that merging costs about what waiting did. At most
        :data:`MOST_WAITING` cells wait, all reaches together. The lists are kept until they
        outgrow their budget. Points of a cell with more than :data:`_MOST_CANDIDATES`
        candidates are scanned too, and so are those of a call whose scan is small
        (:data:`FEW_ROWS`)."""
        if len(todo) * (2 * reach + 1) <= FEW_ROWS:
            self._scan_rows(todo, -1, reach, c, r, x, y, dist, col, row)
            return
        keys = r[todo] * self.width + c[todo]
        store = self._cells.get(reach)
        at, known = self._look_up(store, keys)
        if not known.all():
            if self._seen is None:
                self._seen = np.zeros(self.height * self.width, dtype=bool)
            cells, points = np.unique(keys[~known], return_counts=True)
            before = self._seen[cells]
            self._seen[cells] = True
            if before.any():                               # asked about before: worth a list
                store = self._offer(reach, store, cells[before],
                                    int(points[before].sum()) * (2 * reach + 1))
                at, known = self._look_up(store, keys)
        listed = known.copy()
        if listed.any():
            listed[listed] = store.count[at[listed]] >= 0  # not too many candidates
        if not listed.all():
            self._scan_rows(todo[~listed], -1, reach, c, r, x, y, dist, col, row)
            if not listed.any():
                return
            todo, at = todo[listed], at[listed]
        edge, left, below, above = store.edge, store.left, store.below, store.above
        pair = store.pair
        width = int(store.count[at].max())            # the lists are packed to the left
        chunk = 1 << 16
        for s in range(0, len(todo), chunk):
            idx, k_ = todo[s:s + chunk], at[s:s + chunk]
            px, py = x[idx], y[idx]
            best = np.full(len(idx), np.inf)
            pick = np.full(len(idx), -1, dtype=np.intp)
            last = np.zeros(len(idx))
            # a column at a time (numpy's reductions along a short last axis are slow); each
            # column of the store is contiguous, so np.take gathers only what it needs
            for j in range(width):
                # the scan's dxr = max(cc cs - px, 0), dxl = max(px - (cc + 1) cs, 0): an
                # edge minus px, negated on the left (exactly), so every float is the scan's
                dx = np.take(edge[j], k_) - px
                np.negative(dx, out=dx, where=np.take(left[j], k_))
                np.maximum(dx, 0.0, out=dx)
                dy = np.maximum(np.maximum(np.take(below[j], k_) - py,
                                           py - np.take(above[j], k_)), 0.0)
                d2 = dx * dx
                d2 += dy * dy
                # between rows the first least, as argmin; a row's right square follows its
                # left one and replaces it when nearer in x, as the scan picks (its d2 may
                # round to the left one's)
                paired = np.take(pair[j], k_)
                nearer = d2 < best
                if paired.any():
                    right = paired & (dx < last)
                    nearer = np.where(paired, right & (nearer | (pick == j - 1)), nearer)
                np.copyto(best, d2, where=nearer)
                pick[nearer] = j
                last = dx
            best = np.sqrt(best)
            better = best < dist[idx]
            hit, k_, pick = idx[better], k_[better], pick[better]
            dist[hit] = best[better]
            row[hit] = store.row[pick, k_]
            col[hit] = store.col[pick, k_]

    def _offer(self, reach: int, store: _Lists | None, again: np.ndarray,
               rows: int) -> _Lists | None:
        """Add the cells ``again`` (asked about before, with no list; sorted, distinct) to those
        waiting for a list at ``reach``, and ``rows`` (what scanning their points costs) to
        what the waiting cells have cost; once that reaches a merge's cost, give them their
        lists. Returns the store to use (the same one, unless it merged)."""
        before, spent = self._waiting.get(reach, (again[:0], 0))
        waiting = np.concatenate([before, again])
        waiting.sort()                  # (np.union1d takes unique's slow path: 30x slower)
        waiting = waiting[np.r_[True, waiting[1:] != waiting[:-1]]]
        spent += rows
        held = 0 if store is None else len(store.keys)
        cost = (MERGE_ROWS + MERGE_ROWS_PER_HELD * held
                + MERGE_ROWS_PER_PLACE * (4 * reach + 2) * len(waiting))
        if spent < cost:
            others = sum(len(w) for k, (w, _) in list(self._waiting.items()) if k != reach)
            room = max(0, MOST_WAITING - others)
            if len(waiting) > room:
                # keep this call's cells first, then older ones, as many as fit: dropping
                # them all, 5,000 cells asked about at every call were never listed
                older = before[~np.isin(before, again)]
                waiting = np.sort(np.concatenate([again[:room],
                                                  older[:max(0, room - len(again))]]))
            self._waiting[reach] = (waiting, spent)
            return store
        self._waiting.pop(reach, None)
        if store is not None:                # another thread may have listed some meanwhile
            waiting = waiting[~self._look_up(store, waiting)[1]]
        # a cell holds at most this many places: its candidates, its key and its count
        per_cell = min(_MOST_CANDIDATES, 4 * reach + 2) + 2
        if not len(waiting) or len(waiting) * per_cell > CELL_CANDIDATES:
            return store
        others = sum(v.size() for k, v in list(self._cells.items()) if k != reach)
        if others + (held + len(waiting)) * per_cell > CELL_CANDIDATES:
            self._cells.clear()              # forget, rather than grow past it
            store = None
        return self._merge(reach, store, waiting)

    @staticmethod
    def _look_up(store: _Lists | None, keys: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Each key's place in ``store`` and whether it is there."""
        if store is None:
            return np.zeros(len(keys), dtype=np.intp), np.zeros(len(keys), dtype=bool)
        at = np.minimum(np.searchsorted(store.keys, keys), len(store.keys) - 1)
        return at, store.keys[at] == keys

    def _merge(self, reach: int, store: _Lists | None, new: np.ndarray) -> _Lists:
        """The kept lists for ``reach`` (:class:`_Lists`) with the cells ``new`` added. A list
        is packed to the left and padded (column -1, its edge at infinity).

        A cell's candidates are the squares the row scan within ``reach`` weighs for its
        points -- each row's nearest occupied column left and right -- in the scan's order,
        less those that are nearest to no point of the cell: a square farther from the whole
        cell than another square is from the cell's farthest corner, ``reach`` cells or more
        from it (beyond the cap), or shadowed (:meth:`_shadowed`)."""
        step = max(1, (1 << 18) // (4 * reach + 2))
        parts = [self._kept(reach, new[i:i + step]) for i in range(0, len(new), step)]
        if store is not None:
            parts.append(store[1:])              # every field but the keys
        width = max(p[1].shape[0] for p in parts)
        keys = np.concatenate([new] + ([store.keys] if store is not None else []))
        order = np.argsort(keys, kind="stable")
        merged = [keys[order], np.concatenate([p[0] for p in parts])[order]]
        for j, pad in enumerate((-1, 0, False, np.inf, False, 0.0, 0.0), start=1):
            merged.append(np.concatenate(
                [np.pad(p[j], ((0, width - p[j].shape[0]), (0, 0)), constant_values=pad)
                 for p in parts], axis=1)[:, order])
        self._cells[reach] = lists = _Lists(*merged)
        return lists

    def _kept(self, reach: int, new: np.ndarray) -> tuple[np.ndarray, ...]:
        """The fields of :class:`_Lists` but the keys for the cells ``new``."""
        r, c = new // self.width, new % self.width
        rows = r[:, None] + np.arange(-reach, reach + 1)
        valid = (rows >= 0) & (rows < self.height)
        rows = np.clip(rows, 0, self.height - 1)
        cand_c = np.stack([self.left[rows, c[:, None]], self.right[rows, c[:, None]]],
                          axis=2).reshape(len(new), -1)        # per row: left, then right
        cand_r = np.repeat(rows, 2, axis=1)
        right = np.zeros(cand_c.shape, dtype=bool)
        right[:, 1::2] = True
        ok = np.repeat(valid, 2, axis=1) & np.isfinite(cand_c)
        cc = np.where(ok, cand_c, c[:, None])
        # in cells: the cell is [c, c+1] x [r, r+1], a candidate [cc, cc+1] x [rr, rr+1]
        gap_x = np.maximum(np.abs(cc - c[:, None]) - 1.0, 0.0)
        gap_y = np.maximum(np.abs(cand_r - r[:, None]) - 1.0, 0.0)
        near = np.hypot(gap_x, gap_y)
        far = np.zeros(cc.shape)
        for ax in (0.0, 1.0):                 # a square's distance is largest at a corner
            px = c[:, None] + ax
            dx = np.maximum(np.maximum(cc - px, px - cc - 1.0), 0.0)
            for ay in (0.0, 1.0):
                py = r[:, None] + ay
                dy = np.maximum(np.maximum(cand_r - py, py - cand_r - 1.0), 0.0)
                far = np.maximum(far, np.hypot(dx, dy))
        bound = np.where(ok, far, np.inf).min(axis=1, keepdims=True) + _PRUNE_SLACK
        keep = ok & (near <= bound) & (near < reach + _PRUNE_SLACK) & ~self._shadowed(
            cand_c.reshape(len(new), -1, 2), reach).reshape(len(new), -1)
        count = keep.sum(axis=1)
        wide = count > _MOST_CANDIDATES
        keep[wide] = False                    # left to the row scan
        width = int(count[~wide].max(initial=0))
        order = np.argsort(~keep, axis=1, kind="stable")[:, :width]   # kept ones, in order
        lane = np.arange(len(new))[:, None]
        kept = keep[lane, order]
        cc = np.where(kept, cand_c[lane, order], np.inf)   # padding: its edge at infinity
        rr = np.where(kept, cand_r[lane, order], 0)
        rt = np.where(kept, right[lane, order], True)
        pair = np.zeros(kept.shape, dtype=bool)            # right after its row's left
        pair[:, 1:] = kept[:, 1:] & rt[:, 1:] & ~rt[:, :-1] & (rr[:, 1:] == rr[:, :-1])
        cs = self.cs
        places = (np.where(kept, cc, -1).astype(np.int64), rr.astype(np.int32), pair,
                  np.where(rt, cc * cs, (cc + 1.0) * cs), ~rt, rr * cs, (rr + 1) * cs)
        return (np.where(wide, -1, count),) + tuple(np.ascontiguousarray(a.T) for a in places)

    @staticmethod
    def _shadowed(cand: np.ndarray, reach: int) -> np.ndarray:
        """Which of the candidates ``cand[:, i, side]`` (rows ``r - reach .. r + reach`` of a
        cell in row ``r``, side 0 the nearest occupied column left of it, 1 right) are farther
        from every point of the cell than another, so never nearest (or tied).

        A square in a row on the same side of the cell (above, or below) but nearer to it, and
        in a column on the same side as near or nearer, is no farther in x from any point of
        the cell and a whole cell nearer in y; so is the cell's own row's square for rows two or
        more away. (Rows one away can tie with the own row's square, on the cell's edge, and
        stay: the scan, which weighs them first below the cell, would pick them.)"""
        own = cand[:, reach]                                      # (n, 2)
        out = np.zeros(cand.shape, dtype=bool)
        for rows in (slice(reach + 1, None), slice(reach - 1, None, -1) if reach else
                     slice(0, 0)):                               # above, below: outward
            side = cand[:, rows]
            if not side.shape[1]:
                continue
            for k, acc in ((0, np.maximum), (1, np.minimum)):     # left: larger is nearer
                reach_ = acc.accumulate(side[:, :, k], axis=1)    # nearest up to each row
                best = np.empty_like(reach_)
                best[:, 0] = -np.inf if k == 0 else np.inf        # nothing is nearer than row 1
                best[:, 1:] = acc(reach_[:, :-1], own[:, k, None])
                worse = side[:, :, k] <= best if k == 0 else side[:, :, k] >= best
                out[:, rows, k] = worse
        return out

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
        """The optimiser's signed distance within ``reach`` cells
        (:class:`~bgtui.core.geometry.nearby.LocalDistance`)."""
        from bgtui.core.geometry.nearby import LocalDistance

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
