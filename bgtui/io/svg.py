"""SVG pictures of a plan, as strings: the map with the path (the paper's Fig. 3), the best
objective per generation (Fig. 4) and the curvature along the path (Fig. 5).

Everything here is pure string generation from numpy arrays: no plotting library, no clock, no
random ids, so the same input always gives the same bytes (the golden-file tests rely on it).

**The map picture** (:func:`plan_svg_from`, :func:`plan_svg`). The workspace is drawn in its own
units inside one scaled group, ``<g transform="translate(mx my) scale(k)">``, so that a point of
the local frame (x right, y up, origin at cell 0's bottom-left corner) appears at::

    x_svg = x            y_svg = height * cell_size - y        (SVG's y axis points down)

and ``k`` makes the map about 600 px wide whatever the cell size (a ROS map's 0.05 m cells and
the paper's 10-unit cells look alike). Coordinates are rounded to 3 decimals (more, only for maps
under one unit across, so that the rounding stays below a pixel). Only the map's
``width x height`` cells are drawn, never the power-of-two padding the GA works on. Layers, bottom
to top, each a ``<g>`` or element with a ``class`` naming it:

``map``            the free space, a white rectangle with a border
``occupied``       black squares, one ``<rect>`` per occupied cell; on maps of more than
                   ``MERGE_ABOVE`` cells, rectangles instead: a row's run of occupied cells,
                   merged with the same run in the rows above (big blocks of a ROS map's
                   unknown space become one rect)
``grid``           light cell lines (only when a cell is at least 4 px)
``cell-numbers``   ``col + row * width`` in each cell, on maps of at most 16 x 16 (as in Fig. 3)
``start``/``goal`` green and orange squares on the start and goal cells, lettered S and G
``hull``           the convex hull of the control points (blue polygon, computed here by
                   Andrew's monotone chain: :func:`convex_hull`)
``path``           the curve in red, one ``<path>``: a degree 1, 2 or 3 piece is the exact SVG
                   ``L``, ``Q`` or ``C`` command with its own control points; a higher degree is a
                   dense polyline (``L``) of evaluated points
``control-points`` blue circles

**The charts** (:func:`convergence_svg`, :func:`curvature_svg`) share :func:`line_chart`: axes
with 1-2-5 "nice" ticks (:func:`nice_ticks`), light grid lines, a legend, optional reference lines
and labelled markers, in pixel coordinates.

**Non-finite values** never raise. A control point or a path piece with a non-finite coordinate is
left out (the path restarts with ``M`` after it). In a chart, a non-finite sample is skipped and
the line is broken there; the curvature chart also draws a dashed vertical "cusp" line where the
curvature is infinite (zero speed, see :func:`bgtui.core.curves.bezier.curvature`) and labels the
maximum as ``inf``. Captions print ``inf`` / ``n/a`` for non-finite figures.
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Sequence
from dataclasses import dataclass
from html import escape
from typing import Any

import numpy as np

from bgtui.core.curves.bezier import convex_hull, evaluate
from bgtui.io.atomic import atomic_write_text

SVG_NS = "http://www.w3.org/2000/svg"
MAP_WIDTH_PX = 600.0  # the map picture's drawing width
MAP_MAX_HEIGHT_PX = 900.0  # a tall map is scaled down to this height instead
MARGIN_PX = 12.0
MERGE_ABOVE = 64 * 64  # maps with more cells draw blocks of occupied cells as one rect
NUMBERS_UP_TO = 16  # cell numbers on maps of at most this many columns and rows

# colours (matplotlib's defaults, close to the paper's figures)
BLUE = "#1f77b4"
RED = "#d62728"
GREEN = "#2ca02c"
ORANGE = "#ff7f0e"
GREY = "#7f7f7f"
LIGHT = "#d9d9d9"
FONT = "font-family=\"DejaVu Sans, Helvetica, Arial, sans-serif\""


# -- numbers ----------------------------------------------------------------------------------
def _fmt(v: float, nd: int = 3) -> str:
    """``v`` rounded to ``nd`` decimals, without trailing zeros; ``-0`` is written ``0``."""
    s = f"{round(float(v), nd):.{nd}f}"
    if "." in s:
        s = s.rstrip("0").rstrip(".")
    return "0" if s in ("-0", "") else s


def _figure(v: float, digits: int = 4) -> str:
    """A measured figure for a caption or label: 4 significant digits, ``inf`` / ``n/a``."""
    v = float(v)
    if math.isnan(v):
        return "n/a"
    if math.isinf(v):
        return "inf" if v > 0 else "-inf"
    return f"{v:.{digits}g}"


def _finite(a: Any) -> np.ndarray:
    return np.isfinite(np.asarray(a, dtype=float))


# -- geometry ---------------------------------------------------------------------------------
def _segments(path: Any) -> tuple[np.ndarray, ...]:
    """A :class:`~bgtui.core.curves.bezier.Path`'s segments, or a sequence of control arrays."""
    if path is None:
        return ()
    segs = getattr(path, "segments", path)
    return tuple(np.asarray(s, dtype=float).reshape(-1, 2) for s in segs)


