"""Initial control polygons for the default planner, from a shortest path (cell units).

Without a curvature limit the polygon follows the polyline with control points every cell and
close to each corner, where the curve must bend tightly (:func:`corner_polygon`).

With a turning radius ``rho`` the polygon follows a path of straight legs and circular arcs of
radius ``rho`` that is already within the limit (:func:`turning_path`): at each corner ``W`` of
the shortest path a circle of radius ``rho`` passes through ``W`` with its centre on the inner
bisector, so the corner of the obstacle, which lies inside the turn, stays inside the circle and
the arc keeps (at least) the shortest path's clearance from it; consecutive circles are joined by
their common tangents (outer ones for turns the same way, inner ones for an S-bend), and the
start and goal by tangents from the point. Where circles are too close for that, the radius is
halved at that corner, and at worst the corner is kept sharp and left to the optimiser. A start
or goal heading adds a circle through the start (goal) tangent to it, on the side the path turns
to. Control points are then laid along the legs (about every ``1.5`` cells) and the arcs (every
0.35 rad), so the B-spline's curvature is close to ``1 / rho``.
"""

from __future__ import annotations

import math

import numpy as np

Point = np.ndarray

_ARC_STEP = 0.35  # radians between control points along an arc
_LEG_STEP = 1.5  # cells between control points along a straight leg


def corner_polygon(waypoints: np.ndarray, spacing: float = 1.0, corner: float = 0.25
                   ) -> np.ndarray:
    """Control points along a polyline: every ``spacing`` on straight runs, and at ``corner``
    and ``2 * corner`` either side of each interior vertex, where the curve must bend tightly.
    """
    pts = [waypoints[0]]
    m = len(waypoints) - 1
    for i in range(m):
        a, b = waypoints[i], waypoints[i + 1]
        seg = b - a
        ln = float(np.hypot(*seg))
        if ln == 0:
            continue
        u = seg / ln
        lo = min(2 * corner, ln / 3) if i > 0 else 0.0
        hi = ln - (min(2 * corner, ln / 3) if i < m - 1 else 0.0)
        stops = []
        if i > 0:
            stops += [min(corner, ln / 6), lo]
        n_mid = max(int(math.ceil((hi - lo) / spacing)) - 1, 0)
        stops += list(np.linspace(lo, hi, n_mid + 2)[1:-1])
        if i < m - 1:
            stops += [hi, ln - min(corner, ln / 6)]
        for s in stops:
            pts.append(a + s * u)
        if i < m - 1:
            pts.append(b)
    pts.append(waypoints[-1])
    return _at_least_four(_dedupe(np.array(pts)))


def _dedupe(pts: np.ndarray, gap: float = 1e-9) -> np.ndarray:
    """Drop points closer than ``gap`` to the last one kept (never the first or the last)."""
    keep = [0]
    for i in range(1, len(pts) - 1):
        if float(np.hypot(*(pts[i] - pts[keep[-1]]))) > gap:
            keep.append(i)
    if len(pts) > 1:
        if len(keep) > 1 and float(np.hypot(*(pts[-1] - pts[keep[-1]]))) <= gap:
            keep.pop()
        keep.append(len(pts) - 1)
    return pts[keep]


def _at_least_four(pts: np.ndarray) -> np.ndarray:
    while len(pts) < 4:  # a cubic B-spline needs four points: add midpoints
        i = int(np.argmax(np.hypot(*np.diff(pts, axis=0).T)))
        pts = np.insert(pts, i + 1, 0.5 * (pts[i] + pts[i + 1]), axis=0)
    return pts


def _rn(v: Point) -> Point:
    """Right normal."""
    return np.array([v[1], -v[0]])


def _unit(v: Point) -> Point:
    n = float(np.hypot(*v))
    return v / n if n > 0 else v


