"""The planned curve as braille dots, at whatever scale the map is drawn (numpy only).

A braille character is a 2 x 4 grid of dots. The map is drawn at a *scale*: ``dots`` braille
dots per map cell along each axis -- ``4 * z`` when a cell is ``2z`` characters by ``z`` lines
(the detail view at zoom z), ``1 / m`` when one dot covers ``m x m`` cells (the overview). A dot
``(dx, dy)`` -- x from the left, y from the TOP of the map -- lies in character ``dx // 2`` of
screen line ``dy // 4``; its bit is ``DOT_BIT[dy % 4, dx % 2]`` (``chr(0x2800 + mask)``).

An :class:`Overlay` is what the planning worker computes once per new best curve, in its own
thread: the curve as a polyline at most :data:`FINE` of a cell apart, the control points and
their convex hull, all in cell units. It holds nothing the size of the map: a 5000 x 5000 map
costs what the curve costs. The UI thread asks it for the :class:`Layers` of the scale it draws
(:meth:`Overlay.layers`, cached): sparse per screen line, so drawing a line is a lookup.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from bgtui.core.curves import bezier
from bgtui.core.model.grid import Grid

BRAILLE = 0x2800
# Bit of the dot at (row within the character 0..3 from the top, column 0..1).
DOT_BIT = np.array([[0x01, 0x08], [0x02, 0x10], [0x04, 0x20], [0x40, 0x80]], dtype=np.uint8)
FINE = 1.0 / 8.0  # cells between consecutive points of an overlay's polyline
_MAX_EVAL = 4096  # curve points evaluated per segment; the gaps are filled by straight lines
_EMPTY_I = np.zeros(0, np.int64)
_EMPTY_B = np.zeros(0, np.uint8)


def densify(points: np.ndarray, step: float) -> np.ndarray:
    """The polyline through ``points`` (N, 2) resampled so consecutive points are <= step apart."""
    pts = np.asarray(points, dtype=float)
    if len(pts) < 2:
        return pts
    d = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    n = np.maximum(1, np.ceil(d / step).astype(np.int64))
    seg = np.repeat(np.arange(len(d)), n)
    start = np.concatenate([[0], np.cumsum(n)[:-1]])
    frac = (np.arange(n.sum()) - np.repeat(start, n)) / np.repeat(n, n)
    out = pts[seg] + (pts[seg + 1] - pts[seg]) * frac[:, None]
    return np.vstack([out, pts[-1:]])


def _by_degree(path: bezier.Path) -> list[tuple[np.ndarray, np.ndarray]]:
    """The path's pieces grouped by degree: ``(indices, control points (K, d+1, 2))`` per
    degree, so each group is evaluated in one batched call."""
    groups: dict[int, list[int]] = {}
    for i, seg in enumerate(path.segments):
        groups.setdefault(len(seg), []).append(i)
    return [(np.array(idx), np.stack([path.segments[i] for i in idx]))
            for _, idx in sorted(groups.items())]


def curve_points(path: bezier.Path, step: float) -> np.ndarray:
    """Points along ``path`` at most ``step`` apart (the path's units)."""
    chunks: list[np.ndarray | None] = [None] * len(path.segments)
    for idx, ctrl in _by_degree(path):
        if ctrl.shape[1] == 2:
            for i, seg in zip(idx, ctrl):
                chunks[i] = seg
            continue
        # |P'(t)| <= n * max |P_(i+1) - P_i|, so this many parameters keeps steps under
        # `step`; pieces needing the same number are evaluated together
        n = ctrl.shape[1] - 1
        reach = n * np.linalg.norm(np.diff(ctrl, axis=1), axis=2).max(axis=1)
        need = np.minimum(_MAX_EVAL, np.maximum(2, np.ceil(reach / step) + 1)).astype(np.int64)
        for size in np.unique(need):
            these = np.flatnonzero(need == size)
            pts = bezier.evaluate(ctrl[these], np.linspace(0.0, 1.0, int(size)))
            for i, p in zip(idx[these], pts):
                chunks[i] = p
    return densify(np.vstack(chunks), step)


@dataclass(frozen=True, eq=False)
class Sparse:
    """A braille layer by screen line: the characters of line ``lines[i]`` are
    ``cols[starts[i]:starts[i + 1]]`` (increasing), their dot masks ``bits[...]``."""

    lines: np.ndarray
    starts: np.ndarray
    cols: np.ndarray
    bits: np.ndarray

    @classmethod
    def empty(cls) -> "Sparse":
        return cls(_EMPTY_I, np.zeros(1, np.int64), _EMPTY_I, _EMPTY_B)

    @classmethod
    def of_dots(cls, dx: np.ndarray, dy: np.ndarray) -> "Sparse":
        """The layer with a dot at each (dx, dy) (repeats are fine)."""
        if len(dx) == 0:
            return cls.empty()
        line, char = dy // 4, dx // 2
        bit = DOT_BIT[dy % 4, dx % 2]
        width = int(char.max()) + 1
        key = line * width + char
        order = np.argsort(key, kind="stable")
        key, bit = key[order], bit[order]
        first = np.flatnonzero(np.concatenate([[True], key[1:] != key[:-1]]))
        bits = np.bitwise_or.reduceat(bit, first)
        key = key[first]
        line, col = key // width, key % width
        new_line = np.flatnonzero(np.concatenate([[True], line[1:] != line[:-1]]))
        return cls(line[new_line], np.concatenate([new_line, [len(line)]]), col, bits)

    def row(self, line: int, lo: int, hi: int) -> tuple[np.ndarray, np.ndarray]:
        """Columns in [lo, hi) of screen ``line`` that have dots, and their masks."""
        i = int(np.searchsorted(self.lines, line))
        if i == len(self.lines) or self.lines[i] != line:
            return _EMPTY_I, _EMPTY_B
        a, b = int(self.starts[i]), int(self.starts[i + 1])
        cols = self.cols[a:b]
        j, k = np.searchsorted(cols, (lo, hi))
        return cols[j:k], self.bits[a + j:a + k]

    def same_row(self, other: "Sparse", line: int) -> bool:
        mine, theirs = self.row(line, 0, 1 << 62), other.row(line, 0, 1 << 62)
        return np.array_equal(mine[0], theirs[0]) and np.array_equal(mine[1], theirs[1])

    @property
    def span(self) -> tuple[int, int]:
        """First and last screen line with dots ((0, -1) when empty)."""
        return (int(self.lines[0]), int(self.lines[-1])) if len(self.lines) else (0, -1)


@dataclass(frozen=True, eq=False)
class Layers:
    """What the grid view draws over the map at one scale."""

    path: Sparse
    hull: Sparse
    marks: Sparse  # a character holding a control point (start and goal excluded)

    def lines_with_ink(self) -> set[int]:
        return {int(v) for layer in (self.path, self.hull, self.marks) for v in layer.lines}


@dataclass(frozen=True, eq=False)
class Overlay:
    """One curve to draw: polyline, control points and hull ring in cell units (see above)."""

    curve: np.ndarray  # (N, 2), consecutive points at most FINE apart
    control: np.ndarray  # (K, 2), start and goal included
    ring: np.ndarray  # (H, 2) the control points' convex hull, closed
    height: int  # rows of the map (y is flipped to count from the top)
    width: int
    _cache: dict = field(default_factory=dict, repr=False, compare=False)

    @classmethod
    def empty(cls, grid: Grid | None = None) -> "Overlay":
        none = np.zeros((0, 2))
        h, w = (grid.height, grid.width) if grid is not None else (0, 0)
        return cls(none, none, none, h, w)

    @property
    def is_empty(self) -> bool:
        return len(self.curve) == 0

    def fits(self, grid: Grid) -> bool:
        return self.is_empty or (self.height, self.width) == (grid.height, grid.width)

    def layers(self, dots: float) -> Layers:
        """The layers at ``dots`` braille dots per cell (cached per scale)."""
        found = self._cache.get(dots)
        if found is None:
            found = self._cache[dots] = self._compute(dots)
        return found

    def _dots(self, points: np.ndarray, dots: float) -> tuple[np.ndarray, np.ndarray]:
        if len(points) == 0:
            return _EMPTY_I, _EMPTY_I
        dx = np.floor(points[:, 0] * dots).astype(np.int64)
        dy = np.floor((self.height - points[:, 1]) * dots).astype(np.int64)
        inside = ((dx >= 0) & (dx < np.ceil(self.width * dots))
                  & (dy >= 0) & (dy < np.ceil(self.height * dots)))
        return dx[inside], dy[inside]

    def _compute(self, dots: float) -> Layers:
        half = 0.5 / dots  # half a dot, in cells: fine enough that the line has no gaps
        pts = self.curve
        if len(pts) > 2 and half > FINE:
            stride = int(half / FINE)
            pts = np.vstack([pts[::stride], pts[-1:]])
        elif len(pts) > 1 and half < FINE:
            pts = densify(pts, half)
        path = Sparse.of_dots(*self._dots(pts, dots))
        hull = Sparse.empty()
        if len(self.ring) > 1:
            hull = Sparse.of_dots(*self._dots(densify(self.ring, half)[::4], dots))
        dx, dy = self._dots(self.control[1:-1], dots)  # start and goal have their own glyphs
        marks = Sparse.of_dots(dx - dx % 2, dy - dy % 4)
        return Layers(path, hull, marks)


def overlay(path: bezier.Path, control_points: np.ndarray, grid: Grid) -> Overlay:
    """The curve ``path`` and its control points (map units, local frame) as an Overlay."""
    cs = grid.cell_size
    curve = curve_points(path, FINE * cs) / cs
    ctrl = np.asarray(control_points, dtype=float) / cs
    ring = bezier.convex_hull(ctrl) if len(ctrl) else np.zeros((0, 2))
    ring = np.vstack([ring, ring[:1]]) if len(ring) else ring
    return Overlay(curve, ctrl, ring, grid.height, grid.width)


def curvature_profile(path: bezier.Path, per_segment: int = 200) -> tuple[np.ndarray, np.ndarray]:
    """Arc length s and signed curvature along ``path`` for a live plot (cheap, approximate).

    ``s`` is the cumulative chord length of the samples; curvature is eq. (5), NaN at a cusp.
    The certified figures come from the result (:meth:`PlanResult.samples`) when a run ends.
    Long paths get fewer samples per piece (at most ~20000 in all), so the worker stays quick;
    pieces of one degree are evaluated together.
    """
    count = len(path.segments)
    per_segment = max(8, min(per_segment, 20000 // max(1, count)))
    t = np.linspace(0.0, 1.0, per_segment)
    pts = np.empty((count, per_segment, 2))
    k = np.zeros((count, per_segment))
    for idx, ctrl in _by_degree(path):
        pts[idx] = bezier.evaluate(ctrl, t)
        if ctrl.shape[1] > 2:
            with np.errstate(divide="ignore", invalid="ignore"):
                k[idx] = bezier.curvature(ctrl, t)
    steps = np.linalg.norm(np.diff(pts, axis=1), axis=2)          # (count, per_segment - 1)
    s = np.concatenate([np.zeros((count, 1)), np.cumsum(steps, axis=1)], axis=1)
    s += np.concatenate([[0.0], np.cumsum(s[:-1, -1])])[:, None]   # each piece after the last
    keep = np.ones((count, per_segment), dtype=bool)
    keep[1:, 0] = False                                            # a join is sampled once
    k = k[keep]
    return s[keep], np.where(np.isfinite(k), k, np.nan)