# -- the map picture --------------------------------------------------------------------------
def plan_svg_from(grid: Any, start: tuple[int, int] | None = None,
                  goal: tuple[int, int] | None = None, path: Any = None,
                  control_points: Any = None, *, hull: bool = True, title: str | None = None,
                  caption: str | None = None) -> str:
    """The map picture (Fig. 3) from raw parts; any of start, goal, path, control points may be
    None. ``start``/``goal`` are ``(col, row)`` cells; ``path`` a Bezier ``Path`` (or a sequence
    of ``(n + 1, 2)`` control arrays) and ``control_points`` a ``(k, 2)`` array, both in local
    units. ``title`` goes above the map and ``caption`` below it (each omitted when None).
    """
    w, h, cs = int(grid.width), int(grid.height), float(grid.cell_size)
    ext_x, ext_y = w * cs, h * cs
    k = MAP_WIDTH_PX / ext_x
    if ext_y * k > MAP_MAX_HEIGHT_PX:
        k = MAP_MAX_HEIGHT_PX / ext_y
    k = float(f"{k:.6g}")
    nd = max(3, 3 - math.floor(math.log10(max(ext_x, ext_y))))  # keeps rounding under a pixel
    px = 1.0 / k  # one pixel in workspace units

    def f(v: float) -> str:
        return _fmt(v, nd)

    def pt(x: float, y: float) -> str:
        return f"{f(x)},{f(ext_y - y)}"

    map_w, map_h = ext_x * k, ext_y * k
    top = MARGIN_PX + (22.0 if title is not None else 0.0)
    total_w = map_w + 2 * MARGIN_PX
    total_h = top + map_h + MARGIN_PX + (22.0 if caption is not None else 0.0)
    out: list[str] = [_svg_open(total_w, total_h)]
    out.append(f"<title>{_xml(title if title is not None else grid_label(grid))}</title>")
    out.append(f'<rect width="{_fmt(total_w)}" height="{_fmt(total_h)}" fill="#fff"/>')
    if title is not None:
        out.append(f'<text x="{_fmt(total_w / 2)}" y="{_fmt(MARGIN_PX + 14)}" '
                   f'text-anchor="middle" font-size="15" {FONT}>{_xml(title)}</text>')
    out.append(f'<g class="workspace" transform="translate({_fmt(MARGIN_PX)} {_fmt(top)}) '
               f'scale({k:.6g})">')
    out.append(f'<rect class="map" x="0" y="0" width="{f(ext_x)}" height="{f(ext_y)}" '
               f'fill="#fff"/>')

    # occupied cells: one rect per cell, or per run of cells on big maps
    occ = np.asarray(grid.occupied, dtype=bool)[:h, :w]
    if w * h > MERGE_ABOVE:
        blocks = _occupied_blocks(occ)
    else:
        blocks = [(int(c), int(r), 1, 1) for r, c in zip(*np.nonzero(occ), strict=True)]
    out.append('<g class="occupied" fill="#000">')
    for col, row, bw, bh in blocks:
        out.append(f'<rect x="{f(col * cs)}" y="{f(ext_y - (row + bh) * cs)}" '
                   f'width="{f(bw * cs)}" height="{f(bh * cs)}"/>')
    out.append("</g>")

    if cs * k >= 4.0:  # a light grid, when the lines would not fill the picture
        d = [f"M{f(c * cs)} 0V{f(ext_y)}" for c in range(1, w)]
        d += [f"M0 {f(r * cs)}H{f(ext_x)}" for r in range(1, h)]
        if d:
            out.append(f'<path class="grid" d="{"".join(d)}" fill="none" stroke="{LIGHT}" '
                       f'stroke-width="{f(0.6 * px)}"/>')
    if w <= NUMBERS_UP_TO and h <= NUMBERS_UP_TO:
        out.append(f'<g class="cell-numbers" fill="{GREY}" font-size="{f(0.28 * cs)}" '
                   f'text-anchor="middle" {FONT}>')
        for row in range(h):
            for col in range(w):
                out.append(f'<text x="{f((col + 0.5) * cs)}" y="{f(ext_y - (row + 0.5) * cs)}" '
                           f'dy="0.35em">{grid.number(col, row)}</text>')
        out.append("</g>")
    out.append(f'<rect class="border" x="0" y="0" width="{f(ext_x)}" height="{f(ext_y)}" '
               f'fill="none" stroke="#000" stroke-width="{f(1.5 * px)}"/>')

    # start and goal
    side = max(0.6 * cs, 9.0 * px)
    for cls, cell, colour, letter in (("start", start, GREEN, "S"), ("goal", goal, ORANGE, "G")):
        if cell is None:
            continue
        cx, cy = (cell[0] + 0.5) * cs, (cell[1] + 0.5) * cs
        out.append(f'<g class="{cls}"><rect x="{f(cx - side / 2)}" y="{f(ext_y - cy - side / 2)}" '
                   f'width="{f(side)}" height="{f(side)}" fill="{colour}" fill-opacity="0.75"/>')
        if cs * k >= 14.0:
            out.append(f'<text x="{f(cx)}" y="{f(ext_y - cy)}" dy="0.35em" text-anchor="middle" '
                       f'font-size="{f(0.4 * cs)}" font-weight="bold" fill="#fff" {FONT}>'
                       f'{letter}</text>')
        out.append("</g>")

    ctrl = None if control_points is None else np.asarray(control_points, dtype=float)
    if ctrl is not None:
        ctrl = ctrl.reshape(-1, 2)
        ctrl = ctrl[np.all(np.isfinite(ctrl), axis=1)]
    if hull and ctrl is not None and len(ctrl) >= 2:
        poly = " ".join(pt(x, y) for x, y in convex_hull(ctrl))
        out.append(f'<polygon class="hull" points="{poly}" fill="{BLUE}" fill-opacity="0.06" '
                   f'stroke="{BLUE}" stroke-width="{f(1.2 * px)}" stroke-linejoin="round"/>')

    d = _path_data(_segments(path), pt, k)
    if d:
        out.append(f'<path class="path" d="{d}" fill="none" stroke="{RED}" '
                   f'stroke-width="{f(2.2 * px)}" stroke-linejoin="round" '
                   f'stroke-linecap="round"/>')

    if ctrl is not None and len(ctrl):
        r = min(max(0.2 * cs, 3.0 * px), 6.0 * px)
        out.append(f'<g class="control-points" fill="#fff" fill-opacity="0.6" stroke="{BLUE}" '
                   f'stroke-width="{f(1.5 * px)}">')
        for x, y in ctrl:
            out.append(f'<circle cx="{f(x)}" cy="{f(ext_y - y)}" r="{f(r)}"/>')
        out.append("</g>")
    out.append("</g>")

    if caption is not None:
        out.append(f'<text class="caption" x="{_fmt(MARGIN_PX)}" '
                   f'y="{_fmt(top + map_h + MARGIN_PX + 12)}" font-size="13" {FONT}>'
                   f'{_xml(caption)}</text>')
    out.append("</svg>\n")
    return "\n".join(out)


