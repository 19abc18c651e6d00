"""How a seed leaves a start heading and reaches a goal heading without hitting anything.

A pinned start heading can point at a wall half a cell away, or away from where the route goes.
The seed used to put one circle through the start, tangent to the heading, on the side the
shortest path turns to, whatever lay on it; the optimiser then started inside a wall. On random
16-32 cell maps (10-30 % occupied), 45 of 82 plans with a random heading were certified with
that seed, 57 with the arc-line-arc departures below, and 64 with the search over manoeuvres
too; none was lost (all 33 plans without a heading were certified either way).

Here the seed leaves the start along its heading by a *Dubins* path of a chosen turning radius
(an arc, a straight leg, an arc: the four words LSL, RSR, LSR, RSL) and joins the shortest path
at one of several stations along it, moving along that path's leg there. Every candidate is
sampled and kept only if it keeps the wanted clearance; the shortest survivor (its own length
plus the shortest path's rest) wins. The goal is the same problem run backwards. A radius for
which nothing is clear gives way to the next one in the caller's list. If none is (walls too
near the heading for any of them), a bounded best-first search over short manoeuvres (arcs of
the tightest radius either way, straight legs) looks for a pose from which one is
(:func:`_explore`); if that fails too, the caller keeps its old seed. Candidates are checked in
batches, a coarse look first: the search's worst case on those maps was 0.37 s.

Geometry is in cell units; pieces are :mod:`bgtui.core.algorithms.seeding`'s ``("line", a, b)``
and ``("arc", centre, a, b, sigma)``.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Callable, Generator, Sequence

import numpy as np

from bgtui.core.algorithms.seeding import _arc_angle, _circle_to_circle, turning_path

#: where the seed may join the shortest path, in turning radii along it from its start
STATIONS = (0.25, 0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 6.0, 8.0)
#: the four words: the directions of the first and the last arc (+1 counter-clockwise)
WORDS = ((1, 1), (-1, -1), (1, -1), (-1, 1))
#: poses the search over manoeuvres may reach (see _explore)
EXPLORE_POSES = 400
#: the search yields (to be stopped) every this many poses
YIELD_POSES = 25
#: cells between collision samples along a candidate (a first look: COARSE_STEP)
SAMPLE_STEP = 0.05
COARSE_STEP = 0.3

Pieces = list[tuple]
#: for points (M, 2): whether each keeps the wanted clearance, (M,) bool
Clear = Callable[[np.ndarray], np.ndarray]


def _left(h: float) -> np.ndarray:
    return np.array([-math.sin(h), math.cos(h)])


def csc(p0: np.ndarray, h0: float, p1: np.ndarray, h1: float, rho: float
        ) -> list[tuple[float, Pieces]]:
    """The arc-line-arc paths of radius ``rho`` from pose (p0, h0) to pose (p1, h1): (length,
    pieces) for each of the four words that exists."""
    out = []
    for s0, s1 in WORDS:
        c0 = p0 + s0 * rho * _left(h0)
        c1 = p1 + s1 * rho * _left(h1)
        if s0 == s1 and float(np.hypot(*(c1 - c0))) < 1e-9 * max(rho, 1.0):
            # one circle: the path is the arc along it (a U-turn, say)
            sweep = _arc_angle(c0, p0, p1, s0)
            if sweep * rho > 1e-12:
                out.append((rho * sweep, [("arc", c0, np.asarray(p0, dtype=float),
                                           np.asarray(p1, dtype=float), s0)]))
            continue
        tangent = _circle_to_circle(c0, s0, rho, c1, s1, rho)
        if tangent is None:
            continue
        leave, enter = tangent
        a0 = _arc_angle(c0, p0, leave, s0)
        a1 = _arc_angle(c1, enter, p1, s1)
        line = float(np.hypot(*(enter - leave)))
        pieces: Pieces = []
        if a0 * rho > 1e-12:
            pieces.append(("arc", c0, np.asarray(p0, dtype=float), leave, s0))
        if line > 1e-12:
            pieces.append(("line", leave, enter))
        if a1 * rho > 1e-12:
            pieces.append(("arc", c1, enter, np.asarray(p1, dtype=float), s1))
        if pieces:
            out.append((rho * (a0 + a1) + line, pieces))
    return out


def sample(pieces: Pieces, step: float = SAMPLE_STEP) -> np.ndarray:
    """Points along the pieces, at most ``step`` apart, both ends of each piece included."""
    return _sample_table(_piece_table([pieces]), np.zeros(1, dtype=np.int64), step)[0]


def all_clear(clear: Clear, candidates: Sequence[Pieces]) -> np.ndarray:
    """Whether each candidate's samples are all clear: first a few samples of every
    candidate (most that collide do so there), then the full sampling of the rest, each pass
    in one call of ``clear``."""
    out = np.zeros(len(candidates), dtype=bool)
    live = np.arange(len(candidates))
    table = _piece_table(candidates)
    for step in (COARSE_STEP, SAMPLE_STEP):
        if not len(live):
            break
        pts, owner = _sample_table(table, live, step)
        bad = ~np.asarray(clear(pts), dtype=bool)
        live = np.setdiff1d(live, owner[bad])
    out[live] = True
    return out


def _piece_table(candidates: Sequence[Pieces]) -> np.ndarray:
    """One row per piece of every candidate: owner, arc (0/1), then a line's ends
    (ax, ay, bx, by) or an arc's centre, radius, start angle and signed sweep."""
    rows = []
    for k, pieces in enumerate(candidates):
        for p in pieces:
            if p[0] == "line":
                rows.append((k, 0.0, p[1][0], p[1][1], p[2][0], p[2][1], 0.0))
            else:
                _, c, a, b, sigma = p
                rows.append((k, 1.0, c[0], c[1], float(np.hypot(*(a - c))),
                             math.atan2(a[1] - c[1], a[0] - c[0]),
                             sigma * _arc_angle(c, a, b, sigma)))
    return np.array(rows, dtype=float).reshape(-1, 7)


