"""Bezier curve kernels (paper Section II), vectorised over leading batch axes.

Control points are arrays of shape ``(..., n + 1, 2)`` for a curve of degree ``n``; any leading
axes (a whole GA population, say) are carried through. Parameters ``t`` are 1-D arrays in [0, 1].

* eq. (1)-(2)  ``P(t) = sum_i B_i^n(t) P_i``, ``B_i^n(t) = C(n, i) t^i (1 - t)^(n - i)``
* eq. (3)      ``P'(t) = n sum_i B_i^(n-1)(t) (P_(i+1) - P_i)``  (the hodograph, a degree n-1 curve)
* eq. (4)      the second derivative, the hodograph of the hodograph
* eq. (5)      ``kappa = (x' y'' - y' x'') / (x'^2 + y'^2)^(3/2)``, signed, left turns positive

:class:`Path` is a composite (piecewise) Bezier path with the few methods the rest of bgtui needs.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass
from functools import lru_cache
from math import comb

import numpy as np
from numpy.typing import ArrayLike

# 16-point Gauss-Legendre rule on [0, 1].
_GL_X, _GL_W = np.polynomial.legendre.leggauss(16)
_GL_X = (_GL_X + 1.0) / 2.0
_GL_W = _GL_W / 2.0


@lru_cache(maxsize=256)
def _binom(n: int) -> np.ndarray:
    return np.array([comb(n, i) for i in range(n + 1)], dtype=float)


def bernstein(n: int, t: np.ndarray) -> np.ndarray:
    """Bernstein basis, shape ``(len(t), n + 1)``: column i is ``B_i^n(t)`` (eq. 2)."""
    t = np.asarray(t, dtype=float)[:, None]
    i = np.arange(n + 1)
    return _binom(n) * t**i * (1.0 - t) ** (n - i)


def evaluate(ctrl: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Points on the curve, shape ``(..., len(t), 2)`` (eq. 1)."""
    ctrl = np.asarray(ctrl, dtype=float)
    return bernstein(ctrl.shape[-2] - 1, t) @ ctrl


def derivative_basis(n: int, t: np.ndarray) -> np.ndarray:
    """Matrix ``(len(t), n + 1)`` mapping control points to first derivatives at ``t`` (eq. 3)."""
    diff = np.zeros((n, n + 1))
    idx = np.arange(n)
    diff[idx, idx], diff[idx, idx + 1] = -float(n), float(n)
    return bernstein(n - 1, t) @ diff


def hodograph(ctrl: np.ndarray) -> np.ndarray:
    """Control points of the derivative curve, ``n (P_(i+1) - P_i)``, shape ``(..., n, 2)``."""
    ctrl = np.asarray(ctrl, dtype=float)
    n = ctrl.shape[-2] - 1
    if n == 0:
        return np.zeros(ctrl.shape, dtype=float)
    return n * np.diff(ctrl, axis=-2)


def derivative(ctrl: np.ndarray, t: np.ndarray, order: int = 1) -> np.ndarray:
    """The ``order``-th derivative at ``t``, shape ``(..., len(t), 2)`` (eq. 3, 4)."""
    h = np.asarray(ctrl, dtype=float)
    for _ in range(order):
        h = hodograph(h)
    return evaluate(h, t)