def _occupied_blocks(occ: np.ndarray) -> list[tuple[int, int, int, int]]:
    """Occupied cells as ``(col, row, width, height)`` rectangles (row = the bottom one): each
    row's runs of occupied cells, a run repeated exactly in the rows above merged into one.
    They cover the occupied cells exactly, without overlap; the order is deterministic.
    """
    h = occ.shape[0]
    blocks: list[tuple[int, int, int, int]] = []
    open_runs: dict[tuple[int, int], int] = {}  # (first col, end col) -> first row
    for row in range(h + 1):
        runs: set[tuple[int, int]] = set()
        if row < h:
            d = np.diff(np.concatenate([[0], occ[row].astype(np.int8), [0]]))
            runs = set(zip(np.flatnonzero(d == 1).tolist(), np.flatnonzero(d == -1).tolist(),
                           strict=True))
        for c0, c1 in sorted(open_runs.keys() - runs):
            r0 = open_runs.pop((c0, c1))
            blocks.append((c0, r0, c1 - c0, row - r0))
        for run in runs:
            open_runs.setdefault(run, row)
    return blocks


def _path_data(segs: Sequence[np.ndarray], pt: Any, px_per_unit: float) -> str:
    """SVG path data for the pieces: exact L/Q/C for degree 1-3, a dense L polyline above.

    ``pt`` formats one local point (flipped); pieces with a non-finite coordinate are skipped and
    the next finite piece starts a new subpath.
    """
    parts: list[str] = []
    pen_at: np.ndarray | None = None
    for seg in segs:
        if not np.all(np.isfinite(seg)):
            pen_at = None
            continue
        if pen_at is None or not np.array_equal(pen_at, seg[0]):
            parts.append("M" + pt(*seg[0]))
        degree = len(seg) - 1
        if degree == 1:
            parts.append("L" + pt(*seg[1]))
        elif degree == 2:
            parts.append("Q" + " ".join(pt(*p) for p in seg[1:]))
        elif degree == 3:
            parts.append("C" + " ".join(pt(*p) for p in seg[1:]))
        else:
            # about one point every 2 px of control polygon, 16 to 1024 per piece
            poly_px = float(np.linalg.norm(np.diff(seg, axis=0), axis=1).sum()) * px_per_unit
            count = int(min(max(math.ceil(poly_px / 2.0), 16), 1024))
            pts = evaluate(seg, np.linspace(0.0, 1.0, count + 1))[1:]
            pts[-1] = seg[-1]  # end exactly on the join
            parts.append("L" + " ".join(pt(*p) for p in pts))
        pen_at = seg[-1]
    return "".join(parts)