def _sample_table(table: np.ndarray, owners: np.ndarray, step: float
                  ) -> tuple[np.ndarray, np.ndarray]:
    """Points at most ``step`` apart along the pieces of candidates ``owners``, and the
    candidate each belongs to."""
    t = table[np.isin(table[:, 0].astype(np.int64), owners)]
    n = np.maximum(np.ceil(_lengths(t) / step), 1).astype(np.int64)
    row = np.repeat(np.arange(len(t)), n + 1)
    frac = (np.arange(len(row)) - np.repeat(np.cumsum(n + 1) - (n + 1), n + 1)) / n[row]
    r = t[row]
    ang = r[:, 5] + frac * r[:, 6]
    x = np.where(r[:, 1] > 0, r[:, 2] + r[:, 4] * np.cos(ang), r[:, 2] + frac * (r[:, 4] - r[:, 2]))
    y = np.where(r[:, 1] > 0, r[:, 3] + r[:, 4] * np.sin(ang), r[:, 3] + frac * (r[:, 5] - r[:, 3]))
    return np.stack([x, y], axis=1), r[:, 0].astype(np.int64)


def _lengths(table: np.ndarray) -> np.ndarray:
    """Each piece's length, from its row of :func:`_piece_table`."""
    return np.where(table[:, 1] > 0, table[:, 4] * np.abs(table[:, 6]),
                    np.hypot(table[:, 4] - table[:, 2], table[:, 5] - table[:, 3]))


def reverse(pieces: Pieces) -> Pieces:
    """The same pieces travelled the other way."""
    out: Pieces = []
    for p in reversed(pieces):
        if p[0] == "line":
            out.append(("line", p[2], p[1]))
        else:
            _, c, a, b, sigma = p
            out.append(("arc", c, b, a, -sigma))
    return out


