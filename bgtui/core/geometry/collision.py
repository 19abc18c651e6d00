"""The exact collision certifier for a final path on a grid workspace.

Obstacle set
------------
For a :class:`~bgtui.core.model.grid.Grid` of ``W x H`` cells of side ``cs`` the workspace is the
*open* rectangle ``(0, W cs) x (0, H cs)`` in the local frame. The obstacle set is::

    O = (union of the CLOSED occupied squares [c cs, (c+1) cs] x [r cs, (r+1) cs])
        U (the complement of the open workspace)

so the padding cells of :meth:`Grid.padded` (outside the map) and the map's own border count as
obstacle, and *touching* an occupied square or the border is a collision. The clearance of a
point is ``dist(p, O)`` (Euclidean; 0 on or in ``O``) and a path with clearance requirement
``R >= 0`` is feasible iff ``dist(curve, O) > R`` (strictly; for ``R = 0`` this is "the curve
never touches O").

What is here
------------
The obstacle model (distances, the sampled test) is :mod:`bgtui.core.geometry.obstacles`.

* :func:`certify` -- decides feasibility of a :class:`~bgtui.core.curves.bezier.Path` on the curve
  itself (not on samples) by branch and bound over de Casteljau subdivisions, and brackets the
  curve's clearance.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from bgtui.core.curves.bezier import Path, split
from bgtui.core.geometry.hulls import hull_lower_bounds, segment_nearest
from bgtui.core.geometry.obstacles import Obstacles, of_grid
from bgtui.core.model.grid import Grid

# Subdivision limits of the certifier: parameter intervals never get shorter than 2^-MAX_DEPTH,
# and a level holding more sub-curves than MAX_LEAVES is not refined further (the answer is then
# "undecided").
MAX_DEPTH = 40
MAX_LEAVES = 20000
# The certifier cuts every curved segment into 2^_FIRST_CUT pieces to start with and then each
# unsettled piece into 2^_STEP_CUT per level (a few halvings per level saves numpy overhead).
_FIRST_CUT = 4
_STEP_CUT = 3
# ---------------------------------------------------------------------------------------------
# Exact certification
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Certificate:
    """The certifier's verdict on a path.

    * ``feasible`` -- True only with a proof that ``dist(curve, O) > R``.
    * ``reason`` -- one line: ``"clear"``, or what went wrong and where, e.g.
      ``"segment 2 enters occupied cell (5, 7) near (55, 72.1)"`` (segments are numbered from
      0 as in ``Path.segments``, cells are map ``(col, row)``, points are in the map's frame:
      ``unit`` times the local coordinates, plus ``origin``).
    * ``witness`` -- a point on the curve that comes within ``R`` (+ the tolerance ``eps``) of
      ``O``, or where an undecided search stopped; None when feasible.
    * ``min_clearance`` -- a lower bound ``L`` on ``dist(curve, O)``; see :func:`certify`.
    """

    feasible: bool
    reason: str
    witness: tuple[float, float] | None
    min_clearance: float
    segment: int | None = None  # the segment the witness lies on


@lru_cache(maxsize=64)
def _cut_matrix(m: int, halvings: int) -> np.ndarray:
    """The ``(2^halvings m, m)`` matrix of repeated de Casteljau halving at ``t = 1/2``: rows
    ``j m .. (j+1) m - 1`` map ``m`` control points to those of the piece over
    ``[j, j + 1] / 2^halvings`` (the halvings applied to the identity, so all weights are
    ``>= 0`` and exact dyadic fractions for the degrees used)."""
    mats = np.eye(m)[None]
    for _ in range(halvings):
        left, right = split(mats, 0.5)
        mats = np.stack([left, right], axis=1).reshape(-1, m, m)
    out = mats.reshape(-1, m)
    out.flags.writeable = False
    return out


def _cut(ctrl: np.ndarray, seg_of: np.ndarray, halvings: int
         ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Cut sub-curves ``(K, m, 2)`` into ``2^halvings`` pieces each, in parameter order.

    Returns the pieces ``(K 2^h, m, 2)``, their segment numbers, and the new interior cut
    points (points on the curve, shared end points of consecutive pieces) with theirs."""
    k, m = ctrl.shape[0], ctrl.shape[1]
    n = 1 << halvings
    pieces = (_cut_matrix(m, halvings) @ ctrl).reshape(k, n, m, 2)
    cuts = pieces[:, :-1, -1, :].reshape(-1, 2)
    return (pieces.reshape(k * n, m, 2), np.repeat(seg_of, n), cuts, np.repeat(seg_of, n - 1))


def _fmt(v: float) -> str:
    return f"{v:.6g}"


def apart(a: float, b: float, digits: int = 6) -> tuple[str, str]:
    """``a`` and ``b`` written with as few digits (from ``digits``) as tell them apart: a
    clearance of 4.99999999 a hair under a distance of 5 read "within 5 ... (distance 5)"."""
    for n in (digits, 9, 12, 17):
        sa, sb = f"{a:.{n}g}", f"{b:.{n}g}"
        if sa != sb:
            break
    return sa, sb