def grid_label(grid: Any) -> str:
    name = getattr(grid, "name", "") or "map"
    return f"{name} ({grid.width}x{grid.height}, cell {_figure(grid.cell_size)})"


def plan_caption(result: Any) -> str:
    """The caption line of a result: length, feasible, max curvature and gap."""
    gap = float(result.gap)
    gap_text = "n/a" if not math.isfinite(gap) else f"{100 * gap:.2f}%"
    return (f"length {_figure(result.length, 6)}   feasible {'yes' if result.feasible else 'no'}"
            f"   max curvature {_figure(result.max_curvature)}   gap {gap_text}")


def plan_svg(result: Any, *, hull: bool = True, title: str | None = None) -> str:
    """The map picture (Fig. 3) of a :class:`~bgtui.core.model.result.PlanResult`, captioned with
    its length, feasibility, max curvature and gap. ``title=None`` gives "Smooth path from cell A to
    cell B" (the paper's Fig. 3 caption); pass ``""`` for an empty title line.
    """
    problem = result.problem
    grid = problem.grid
    if title is None:
        title = (f"Smooth path from cell {grid.number(*problem.start)} "
                 f"to cell {grid.number(*problem.goal)}")
        if getattr(grid, "name", ""):
            title += f" ({grid.name})"
    return plan_svg_from(grid, problem.start, problem.goal, path=result.path,
                         control_points=result.control_points, hull=hull, title=title,
                         caption=plan_caption(result))


# -- charts -----------------------------------------------------------------------------------
def loose_extent(lo: float, hi: float, loose: Sequence[float]) -> tuple[float, float]:
    """The y range for series spanning ``[lo, hi]`` and a series ``loose`` that may be cut off
    at the top (Fig. 4's mean, 10^4 times the best in a first generation of wild guesses): the
    axis reaches at most twice the range above ``hi``, and always the loose series' lowest
    point (so that some of it shows). ``loose`` holds finite values."""
    if not loose:
        return lo, hi
    span = max(hi - lo, 1e-9 * max(1.0, abs(hi)))
    return min(lo, min(loose)), max(hi, min(max(loose), hi + 2 * span), min(loose))


def nice_ticks(lo: float, hi: float, count: int = 6, integer: bool = False
               ) -> tuple[float, float, float, list[float]]:
    """Axis ``(start, end, step, ticks)`` covering ``[lo, hi]`` with a 1, 2 or 5 x 10^k step
    giving about ``count`` intervals; ``start`` and ``end`` are multiples of ``step``.

    An empty range (``lo == hi``, or one too narrow for floats to tell its ticks apart, such as
    the constant objective of a straight path: 29.999999999999996 .. 30.0) is widened by 10 % of
    the value (or 1 around 0) so that nothing divides by zero; ``integer`` keeps the step at
    least 1 (generations).
    """
    lo, hi = float(lo), float(hi)
    if not (math.isfinite(lo) and math.isfinite(hi)):
        lo, hi = 0.0, 1.0
    if hi < lo:
        lo, hi = hi, lo
    if hi - lo <= 1e-9 * max(abs(lo), abs(hi)):
        mid = (lo + hi) / 2
        pad = abs(mid) * 0.1 or 1.0
        lo, hi = mid - pad, mid + pad
    raw = (hi - lo) / max(count, 1)
    e = math.floor(math.log10(raw))
    m = next(m for m in (1, 2, 5, 10) if m * 10.0**e >= raw * (1 - 1e-9))
    if integer and m * 10.0**e < 1:
        m, e = 1, 0

    def tick(i: int) -> float:  # i * m * 10^e, correctly rounded (no 0.30000000000000004)
        return float(i * m * 10**e) if e >= 0 else (i * m) / 10 ** (-e)

    step = tick(1)
    i0, i1 = math.floor(lo / step + 1e-9), math.ceil(hi / step - 1e-9)
    ticks = [tick(i) for i in range(i0, i1 + 1)]
    return ticks[0], ticks[-1], step, ticks


