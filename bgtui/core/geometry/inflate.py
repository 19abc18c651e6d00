"""Obstacles grown by a robot's radius, as lattices the rectangle mesh can search exactly.

A robot of radius ``R`` (cell units) fits at ``p`` iff ``dist(p, O) > R``: the obstacles grown by
a disk. Disks make arcs, which a rectangle mesh cannot hold, so the disk is replaced by
axis-aligned shapes on either side of it:

* **inside the disk** (a relaxation: more room than the robot really has, so the shortest path
  there is a *lower bound*): the union of a horizontal bar ``[-R, R] x {0}``, a vertical bar
  ``{0} x [-R, R]`` and the square ``[-r, r]^2`` with ``r = R / sqrt(2)``, a staircase inscribed in
  the disk. Along a wall it grows by exactly ``R``; around a convex corner it cuts the quarter
  circle by three chords, so a path wrapping a corner by 90 degrees is at most ~0.04 R shorter
  than with the true disk. On big maps the lattice is kept small by growing less (a smaller
  shape is still inside the disk): the growths are rounded down to a multiple of ``1/q`` cell,
  or the bars are dropped (the square alone, ``r`` exact), whichever the size allows;
* **around the disk** (conservative: every point with clearance ``R`` in the L-infinity sense has
  Euclidean clearance ``R`` too, so a path found there keeps the clearance): the square
  ``[-R, R]^2``.

The workspace border is exact in both: the robot's centre stays in ``[R, W - R] x [R, H - R]``.
Every shape is a union of closed boxes, so the grown obstacles are unions of closed lattice
cells whose lines are the cell lines shifted by the growths.
"""

from __future__ import annotations

import math
from collections.abc import Generator
from dataclasses import dataclass

import numpy as np

from bgtui.core.steps import finish

#: the most lattice cells a relaxed lattice may have before the growths are coarsened
CELL_BUDGET = 16_000_000


@dataclass(frozen=True, eq=False)
class Lattice:
    free: np.ndarray  # (len(ys) - 1, len(xs) - 1) bool
    xs: np.ndarray
    ys: np.ndarray
    kind: str  # how the disk was replaced, for the record (see module docstring)


def _lines(n: int, radius: float, growths: tuple[float, ...]) -> np.ndarray:
    """Lattice lines on one axis: the cell lines shifted by +-growth, inside [R, n - R]."""
    k = np.arange(n + 1, dtype=float)
    parts = [k + s * g for g in set(growths) for s in ((-1.0, 1.0) if g > 0 else (0.0,))]
    v = np.unique(np.concatenate(parts + [np.array([radius, n - radius])]))
    return v[(v >= radius) & (v <= n - radius)]


def _range_any(a: np.ndarray, start: np.ndarray, stop: np.ndarray,
               axis: int) -> Generator[None, None, np.ndarray]:
    """``a[start[k]:stop[k]].any()`` along ``axis`` (1: columns, 0: rows), one output column
    (row) per range.

    Ranges come in a few lengths; for each, windows of that length are ORed from two windows of
    the largest power of two below it, built by doubling (log m boolean passes, no sums, no
    transposes). A generator yielding between passes (big lattices take a while)."""
    take = (lambda w, i: w[:, i]) if axis == 1 else (lambda w, i: w[i])  # noqa: E731

    def shift(w: np.ndarray, lo: int, hi: int) -> np.ndarray:
        return w[:, lo:hi] if axis == 1 else w[lo:hi]

    n = a.shape[axis]
    shape = (a.shape[0], len(start)) if axis == 1 else (len(start), a.shape[1])
    out = np.zeros(shape, dtype=bool)
    length = stop - start
    powers = {1: a}
    for m in np.unique(length[length > 0]).tolist():
        p = 1
        while p * 2 <= m:
            if p * 2 not in powers:
                w = powers[p]
                size = w.shape[axis]
                powers[p * 2] = shift(w, 0, size - p) | shift(w, p, size)
                yield
            p *= 2
        w = powers[p]
        window = shift(w, 0, n - m + 1) | shift(w, m - p, m - p + n - m + 1)
        sel = np.flatnonzero(length == m)
        if axis == 1:
            out[:, sel] = take(window, start[sel])
        else:
            out[sel] = take(window, start[sel])
        yield
    return out


