"""Which control points of the default planner's polygon an optimiser may move, and how.

A :class:`Layout` packs the free points (never the end points; a heading pins the second or
second-last point to its ray, leaving only the distance along it) into one vector for L-BFGS
and unpacks it again; :func:`pieces_moved_by` says which B-spline pieces a move of those points
bends (piece k depends on points k .. k + 3), so an objective can evaluate just those.
"""

from __future__ import annotations

import math

import numpy as np


class Layout:
    """Free variables of a control polygon: the points marked free (never the end points), with
    a heading pinning the second (second-last) point, if marked free, to the ray from the start
    (goal) along it (its log distance along the ray is the variable). Points not free keep
    their place in ``base``."""

    def __init__(self, base: np.ndarray, start_heading: float | None,
                 goal_heading: float | None, free: np.ndarray | None = None) -> None:
        self.n = len(base)
        self.base = base.copy()
        self.q0, self.qn = base[0].copy(), base[-1].copy()
        self.h0 = None if start_heading is None else np.array(
            [math.cos(start_heading), math.sin(start_heading)])
        self.h1 = None if goal_heading is None else np.array(
            [math.cos(goal_heading), math.sin(goal_heading)])
        mask = np.ones(self.n, dtype=bool) if free is None else np.asarray(free, dtype=bool).copy()
        mask[0] = mask[-1] = False
        # a heading's point not marked free stays where it is on its ray (a repair that frees
        # only the points near a violation must not move it: the pieces it bends are not
        # evaluated)
        if not mask[1]:
            self.h0 = None
        if not mask[-2]:
            self.h1 = None
        if self.h0 is not None:
            mask[1] = False
        if self.h1 is not None:
            mask[-2] = False
        self.free = np.flatnonzero(mask)

    def pack(self, q: np.ndarray) -> np.ndarray:
        parts = [q[self.free].ravel()]
        if self.h0 is not None:
            parts.append([math.log(max(float((q[1] - self.q0) @ self.h0), 1e-6))])
        if self.h1 is not None:
            parts.append([math.log(max(float((self.qn - q[-2]) @ self.h1), 1e-6))])
        return np.concatenate(parts)

    def unpack(self, x: np.ndarray) -> np.ndarray:
        q = self.base.copy()
        m = 2 * len(self.free)
        q[self.free] = x[:m].reshape(-1, 2)
        k = m
        if self.h0 is not None:
            q[1] = self.q0 + _handle(x[k]) * self.h0
            k += 1
        if self.h1 is not None:
            q[-2] = self.qn - _handle(x[k]) * self.h1
        return q

    def grad(self, q: np.ndarray, g: np.ndarray) -> np.ndarray:
        """Gradient with respect to the packed variables from the gradient over all points."""
        parts = [g[self.free].ravel()]
        if self.h0 is not None:
            parts.append([float(g[1] @ self.h0) * float((q[1] - self.q0) @ self.h0)])
        if self.h1 is not None:
            parts.append([-float(g[-2] @ self.h1) * float((self.qn - q[-2]) @ self.h1)])
        return np.concatenate(parts)

    def rebase(self, q: np.ndarray) -> "Layout":
        """The same free set over another polygon (its fixed points become the base)."""
        out = Layout.__new__(Layout)
        out.__dict__.update(self.__dict__)
        out.base = q.copy()
        return out


_LOG_HANDLE = (math.log(1e-4), math.log(100.0))


def _handle(x: float) -> float:
    """The distance along a heading's ray of a log-distance variable, kept within 1e-4 to 100
    cells (a line search may try anything)."""
    return math.exp(min(max(x, _LOG_HANDLE[0]), _LOG_HANDLE[1]))


def pieces_moved_by(free: np.ndarray, n: int) -> np.ndarray:
    """The pieces (k depends on points k .. k+3) that a move of the free points bends."""
    touched = np.zeros(n - 3, dtype=bool)
    for j in range(4):
        idx = free - j
        touched[idx[(idx >= 0) & (idx < n - 3)]] = True
    return np.flatnonzero(touched)


def near(indices: np.ndarray, n: int, span: int) -> np.ndarray:
    """A mask of the points within ``span`` of any of ``indices``."""
    mask = np.zeros(n, dtype=bool)
    for i in np.asarray(indices, dtype=np.int64).tolist():
        mask[max(i - span, 0):min(i + span + 1, n)] = True
    return mask