def _point_to_circle(p: Point, c: Point, rho: float, sigma: int) -> Point | None:
    """Tangent point on circle (c, rho) of a line from p that then runs round the circle in
    direction sigma (+1 counter-clockwise); None if p is inside the circle."""
    d = c - p
    dist = float(np.hypot(*d))
    if dist <= rho:
        return None
    phi = math.atan2(d[1], d[0]) - sigma * math.acos(-rho / dist)
    return c + rho * np.array([math.cos(phi), math.sin(phi)])


def _circle_to_circle(c1: Point, s1: int, r1: float, c2: Point, s2: int,
                      r2: float) -> tuple[Point, Point] | None:
    """Tangent points of the common tangent leaving circle 1 (direction s1) for circle 2
    (direction s2): an outer tangent when they turn the same way, an inner one otherwise."""
    d = c2 - c1
    dist = float(np.hypot(*d))
    off = s1 * (r1 - r2) if s1 == s2 else s1 * (r1 + r2)
    if dist < 1e-12 or abs(off) > dist:
        return None
    beta = math.atan2(d[1], d[0]) + math.asin(off / dist)
    n = _rn(np.array([math.cos(beta), math.sin(beta)]))
    return c1 + s1 * r1 * n, c2 + (s2 * r2) * n


def _arc_angle(c: Point, a: Point, b: Point, sigma: int) -> float:
    """Angle swept from a to b round c in direction sigma, in [0, 2 pi)."""
    t0 = math.atan2(a[1] - c[1], a[0] - c[0])
    t1 = math.atan2(b[1] - c[1], b[0] - c[0])
    return (sigma * (t1 - t0)) % (2 * math.pi)


def turning_path(waypoints: np.ndarray, rho: float, start_heading: float | None = None,
                 goal_heading: float | None = None, grown: float = 0.0,
                 keep: float = 0.0) -> list[tuple]:
    """Legs and arcs round the corners of ``waypoints`` with turning radius ``rho``.

    ``waypoints`` is a shortest path round obstacles grown by squares of half-side ``grown``,
    so each corner it turns at is a grown square's corner and the obstacle's own corner lies
    ``grown`` further in, diagonally. Each arc keeps ``keep`` from that obstacle corner: its
    circle's centre is ``rho - keep`` from the corner along the inner bisector (at worst the
    circle of radius ``keep`` about the corner itself). Returns the pieces in order:
    ``("line", a, b)`` and ``("arc", centre, a, b, sigma)``.
    """
    w = np.asarray(waypoints, dtype=float)
    corners = []                                          # (waypoint index, sigma, turn)
    for i in range(1, len(w) - 1):
        u_in, u_out = _unit(w[i] - w[i - 1]), _unit(w[i + 1] - w[i])
        turn = math.acos(float(np.clip(u_in @ u_out, -1.0, 1.0)))
        if turn > 1e-6:
            cross = u_in[0] * u_out[1] - u_in[1] * u_out[0]
            corners.append((i, 1 if cross > 0 else -1, turn))
    elems = _elements(w, corners, rho, start_heading, goal_heading, grown, keep)
    for _ in range(64):
        pieces, failed = _assemble(w[0], w[-1], elems)
        if pieces is not None:
            return pieces
        for k in failed:                                  # circles clash there: turn tighter
            elems[k].shrink()
    return [("line", w[k], w[k + 1]) for k in range(len(w) - 1)]


class _Circle:
    """A circle the path runs round: centre on the inner bisector of its corner (or beside a
    pinned start/goal heading), direction (+1 counter-clockwise), radius, the most it may sweep,
    and the point where the path must get on (start) or off (goal), if pinned."""

    def __init__(self, anchor: Point, toward: Point, sigma: int, radius: float,
                 max_sweep: float, pin_in: Point | None = None,
                 pin_out: Point | None = None, keep: float = 0.0,
                 sharp: Point | None = None) -> None:
        # centre = anchor + (r - keep) * toward: the circle passes keep beyond the anchor
        self.anchor, self.toward, self.keep = anchor, toward, keep
        self.sigma, self.r, self.max_sweep = sigma, max(radius, keep), max_sweep
        self.pin_in, self.pin_out = pin_in, pin_out
        # where the path turns if no circle fits here at all (radius 0): the waypoint itself
        self.sharp = anchor if sharp is None else sharp

    @property
    def c(self) -> Point:
        return self.anchor + (self.r - self.keep) * self.toward

    def shrink(self) -> None:
        """Halve the radius's spare over ``keep``; once none is left, no circle: the path
        turns sharply at :attr:`sharp` (corners of a fine staircase, closer together than
        circles of ``keep`` allow, would otherwise fail the whole path)."""
        spare = self.r - self.keep
        self.r = self.keep + spare * 0.5 if spare > 1e-3 else 0.0


