"""Can a robot of radius R get from start to goal at all? Decided before any GA runs.

In cell units. The answers are proofs, in the order a user needs them:

* the start or goal is not farther than ``R`` from an obstacle or the border (exact distance);
* start and goal lie in different pieces of the free space (the rectangle mesh's components:
  closed squares, so a pinch does not join them);
* with ``R > 0``: they lie in different pieces of the free space left by obstacles grown by a
  staircase *inside* the robot's disk -- more room than the robot has, so no route exists.

Each failure raises :class:`~bgtui.core.model.problem.PlanError` with one line that says what
is too narrow and where, in the map's units (``unit`` per cell).
"""

from __future__ import annotations

import math
from collections.abc import Generator

import numpy as np

from bgtui.core.geometry.collision import apart
from bgtui.core.geometry.obstacles import Obstacles
from bgtui.core.geometry.workspace import Workspace
from bgtui.core.model.problem import PlanError
from bgtui.core.steps import relay

Point = tuple[float, float]


def _fmt(v: float) -> str:
    return f"{v:.4g}"


def _at(v: float) -> str:
    """A coordinate: six digits, so a point on a big map reads as itself (10235, not 1.024e+04)."""
    return f"{v:.6g}"


def check(ws: Workspace, start: Point, goal: Point, radius: float, unit: float = 1.0,
          origin: Point = (0.0, 0.0), units: str | None = None) -> Generator[str, None, None]:
    """Raise PlanError if no path with clearance ``radius`` can join start and goal.

    A generator yielding a short description before each step that may take a while. The
    messages give lengths in map units (``unit`` of them a cell), followed by ``units`` when
    they have a name ("m" on a ROS map).
    """
    u = f" {units}" if units else ""

    def where(p: Point) -> str:
        return f"({_at(p[0] * unit + origin[0])}, {_at(p[1] * unit + origin[1])})"

    ends = np.array([start, goal], dtype=float)
    dist, col, row = ws.obstacles.distance(ends)
    # the certifier's tolerance (collision.certify): a curve must keep more than radius + eps,
    # so an end within it could only be planned to a certain NOT FEASIBLE
    eps = 1e-9 * max(ws.obstacles.extent)
    for what, p, d, c, r in zip(("start", "goal"), (start, goal), dist, col, row):
        if d <= radius + eps:
            near = "the map border" if c < 0 else f"occupied cell ({c},{r})"
            if radius == 0:
                raise PlanError(f"the {what} {where(p)} touches {near}")
            shown, rshown = apart(d * unit, radius * unit, 4)
            hair = (f" (it is {(d - radius) * unit:.2g}{u} over it, within the certifier's "
                    f"tolerance of {eps * unit:.2g}{u})" if d > radius else "")
            raise PlanError(f"the {what} {where(p)} is {shown}{u} from {near}; a robot "
                            f"of radius {rshown}{u} does not fit there{hair}")
    yield "free space"
    mesh = yield from relay(ws.mesh_steps(), "free space")
    yield "free space"                      # (the flood fill next: a few hundredths of a second)
    if not ws.connected(mesh, start, goal):
        raise PlanError(f"the goal {where(goal)} is unreachable from the start {where(start)}: "
                        f"no free connection between them")
    if radius <= 0:
        return
    yield "room for the robot"
    growing = ws.grown_steps("relaxed", radius)
    while True:
        try:
            next(growing)
        except StopIteration as stop:
            lattice, mesh = stop.value
            break
        yield "room for the robot"
    if ws.connected(mesh, start, goal):
        return
    message = yield from _too_narrow(ws, start, goal, radius, where, unit, mesh, u)
    raise PlanError(message)


#: what the check says while it works out how narrow the widest passage is
_MEASURING = "how wide the widest passage is"
#: bisection steps on the radius that bound the widest passage, at most; and the map cells all
#: of them may grow lattices over together (a lattice of the nav2 warehouse's 1.7 million
#: cells takes about 0.35 s, and five made an impossible robot take 2.2 s there: none there
#: now, nor on a 1024 x 1024 map; three on 512 x 512, five on 256 x 256)
BISECT_STEPS = 5
BISECT_CELLS = 1_000_000


def _above(v: float) -> str:
    """``v`` to four significant digits, rounded up: a bound stays a bound when printed."""
    if not v > 0 or not math.isfinite(v) or float(_fmt(v)) >= v:
        return _fmt(v)
    q = 10.0 ** (math.floor(math.log10(v)) - 3)
    return _fmt(math.ceil(v / q) * q)