def _tick_label(v: float, step: float) -> str:
    if abs(v) < step * 1e-6:
        return "0"
    if step >= 1e6 or step < 1e-4:
        return f"{v:.3g}"
    decimals = max(0, -math.floor(math.log10(step) + 1e-9))
    return f"{v:.{decimals}f}"


@dataclass(frozen=True)
class Series:
    """One line of a chart; non-finite points are skipped and break the line. A series that
    does not ``bound`` the axes is cut off at the plot's top edge as :func:`loose_extent` says."""

    x: Sequence[float]
    y: Sequence[float]
    label: str = ""
    color: str = BLUE
    width: float = 2.0
    opacity: float = 1.0
    dash: str = ""
    bound: bool = True


@dataclass(frozen=True)
class Guide:
    """A dashed reference line across the plot: ``axis="y"`` is horizontal at ``value``."""

    value: float
    label: str = ""
    axis: str = "y"
    color: str = GREY
    dash: str = "6 4"


@dataclass(frozen=True)
class Marker:
    """A labelled point."""

    x: float
    y: float
    label: str = ""
    color: str = "#000"


#: the plot area's clip path, for the series that do not bound the axes
CLIP_ID = "bgtui-plot-area"


def line_chart(series: Sequence[Series], *, title: str = "", x_label: str = "",
               y_label: str = "", guides: Sequence[Guide] = (), markers: Sequence[Marker] = (),
               x_include: Sequence[float] = (), y_include: Sequence[float] = (),
               x_integer: bool = False, width: float = 640.0, height: float = 400.0) -> str:
    """A line chart in SVG: the axes cover all finite data, guides, markers and the values in
    ``x_include`` / ``y_include``, with :func:`nice_ticks` ticks. Shared by the Fig. 4 and
    Fig. 5 pictures; with no finite data at all it draws empty axes saying "no data".
    """
    left, right, top, bottom = 72.0, 18.0, 34.0 if title else 14.0, 48.0
    pw, ph = width - left - right, height - top - bottom

    xs: list[float] = [float(v) for v in x_include if math.isfinite(v)]
    ys: list[float] = [float(v) for v in y_include if math.isfinite(v)]
    has_data = False
    loose: list[float] = []
    for s in series:
        x, y = _xy(s)
        ok = _finite(x) & _finite(y)
        xs += x[ok].tolist()
        (ys if s.bound else loose).extend(y[ok].tolist())
        has_data = has_data or bool(ok.any())
    if loose and ys:
        ys += list(loose_extent(min(ys), max(ys), loose))
    else:
        ys += loose
    xs += [m.x for m in markers if math.isfinite(m.x) and math.isfinite(m.y)]
    ys += [m.y for m in markers if math.isfinite(m.x) and math.isfinite(m.y)]
    xs += [g.value for g in guides if g.axis == "x" and math.isfinite(g.value)]
    ys += [g.value for g in guides if g.axis == "y" and math.isfinite(g.value)]
    x0, x1, xstep, xticks = nice_ticks(min(xs, default=0.0), max(xs, default=1.0),
                                       integer=x_integer)
    y0, y1, ystep, yticks = nice_ticks(min(ys, default=0.0), max(ys, default=1.0), count=5)

    def sx(v: float) -> float:
        return left + (v - x0) / (x1 - x0) * pw

    def sy(v: float) -> float:
        return top + (y1 - v) / (y1 - y0) * ph

    out = [_svg_open(width, height)]
    out.append(f"<title>{_xml(title or y_label)}</title>")
    out.append(f'<rect width="{_fmt(width)}" height="{_fmt(height)}" fill="#fff"/>')
    if title:
        out.append(f'<text class="title" x="{_fmt(left + pw / 2)}" y="20" text-anchor="middle" '
                   f'font-size="15" {FONT}>{_xml(title)}</text>')
    # grid lines and ticks
    grid = [f"M{_fmt(sx(t))} {_fmt(top)}V{_fmt(top + ph)}" for t in xticks]
    grid += [f"M{_fmt(left)} {_fmt(sy(t))}H{_fmt(left + pw)}" for t in yticks]
    out.append(f'<path class="gridlines" d="{"".join(grid)}" fill="none" stroke="#eeeeee" '
               f'stroke-width="1"/>')
    ticks = [f"M{_fmt(sx(t))} {_fmt(top + ph)}v5" for t in xticks]
    ticks += [f"M{_fmt(left)} {_fmt(sy(t))}h-5" for t in yticks]
    out.append(f'<path class="ticks" d="{"".join(ticks)}" stroke="#000" stroke-width="1"/>')
    out.append(f'<g class="tick-labels" font-size="11" {FONT}>')
    for t in xticks:
        out.append(f'<text x="{_fmt(sx(t))}" y="{_fmt(top + ph + 18)}" text-anchor="middle">'
                   f"{_tick_label(t, xstep)}</text>")
    for t in yticks:
        out.append(f'<text x="{_fmt(left - 8)}" y="{_fmt(sy(t))}" dy="0.35em" '
                   f'text-anchor="end">{_tick_label(t, ystep)}</text>')
    out.append("</g>")
    out.append(f'<rect class="axes" x="{_fmt(left)}" y="{_fmt(top)}" width="{_fmt(pw)}" '
               f'height="{_fmt(ph)}" fill="none" stroke="#000" stroke-width="1"/>')
    if x_label:
        out.append(f'<text class="x-label" x="{_fmt(left + pw / 2)}" y="{_fmt(height - 10)}" '
                   f'text-anchor="middle" font-size="13" {FONT}>{_xml(x_label)}</text>')
    if y_label:
        cx, cy = 18.0, top + ph / 2
        out.append(f'<text class="y-label" x="{_fmt(cx)}" y="{_fmt(cy)}" text-anchor="middle" '
                   f'transform="rotate(-90 {_fmt(cx)} {_fmt(cy)})" font-size="13" {FONT}>'
                   f"{_xml(y_label)}</text>")

    for g in guides:
        if not math.isfinite(g.value):
            continue
        if g.axis == "x":
            d, lx, ly, anchor = (f"M{_fmt(sx(g.value))} {_fmt(top)}V{_fmt(top + ph)}",
                                 sx(g.value) + 4, top + 12, "start")
        else:
            d, lx, ly, anchor = (f"M{_fmt(left)} {_fmt(sy(g.value))}H{_fmt(left + pw)}",
                                 left + pw - 4, sy(g.value) - 4, "end")
        out.append(f'<path class="guide" d="{d}" stroke="{g.color}" stroke-width="1.2" '
                   f'stroke-dasharray="{g.dash}"/>')
        if g.label:
            out.append(f'<text x="{_fmt(lx)}" y="{_fmt(ly)}" text-anchor="{anchor}" '
                       f'font-size="11" fill="{g.color}" {FONT}>{_xml(g.label)}</text>')

    if not all(s.bound for s in series):
        out.append(f'<clipPath id="{CLIP_ID}"><rect x="{_fmt(left)}" y="{_fmt(top)}" '
                   f'width="{_fmt(pw)}" height="{_fmt(ph)}"/></clipPath>')
    for s in series:
        x, y = _xy(s)
        n = len(x)
        ok = _finite(x) & _finite(y)
        style = (f'stroke="{s.color}" stroke-width="{_fmt(s.width)}"'
                 + (f' stroke-opacity="{_fmt(s.opacity)}"' if s.opacity < 1 else "")
                 + (f' stroke-dasharray="{s.dash}"' if s.dash else ""))
        d: list[str] = []
        dots: list[str] = []
        i = 0
        while i < n:  # runs of finite points; a run of one is drawn as a dot
            if not ok[i]:
                i += 1
                continue
            j = i
            while j < n and ok[j]:
                j += 1
            if j - i == 1:
                dots.append(f'<circle cx="{_fmt(sx(x[i]))}" cy="{_fmt(sy(y[i]))}" r="2.5" '
                            f'fill="{s.color}"/>')
            else:
                d.append("M" + " ".join(f"{_fmt(sx(a))},{_fmt(sy(b))}"
                                        for a, b in zip(x[i:j], y[i:j], strict=True)))
            i = j
        out.append('<g class="series">' if s.bound else
                   f'<g class="series" clip-path="url(#{CLIP_ID})">')
        if d:
            out.append(f'<path d="{"".join(d)}" fill="none" {style} stroke-linejoin="round"/>')
        out.extend(dots)
        out.append("</g>")

    for m in markers:
        if not (math.isfinite(m.x) and math.isfinite(m.y)):
            continue
        mx, my = sx(m.x), sy(m.y)
        out.append(f'<circle class="marker" cx="{_fmt(mx)}" cy="{_fmt(my)}" r="4" fill="none" '
                   f'stroke="{m.color}" stroke-width="1.5"/>')
        if m.label:
            # to the right of the point unless it would run past the plot (about 6 px a letter)
            fits = mx + 8 + 6.0 * len(m.label) <= left + pw
            anchor, dx = ("start", 8) if fits else ("end", -8)
            ly = my - 10 if my > top + 20 else my + 18
            out.append(f'<text class="marker-label" x="{_fmt(mx + dx)}" y="{_fmt(ly)}" '
                       f'text-anchor="{anchor}" font-size="11" fill="{m.color}" {FONT}>'
                       f"{_xml(m.label)}</text>")

    labelled = [s for s in series if s.label]
    if labelled:
        out.append(f'<g class="legend" font-size="11" {FONT}>')
        for i, s in enumerate(labelled):
            ly = top + 14 + 16 * i
            lx = left + pw - 150
            out.append(f'<path d="M{_fmt(lx)} {_fmt(ly)}h22" stroke="{s.color}" '
                       f'stroke-width="{_fmt(s.width)}"'
                       + (f' stroke-opacity="{_fmt(s.opacity)}"' if s.opacity < 1 else "")
                       + (f' stroke-dasharray="{s.dash}"' if s.dash else "") + "/>")
            out.append(f'<text x="{_fmt(lx + 28)}" y="{_fmt(ly)}" dy="0.35em">'
                       f"{_xml(s.label)}</text>")
        out.append("</g>")
    if not has_data:
        out.append(f'<text x="{_fmt(left + pw / 2)}" y="{_fmt(top + ph / 2)}" '
                   f'text-anchor="middle" font-size="13" fill="{GREY}" {FONT}>no data</text>')
    out.append("</svg>\n")
    return "\n".join(out)


