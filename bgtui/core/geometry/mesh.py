"""A navigation mesh of axis-aligned rectangles over the free cells of a lattice.

The lattice has vertical lines at ``xs[0] < xs[1] < ...`` and horizontal lines at ``ys[0] < ...``
(cell units; for a plain grid ``xs = 0, 1, ..., W``); lattice cell ``(i, j)`` is the box
``[xs[i], xs[i+1]] x [ys[j], ys[j+1]]``, free or blocked. Blocked cells are *closed*: their
boundary is obstacle, so two free cells that meet only at a corner (a pinch) are not joined.

The free cells are cut into rectangles: maximal horizontal runs of free cells in every row,
with runs of identical extent in consecutive rows merged. Because every run is maximal, the left
and right sides of every rectangle are obstacle; only top and bottom sides border other
rectangles, each along the intersection of the two x-extents. So every edge a path can cross is
horizontal, which is what :mod:`bgtui.core.geometry.polyanya` relies on.

Per rectangle ``k`` the mesh keeps its lattice extent ``x0[k], x1[k], y0[k], y1[k]`` and its
crossable edges, bottom and top, as lists of ``(i_from, i_to, neighbour)`` sorted by x. Per
lattice vertex it keeps whether a path may turn there (``corner``: a blocked cell or the outside
touches it) and whether it is a pinch (``pinch``: exactly two diagonally opposite cells blocked),
where the free space on either side is not joined through the vertex.
"""

from __future__ import annotations

from array import array
from bisect import bisect_right
from collections.abc import Generator
from dataclasses import dataclass

import numpy as np

from bgtui.core.steps import finish


class Edges:
    """The crossable edges of one side of every rectangle: ``edges[k]`` is rectangle k's list
    of ``(i_from, i_to, neighbour)``, sorted by x. Kept as flat machine integers (CSR), not a
    list of tuples per rectangle: on a 1000 x 1000 grid of one-cell pillars (250,000
    rectangles, 500,000 edges) the tuples took ~200 MB of the mesh's 266."""

    __slots__ = ("_ptr", "_a", "_b", "_nb", "_built")

    def __init__(self, owner: np.ndarray, a: np.ndarray, b: np.ndarray, nb: np.ndarray,
                 count: int) -> None:
        order = np.lexsort((nb, b, a, owner))
        self._ptr = _ints(np.r_[0, np.cumsum(np.bincount(owner, minlength=count))])
        self._a, self._b, self._nb = _ints(a[order]), _ints(b[order]), _ints(nb[order])
        # each list is built once, when a search first asks for it: Polyanya reads a
        # rectangle's edges at every visit (building them each time doubled a search's time)
        self._built: dict[int, list[tuple[int, int, int]]] = {}

    def __getitem__(self, k: int) -> list[tuple[int, int, int]]:
        got = self._built.get(k)
        if got is None:
            lo, hi = self._ptr[k], self._ptr[k + 1]
            got = self._built[k] = list(zip(self._a[lo:hi], self._b[lo:hi], self._nb[lo:hi]))
        return got

    def __len__(self) -> int:
        return len(self._ptr) - 1

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Edges) and all(
            getattr(self, n) == getattr(other, n) for n in ("_ptr", "_a", "_b", "_nb"))

    def pairs(self) -> tuple[np.ndarray, np.ndarray]:
        """Every edge as (rectangle, neighbour), numpy arrays."""
        ptr = np.frombuffer(self._ptr, dtype=np.int32)
        owner = np.repeat(np.arange(len(ptr) - 1), np.diff(ptr))
        return owner, np.frombuffer(self._nb, dtype=np.int32)


def _ints(values: np.ndarray) -> array:
    """``values`` as a flat array of C ints (item access gives Python ints, as a list's)."""
    out = array("i")
    out.frombytes(np.ascontiguousarray(values, dtype=np.int32).tobytes())
    return out


