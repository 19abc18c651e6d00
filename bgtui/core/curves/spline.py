"""Clamped uniform cubic B-splines as composite Bezier paths, with the matrices the optimiser needs.

A clamped cubic B-spline with control points ``Q_0 .. Q_(N-1)`` (N >= 4) and uniform interior
knots is exactly a composite of ``N - 3`` cubic Bezier pieces joined with C2 continuity (equal
first and second derivatives at every join), starting at ``Q_0`` and ending at ``Q_(N-1)``.
Bezier extraction (Boehm knot insertion to full multiplicity) gives each piece's four control
points as a fixed linear map of the four control points it depends on, ``piece_k = L[k] @
Q[k : k + 4]``; the blocks have a closed form (two special spans at each end, uniform ones in
between), so building a path costs O(N). Everything the optimiser evaluates -- points, first
and second derivatives at sample parameters -- is a constant matrix times ``Q``, and the curve it
scores is exactly the curve that is exported and certified.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from bgtui.core.curves import bezier

_D1 = 3.0 * np.array([[-1.0, 1, 0, 0], [0, -1, 1, 0], [0, 0, -1, 1]])  # cubic -> hodograph
_D2 = 6.0 * np.array([[1.0, -2, 1, 0], [0, 1, -2, 1]])  # cubic -> second derivative
SECOND_DIFF = _D2


def _knot_insertion(n_ctrl: int) -> np.ndarray:
    """Bezier extraction by Boehm knot insertion, shape ``(n_ctrl - 3, 4, n_ctrl)`` (dense).

    The definition of the operator; :func:`local_extraction` uses it for the short splines whose
    end spans overlap, and the tests check the closed form against it.
    """
    if n_ctrl < 4:
        raise ValueError("a cubic B-spline needs at least four control points")
    p = 3
    pieces = n_ctrl - 3
    knots = [0.0] * (p + 1) + [i / pieces for i in range(1, pieces)] + [1.0] * (p + 1)
    ctrl = np.eye(n_ctrl)
    for u in (i / pieces for i in range(1, pieces)):
        for _ in range(p - 1):  # interior knots start with multiplicity 1; raise them to 3
            k = max(i for i in range(len(knots) - 1) if knots[i] <= u < knots[i + 1])
            new = np.empty((ctrl.shape[0] + 1, n_ctrl))
            new[: k - p + 1] = ctrl[: k - p + 1]
            new[k + 1 :] = ctrl[k:]
            for i in range(k - p + 1, k + 1):
                a = (u - knots[i]) / (knots[i + p] - knots[i])
                new[i] = (1.0 - a) * ctrl[i - 1] + a * ctrl[i]
            ctrl = new
            knots.insert(k + 1, u)
    return np.stack([ctrl[3 * k : 3 * k + 4] for k in range(pieces)])


# The 4x4 blocks of a clamped uniform cubic B-spline with seven or more control points: piece k
# of the spline is ``block @ Q[k : k + 4]``. The two spans at each end feel the clamped knots;
# every other span has the uniform B-spline's Bezier points (1 4 1)/6, (2 1)/3, (1 2)/3, (1 4 1)/6.
_UNIFORM = np.array([[1, 4, 1, 0], [0, 4, 2, 0], [0, 2, 4, 0], [0, 1, 4, 1]]) / 6.0
_FIRST = np.array([[12, 0, 0, 0], [0, 12, 0, 0], [0, 6, 6, 0], [0, 3, 7, 2]]) / 12.0
_SECOND = np.array([[3, 7, 2, 0], [0, 8, 4, 0], [0, 4, 8, 0], [0, 2, 8, 2]]) / 12.0
_LAST = _FIRST[::-1, ::-1]
_SECOND_LAST = _SECOND[::-1, ::-1]


@lru_cache(maxsize=64)
def local_extraction(n_ctrl: int) -> np.ndarray:
    """Per piece the 4x4 Bezier extraction block: ``piece_k = L[k] @ Q[k : k + 4]``, O(N).

    B-spline locality: on the k-th knot span only the basis functions k .. k+3 are nonzero, so
    each piece depends on four consecutive control points. Read-only, shape ``(n_ctrl - 3, 4, 4)``.
    """
    if n_ctrl < 4:
        raise ValueError("a cubic B-spline needs at least four control points")
    if n_ctrl < 7:
        dense = _knot_insertion(n_ctrl)
        out = np.stack([dense[k][:, k : k + 4] for k in range(n_ctrl - 3)])
    else:
        out = np.broadcast_to(_UNIFORM, (n_ctrl - 3, 4, 4)).copy()
        out[0], out[1], out[-2], out[-1] = _FIRST, _SECOND, _SECOND_LAST, _LAST
    out.flags.writeable = False
    return out


def to_path(q: np.ndarray) -> bezier.Path:
    """The composite Bezier path of control points ``q`` (N, 2), in O(N)."""
    q = np.asarray(q, dtype=float)
    blocks = local_extraction(len(q))
    idx = np.arange(len(blocks))[:, None] + np.arange(4)[None, :]
    pieces = blocks @ q[idx]                       # (N - 3, 4, 2)
    # joins are shared exactly: take each piece's first point from its predecessor's last
    pieces[1:, 0] = pieces[:-1, 3]
    pieces[0, 0], pieces[-1, 3] = q[0], q[-1]
    return bezier.Path(pieces)