def _too_narrow(ws: Workspace, start: Point, goal: Point, radius: float, where,
                unit: float, mesh, u: str = "") -> Generator[str, None, str]:
    """The message for a route that exists but is too narrow: how wide it can be, and where.

    ``mesh`` is the free space the relaxed test left at ``radius`` (start and goal apart). The
    widest passage is bracketed by bisection on the radius with the same test: where it
    leaves start and goal apart, no robot that wide gets through (the test gives the robot
    more room than it has), so the widest passage is narrower than the smallest such radius,
    a bound; the largest radius the test lets through is an estimate, which may be a little
    wide. Its narrowest place is where the piece of free space around the start, at that
    bound, comes closest to the goal's. Each step grows a lattice over the whole map, so a big
    map takes fewer (:data:`BISECT_CELLS`). A generator, like :func:`check`: escape or Ctrl+C
    must be able to stop it between the lattices' steps.
    """
    cells = int(ws.occ.size)
    steps = min(BISECT_STEPS, BISECT_CELLS // max(1, cells))
    lo, hi, apart_at = 0.0, radius, mesh
    for _ in range(steps):
        mid = 0.5 * (lo + hi)
        _, grown = yield from relay(ws.grown_steps("relaxed", mid, keep=False), _MEASURING)
        yield _MEASURING
        if ws.connected(grown, start, goal):
            lo = mid
        else:
            hi, apart_at = mid, grown
        yield _MEASURING
    labels = ws.components(apart_at)
    yield _MEASURING
    a = {labels[k] for k in apart_at.rects_at(*start)}
    b = {labels[k] for k in apart_at.rects_at(*goal)}
    spot = yield from _closest_approach(apart_at, labels, a, b)
    at = f"; the start's side and the goal's come closest near {where(spot)}" if (
        spot is not None) else ""
    ends = f"the start {where(start)} and the goal {where(goal)}"
    head = f"no route for a robot of radius {_fmt(radius * unit)}{u}"
    # the estimate: what a test that gives the robot more room than it has lets through
    through = (f" (a test that gives the robot a little more room lets {_fmt(lo * unit)}{u} "
               f"through)" if lo > 0 else "")
    if hi >= radius:                 # no radius tried was stopped: the bound is the one asked
        return f"{head}: the passages between {ends} are too narrow for it{through}{at}"
    return (f"{head}: the widest passage between {ends} leaves room for a radius below "
            f"{_above(hi * unit)}{u}{through}{at}")


#: rectangle pairs the closest approach of the start's side and the goal's may weigh (it weighs
#: them all: a cluttered 400 x 400 map took 10 s, a 1024 x 1024 one minutes); past it the
#: message names no place
CLOSEST_PAIRS = 20_000_000


def _closest_approach(mesh, labels: list[int], a: set[int], b: set[int]
                      ) -> Generator[str, None, Point | None]:
    """The midpoint of the closest pair of rectangles, one from components a and one from b
    (a generator: it yields between blocks of pairs); None past :data:`CLOSEST_PAIRS`."""
    lab = np.asarray(labels)
    xs, ys = np.asarray(mesh.xs, dtype=float), np.asarray(mesh.ys, dtype=float)
    x0, y0 = np.asarray(mesh.x0), np.asarray(mesh.y0)
    x1, y1 = np.asarray(mesh.x1), np.asarray(mesh.y1)

    def boxes(which: set[int]) -> np.ndarray:
        ks = np.flatnonzero(np.isin(lab, sorted(which)))
        return np.column_stack([xs[x0[ks]], ys[y0[ks]], xs[x1[ks]], ys[y1[ks]]]).reshape(-1, 4)
    ba, bb = boxes(a), boxes(b)
    if not len(ba) or not len(bb) or len(ba) * len(bb) > CLOSEST_PAIRS:
        return None
    best, spot = np.inf, None
    rows = max(1, 2_000_000 // len(bb))            # pairs a block: a few hundredths of a second
    for chunk in range(0, len(ba), rows):
        yield _MEASURING
        p = ba[chunk:chunk + rows, None, :]
        q = bb[None, :, :]
        gx = np.maximum(np.maximum(q[..., 0] - p[..., 2], p[..., 0] - q[..., 2]), 0.0)
        gy = np.maximum(np.maximum(q[..., 1] - p[..., 3], p[..., 1] - q[..., 3]), 0.0)
        d = np.hypot(gx, gy)
        i, j = np.unravel_index(int(np.argmin(d)), d.shape)
        if d[i, j] < best:
            best = float(d[i, j])
            pa, pb = ba[chunk + i], bb[j]
            # nearest points of the two boxes, then their midpoint
            ca = np.clip([(pb[0] + pb[2]) / 2, (pb[1] + pb[3]) / 2], pa[:2], pa[2:])
            cb = np.clip(ca, pb[:2], pb[2:])
            ca = np.clip(cb, pa[:2], pa[2:])
            spot = (float((ca[0] + cb[0]) / 2), float((ca[1] + cb[1]) / 2))
    return spot


def heading_blocked(occupied: np.ndarray, p: Point, heading: float, rho: float,
                    within: float, tries: int = 48, clearance: float = 0.0,
                    obstacles: Obstacles | None = None) -> tuple[float, str] | None:
    """An arc length ``s`` at which every curve that leaves ``p`` along ``heading`` and never
    turns tighter than radius ``rho`` is inside occupied cells (or off the map), or -- with a
    ``clearance`` R > 0 and the ``obstacles`` to measure it -- not farther than R from them,
    and what blocks it (``"occupied cells"``, ``"the map border"`` or both); None if no ``s``
    up to ``min(pi rho / 2, within)`` is shown to be.

    The proof: in the frame of the start (x along the heading), a curve of curvature at most
    ``1 / rho`` has turned by at most ``t / rho`` after a length ``t``. Up to ``s <= pi rho / 2``
    that gives ``rho sin(s / rho) <= x(s) <= s`` and ``|y(s)| <= rho (1 - cos(s / rho))``: the
    point at length ``s`` lies in that rectangle. If the rectangle lies inside closed occupied
    squares -- every cell whose interior meets the rectangle's interior is occupied or off the
    map -- so does the point, and any path longer than ``s`` (every path to a goal farther than
    ``s``) collides there. With a clearance, it is enough that every point of the rectangle is
    within R of them (:func:`_within`): the robot's disk would touch them there.
    """
    h, w = occupied.shape
    u = np.array([math.cos(heading), math.sin(heading)])
    v = np.array([-u[1], u[0]])
    top = min(0.5 * math.pi * rho, within)
    for s in np.linspace(top / tries, top, tries):
        x0, half_y = rho * math.sin(s / rho), rho * (1.0 - math.cos(s / rho))
        if s - x0 <= 1e-12 or half_y <= 1e-12:
            continue
        centre = np.asarray(p, dtype=float) + 0.5 * (x0 + s) * u
        ax, ay = 0.5 * (s - x0), half_y                  # half extents along u and v
        ext = ax * np.abs(u) + ay * np.abs(v)            # the rectangle's half extents on x, y
        c0, c1 = math.floor(centre[0] - ext[0]), math.floor(centre[0] + ext[0])
        r0, r1 = math.floor(centre[1] - ext[1]), math.floor(centre[1] + ext[1])
        cols, rows = np.meshgrid(np.arange(c0, c1 + 1), np.arange(r0, r1 + 1))
        cols, rows = cols.ravel(), rows.ravel()
        d = np.stack([cols + 0.5, rows + 0.5], axis=1) - centre   # cell centre - rectangle's
        # separating axes: x and y (the cells'), u and v (the rectangle's); open interiors meet
        # when every projection overlaps strictly
        meet = (np.abs(d[:, 0]) < 0.5 + ext[0]) & (np.abs(d[:, 1]) < 0.5 + ext[1])
        cell_u = 0.5 * (abs(u[0]) + abs(u[1]))
        meet &= np.abs(d @ u) < cell_u + ax
        meet &= np.abs(d @ v) < cell_u + ay
        cols, rows = cols[meet], rows[meet]
        inside = (cols >= 0) & (cols < w) & (rows >= 0) & (rows < h)
        if not inside.any() or occupied[rows[inside], cols[inside]].all():
            what = [name for name, there in (("occupied cells", inside.any()),
                                             ("the map border", not inside.all())) if there]
            return float(s), " and ".join(what)
        if clearance > 0 and obstacles is not None:
            near = _within(obstacles, centre, u, v, ax, ay, clearance)
            if near is not None:
                return float(s), near
    return None


def _within(obstacles: Obstacles, centre: np.ndarray, u: np.ndarray, v: np.ndarray,
            ax: float, ay: float, radius: float, budget: int = 4096, depth: int = 4
            ) -> str | None:
    """What every point of the rectangle ``centre +- ax u +- ay v`` is within ``radius`` of
    (``"occupied cells"``, ``"the map border"`` or both), or None if that is not shown.

    Exact distances at the centres of sub-rectangles, and the distance is 1-Lipschitz: a
    sub-rectangle whose centre is at most ``radius`` minus its half-diagonal away is within
    ``radius`` everywhere; one whose centre is farther than ``radius`` is a point that is not
    (no proof); the others are split in four, ``depth`` times at most, ``budget`` centres at
    most in all.
    """
    step = 0.5 * radius
    nx, ny = max(1, math.ceil(2 * ax / step)), max(1, math.ceil(2 * ay / step))
    if nx * ny > budget:
        return None
    gx = (np.arange(nx) + 0.5) / nx * 2 - 1
    gy = (np.arange(ny) + 0.5) / ny * 2 - 1
    a, b = (m.ravel() for m in np.meshgrid(gx * ax, gy * ay))
    hx, hy = ax / nx, ay / ny                      # the sub-rectangles' half sides
    blockers: set[str] = set()
    spent = 0
    for _ in range(depth + 1):
        spent += len(a)
        pts = centre + a[:, None] * u + b[:, None] * v
        d, col, _row = obstacles.distance(pts, cap=2 * radius)
        half = math.hypot(hx, hy)
        if (d > radius).any():
            return None
        sure = d + half <= radius
        blockers.update("the map border" if c < 0 else "occupied cells" for c in set(col[sure]))
        a, b = a[~sure], b[~sure]
        if not len(a):
            return " and ".join(w for w in ("occupied cells", "the map border") if w in blockers)
        if spent + 4 * len(a) > budget:
            return None
        hx, hy = hx / 2, hy / 2
        a = np.concatenate([a - hx, a + hx, a - hx, a + hx])
        b = np.concatenate([b - hy, b - hy, b + hy, b + hy])
    return None