def _hits(occ: np.ndarray, mx: np.ndarray, my: np.ndarray, gx: float,
          gy: float) -> Generator[None, None, np.ndarray]:
    """Lattice cells (midpoints mx, my) within the closed box-growth (gx, gy) of an occupied cell.

    A cell (c, r) grown by (gx, gy) covers ``[c - gx, c + 1 + gx] x [r - gy, r + 1 + gy]``; the
    midpoint lies in it iff ``c`` is in ``(mx - 1 - gx, mx + gx)`` (midpoints never sit on a
    lattice line, so open and closed agree) and likewise for rows. Separable: first per row
    and lattice column, then per lattice row. A generator (see :func:`_range_any`).
    """
    h, w = occ.shape
    c0 = np.clip(np.floor(mx - 1 - gx).astype(np.int64) + 1, 0, w)
    c1 = np.clip(np.ceil(mx + gx).astype(np.int64), 0, w)     # exclusive
    per_row = yield from _range_any(occ, c0, c1, axis=1)       # (H, len(mx))
    r0 = np.clip(np.floor(my - 1 - gy).astype(np.int64) + 1, 0, h)
    r1 = np.clip(np.ceil(my + gy).astype(np.int64), 0, h)
    return (yield from _range_any(per_row, r0, r1, axis=0))    # (len(my), len(mx))


def _grow(occ: np.ndarray, radius: float, shapes: list[tuple[float, float]],
          kind: str) -> Generator[None, None, Lattice]:
    """The lattice of the obstacles grown by ``shapes``; a generator yielding after each shape
    (a big map takes a while), the lattice its return value."""
    h, w = occ.shape
    gx_all = tuple(g for g, _ in shapes)
    gy_all = tuple(g for _, g in shapes)
    xs = _lines(w, radius, gx_all)
    ys = _lines(h, radius, gy_all)
    if len(xs) < 2 or len(ys) < 2:
        # no room across one axis (a radius over half the map's width or height): no free
        # space at all, as a lattice of no cells (its shapes consistent: a strip one cell
        # high with a radius of 0.53 cell had rows for a lattice with no lines)
        return Lattice(np.zeros((0, 0), dtype=bool), xs[:1] if len(xs) else np.zeros(1),
                       ys[:1] if len(ys) else np.zeros(1), kind)
    mx = 0.5 * (xs[:-1] + xs[1:])
    my = 0.5 * (ys[:-1] + ys[1:])
    blocked = np.zeros((len(my), len(mx)), dtype=bool)
    for gx, gy in shapes:
        yield
        blocked |= yield from _hits(occ, mx, my, gx, gy)
    return Lattice(~blocked, xs, ys, kind)


def relaxed(occ: np.ndarray, radius: float, budget: int = CELL_BUDGET) -> Lattice:
    """The staircase-grown obstacles (inside the disk of ``radius``): for lower bounds."""
    return _run(relaxed_steps(occ, radius, budget))


def conservative(occ: np.ndarray, radius: float) -> Lattice:
    """The square-grown obstacles (around the disk of ``radius``): every path keeps clearance."""
    return _run(conservative_steps(occ, radius))


def _run(gen: Generator[None, None, Lattice]) -> Lattice:
    return finish(gen)


def relaxed_steps(occ: np.ndarray, radius: float,
                  budget: int = CELL_BUDGET) -> Generator[None, None, Lattice]:
    """:func:`relaxed` as a generator (see :func:`_grow`)."""
    h, w = occ.shape
    r = radius / math.sqrt(2.0)
    frac = {round(v % 1.0, 12) for v in (radius, -radius, r, -r)} - {0.0, 1.0}
    per_unit = 1 + len(frac)    # the cell lines and the shifted ones, mod 1
    if per_unit ** 2 * h * w <= budget:
        return (yield from _grow(occ, radius, [(radius, 0.0), (0.0, radius), (r, r)],
                                 "staircase inscribed in the robot's disk"))
    q = int(math.isqrt(max(budget // (h * w), 1)))
    if radius >= 1.0 or 4 * h * w > budget:
        rq, rr = math.floor(radius * q) / q, math.floor(r * q) / q
        return (yield from _grow(occ, radius, [(rq, 0.0), (0.0, rq), (rr, rr)],
                                 f"staircase inscribed in the robot's disk, growths rounded "
                                 f"down to 1/{q} cell"))
    return (yield from _grow(occ, radius, [(r, r)], "square inscribed in the robot's disk"))


def conservative_steps(occ: np.ndarray, radius: float) -> Generator[None, None, Lattice]:
    """:func:`conservative` as a generator (see :func:`_grow`)."""
    return (yield from _grow(occ, radius, [(radius, radius)], "square around the robot's disk"))