def _xy(s: Series) -> tuple[np.ndarray, np.ndarray]:
    """A series' x and y as float arrays of the same length (the shorter one's)."""
    x = np.asarray(s.x, dtype=float).ravel()
    y = np.asarray(s.y, dtype=float).ravel()
    n = min(len(x), len(y))
    return x[:n], y[:n]


def convergence_svg(result: Any) -> str:
    """Fig. 4: the best objective so far per generation, the best of each generation (the
    paper's "optimum chromosome in each generation": with no elitism, as bgtui reads the
    paper's GA, it can rise again) and the population's mean objective as a lighter line --
    the three series the app plots; the generation at which the final best was first reached
    is marked. A mean far above
    the best (a first generation of wild guesses) is cut off at the top, as in the app, so that
    it does not flatten the best."""
    rows = tuple(result.history)
    gens = [float(r.generation) for r in rows]
    best = [float(r.best) for r in rows]
    generation_best = [float(r.population_best) for r in rows]
    mean = [float(r.mean) for r in rows]
    markers = []
    found = getattr(result, "generation_found", None)
    for r in rows:
        if found is not None and r.generation == found and math.isfinite(r.best):
            markers.append(Marker(float(r.generation), float(r.best),
                                  f"best {_figure(r.best, 6)} at generation {r.generation}",
                                  RED))
            break
    one = (min(gens), min(gens) + 1.0) if len(gens) == 1 else ()  # a lone generation: 0..1
    return line_chart(
        [Series(gens, best, "best objective", RED, 2.0),
         Series(gens, generation_best, "generation best", GREEN, 1.25, opacity=0.8),
         Series(gens, mean, "population mean", BLUE, 1.5, opacity=0.45, bound=False)],
        title="Optimum objective function value per generation", x_label="generation",
        y_label="objective (length + penalty)", markers=markers, x_integer=True,
        x_include=one)


