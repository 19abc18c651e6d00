"""Exact distances from convex hulls of control points, and from segments, to the obstacles.

The certifier (:mod:`bgtui.core.geometry.collision`) bounds each sub-curve by the distance from
the convex hull of its control points (which contains it) to the obstacle set of
:class:`~bgtui.core.geometry.obstacles.Obstacles`, and settles straight pieces exactly.
"""

from __future__ import annotations

import numpy as np

from bgtui.core.geometry.obstacles import Obstacles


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


def hull_lower_bounds(geo: Obstacles, ctrl: np.ndarray, reach: float) -> np.ndarray:
    """``LB_k <= dist(hull(ctrl[k]), O)`` for sub-curves ``ctrl`` ``(K, m, 2)``, each LB capped
    at ``reach`` and clipped at 0, exact below the cap when positive.

    ``LB = max(0, min(reach, border gap, gaps to the edge squares within reach of the box))``.
    The border gap ``min over control points of min(x, X - x, y, Y - y)`` is exact for the
    hull (a convex set meets a half-plane first at a vertex). Only edge squares are needed
    because every sub-curve handled here has an end point outside the occupied union (see
    :class:`Obstacles`). Squares whose box-to-box distance to the sub-curve's bounding box is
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


def segment_nearest(geo: Obstacles, a: np.ndarray, b: np.ndarray, reach: float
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