def _elements(w: np.ndarray, corners: list[tuple[int, int, float]], r: float,
              start_heading: float | None, goal_heading: float | None, grown: float,
              keep: float) -> list[_Circle]:
    start, goal = w[0], w[-1]
    elems: list[_Circle] = []
    if start_heading is not None:
        h = np.array([math.cos(start_heading), math.sin(start_heading)])
        ahead = _unit((w[corners[0][0]] if corners else goal) - start)
        sig = 1 if h[0] * ahead[1] - h[1] * ahead[0] >= 0 else -1
        elems.append(_Circle(start, -sig * _rn(h), sig, r, 1.5 * math.pi, pin_in=start))
    for i, sigma, turn in corners:
        n_in = _unit(_unit(w[i + 1] - w[i]) - _unit(w[i] - w[i - 1]))
        corner = w[i] + grown * np.sign(n_in)             # the obstacle's own corner
        elems.append(_Circle(corner, n_in, sigma, r, turn + math.pi / 2, keep=keep,
                             sharp=w[i]))
    if goal_heading is not None:
        h = np.array([math.cos(goal_heading), math.sin(goal_heading)])
        behind = _unit(goal - (w[corners[-1][0]] if corners else start))
        sig = 1 if behind[0] * h[1] - behind[1] * h[0] >= 0 else -1
        elems.append(_Circle(goal, -sig * _rn(h), sig, r, 1.5 * math.pi, pin_out=goal))
    return elems


def _assemble(start: Point, goal: Point, elems: list[_Circle]
              ) -> tuple[list[tuple] | None, list[int]]:
    """Join start, the circles and goal by tangents: (pieces, []) or (None, every circle whose
    joint could not be made or that would be swept round more than its turn needs).

    Each joint depends only on its two neighbours, so all of them are tried in one pass and
    every failure is reported at once (shrinking them all costs a few passes, not one per
    failure)."""
    nodes: list[Point | _Circle] = [start, *(e if e.r > 0 else e.sharp for e in elems), goal]
    joints: list[tuple[Point, Point] | None] = []    # (leave the node before, enter the next)
    for a, b in zip(nodes, nodes[1:]):
        if isinstance(a, _Circle) and isinstance(b, _Circle):
            joints.append(_circle_to_circle(a.c, a.sigma, a.r, b.c, b.sigma, b.r))
        elif isinstance(b, _Circle):
            enter = b.pin_in if b.pin_in is not None else _point_to_circle(a, b.c, b.r, b.sigma)
            joints.append(None if enter is None else (a, enter))
        elif isinstance(a, _Circle):
            leave = a.pin_out if a.pin_out is not None else _leave_for(a, b)
            joints.append(None if leave is None else (leave, b))
        else:
            joints.append((a, b))
    failed: set[int] = set()
    for j, joint in enumerate(joints):
        if joint is None:
            failed.update(k - 1 for k in (j, j + 1) if 1 <= k <= len(elems)
                          and isinstance(nodes[k], _Circle))
    for k in range(1, len(nodes) - 1):
        node = nodes[k]
        if isinstance(node, _Circle) and joints[k - 1] is not None and joints[k] is not None:
            if _arc_angle(node.c, joints[k - 1][1], joints[k][0], node.sigma) > (
                    node.max_sweep + 1e-9):
                failed.add(k - 1)
    if failed:
        return None, sorted(failed)
    pieces: list[tuple] = []
    for k, joint in enumerate(joints):
        leave, enter = joint
        if k > 0 and isinstance(nodes[k], _Circle):
            pieces.append(("arc", nodes[k].c, joints[k - 1][1], leave, nodes[k].sigma))
        if float(np.hypot(*(enter - leave))) > 1e-12:
            pieces.append(("line", leave, enter))
    return pieces, []