@dataclass(frozen=True, eq=False)
class RectMesh:
    xs: list[float]
    ys: list[float]
    x0: array
    x1: array
    y0: array
    y1: array
    bottom: Edges
    top: Edges
    corner: np.ndarray  # (len(ys), len(xs)) bool
    pinch: np.ndarray  # (len(ys), len(xs)) bool
    run_key: np.ndarray  # row * (columns + 2) + first column of every run, sorted
    run_end: np.ndarray  # one past the last column of each run
    run_rect: np.ndarray  # the rectangle each run belongs to

    @property
    def size(self) -> int:
        return len(self.x0)

    def rects_at(self, x: float, y: float) -> list[int]:
        """The rectangles whose closed boxes hold the point (x, y); empty if it is not free.

        A point on a lattice line belongs to the rectangles on both sides of it, and a point on
        an obstacle boundary to the free side only.
        """
        xs, ys = self.xs, self.ys
        if not (xs[0] <= x <= xs[-1] and ys[0] <= y <= ys[-1]):
            return []
        out: list[int] = []
        for j in _around(ys, y):
            for i in _around(xs, x):
                k = self.rect_of_cell(i, j)
                if k >= 0 and k not in out:
                    out.append(k)
        return out

    def rect_of_cell(self, i: int, j: int) -> int:
        """The rectangle holding lattice cell (i, j), or -1 (blocked or outside)."""
        w, h = len(self.xs) - 1, len(self.ys) - 1
        if not (0 <= i < w and 0 <= j < h):
            return -1
        n = int(np.searchsorted(self.run_key, j * (w + 2) + i, side="right")) - 1
        if n < 0 or self.run_key[n] // (w + 2) != j or self.run_end[n] <= i:
            return -1
        return int(self.run_rect[n])


def _around(lines: list[float], v: float) -> list[int]:
    """Lattice intervals ``[lines[i], lines[i+1]]`` along one axis that hold v."""
    i = bisect_right(lines, v) - 1
    if 0 <= i < len(lines) and lines[i] == v:
        return [i - 1, i]
    return [i]


#: lattice cells a whole-lattice pass of :func:`build_mesh_steps` takes between two yields
BAND_CELLS = 1 << 20


def build_mesh(free: np.ndarray, xs: np.ndarray | None = None,
               ys: np.ndarray | None = None) -> RectMesh:
    """The rectangle mesh of ``free[j, i]`` (lattice cell i of row j), rows from the bottom.

    ``xs`` and ``ys`` default to the integers ``0 .. W`` and ``0 .. H``. Cost O(cells) in numpy
    plus O(rectangles) in Python.
    """
    return finish(build_mesh_steps(free, xs, ys))