def curvature_svg(result: Any) -> str:
    """Fig. 5: signed curvature (eq. 5) against arc length ``s`` along the path.

    The sample with the largest finite |curvature| is marked and labelled with the larger of its
    value and ``result.max_curvature`` (the refined maximum); dashed lines at ``±limit`` when
    ``result.config.max_curvature`` is set. Non-finite samples (a cusp) are skipped (the line
    breaks there) and drawn as dashed vertical "cusp" lines, the first labelled
    "max |curvature| = inf"; the marker then reads "max finite |curvature|".
    """
    smp = result.samples()
    s = np.asarray(smp["s"], dtype=float)
    kap = np.asarray(smp["curvature"], dtype=float)
    ok = np.isfinite(s) & np.isfinite(kap)
    guides: list[Guide] = []
    limit = plottable_limit(_curvature_limit(result))
    if limit is not None:
        guides += [Guide(float(limit), f"limit \u00b1{_figure(limit)}", color=ORANGE),
                   Guide(-float(limit), "", color=ORANGE)]
    cusp_s = s[np.isfinite(s) & ~np.isfinite(kap)]
    last = -math.inf
    spacing = (float(s[ok].max() - s[ok].min()) if ok.any() else 1.0) / 100.0
    for v in cusp_s[:50]:  # one line per cusp, not per sample
        if v - last > spacing:
            label = "cusp" if guides and guides[-1].axis == "x" else "cusp: max |curvature| = inf"
            guides.append(Guide(float(v), label, axis="x", color=RED, dash="3 3"))
        last = float(v)
    markers: list[Marker] = []
    if ok.any():
        i = int(np.argmax(np.where(ok, np.abs(kap), -1.0)))
        peak = abs(float(kap[i]))
        if cusp_s.size:
            text = f"max finite |curvature| = {_figure(peak)}"
        else:
            refined = float(getattr(result, "max_curvature", math.nan))
            value = refined if math.isfinite(refined) and refined > peak else peak
            text = f"max |curvature| = {_figure(value)}"
            peak = value                    # the marker sits at the value its label gives
        markers.append(Marker(float(s[i]), math.copysign(peak, float(kap[i])),
                              f"{text} at s = {_figure(s[i])}", RED))
    return line_chart([Series(s, kap, "", BLUE, 1.8)], title="Path curvature",
                      x_label="arc length s", y_label="curvature", guides=guides,
                      markers=markers, y_include=(0.0,))


