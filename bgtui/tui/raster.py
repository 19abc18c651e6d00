"""The planned curve as braille dots over the character grid (numpy only, no Textual).

A map cell is drawn two characters wide and one line tall, and a braille character is a
2 x 4 grid of dots, so one map cell holds 4 x 4 dots: the curve is drawn at a quarter-cell
resolution. Everything here is computed in the planning worker's thread, so the UI thread only
compares two small arrays and repaints the lines that differ.

Layers are ``uint8`` arrays of shape ``(height, 2 * width)`` indexed by *screen* line (0 is the
TOP map row) and character column; a value is the braille dot bit mask of that character
(``chr(0x2800 + mask)``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from bgtui.core.curves import bezier
from bgtui.core.model.grid import Grid

BRAILLE = 0x2800
# Bit of the dot at (row within the character 0..3 from the top, column 0..1).
_DOT_BIT = np.array([[0x01, 0x08], [0x02, 0x10], [0x04, 0x20], [0x40, 0x80]], dtype=np.uint8)
_MAX_EVAL = 4096  # curve points evaluated per segment; the gaps are filled by straight lines


@dataclass(frozen=True, eq=False)
class Overlay:
    """What the grid view draws over the map for one curve."""

    path: np.ndarray  # (h, 2w) uint8 braille masks of the curve
    hull: np.ndarray  # (h, 2w) uint8 braille masks of the control points' convex hull (dashed)
    marks: np.ndarray  # (h, 2w) bool: a control point lies in this character

    @classmethod
    def empty(cls, grid: Grid) -> "Overlay":
        shape = (grid.height, 2 * grid.width)
        return cls(np.zeros(shape, np.uint8), np.zeros(shape, np.uint8), np.zeros(shape, bool))

    def differs(self, other: "Overlay") -> np.ndarray:
        """(h, 2w) bool: characters whose drawing differs between the two overlays."""
        if self.path.shape != other.path.shape:
            return np.ones(self.path.shape, bool)
        return ((self.path != other.path) | (self.hull != other.hull)
                | (self.marks != other.marks))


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


def curve_points(path: bezier.Path, step: float) -> np.ndarray:
    """Points along ``path`` at most ``step`` apart (local units)."""
    chunks = []
    for seg in path.segments:
        if len(seg) == 2:
            chunks.append(seg)
            continue
        # |P'(t)| <= n * max |P_(i+1) - P_i|, so this many parameters keeps steps under `step`
        n = len(seg) - 1
        reach = n * float(np.max(np.linalg.norm(np.diff(seg, axis=0), axis=1)))
        count = int(min(_MAX_EVAL, max(2, np.ceil(reach / step) + 1)))
        chunks.append(bezier.evaluate(seg, np.linspace(0.0, 1.0, count)))
    return densify(np.vstack(chunks), step)


def _dots(points: np.ndarray, grid: Grid) -> tuple[np.ndarray, np.ndarray]:
    """Integer dot coordinates (x from the left, y from the TOP) of points inside the map."""
    scale = 4.0 / grid.cell_size
    dx = np.floor(points[:, 0] * scale).astype(np.int64)
    dy = np.floor((grid.height * grid.cell_size - points[:, 1]) * scale).astype(np.int64)
    inside = (dx >= 0) & (dx < 4 * grid.width) & (dy >= 0) & (dy < 4 * grid.height)
    return dx[inside], dy[inside]


def braille(points: np.ndarray, grid: Grid, every: int = 1) -> np.ndarray:
    """A braille layer with a dot at each point (every ``every``-th point, for dashed lines)."""
    layer = np.zeros((grid.height, 2 * grid.width), np.uint8)
    if len(points) == 0:
        return layer
    dx, dy = _dots(np.asarray(points, dtype=float)[::every], grid)
    np.bitwise_or.at(layer, (dy // 4, dx // 2), _DOT_BIT[dy % 4, dx % 2])
    return layer


def overlay(path: bezier.Path, control_points: np.ndarray, grid: Grid) -> Overlay:
    """The curve, its control points and their convex hull as braille layers."""
    dot = grid.cell_size / 4.0
    curve = braille(curve_points(path, dot / 2.0), grid)
    ctrl = np.asarray(control_points, dtype=float)
    ring = bezier.convex_hull(ctrl)
    ring = np.vstack([ring, ring[:1]])  # closed
    hull = braille(densify(ring, dot / 2.0), grid, every=4)
    marks = np.zeros(curve.shape, bool)
    dx, dy = _dots(ctrl[1:-1], grid)  # start and goal have their own glyphs
    marks[dy // 4, dx // 2] = True
    return Overlay(curve, hull, marks)


def curvature_profile(path: bezier.Path, per_segment: int = 200) -> tuple[np.ndarray, np.ndarray]:
    """Arc length s and signed curvature along ``path`` for a live plot (cheap, approximate).

    ``s`` is the cumulative chord length of the samples; curvature is eq. (5), NaN at a cusp.
    The certified figures come from the result (:meth:`PlanResult.samples`) when a run ends.
    """
    s_parts, k_parts = [], []
    offset = 0.0
    t = np.linspace(0.0, 1.0, per_segment)
    for i, seg in enumerate(path.segments):
        pts = bezier.evaluate(seg, t)
        k = np.zeros(len(t)) if len(seg) == 2 else bezier.curvature(seg, t)
        steps = np.linalg.norm(np.diff(pts, axis=0), axis=1)
        s = offset + np.concatenate([[0.0], np.cumsum(steps)])
        offset = float(s[-1])
        if i > 0:
            s, k = s[1:], k[1:]
        s_parts.append(s)
        k_parts.append(k)
    s = np.concatenate(s_parts)
    k = np.concatenate(k_parts)
    return s, np.where(np.isfinite(k), k, np.nan)