def _stations(w: np.ndarray, rho: float, upto: float) -> list[tuple[float, int, np.ndarray,
                                                                      float]]:
    """(arc length, index of the leg, point, leg direction) at STATIONS x rho along polyline
    ``w``, up to ``upto`` of its length; the last point always. A station leaves room before
    the leg's end for the next corner's turn at radius rho (its tangent length,
    ``rho tan(turn / 2)``): joined nearer, the seed would turn there on a kink."""
    seg = np.hypot(*np.diff(w, axis=0).T)
    cum = np.r_[0.0, np.cumsum(seg)]
    total = float(cum[-1])
    d = np.diff(w, axis=0)
    turn = np.zeros(len(w))
    turn[1:-1] = np.abs(np.arctan2(d[:-1, 0] * d[1:, 1] - d[:-1, 1] * d[1:, 0],
                                   np.einsum("ij,ij->i", d[:-1], d[1:])))
    out = []
    for s in sorted({min(k * rho, upto) for k in STATIONS} | {upto}):
        if s <= 0:
            continue
        i = int(min(np.searchsorted(cum, s, side="right") - 1, len(seg) - 1))
        while i < len(seg) - 1 and seg[i] <= 1e-12:
            i += 1
        if seg[i] <= 1e-12:
            continue
        if cum[i + 1] - s < rho * math.tan(min(turn[i + 1], 3.0) / 2) - 1e-12:
            continue
        t = (s - cum[i]) / seg[i]
        u = (w[i + 1] - w[i]) / seg[i]
        out.append((total - s, i, w[i] + t * (w[i + 1] - w[i]), math.atan2(u[1], u[0])))
    return out


def leave(w: np.ndarray, heading: float, radii: Sequence[float], clear: Clear,
          share: float = 1.0, widest: bool = True
          ) -> Generator[None, None, tuple[Pieces, np.ndarray] | None]:
    """The best clear departure from ``w[0]`` along ``heading`` onto polyline ``w`` (joined
    within its first ``share`` of length): (the departure's pieces, the rest of the polyline
    from the join), or None when no radius of ``radii`` has a clear candidate. ``widest``: the
    first radius with a clear candidate wins (a turning limit: the widest turn is the easiest
    to keep); otherwise the shortest candidate of any radius (no limit: tighter is shorter).
    A generator, as :func:`_explore`; the answer is its return value."""
    seg = np.hypot(*np.diff(w, axis=0).T)
    total = float(seg.sum())
    if total <= 1e-12:
        return None
    yield None
    best: tuple[float, Pieces, np.ndarray] | None = None
    for rho in radii:
        if widest:
            best = None
        cands = [(length + rest, pieces, i, p) for rest, i, p, h in _stations(w, rho, share * total)
                 for length, pieces in csc(w[0], heading, p, h, rho)]
        cands = [c for c in cands if best is None or c[0] < best[0]]
        for (cost, pieces, i, p), ok in zip(cands, all_clear(clear, [c[1] for c in cands])):
            if ok and (best is None or cost < best[0]):
                best = (cost, pieces, np.vstack([p[None], w[i + 1:]]))
        if widest and best is not None:
            return best[1], best[2]
    if best is None and radii:
        best = yield from _explore(w, heading, radii[-1], clear, share * total)
    return None if best is None else (best[1], best[2])


def _motion(p: np.ndarray, h: float, turn: int, rho: float, step: float
            ) -> tuple[tuple, np.ndarray, float]:
    """One manoeuvre from pose (p, h): an arc of ``step`` turning ``turn`` (+1 left, -1
    right) at radius ``rho``, or a straight leg (0). Returns (piece, end point, end heading)."""
    if turn == 0:
        q = p + step * np.array([math.cos(h), math.sin(h)])
        return ("line", p, q), q, h
    c = p + turn * rho * _left(h)
    a = math.atan2(p[1] - c[1], p[0] - c[0]) + turn * step / rho
    q = c + rho * np.array([math.cos(a), math.sin(a)])
    return ("arc", c, p, q, turn), q, h + turn * step / rho