def curvature(ctrl: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Signed curvature at ``t``, shape ``(..., len(t))`` (eq. 5).

    Where the speed is zero (a cusp of coincident control points) the curvature is undefined;
    it is returned as ``inf`` so that no limit check can pass over it silently.
    """
    d1 = derivative(ctrl, t, 1)
    d2 = derivative(ctrl, t, 2)
    cross = d1[..., 0] * d2[..., 1] - d1[..., 1] * d2[..., 0]
    speed2 = d1[..., 0] ** 2 + d1[..., 1] ** 2
    with np.errstate(divide="ignore", invalid="ignore"):
        k = cross / (speed2 * np.sqrt(speed2))
    return np.where(speed2 > 0, k, np.inf)


def speed(ctrl: np.ndarray, t: np.ndarray) -> np.ndarray:
    """``|P'(t)|``, shape ``(..., len(t))``."""
    d1 = derivative(ctrl, t, 1)
    return np.hypot(d1[..., 0], d1[..., 1])


def length_fixed(ctrl: np.ndarray, pieces: int = 4) -> np.ndarray:
    """Arc length by a composite 16-point Gauss-Legendre rule over ``pieces`` equal intervals.

    Shape ``(...)``. Cheap and vectorised; used inside the GA only, where a ranking is all that
    is needed: about 1e-4 relative on wiggly degree-9 curves with near-cusps, far better on
    smooth ones. Reported lengths always come from the adaptive :func:`arc_length`.
    """
    t, w = gauss_nodes(pieces)
    return speed(ctrl, t) @ w


def gauss_nodes(pieces: int = 4) -> tuple[np.ndarray, np.ndarray]:
    """Nodes and weights of the composite 16-point Gauss-Legendre rule on [0, 1]."""
    edges = np.linspace(0.0, 1.0, pieces + 1)
    t = (edges[:-1, None] + (edges[1:] - edges[:-1])[:, None] * _GL_X[None, :]).ravel()
    return t, np.tile(_GL_W, pieces) / pieces


def _gl_many(hodo: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """16-point Gauss-Legendre integrals of the speed over many intervals at once."""
    t = (lo[:, None] + (hi - lo)[:, None] * _GL_X[None, :]).ravel()
    v = bernstein(len(hodo) - 1, t) @ hodo
    return (np.hypot(v[:, 0], v[:, 1]).reshape(len(lo), -1) @ _GL_W) * (hi - lo)


def _power_basis(ctrl: np.ndarray) -> np.ndarray:
    """Power-basis coefficients ``(n + 1, 2)`` (lowest degree first) of a Bezier curve."""
    n = ctrl.shape[0] - 1
    # B_i^n(t) = sum_j C(n, j) C(j, i) (-1)^(j - i) t^j
    m = np.zeros((n + 1, n + 1))
    for i in range(n + 1):
        for j in range(i, n + 1):
            m[j, i] = comb(n, j) * comb(j, i) * (-1) ** (j - i)
    return m @ ctrl


def _speed_kinks(ctrl: np.ndarray) -> list[float]:
    """Parameters in (0, 1) where the speed has a local minimum.

    ``|P'(t)|`` has a kink where the speed vanishes (a cusp; collinear control points running
    back and forth make these often) and a sharp valley where it nearly does; both sit at a
    local minimum of the squared speed ``x'^2 + y'^2``, i.e. a real root of its derivative
    ``2 (x' x'' + y' y'')``, a polynomial found in the power basis. Cutting there leaves pieces
    on which the integrand is smooth, so Gauss-Legendre converges fast.
    """
    hodo = hodograph(ctrl)
    if hodo.shape[0] < 2:
        return []
    coef = _power_basis(hodo)  # x'(t), y'(t), lowest degree first
    poly = np.polynomial.polynomial
    s2 = poly.polyadd(poly.polymul(coef[:, 0], coef[:, 0]),
                      poly.polymul(coef[:, 1], coef[:, 1]))
    ds2 = poly.polyder(s2)
    scale = float(np.abs(ds2).max())
    if scale == 0.0:
        return []
    nz = np.flatnonzero(np.abs(ds2) > 1e-13 * scale)
    if len(nz) == 0 or nz[-1] == 0:
        return []
    roots = poly.polyroots(ds2[: nz[-1] + 1])
    real = roots.real[(np.abs(roots.imag) < 1e-7) & (roots.real > 0) & (roots.real < 1)]
    return sorted(float(t) for t in real)


def arc_length(ctrl: np.ndarray, rtol: float = 1e-10, a: float = 0.0, b: float = 1.0) -> float:
    """Arc length of one curve over ``[a, b]`` by adaptive 16-point Gauss-Legendre quadrature.

    ``[a, b]`` is first cut at the zeros of the speed (where ``|P'(t)|`` has a kink and
    Gauss-Legendre converges slowly). Each piece is bisected until an interval's value and the
    sum over its two halves agree to ``rtol`` times the control polygon's length, in proportion
    to the interval's width (or an absolute 1e-13 for a degenerate curve); intervals wider than
    1/8 are always split so a feature cannot hide between two agreeing coarse estimates.
    """
    ctrl = np.asarray(ctrl, dtype=float)
    if ctrl.ndim != 2:
        raise ValueError("arc_length takes one curve, shape (n + 1, 2)")
    return float(cumulative_length(ctrl, np.array([a, b]), rtol)[-1])


def cumulative_length(ctrl: np.ndarray, t: np.ndarray, rtol: float = 1e-10) -> np.ndarray:
    """Arc length from ``t[0]`` to each of the sorted parameters ``t`` (first entry 0).

    One adaptive pass (see :func:`arc_length`) over the intervals between consecutive
    parameters, with the speed's zeros added as extra cuts.
    """
    ctrl = np.asarray(ctrl, dtype=float)
    t = np.asarray(t, dtype=float)
    chord_scale = float(np.abs(np.diff(ctrl, axis=0)).sum()) or 1.0
    tol = max(rtol * chord_scale, 1e-13)
    kinks = [k for k in _speed_kinks(ctrl) if t[0] < k < t[-1]]
    cuts = np.union1d(t, kinks) if kinks else t
    lo, hi = cuts[:-1], cuts[1:]
    hodo = hodograph(ctrl)
    pieces = _adaptive(hodo, lo, hi, _gl_many(hodo, lo, hi), tol, 0)
    cum = np.concatenate([[0.0], np.cumsum(pieces)])
    return cum[np.searchsorted(cuts, t)]


def _adaptive(hodo: np.ndarray, lo: np.ndarray, hi: np.ndarray, whole: np.ndarray,
              tol: float, depth: int) -> np.ndarray:
    """Integrals of the speed over each [lo, hi], bisecting every interval that needs it,
    all intervals of one level in a single vectorised evaluation."""
    if len(lo) == 0:
        return whole
    mid = 0.5 * (lo + hi)
    both = _gl_many(hodo, np.concatenate([lo, mid]), np.concatenate([mid, hi]))
    left, right = both[: len(lo)], both[len(lo):]
    out = left + right
    done = (hi - lo <= 0.125) & (np.abs(out - whole) <= tol * (hi - lo))
    if depth >= 40 or done.all():
        return out
    todo = np.flatnonzero(~done)
    sub = _adaptive(hodo, np.concatenate([lo[todo], mid[todo]]),
                    np.concatenate([mid[todo], hi[todo]]),
                    np.concatenate([left[todo], right[todo]]), tol, depth + 1)
    out[todo] = sub[: len(todo)] + sub[len(todo):]
    return out


def split(ctrl: np.ndarray, t: float = 0.5) -> tuple[np.ndarray, np.ndarray]:
    """de Casteljau subdivision at ``t``: control points of the two halves, each ``(..., n+1, 2)``.

    The left half runs over [0, t] and the right over [t, 1], both reparametrised to [0, 1].
    """
    pts = np.asarray(ctrl, dtype=float)
    n = pts.shape[-2] - 1
    left = [pts[..., 0, :]]
    right = [pts[..., n, :]]
    cur = pts
    for _ in range(n):
        cur = (1.0 - t) * cur[..., :-1, :] + t * cur[..., 1:, :]
        left.append(cur[..., 0, :])
        right.append(cur[..., -1, :])
    return np.stack(left, axis=-2), np.stack(right[::-1], axis=-2)


def arc_param_samples(ctrl: np.ndarray, count: int) -> np.ndarray:
    """``count`` parameters whose points are (nearly) equally spaced in arc length."""
    dense = np.linspace(0.0, 1.0, max(64, 8 * count))
    sp = speed(ctrl, dense)
    cum = np.concatenate([[0.0], np.cumsum(0.5 * (sp[1:] + sp[:-1]) * np.diff(dense))])
    if cum[-1] <= 0:
        return np.linspace(0.0, 1.0, count)
    return np.interp(np.linspace(0.0, cum[-1], count), cum, dense)


_EPS = float(np.finfo(float).eps)
#: units in the last place of the coordinates that a tangent jump at a join may be and still
#: be rounding (see Path.first_corner); measured C2 spline joins reach about two
CORNER_ULPS = 32.0
#: the largest tangent jump (radians) Path.first_corner may take for rounding, however short
#: the tangents: C2 spline joins at 1e5 ulps a piece (coordinates of 5e6, pieces of 1e-4) reach
#: about 1e-5
CORNER_MAX = 1e-3


@dataclass(frozen=True, eq=False)
class Path:
    """A composite Bezier path: ``segments[k]`` is an ``(n_k + 1, 2)`` array, any degree >= 1.

    Consecutive segments share their end and start points (C0); how smooth the joins are is up
    to the constructor (see :func:`composite_c2`).
    """

    segments: tuple[np.ndarray, ...]

    def __post_init__(self) -> None:
        raw = self.segments
        if isinstance(raw, np.ndarray) and raw.ndim == 3:
            # pieces of one degree stacked (K, n + 1, 2), as a spline's are: one copy, checked
            # at once (a Python loop over thousands of pieces took 20 ms a path)
            stack = np.array(raw, dtype=float)
            if stack.shape[2] != 2 or stack.shape[1] < 2:
                raise ValueError("each segment needs two or more 2-D control points")
            stack.flags.writeable = False
            segs = list(stack)                  # read-only views of the one copy
        else:
            segs = []
            for s in raw:
                a = np.array(s, dtype=float)
                if a.ndim != 2 or a.shape[1] != 2 or a.shape[0] < 2:
                    raise ValueError("each segment needs two or more 2-D control points")
                a.flags.writeable = False
                segs.append(a)
        if not segs:
            raise ValueError("a path needs at least one segment")
        if len(segs) > 1:
            ends = np.array([a[-1] for a in segs[:-1]])
            starts = np.array([b[0] for b in segs[1:]])
            if not np.array_equal(ends, starts):
                raise ValueError("segments must join end to start (C0)")
        object.__setattr__(self, "segments", tuple(segs))

    @classmethod
    def single(cls, ctrl: np.ndarray) -> "Path":
        return cls((np.asarray(ctrl, dtype=float),))

    @classmethod
    def polyline(cls, points: np.ndarray) -> "Path":
        pts = np.asarray(points, dtype=float)
        return cls(tuple(pts[i : i + 2] for i in range(len(pts) - 1)))

    @property
    def start(self) -> np.ndarray:
        return self.segments[0][0]

    @property
    def end(self) -> np.ndarray:
        return self.segments[-1][-1]

    def control_points(self) -> np.ndarray:
        """All control points in order, join points once."""
        pts = [self.segments[0]] + [s[1:] for s in self.segments[1:]]
        return np.concatenate(pts, axis=0)

    def segment_lengths(self) -> list[float]:
        from bgtui.core.curves import batch

        return batch.lengths(self.segments).tolist()

    def length(self) -> float:
        return float(math.fsum(self.segment_lengths()))

    def scaled(self, factor: float) -> "Path":
        """The path with every control point multiplied by ``factor`` (cells to map units)."""
        segs = self.segments
        if len({len(seg) for seg in segs}) == 1:      # one degree: scaled as one array
            return Path(np.stack(segs) * factor)
        return Path(tuple(seg * factor for seg in segs))

    def reversed(self) -> "Path":
        return Path(tuple(s[::-1] for s in reversed(self.segments)))

    def sample(self, spacing: float, min_per_segment: int = 8) -> dict[str, np.ndarray]:
        """Samples along the path about ``spacing`` apart in arc length.

        Returns arrays ``s`` (arc length from the start), ``x``, ``y``, ``heading`` (radians,
        atan2 of the tangent) and ``curvature`` (eq. 5; 0 on straight degree-1 pieces). Each
        segment's end point is included once. See :func:`bgtui.core.curves.batch.sample`.
        """
        from bgtui.core.curves import batch

        return batch.sample(self.segments, spacing, min_per_segment)

    def first_corner(self) -> tuple[int, float] | None:
        """(segment, degrees) of the first join where the tangent direction jumps, if any: a
        corner, where the curvature is unbounded (a polyline's joins, say).

        Either side of a join the tangent points to the nearest control point that differs
        from the join point, looking past repeated points and through pieces of zero length:
        a polyline that turns at a doubled point turns on the spot as surely as one that
        turns at a single point. A jump is a corner when it is above what rounding the control
        points can make of a smooth join: :data:`CORNER_ULPS` units in the last place of the
        points' coordinates, over the lengths of the two tangents (a C2 spline's joins, built
        from the same points, differ by about one; a 1e-6 radian kink between unit-length
        pieces is ten million times that), and never more than :data:`CORNER_MAX`."""
        joins, degrees = self._corner_joins()
        if not len(joins):
            return None
        return int(joins[0]), float(degrees[0])

    def _corner_joins(self) -> tuple[np.ndarray, np.ndarray]:
        """The joins that are corners (see :meth:`first_corner`) and their angles (degrees)."""
        segs = self.segments
        if len(segs) < 2:
            return np.empty(0, dtype=np.int64), np.empty(0)
        pts = self.control_points()
        # runs of equal consecutive control points: a join's tangents reach out of its run
        same = np.all(pts[1:] == pts[:-1], axis=1)
        run = np.concatenate([[0], np.cumsum(~same)])
        first_of = np.flatnonzero(np.concatenate([[True], ~same]))
        last_of = np.concatenate([first_of[1:] - 1, [len(pts) - 1]])
        at = np.cumsum([len(seg) - 1 for seg in segs[:-1]])     # each join's index in pts
        before, after = first_of[run[at]] - 1, last_of[run[at]] + 1
        ok = (before >= 0) & (after < len(pts))                 # a direction on both sides
        k_ok = np.flatnonzero(ok)
        a, j, b = pts[before[k_ok]], pts[at[k_ok]], pts[after[k_ok]]
        out, into = j - a, b - j
        with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
            # the largest coordinate of the three points: what their rounding is relative to
            size = np.maximum(np.abs(a).max(axis=1), np.abs(b).max(axis=1))
            size = np.maximum(size, np.abs(j).max(axis=1))
            # scaled to a largest component of 1 first, so that tiny or huge tangents neither
            # underflow nor overflow
            n_out = np.abs(out).max(axis=1, keepdims=True)
            n_in = np.abs(into).max(axis=1, keepdims=True)
            u, v = out / n_out, into / n_in
            cross = u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]
            dot = u[:, 0] * v[:, 0] + u[:, 1] * v[:, 1]
            angle = np.abs(np.arctan2(cross, dot))
            tol = CORNER_ULPS * _EPS * size * (1.0 / n_out[:, 0] + 1.0 / n_in[:, 0])
            # a tangent a few ulps long would make that tolerance excuse any turn (a 90 degree
            # one behind a leg of 1e-13 did): no jump above CORNER_MAX is ever rounding
            tol = np.fmin(tol, CORNER_MAX)            # (fmin: 0 * inf at subnormal scale)
        bad = np.flatnonzero(angle > tol)                   # NaN (no direction) is no corner
        return k_ok[bad].astype(np.int64), np.degrees(angle[bad])

    def corners(self) -> np.ndarray:
        """Every join where :meth:`first_corner` finds a corner: join ``k`` is the end of
        segment ``k`` (a polyline's samples there have unbounded curvature)."""
        return self._corner_joins()[0]

    def max_abs_curvature(self) -> float:
        """max |kappa| over the whole path; ``inf`` at a cusp or a corner between pieces."""
        from bgtui.core.curves import batch

        if self.first_corner() is not None:
            return float("inf")
        k = batch.max_abs_curvature(self.segments)
        return float(k.max()) if len(k) else 0.0


def turns_back(ctrl: np.ndarray, t: np.ndarray, rounds: int = 60) -> np.ndarray:
    """Per curve of ``ctrl`` (K, n + 1, 2): whether it stops and turns back on the spot -- its
    tangent reverses at a point, where the curvature is unbounded although it may be finite
    (0, for a straight piece) on either side.

    Every step between consecutive parameters ``t`` where the tangent turns by more than a
    right angle is halved ``rounds`` times, all of them at once, keeping the half that still
    turns that much; a smooth turn, however sharp, spreads over its halves and drops out, a
    turn on the spot does not (after 60 halvings it is within 1e-18 of a parameter), nor one
    whose tangent at a midpoint is 0 or as small as its rounding (64 ulps of the hodograph's
    points' summed lengths): there, which half turns is noise, and a review found turn-backs
    of quartics to degree-20 curves dropped as smooth, with a finite curvature reported."""
    n = ctrl.shape[1] - 1
    hodo = n * np.diff(ctrl, axis=1)
    noise = 64 * np.finfo(float).eps * np.hypot(hodo[..., 0], hodo[..., 1]).sum(axis=1)
    v = bernstein(n - 1, t) @ hodo                    # matmul: far faster than einsum here
    dot = v[:, :-1, 0] * v[:, 1:, 0] + v[:, :-1, 1] * v[:, 1:, 1]
    k, j = np.nonzero(dot < 0)
    out = np.zeros(len(ctrl), dtype=bool)
    lo, hi = t[j].astype(float), t[j + 1].astype(float)
    h = hodo[k]

    def tangent(x: np.ndarray) -> np.ndarray:
        return (bernstein(n - 1, x)[:, None, :] @ h)[:, 0]
    for _ in range(rounds):
        if not len(k):
            break
        mid = 0.5 * (lo + hi)
        a, m, b = tangent(lo), tangent(mid), tangent(hi)
        # at rest at the midpoint (to rounding), between tangents that point apart
        stop = ~m.any(axis=1) | (np.hypot(m[:, 0], m[:, 1]) <= noise[k])
        out[k[stop]] = True
        left = ~stop & (np.einsum("md,md->m", a, m) < 0)
        right = ~stop & ~left & (np.einsum("md,md->m", m, b) < 0)
        hi = np.where(left, mid, hi)
        lo = np.where(right, mid, lo)
        live = (left | right) & ~out[k]               # the rest spread over two halves
        k, lo, hi, h = k[live], lo[live], hi[live], h[live]
    else:
        out[k] = True                                 # still turning back at a point
    return out


def max_abs_curvature(ctrl: np.ndarray, grid: int = 257, rounds: int = 6) -> float:
    """max over t in [0, 1] of |kappa(t)| for one curve: a grid, then zooming in on each place
    a peak may be (:func:`peak_places`: the grid's highest peaks and the speed's slowest
    points).

    Each round samples 33 points across the window around a place's best so far, which
    shrinks it 16-fold; six rounds pin the peak's parameter to ~1e-10. ``inf``
    if the curve has a cusp (zero speed) on the grid, or turns back between two grid points
    (:func:`turns_back`).
    """
    ctrl = np.asarray(ctrl, dtype=float)
    t = np.linspace(0.0, 1.0, grid)
    k = np.abs(curvature(ctrl, t))
    if not np.all(np.isfinite(k)) or turns_back(ctrl[None], t)[0]:
        return float("inf")
    d1 = derivative(ctrl, t, 1)
    _, places, widths = peak_places(k[None], (d1[:, 0] ** 2 + d1[:, 1] ** 2)[None],
                                    len(ctrl) - 1)
    best = float(k.max())
    for i, width in zip(places.tolist(), widths.tolist()):
        peak, t0, h = float(k[i]), float(t[i]), width / (grid - 1)
        for _ in range(rounds):
            tt = np.clip(np.linspace(t0 - h, t0 + h, 33), 0.0, 1.0)
            kk = zoomed_curvature(derivative(ctrl, tt, 1), derivative(ctrl, tt, 2))
            j = int(np.argmax(kk))
            if kk[j] > peak:
                peak, t0 = float(kk[j]), float(tt[j])
            h /= 16.0
        best = max(best, peak)
    return best


def zoomed_curvature(d1: np.ndarray, d2: np.ndarray) -> np.ndarray:
    """|kappa| from first and second derivatives (..., 2), as a zoom measures it: where the
    speed is 0 to rounding and the cross product too, 0 -- a straight piece that stops at an
    end (its two last control points a bit apart, or not) has no turn there, and a cusp is
    found by the grid and :func:`turns_back`, not by where a zoom's samples round to zero;
    with a cross product left, a spike: inf."""
    cross = d1[..., 0] * d2[..., 1] - d1[..., 1] * d2[..., 0]
    s2 = d1[..., 0] ** 2 + d1[..., 1] ** 2
    with np.errstate(divide="ignore", invalid="ignore"):
        k = np.abs(cross / (s2 * np.sqrt(s2)))
    return np.where(s2 > 0, k, np.where(cross == 0, 0.0, np.inf))


#: grid local maxima of |kappa| a curve's search zooms in on, the highest first, and how near
#: the grid's highest they must be: two peaks within a grid step's rounding of each other are
#: ranked by luck (a review: 0.6268 at t=0.707 zoomed, 0.6266 at t=0.098 not, whose true peak
#: is 0.6299). A smooth peak's grid value is within a fraction of a percent of its top; one
#: far above its grid values is a spike, which stands where the speed dips
PEAKS, NEAR_PEAK = 3, 0.9


def peak_places(k: np.ndarray, speed2: np.ndarray, degree: int
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Where on a grid (curves x parameters: ``k`` = |kappa|, ``speed2`` = squared speed) the
    curvature's maximum may be, as (curve, grid index, half-width in grid steps) triples, the
    windows a search zooms in on:

    * the grid's highest local maxima of |kappa| (:data:`PEAKS` a curve, those within
      :data:`NEAR_PEAK` of the highest), one step either side: the peak they stand for is
      between their neighbours;
    * its slowest points: the grid's local minima of the speed (ends included), the slowest
      first, two steps either side. kappa = cross / speed^3, so a sharp turn where the speed
      nearly vanishes is a spike narrower than the grid's step, or two spikes beside the dip
      (a review found one 1.5 steps from it): the grid's own peaks, elsewhere, were no guide
      (a degree-8 curve measured at 44.09 reaches 6.69e5). The speed is smooth, so the grid
      sees its dip even when it misses the spike. The squared speed of a degree-n curve has
      degree 2n - 2, so at most n - 1 dips inside; with the two ends, n + 1 are kept.

    A place is a window the zoom searches, not a proof: a peak of |kappa| that is neither near
    a grid peak nor near a dip -- one narrower than a grid step and away from every dip of the
    speed -- can still be missed."""
    n = k.shape[1]
    rows = np.arange(len(k))

    def extrema(v: np.ndarray, count: int) -> tuple[np.ndarray, np.ndarray]:
        """The grid's local minima of ``v`` (strictly below the point before: a plateau is
        none), the ``count`` lowest a curve: (curve, index)."""
        low = np.ones(v.shape, dtype=bool)
        low[:, 1:] &= v[:, 1:] < v[:, :-1]
        low[:, :-1] &= v[:, :-1] <= v[:, 1:]
        keep = min(count, n)
        ranked = np.argsort(np.where(low, v, np.inf), axis=1, kind="stable")[:, :keep]
        ok = np.take_along_axis(low, ranked, axis=1)
        return np.repeat(rows[:, None], keep, axis=1)[ok], ranked[ok]

    peak = np.argmax(k, axis=1)              # (a plateau's first point is a peak too)
    pc, pi = extrema(-k, PEAKS)
    other = (pi != peak[pc]) & (k[pc, pi] >= NEAR_PEAK * k[pc, peak[pc]])
    sc, si = extrema(speed2, degree + 1)
    return (np.concatenate([rows, pc[other], sc]), np.concatenate([peak, pi[other], si]),
            np.concatenate([np.ones(len(k) + int(other.sum())), np.full(len(sc), 2.0)]))


def convex_hull(points: ArrayLike) -> np.ndarray:
    """Convex hull of 2-D points by Andrew's monotone chain, shape ``(h, 2)``, counter-clockwise.

    Non-finite points and duplicates are ignored; collinear points on an edge are dropped, so a
    set of collinear points gives its two extreme points and a single point gives itself.
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    uniq = sorted({(float(x), float(y)) for x, y in pts})
    if len(uniq) <= 2:
        return np.array(uniq, dtype=float).reshape(-1, 2)

    def cross(o: tuple[float, float], a: tuple[float, float], b: tuple[float, float]) -> float:
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    def chain(seq: Iterable[tuple[float, float]]) -> list[tuple[float, float]]:
        out: list[tuple[float, float]] = []
        for p in seq:
            while len(out) >= 2 and cross(out[-2], out[-1], p) <= 0:
                out.pop()
            out.append(p)
        return out

    lower, upper = chain(uniq), chain(reversed(uniq))
    return np.array(lower[:-1] + upper[:-1], dtype=float)


