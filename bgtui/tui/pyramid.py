"""Occupied-cell counts over square blocks of the map, for the zoomed-out overview (numpy only).

Level ``L`` counts the occupied cells of each ``2^L x 2^L`` block, blocks aligned at the TOP-left
corner of the map (screen order: the overview is drawn from the top). Level 0 is the map itself.
A block of ``m x m`` cells is drawn as an occupied dot when it holds at least ``m`` occupied
cells -- as many as a wall right across it (:meth:`Pyramid.dots`): a maze's one-cell walls stay
visible at any level, scattered clutter fades out, and a street map keeps its streets.

A level is built the first time it is asked for, from the level below (one pass over a quarter of
the cells each time); after an edit the counts of the flipped cells' blocks are adjusted in place
(:meth:`Pyramid.rebase`), so a key press on a 5000 x 5000 map costs what the edit costs. For a
big map the levels can be built ahead in a thread (:meth:`Pyramid.warm_up`), so the first ``z``
does not wait for them; a lock keeps that thread and the UI's edits apart.
"""

from __future__ import annotations

import threading

import numpy as np

_REBUILD = 20_000  # beyond this many flipped cells, built levels are dropped and rebuilt lazily


class Pyramid:
    def __init__(self, occupied: np.ndarray) -> None:
        """``occupied[row, col]`` with row 0 at the BOTTOM (a Grid's array)."""
        self._reset(occupied)

    def _reset(self, occupied: np.ndarray) -> None:
        self._occ = occupied[::-1]  # top row first (a view)
        self._levels: dict[int, np.ndarray] = {}
        self._lock = threading.RLock()

    def warm_up(self) -> None:
        """Build every level, up to the one where the whole map is a single block, in a
        daemon thread."""
        top = max(0, (max(self._occ.shape) - 1).bit_length())
        threading.Thread(target=self.counts, args=(top,), name="bgtui-overview",
                         daemon=True).start()

    @property
    def shape(self) -> tuple[int, int]:
        return self._occ.shape

    def rebase(self, occupied: np.ndarray, flipped: np.ndarray | None) -> None:
        """The map changed to ``occupied``; ``flipped`` are the (row, col) cells (row 0 at the
        bottom) that changed, or None when unknown (everything is rebuilt, lazily)."""
        if occupied.shape != self._occ.shape or flipped is None or len(flipped) > _REBUILD:
            self._reset(occupied)
            return
        with self._lock:
            self._occ = occupied[::-1]
            if not self._levels or len(flipped) == 0:
                return
            h = self._occ.shape[0]
            top = h - 1 - flipped[:, 0]
            col = flipped[:, 1]
            delta = np.where(self._occ[top, col], 1, -1).astype(np.int64)
            for level, counts in self._levels.items():
                # unsigned: adding -1 cast to the dtype wraps around to exactly count - 1
                np.add.at(counts, (top >> level, col >> level), delta.astype(counts.dtype))

    def counts(self, level: int) -> np.ndarray:
        """Occupied cells per block at ``level`` (shape ceil(h / 2^L) x ceil(w / 2^L))."""
        if level == 0:
            return self._occ
        with self._lock:
            return self._build(level)

    def _build(self, level: int) -> np.ndarray:
        found = self._levels.get(level)
        if found is not None:
            return found
        below = self.counts(level - 1)
        dtype = np.uint16 if level <= 7 else np.uint32
        h, w = below.shape
        padded = below
        if h % 2 or w % 2:
            padded = np.zeros((h + h % 2, w + w % 2), dtype=below.dtype)
            padded[:h, :w] = below
        up = (padded[0::2, 0::2].astype(dtype) + padded[1::2, 0::2] + padded[0::2, 1::2]
              + padded[1::2, 1::2])
        self._levels[level] = up
        return up

    def dots(self, level: int, r0: int, r1: int, c0: int, c1: int) -> np.ndarray:
        """(r1 - r0, c1 - c0) bool: blocks [r0, r1) x [c0, c1) of ``level`` holding a wall's
        worth of occupied cells (see above); blocks beyond the map are False."""
        out = np.zeros((max(0, r1 - r0), max(0, c1 - c0)), dtype=bool)
        counts = self.counts(level)
        rows, cols = counts.shape
        ra, rb, ca, cb = max(r0, 0), min(r1, rows), max(c0, 0), min(c1, cols)
        if ra >= rb or ca >= cb:
            return out
        block = counts[ra:rb, ca:cb]
        if level == 0:
            out[ra - r0:rb - r0, ca - c0:cb - c0] = block
            return out
        m = 1 << level
        h, w = self._occ.shape
        heights = np.minimum(h, (np.arange(ra, rb) + 1) * m) - np.arange(ra, rb) * m
        widths = np.minimum(w, (np.arange(ca, cb) + 1) * m) - np.arange(ca, cb) * m
        area = heights[:, None] * widths[None, :]
        out[ra - r0:rb - r0, ca - c0:cb - c0] = block >= np.minimum(m, area)
        return out