def _near(p: np.ndarray, unit: float, origin: tuple[float, float]) -> str:
    """``near (x, y)``: the point in the map's frame (as the user gives points: ``@x,y``)."""
    return f"near ({_fmt(p[0] * unit + origin[0])}, {_fmt(p[1] * unit + origin[1])})"


def _describe(geo: Obstacles, seg: int, p: np.ndarray, dist: float, col: int, row: int,
              clearance: float, eps: float, unit: float,
              origin: tuple[float, float] = (0.0, 0.0)) -> str:
    """The one-line reason for a witness ``p`` of segment ``seg`` at clearance ``dist``; lengths
    and coordinates are written times ``unit`` (the map's units when the geometry is in cells),
    coordinates plus ``origin`` (a ROS map's)."""
    where = _near(p, unit, origin)
    clearance, dist = clearance * unit, dist * unit
    if col < 0:
        b = float(geo.boundary(p))
        if b < -eps:
            return f"segment {seg} leaves the workspace {where}"
        if dist <= eps:
            return f"segment {seg} touches the workspace border {where}"
        shown, dshown = apart(clearance, dist)
        return (f"segment {seg} comes within {shown} of the workspace border "
                f"(distance {dshown}) {where}")
    cs = geo.cs
    depth = min(p[0] - col * cs, (col + 1) * cs - p[0], p[1] - row * cs, (row + 1) * cs - p[1])
    if depth > eps:
        return f"segment {seg} enters occupied cell ({col}, {row}) {where}"
    if dist <= eps:
        return f"segment {seg} touches occupied cell ({col}, {row}) {where}"
    shown, dshown = apart(clearance, dist)
    return (f"segment {seg} comes within {shown} of occupied cell ({col}, {row}) "
            f"(distance {dshown}) {where}")


#: seed points whose distances are taken at once, in path order, each batch capped at the least
#: distance found before it: a point's exact distance costs a scan of the rows within it, and
#: taken all at once, uncapped, a path crossing an empty 5000 x 5000 map (every point hundreds
#: of cells from the border) took 1.1 s for 200 pieces
SEED_BATCH = 256