def composite_c2(points: np.ndarray, degree: int = 5) -> Path:
    """A composite path of degree-``degree`` pieces with zero-curvature C2 joins (paper Sec. II).

    ``points`` are the via points P_0 .. P_m (start, interior joins, goal). Each piece k runs from
    P_k to P_(k+1). At an interior join J the pieces share a tangent direction d (the direction
    from P_(k-1) to P_(k+1)) and the two control points either side of J lie on the line through J
    along d, spaced so that first and second derivatives agree: first derivatives are
    ``degree * h * d`` on both sides and second derivatives are zero on both sides, so the join is
    C2 with zero curvature -- "a few adjacent points of the connected Bezier curves are on the
    same line". The spacing at a join is the shorter neighbouring chord over ``degree``, shared
    by both sides. ``degree`` must be >= 5 so the two ends' collinear triples do not overlap.
    """
    pts = np.asarray(points, dtype=float)
    m = len(pts) - 1
    if m < 1:
        raise ValueError("need at least two points")
    if degree < 5:
        raise ValueError("zero-curvature C2 joins need degree >= 5")
    if m == 1:
        return Path.single(np.linspace(pts[0], pts[1], degree + 1))
    tangents = np.zeros_like(pts)
    tangents[0] = pts[1] - pts[0]
    tangents[-1] = pts[-1] - pts[-2]
    tangents[1:-1] = pts[2:] - pts[:-2]
    norms = np.linalg.norm(tangents, axis=1, keepdims=True)
    norms[norms == 0] = 1.0
    tangents = tangents / norms
    chords = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    # one spacing per via point, shared by both pieces that meet there: equal first derivatives
    spacing = np.empty(m + 1)
    spacing[0], spacing[-1] = chords[0], chords[-1]
    spacing[1:-1] = np.minimum(chords[:-1], chords[1:])
    spacing /= degree
    segs = []
    for k in range(m):
        a, b = pts[k], pts[k + 1]
        ctrl = np.linspace(a, b, degree + 1)
        ctrl[1] = a + spacing[k] * tangents[k]
        ctrl[2] = a + 2 * spacing[k] * tangents[k]
        ctrl[-2] = b - spacing[k + 1] * tangents[k + 1]
        ctrl[-3] = b - 2 * spacing[k + 1] * tangents[k + 1]
        segs.append(ctrl)
    return Path(tuple(segs))