def build_mesh_steps(free: np.ndarray, xs: np.ndarray | None = None,
                     ys: np.ndarray | None = None) -> Generator[None, None, RectMesh]:
    """:func:`build_mesh` as a generator that yields between its stages (a lattice of ten
    million cells takes a few tenths of a second)."""
    free = np.asarray(free, dtype=bool)
    h, w = free.shape
    xs = np.arange(w + 1, dtype=float) if xs is None else np.asarray(xs, dtype=float)
    ys = np.arange(h + 1, dtype=float) if ys is None else np.asarray(ys, dtype=float)
    if xs.shape != (w + 1,) or ys.shape != (h + 1,):
        raise ValueError("xs and ys need one more entry than the lattice has columns and rows")
    # (the whole-lattice passes go a band of rows at a time, yielding between bands: on a
    # 4000 x 4000 lattice, a 2000 x 2000 map's grown obstacles, one pass took 0.14-0.22 s)
    band = max(1, BAND_CELLS // (w + 2))
    # maximal runs of free cells per row, in row-major order
    r_parts, s_parts, e_parts = [], [], []
    for r0 in range(0, h, band):
        pad = np.zeros((min(band, h - r0), w + 2), dtype=np.int8)
        pad[:, 1:-1] = free[r0:r0 + band]
        step = np.diff(pad, axis=1)
        rows, st = np.nonzero(step == 1)
        _, en = np.nonzero(step == -1)   # same row order, one end per start
        r_parts.append(rows + r0)
        s_parts.append(st)
        e_parts.append(en)
        yield
    rr = np.concatenate(r_parts) if r_parts else np.zeros(0, dtype=np.int64)
    starts = np.concatenate(s_parts) if s_parts else np.zeros(0, dtype=np.int64)
    ends = np.concatenate(e_parts) if e_parts else np.zeros(0, dtype=np.int64)
    # runs with the same extent in consecutive rows form one rectangle
    order = np.lexsort((rr, ends, starts))
    s_o, e_o, r_o = starts[order], ends[order], rr[order]
    new = np.ones(len(order), dtype=bool)
    new[1:] = (s_o[1:] != s_o[:-1]) | (e_o[1:] != e_o[:-1]) | (r_o[1:] != r_o[:-1] + 1)
    group_sorted = np.cumsum(new) - 1
    run_rect = np.empty(len(order), dtype=np.int64)
    run_rect[order] = group_sorted
    n_rect = int(group_sorted[-1]) + 1 if len(order) else 0
    first = np.flatnonzero(new)
    last = np.r_[first[1:] - 1, len(order) - 1] if len(order) else first
    x0, x1 = s_o[first], e_o[first]
    y0, y1 = r_o[first], r_o[last] + 1
    yield
    # crossings: runs of row j-1 overlapping runs of row j, different rectangles
    key_scale = w + 2
    skey = rr * key_scale + starts
    ekey = rr * key_scale + ends
    row_above = rr                       # for each run q in row j, runs p of row j - 1 with
    lo = np.searchsorted(ekey, (row_above - 1) * key_scale + starts, side="right")  # p.end > q.s
    hi = np.searchsorted(skey, (row_above - 1) * key_scale + ends, side="left")     # p.s < q.end
    count = np.maximum(hi - lo, 0)
    q_idx = np.repeat(np.arange(len(rr)), count)
    p_idx = np.repeat(lo, count) + (np.arange(count.sum()) - np.repeat(np.cumsum(count) - count,
                                                                         count))
    del lo, hi, count
    ra, rb = run_rect[q_idx], run_rect[p_idx]          # above, below
    keep = ra != rb
    q_idx, p_idx = q_idx[keep], p_idx[keep]
    # (as C ints from here: on a 2000 x 2000 grid of pillars, 2 million crossings, the
    # int64 temporaries took the build's peak to 380 MB)
    ra, rb = ra[keep].astype(np.int32), rb[keep].astype(np.int32)
    del keep
    ia = np.maximum(starts[q_idx], starts[p_idx]).astype(np.int32)
    ib = np.minimum(ends[q_idx], ends[p_idx]).astype(np.int32)
    del q_idx, p_idx
    bottom = Edges(ra, ia, ib, rb, n_rect)     # the rectangle above's bottom side, and
    top = Edges(rb, ia, ib, ra, n_rect)        # the one below's top
    del ra, rb, ia, ib
    yield
    # vertex flags from the four cells around each vertex (outside counts as blocked)
    blocked = np.ones((h + 2, w + 2), dtype=bool)
    for r0 in range(0, h, band):
        blocked[1 + r0:1 + min(r0 + band, h), 1:-1] = ~free[r0:r0 + band]
    yield
    corner = np.empty((h + 1, w + 1), dtype=bool)
    pinch = np.empty((h + 1, w + 1), dtype=bool)
    for r0 in range(0, h + 1, band):
        r1 = min(r0 + band, h + 1)
        ne, nw = blocked[r0 + 1:r1 + 1, 1:], blocked[r0 + 1:r1 + 1, :-1]
        sw, se = blocked[r0:r1, :-1], blocked[r0:r1, 1:]
        count_b = ne.astype(np.int8) + nw + sw + se
        corner[r0:r1] = count_b > 0
        pinch[r0:r1] = (count_b == 2) & (ne == sw)
        if r1 < h + 1:
            yield
    return RectMesh(xs=xs.tolist(), ys=ys.tolist(), x0=_ints(x0), x1=_ints(x1),
                    y0=_ints(y0), y1=_ints(y1), bottom=bottom, top=top, corner=corner,
                    pinch=pinch, run_key=skey, run_end=ends, run_rect=run_rect)


def components(mesh: RectMesh) -> list[int]:
    """A connected-component label per rectangle (rectangles joined across shared edges),
    numbered in the order of each component's first rectangle.

    The one flood fill of the code base: free cells that share an edge are joined, cells meeting
    only at a corner are not (closed squares), so this is the connectivity of the free space.
    Union-find in numpy: each round every edge whose two roots differ hooks the larger root on
    the smaller, then the pointers are jumped to their roots; a component's root is its first
    rectangle. (A breadth-first search in Python took 0.36 s on 250,000 rectangles.)
    """
    u, v = mesh.bottom.pairs()
    parent = np.arange(mesh.size)
    while True:
        pu, pv = parent[u], parent[v]
        apart = pu != pv
        if not apart.any():
            break
        np.minimum.at(parent, np.maximum(pu, pv)[apart], np.minimum(pu, pv)[apart])
        while True:
            jumped = parent[parent]
            if np.array_equal(jumped, parent):
                break
            parent = jumped
    return np.unique(parent, return_inverse=True)[1].reshape(-1).tolist()
