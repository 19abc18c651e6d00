"""Clamped uniform cubic B-splines as composite Bezier paths, with the matrices the optimiser needs.

A clamped cubic B-spline with control points ``Q_0 .. Q_(N-1)`` (N >= 4) and uniform interior
knots is exactly a composite of ``N - 3`` cubic Bezier pieces joined with C2 continuity (equal
first and second derivatives at every join), starting at ``Q_0`` and ending at ``Q_(N-1)``.
Bezier extraction (Boehm knot insertion to full multiplicity) gives each piece's four control
points as a fixed linear map of ``Q``: ``piece_k = X[k] @ Q`` with ``X`` of shape (N-3, 4, N).
Everything the optimiser evaluates -- points, first and second derivatives at sample
parameters -- is therefore a constant matrix times ``Q``, and the curve it scores is exactly the
curve that is exported and certified.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from bgtui.core.curves import bezier

_D1 = 3.0 * np.array([[-1.0, 1, 0, 0], [0, -1, 1, 0], [0, 0, -1, 1]])  # cubic -> hodograph
_D2 = 6.0 * np.array([[1.0, -2, 1, 0], [0, 1, -2, 1]])  # cubic -> second derivative
SECOND_DIFF = _D2


@lru_cache(maxsize=64)
def extraction(n_ctrl: int) -> np.ndarray:
    """Bezier extraction operator, shape ``(n_ctrl - 3, 4, n_ctrl)``; read-only, cached."""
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
    out = np.stack([ctrl[3 * k : 3 * k + 4] for k in range(pieces)])
    out.flags.writeable = False
    return out


@lru_cache(maxsize=64)
def local_extraction(n_ctrl: int) -> np.ndarray:
    """The nonzero 4x4 blocks of :func:`extraction`: ``piece_k = L[k] @ Q[k : k + 4]``.

    B-spline locality: on the k-th knot span only the basis functions k .. k+3 are nonzero,
    so each piece depends on four consecutive control points (cost O(N) instead of O(N^2)).
    """
    x = extraction(n_ctrl)
    out = np.stack([x[k][:, k : k + 4] for k in range(len(x))])
    out.flags.writeable = False
    return out


def to_path(q: np.ndarray) -> bezier.Path:
    """The composite Bezier path of control points ``q`` (N, 2)."""
    x = extraction(len(q))
    pieces = np.einsum("kin,nd->kid", x, q)
    # joins are shared exactly: take each piece's first point from its predecessor's last
    for k in range(1, len(pieces)):
        pieces[k, 0] = pieces[k - 1, 3]
    pieces[0, 0], pieces[-1, 3] = q[0], q[-1]
    return bezier.Path(tuple(pieces))


@lru_cache(maxsize=64)
def sample_matrices(n_ctrl: int, per_piece: int,
                    nodes: tuple[float, ...] | None = None) -> tuple[np.ndarray, ...]:
    """Matrices (S, N) giving points, first and second derivatives at samples of every piece.

    ``nodes`` are the per-piece parameters (default: ``per_piece`` equally spaced values in
    [0, 1), the last piece also gets u = 1). Derivatives are with respect to each piece's own
    parameter; curvature and arc length do not depend on the parametrisation.
    """
    x = extraction(n_ctrl)
    pieces = len(x)
    rows_p, rows_d, rows_e = [], [], []
    for k in range(pieces):
        if nodes is None:
            u = np.linspace(0.0, 1.0, per_piece, endpoint=(k == pieces - 1))
            if k == pieces - 1:
                u = np.linspace(0.0, 1.0, per_piece + 1)
        else:
            u = np.asarray(nodes)
        rows_p.append(bezier.bernstein(3, u) @ x[k])
        rows_d.append(bezier.bernstein(2, u) @ _D1 @ x[k])
        rows_e.append(bezier.bernstein(1, u) @ _D2 @ x[k])
    mats = tuple(np.vstack(r) for r in (rows_p, rows_d, rows_e))
    for m in mats:
        m.flags.writeable = False
    return mats