def certify(path: Path, grid: Grid | Obstacles, clearance: float = 0.0,
            unit: float = 1.0, first: int = 0,
            origin: tuple[float, float] = (0.0, 0.0), known: float = np.inf) -> Certificate:
    """Decide exactly whether ``dist(path, O) > clearance``, on the curve itself.

    Let ``R = clearance`` and ``eps = 1e-9 * max(W cs, H cs, max |control coordinate|)``; ``eps``
    exceeds the floating-point error of the subdivisions and distance formulas by orders of
    magnitude.

    **Semantics.** ``feasible=True`` is a proof that ``dist(curve, O) > R + eps``, hence that
    the path never touches an occupied (closed) square, stays strictly inside the workspace and
    keeps a clearance strictly greater than ``R``. ``feasible=False`` means either

    * a point of the curve with clearance ``<= R + eps`` was found -- the ``witness``; with
      ``R = 0`` it lies in, on, or within ``eps`` of ``O`` (a near-touch counts as touching), or
    * the search hit its limits (sub-curves of parameter length ``2^-MAX_DEPTH``, or more than
      ``MAX_LEAVES`` in a level) without deciding: "undecided ... treated as infeasible".

    So the only possible error is rejecting a curve whose clearance is within ``eps`` above
    ``R`` (or that the search could not settle); an accepted curve is always safe.

    ``known``: a clearance some other point of the path (beyond this part of it) is known to
    have, above ``R + eps``: the search starts from it as ``U`` (nothing farther matters to the
    path's least clearance), and ``min_clearance`` is then at most ``known``.

    **Method.** Branch and bound over de Casteljau subdivisions of every segment:

    * the upper bound ``U`` of the clearance is the least exact point clearance of points on
      the curve: the end points of the 16 equal-parameter pieces of every segment, then every
      new cut point (end points of sub-curves lie on the curve);
    * a sub-curve's lower bound ``LB`` is the exact distance from the convex hull of its control
      points (which contains it) to ``O``, capped at ``U + eps`` (:func:`_lower_bounds`);
    * with ``tol = max(1e-6 min(cs, U), eps)`` a sub-curve is settled when ``LB > T``, where
      ``T = max(U - tol, R + eps)`` while no witness is known and ``T = U - tol`` after;
      otherwise it is cut into 8 equal-parameter pieces (three de Casteljau halvings);
    * a degree-1 piece is its own hull, so its ``LB`` is its exact clearance: it is settled at
      once and its nearest point to ``O`` joins ``U``;
    * once ``U <= R + eps`` the path is infeasible and the witness is the point realising
      ``U``; the search goes on only to sharpen ``min_clearance``, and stops when ``U = 0``.

    ``min_clearance`` is the least ``LB`` over all settled or abandoned sub-curves, or ``U`` if
    smaller: a proven lower bound on ``dist(curve, O)`` and, when the search finishes, within
    ``tol`` of it. It is ``> R + eps`` when ``feasible`` and ``<= R + eps`` when a witness was
    found.
    """
    R = float(clearance)
    if not (np.isfinite(R) and R >= 0):
        raise ValueError(f"clearance must be a finite number >= 0, got {clearance!r}")
    for k, seg in enumerate(path.segments):
        if not np.all(np.isfinite(seg)):
            return Certificate(False, f"segment {k + first} has a non-finite control point", None,
                               0.0, k + first)
    geo = grid if isinstance(grid, Obstacles) else of_grid(grid)
    scale = max(geo.extent[0], geo.extent[1],
                max(float(np.abs(s).max()) for s in path.segments))
    eps = 1e-9 * scale

    if not known > R + eps:        # (a failure known elsewhere is that part's to report)
        known = np.inf
    U, wit, wit_seg = float(known), np.zeros(2), -1     # upper bound and where it is attained

    def offer(points: np.ndarray, segs: np.ndarray) -> None:
        nonlocal U, wit, wit_seg
        for lo in range(0, len(points), SEED_BATCH):
            batch = points[lo:lo + SEED_BATCH]
            d = geo.distance(batch, cap=U)[0]
            i = int(np.argmin(d))
            if d[i] < U:
                U, wit, wit_seg = float(d[i]), batch[i], int(segs[lo + i])

    # live sub-curves grouped by number of control points: {m: (ctrl (K, m, 2), segment (K,))}
    groups: dict[int, tuple[np.ndarray, np.ndarray]] = {}
    for m in sorted({len(seg) for seg in path.segments}):
        seg_of = np.array([k for k, seg in enumerate(path.segments) if len(seg) == m])
        ctrl = np.stack([path.segments[k] for k in seg_of])
        seg_of = seg_of + first                  # segments are named as in the whole path
        pieces, piece_seg, _, _ = _cut(ctrl, seg_of, _FIRST_CUT)
        starts = pieces[:, 0].reshape(len(ctrl), -1, 2)
        seeds = np.concatenate([starts, ctrl[:, -1:]], axis=1)   # per segment, in path order
        offer(seeds.reshape(-1, 2), np.repeat(seg_of, seeds.shape[1]))
        groups[m] = (pieces, piece_seg) if m > 2 else (ctrl, seg_of)   # lines stay whole

    low = np.inf
    depth = _FIRST_CUT                                   # halvings behind the curved pieces
    abandoned: tuple[float, np.ndarray, int] | None = None   # worst unsettled sub-curve
    while groups and U > 0:
        found = U <= R + eps
        tol = max(1e-6 * min(geo.cs, U), eps)
        T = U - tol if found else max(U - tol, R + eps)
        reach = U + eps
        nxt: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        for m, (ctrl, seg_of) in groups.items():
            lb = hull_lower_bounds(geo, ctrl, reach)
            done = lb > T
            if done.any():
                low = min(low, float(lb[done].min()))
            open_ = np.flatnonzero(~done)
            if m == 2:                                  # straight pieces: LB is exact
                for k in open_:
                    p = segment_nearest(geo, ctrl[k, 0], ctrl[k, 1], reach)
                    d_line = min(float(geo.distance(p[None])[0][0]), float(lb[k]))
                    low = min(low, float(lb[k]))
                    if d_line < U:
                        U, wit, wit_seg = d_line, p, int(seg_of[k])
                continue
            if len(open_) == 0:
                continue
            ctrl, seg_of, lb = ctrl[open_], seg_of[open_], lb[open_]
            if depth + _STEP_CUT > MAX_DEPTH or len(ctrl) << _STEP_CUT > MAX_LEAVES:
                k = int(np.argmin(lb))
                low = min(low, float(lb[k]))
                if abandoned is None or lb[k] < abandoned[0]:
                    abandoned = (float(lb[k]), ctrl[k, 0], int(seg_of[k]))
                continue
            ctrl, seg_of, cuts, cut_seg = _cut(ctrl, seg_of, _STEP_CUT)
            offer(cuts, cut_seg)
            nxt[m] = (ctrl, seg_of)
        groups = nxt
        depth += _STEP_CUT

    min_clear = 0.0 if U <= 0 else float(max(0.0, min(low, U)))
    if U > R + eps and abandoned is not None:
        _, p, k = abandoned
        return Certificate(False, f"segment {k} undecided within subdivision limit "
                           f"{_near(p, unit, origin)}: treated as infeasible",
                           (float(p[0]), float(p[1])), min_clear, k)
    if U > R + eps:
        return Certificate(True, "clear", None, min_clear)
    dist, col, row = geo.distance(wit[None])
    reason = _describe(geo, wit_seg, wit, float(dist[0]), int(col[0]), int(row[0]), R, eps,
                       unit, origin)
    return Certificate(False, reason, (float(wit[0]), float(wit[1])), min_clear, wit_seg)