def _explore(w: np.ndarray, heading: float, rho: float, clear: Clear, upto: float
             ) -> Generator[None, None, tuple[float, Pieces, np.ndarray] | None]:
    """When no arc-line-arc path from the start is clear: a best-first search over short
    manoeuvres (arcs of radius ``rho`` either way and straight legs, each a twelfth of a turn
    long), trying from every pose it reaches the arc-line-arc paths onto the stations of
    ``w``. At most EXPLORE_POSES poses; (cost, pieces, rest of ``w``) or None. A generator
    (it yields every YIELD_POSES poses, so the search can be stopped); the answer is its
    return value."""
    step = rho * math.pi / 6
    stations = _stations(w, rho, upto)
    if not stations:
        return None

    def estimate(p: np.ndarray) -> float:
        return min(float(np.hypot(*(q - p))) + rest for rest, _, q, _ in stations)

    start = np.asarray(w[0], dtype=float)
    best: tuple[float, Pieces, np.ndarray] | None = None
    heap = [(estimate(start), 0.0, 0, start, heading, ())]
    seen: set[tuple[int, int, int]] = set()
    tie = 0
    for count in range(EXPLORE_POSES):
        if count and count % YIELD_POSES == 0:
            yield None
        if not heap:
            break
        f, g, _, p, h, path = heapq.heappop(heap)
        if best is not None and f >= best[0]:
            break
        key = (round(p[0] / (0.5 * step)), round(p[1] / (0.5 * step)),
               round((h % (2 * math.pi)) / (math.pi / 12)) % 24)
        if key in seen:
            continue
        seen.add(key)
        shots = [(g + length + rest, pieces, i, q) for rest, i, q, hq in stations
                 for length, pieces in csc(p, h, q, hq, rho)
                 if best is None or g + length + rest < best[0]]
        moves = [_motion(p, h, turn, rho, step) for turn in (0, 1, -1)]
        ok = all_clear(clear, [c[1] for c in shots] + [[m[0]] for m in moves])
        for (cost, pieces, i, q), good in zip(shots, ok):
            if good and (best is None or cost < best[0]):
                best = (cost, list(path) + pieces, np.vstack([q[None], w[i + 1:]]))
        for (piece, q, hq), good in zip(moves, ok[len(shots):]):
            if good:
                tie += 1
                heapq.heappush(heap, (g + step + estimate(q), g + step, tie, q, hq,
                                      path + (piece,)))
    return best


def direct(p0: np.ndarray, h0: float, p1: np.ndarray, h1: float, radii: Sequence[float],
           clear: Clear, widest: bool = True) -> tuple[float, Pieces] | None:
    """The shortest clear arc-line-arc path from pose to pose (radii chosen as by
    :func:`leave`): (length, pieces), or None."""
    found: list[tuple[float, Pieces]] = []
    for rho in radii:
        if widest:
            found = []
        words = csc(p0, h0, p1, h1, rho)
        found += [w for w, ok in zip(words, all_clear(clear, [w[1] for w in words])) if ok]
        if widest and found:
            break
    return min(found, key=lambda lp: lp[0]) if found else None


def headed_path(w: np.ndarray, rho: float, start_heading: float | None,
                goal_heading: float | None, radii: Sequence[float], clear: Clear,
                grown: float = 0.0, keep: float = 0.0, widest: bool = True
                ) -> Generator[None, None, Pieces]:
    """:func:`~bgtui.core.algorithms.seeding.turning_path` with clear departures and arrivals:
    the headings are met by :func:`leave` (the goal's backwards), the shortest path between
    by turning_path at radius ``rho``. A heading with no clear candidate is left to
    turning_path's circle, as before; with both headings, one arc-line-arc path from start to
    goal is taken instead when it is clear and shorter. A generator, as :func:`leave`."""
    w = np.asarray(w, dtype=float)
    head: Pieces = []
    tail: Pieces = []
    mid = w
    pending_start, pending_goal = start_heading, goal_heading
    if start_heading is not None:
        got = yield from leave(mid, start_heading, radii, clear,
                               0.5 if goal_heading is not None else 1.0, widest)
        if got is not None:
            head, mid = got
            pending_start = None
    if goal_heading is not None:
        got = yield from leave(mid[::-1].copy(), goal_heading + math.pi, radii, clear,
                               widest=widest)
        if got is not None:
            back, rest = got
            tail, mid = reverse(back), rest[::-1].copy()
            pending_goal = None
    body: Pieces = []
    if float(np.hypot(*np.diff(mid, axis=0).T).sum()) > 1e-9:
        body = turning_path(mid, rho, pending_start, pending_goal, grown=grown, keep=keep)
        if (pending_start is not None or pending_goal is not None) and len(mid) > 2 and all(
                p[0] == "line" for p in body):
            # the heading's circle would not join: turning_path gave up on every corner and
            # left the bare polyline; keep the turns and leave that heading to the optimiser
            body = turning_path(mid, rho, grown=grown, keep=keep)
    pieces = head + body + tail
    if start_heading is not None and goal_heading is not None:
        straight = direct(w[0], start_heading, w[-1], goal_heading, radii, clear, widest)
        if straight is not None and (pending_start is not None or pending_goal is not None
                                     or straight[0] < _length(pieces)):
            return straight[1]
    return pieces


def _length(pieces: Pieces) -> float:
    return float(_lengths(_piece_table([pieces])).sum())