def _curvature_limit(result: Any) -> float | None:
    """The run's curvature limit in map units, whether set as a number or as "cell"."""
    if getattr(result, "curvature_limit", None) is not None:
        return float(result.curvature_limit)          # the limit the engine held it to
    config = getattr(result, "config", None)
    if hasattr(config, "curvature_limit"):
        return config.curvature_limit(result.problem.grid.cell_size)
    limit = getattr(config, "max_curvature", None)
    return None if limit is None else float(limit)


#: what XML 1.0 may not contain, even escaped: control characters other than tab and the line
#: ends, lone surrogates (a file name that is not UTF-8 decodes to them) and U+FFFE/U+FFFF
_NOT_XML = re.compile("[\x00-\x08\x0b\x0c\x0e-\x1f\ud800-\udfff\ufffe\uffff]")


def _xml(text: str) -> str:
    """``text`` as SVG character data: escaped, and each character XML cannot hold shown as
    U+FFFD (a map named with a control character gave an SVG no XML parser would read, one
    named with a byte that is not UTF-8 an internal error)."""
    return escape(_NOT_XML.sub("\ufffd", text))


def plottable_limit(limit: float | None) -> float | None:
    """A curvature limit a plot can draw, or None: ``--max-curvature 1e308`` took the plot's
    range past floating point (an OverflowError drawing its ticks)."""
    return None if limit is None or not abs(limit) < 1e300 else float(limit)


def _svg_open(width: float, height: float) -> str:
    return (f'<svg xmlns="{SVG_NS}" version="1.1" width="{_fmt(width)}" height="{_fmt(height)}" '
            f'viewBox="0 0 {_fmt(width)} {_fmt(height)}">')


_MARK = "<!-- bgtui: drawn with the plan whose export digest is {} -->\n"
_MARKED = re.compile(rb"<!-- bgtui: drawn with the plan whose export digest is ([0-9a-f]{64}) -->")
#: the bytes of an SVG that hold its mark, if it has one
MARK_BYTES = len(_MARK.format("0" * 64).encode())


def marked(text: str, digest: str) -> str:
    """An SVG with a comment ahead of it naming the plan it was drawn with
    (:func:`bgtui.io.export.plan_digest`)."""
    return _MARK.format(digest) + text


def mark_of(head: bytes) -> str | None:
    """The digest an SVG's first :data:`MARK_BYTES` bytes name, if they hold a mark."""
    found = _MARKED.match(head)
    return found.group(1).decode() if found else None


def write_svg(text: str, path: str | os.PathLike[str]) -> None:
    """Write an SVG string to ``path`` atomically (all or nothing; see :mod:`bgtui.io.atomic`)."""
    atomic_write_text(path, text)