def _leave_for(circle: _Circle, p: Point) -> Point | None:
    """Where to leave the circle for a straight line to p."""
    return _point_to_circle(p, circle.c, circle.r, -circle.sigma)


def polygon_along(pieces: list[tuple], leg_step: float = _LEG_STEP,
                  arc_step: float = _ARC_STEP) -> np.ndarray:
    """Control points laid along legs and arcs (see the module docstring).

    Along a leg the spacing grows from the neighbouring arcs' spacing to ``leg_step``, so the
    B-spline's parametrisation has no sudden jump where it would bend hardest.
    """
    first = pieces[0]
    pts: list[Point] = [np.asarray(first[1] if first[0] == "line" else first[2])]
    arc_gap = [float(np.hypot(*(p[2] - p[1]))) * arc_step if p[0] == "arc" else None
               for p in pieces]
    for k, p in enumerate(pieces):
        if p[0] == "line":
            a, b = p[1], p[2]
            ln = float(np.hypot(*(b - a)))
            if ln <= 1e-9:
                continue
            g0 = arc_gap[k - 1] if k > 0 and arc_gap[k - 1] else leg_step
            g1 = arc_gap[k + 1] if k + 1 < len(pieces) and arc_gap[k + 1] else leg_step
            for t in _ramp(ln, g0, g1, leg_step):
                pts.append(a + (t / ln) * (b - a))
        else:
            _, c, a, b, sigma = p
            swept = _arc_angle(c, a, b, sigma)
            r = float(np.hypot(*(a - c)))
            n = int(math.ceil(swept / arc_step - 1e-9))
            if n < 2 and swept * r < 0.5 * leg_step:    # a slight bend: one point will do
                pts.append(b)
                continue
            n = max(n, 2)
            t0 = math.atan2(a[1] - c[1], a[0] - c[0])
            for j in range(1, n + 1):
                ang = t0 + sigma * swept * j / n
                pts.append(c + r * np.array([math.cos(ang), math.sin(ang)]))
    return _at_least_four(_dedupe(np.array(pts), 0.05 * leg_step))


def _ramp(length: float, g0: float, g1: float, g: float) -> list[float]:
    """Stations along a leg, ending at ``length``: steps grow by half from g0 (start) and
    towards g1 (end) up to g in between."""
    head, s, step = [], 0.0, g0
    while True:
        step = min(step * 1.5, g)
        if s + step >= length / 2:
            break
        s += step
        head.append(s)
    tail, s, step = [], 0.0, g1
    while True:
        step = min(step * 1.5, g)
        if s + step >= length / 2:
            break
        s += step
        tail.append(length - s)
    inner_lo = head[-1] if head else 0.0
    inner_hi = tail[-1] if tail else length
    n_mid = max(int(math.ceil((inner_hi - inner_lo) / g)) - 1, 0)
    mid = list(np.linspace(inner_lo, inner_hi, n_mid + 2)[1:-1])
    return head + mid + tail[::-1] + [length]


def resample(poly: np.ndarray, count: int) -> np.ndarray:
    """``count`` points equally spaced along a polygon (a user-fixed number of control points)."""
    seg = np.hypot(*np.diff(poly, axis=0).T)
    cum = np.r_[0.0, np.cumsum(seg)]
    s = np.linspace(0.0, cum[-1], max(count, 4))
    return np.column_stack([np.interp(s, cum, poly[:, 0]), np.interp(s, cum, poly[:, 1])])
