"""The optimiser's view of the obstacles: signed distance near the path, with its gradient.

Part of the one obstacle model (:mod:`bgtui.core.geometry.obstacles`): the same closed squares
and border, measured where a hinge penalty needs it -- within a reach of a cell or a few.
"""

from __future__ import annotations

import numpy as np

from bgtui.core.geometry.obstacles import Obstacles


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
        and the gradients (A, 2) at just those points -- the only ones a hinge penalty sees.

        A distance below ``below`` is exact; one at or above it may be reported as a lower
        bound that is itself at least ``below`` (the one-cell reach skips the points farther
        than ``below`` from their own free cell's edges: nothing outside the cell is nearer)."""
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
        lx = pts[ix, 0] - col[ix] * cs
        by = pts[ix, 1] - row[ix] * cs
        if np.ndim(below) or below < cs:
            # in a free cell, a point at least `below` from every edge of its cell is at least
            # that far from anything outside the cell: its edge distance is the reported bound
            # (in narrow corridors most points are so, and the eight candidates are the cost)
            edge = np.minimum(np.minimum(lx, cs - lx), np.minimum(by, cs - by))
            far = ~inside_all[ix] & (edge >= (below[ix] if np.ndim(below) else below))
            d[ix[far]] = edge[far]
            near = ~far
            ix, lx, by = ix[near], lx[near], by[near]
        if not len(ix):
            return self._outside(pts, d, ix, np.empty((0, 2)))
        free, inside = free[ix], inside_all[ix]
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
        return self._outside(pts, d, act, g)

    def _outside(self, pts: np.ndarray, d: np.ndarray, act: np.ndarray,
                 g: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Points outside the workspace get their (negative) border distance and the inward
        normal, however far out they are: the ring of cells round the map would otherwise
        read them as in a square whose nearest edge is the far one, or as clear."""
        h, w = self.shape
        x, y = pts[:, 0], pts[:, 1]
        width, height = w * self.cs, h * self.cs
        out = np.flatnonzero((x < 0) | (x > width) | (y < 0) | (y > height))
        if not len(out):
            return d, act, g
        sides = np.stack([x[out], width - x[out], y[out], height - y[out]], axis=1)
        side = np.argmin(sides, axis=1)
        d[out] = sides[np.arange(len(out)), side]
        keep = ~np.isin(act, out)
        return (d, np.concatenate([act[keep], out]),
                np.concatenate([g[keep], self._EDGE_GRAD[side]]))

    def _general(self, pts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Signed distance, capped at the reach, and its gradient, from the row scan of
        :meth:`Obstacles.distance` (cost per point: the rows within reach, not their squares)."""
        return self.model.signed(pts, self.k * self.cs)
