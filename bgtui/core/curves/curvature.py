"""Certified curvature bounds for Bezier paths.

For a piece of degree n, ``kappa = (P' x P'') / |P'|^3`` (eq. 5). Both the cross product
``c(t) = x' y'' - y' x''`` (degree 2n - 3) and the squared speed ``s(t) = x'^2 + y'^2``
(degree 2n - 2) are polynomials, written exactly in Bernstein form with the product rule

    (f g)_k = sum_(i + j = k) C(m, i) C(n, j) / C(m + n, k) f_i g_j .

On a parameter interval a Bernstein polynomial lies between its smallest and largest
coefficient, so ``|kappa| <= max|c_k| / (min s_k)^(3/2)`` whenever ``min s_k > 0``. Intervals
whose bound is above the limit are halved (de Casteljau on the coefficients) until the bound
proves the limit, or the exact value at a parameter exceeds it (a proven violation), or a depth
limit is hit (undecided, reported as not proven). ``ok=True`` is therefore a proof, up to
floating-point rounding of the coefficients, for which a relative slack of 1e-9 is allowed.

Each piece is bounded in its own frame: moved to start at the origin and scaled to a largest
coordinate of 1 (the bound is divided by the scale), so coordinates of 1e155 cannot overflow the
squared speed into a bound of 0, nor 1e-200 underflow it. A squared speed whose coefficients
fall to rounding level (1e-12 of the piece's largest) may be zero there: a piece that stops and
reverses along a straight line has a cross product of exactly 0, and ``0 / tiny`` proved a
bound of 0 for a turn on the spot; such an interval is never settled by its bound.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from math import comb

import numpy as np

from bgtui.core.curves.bezier import Path


@dataclass(frozen=True)
class CurvatureCertificate:
    ok: bool  # proven |kappa| <= limit on the whole path
    bound: float  # the largest proven upper bound (or the violating value) found
    reason: str
    segment: int | None = None  # where it fails


def _product(f: np.ndarray, g: np.ndarray) -> np.ndarray:
    m, n = len(f) - 1, len(g) - 1
    out = np.zeros(m + n + 1)
    for i in range(m + 1):
        for j in range(n + 1):
            out[i + j] += comb(m, i) * comb(n, j) / comb(m + n, i + j) * f[i] * g[j]
    return out


def bernstein_parts(ctrl: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Bernstein coefficients of the cross product c(t) and squared speed s(t) of one curve."""
    n = len(ctrl) - 1
    h = n * np.diff(ctrl, axis=0)  # P', degree n - 1
    e = (n - 1) * np.diff(h, axis=0)  # P'', degree n - 2
    cross = _product(h[:, 0], e[:, 1]) - _product(h[:, 1], e[:, 0])
    s2 = _product(h[:, 0], h[:, 0]) + _product(h[:, 1], h[:, 1])
    return cross, s2


@lru_cache(maxsize=16)
def _product_tensor(m: int, n: int) -> np.ndarray:
    """T with ``(f g)_k = sum_ij T[k, i, j] f_i g_j`` for Bernstein degrees m and n."""
    t = np.zeros((m + n + 1, m + 1, n + 1))
    for i in range(m + 1):
        for j in range(n + 1):
            t[i + j, i, j] = comb(m, i) * comb(n, j) / comb(m + n, i + j)
    return t


def _parts_batch(ctrl: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`bernstein_parts` for K curves of one degree at once: (K, 2n-2), (K, 2n-1)."""
    n = ctrl.shape[1] - 1
    h = n * np.diff(ctrl, axis=1)
    e = (n - 1) * np.diff(h, axis=1)
    th, tt = _product_tensor(n - 1, n - 2), _product_tensor(n - 1, n - 1)
    cross = (np.einsum("kij,pi,pj->pk", th, h[..., 0], e[..., 1])
             - np.einsum("kij,pi,pj->pk", th, h[..., 1], e[..., 0]))
    s2 = (np.einsum("kij,pi,pj->pk", tt, h[..., 0], h[..., 0])
          + np.einsum("kij,pi,pj->pk", tt, h[..., 1], h[..., 1]))
    return cross, s2


def _halves(coef: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """de Casteljau at 1/2 on rows of Bernstein coefficients."""
    left, right = [coef[:, 0]], [coef[:, -1]]
    cur = coef
    while cur.shape[1] > 1:
        cur = 0.5 * (cur[:, :-1] + cur[:, 1:])
        left.append(cur[:, 0])
        right.append(cur[:, -1])
    return np.stack(left, axis=1), np.stack(right[::-1], axis=1)


def _curvature_at(ctrl: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Signed curvature of curves ``ctrl`` (K, n + 1, 2) each at its own parameter ``t[k]``."""
    n = ctrl.shape[1] - 1
    h1 = n * np.diff(ctrl, axis=1)
    h2 = (n - 1) * np.diff(h1, axis=1)
    b1 = np.stack([comb(n - 1, i) * t**i * (1 - t) ** (n - 1 - i) for i in range(n)], axis=1)
    b2 = np.stack([comb(n - 2, i) * t**i * (1 - t) ** (n - 2 - i) for i in range(n - 1)], axis=1)
    d1 = np.einsum("ki,kid->kd", b1, h1)
    d2 = np.einsum("ki,kid->kd", b2, h2)
    cross = d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]
    s2 = d1[:, 0] ** 2 + d1[:, 1] ** 2
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(s2 > 0, cross / s2**1.5, np.inf)


#: the reason when the limit is infinite (``--max-curvature 1e308`` on 10-unit cells): nothing
#: to prove, and "|curvature| <= inf proven" said nothing
NO_FINITE_LIMIT = "no finite curvature limit in cell units: any smooth curve keeps it"


def certify_curvature(path: Path, limit: float, max_depth: int = 30,
                      unit: float = 1.0, first: int = 0) -> CurvatureCertificate:
    """Prove ``|kappa| <= limit`` on the whole path, or find where it fails.

    All pieces of one degree are bounded together; only the undecided intervals are halved.
    A join where the tangent direction changes (a polyline corner) has unbounded curvature.
    Curvatures in the reasons and ``bound`` are divided by ``unit`` (map units for a path in
    cells).
    """
    if not limit >= 0.0:
        raise ValueError(f"a curvature limit must be a number >= 0, got {limit!r}")
    finite = np.isfinite(path.control_points()).all(axis=1)   # (straight pieces too: no
    if not finite.all():                                         # corner test sees through NaN)
        at = np.cumsum([0] + [len(seg) - 1 for seg in path.segments])
        k = max(int(np.searchsorted(at, int(np.flatnonzero(~finite)[0]), side="left")) - 1, 0)
        k = min(k, len(path.segments) - 1)
        return CurvatureCertificate(False, float("inf"), f"segment {k + first} has a "
                                    f"non-finite control point", k + first)
    corner = path.first_corner()
    if corner is not None:
        k, angle = corner
        return CurvatureCertificate(False, float("inf"),
                                    f"the path turns {angle:.3g} degrees on the spot at the end "
                                    f"of segment {k + first}: unbounded curvature", k + first)
    if limit == float("inf"):      # a limit beyond floating point in cell units
        return CurvatureCertificate(True, float("inf"), NO_FINITE_LIMIT)
    worst = 0.0
    slack = 1.0 + 1e-9
    by_degree: dict[int, list[int]] = {}
    for k, seg in enumerate(path.segments):
        if len(seg) >= 3:
            by_degree.setdefault(len(seg), []).append(k)
    for _, ks in sorted(by_degree.items()):
        raw = np.stack([path.segments[k] for k in ks])     # (finite: checked above)
        # each piece in its own frame: from its first point, scaled to a largest coordinate
        # of 1 (curvature scales by 1 / scale; see the module docstring). Scaled, moved, and
        # scaled again, by two factors, so that points of +-1e308 cannot overflow either
        s0 = np.abs(raw).max(axis=(1, 2))
        s0 = np.where(s0 > 0, s0, 1.0)
        rel = raw / s0[:, None, None]
        rel = rel - rel[:, :1]
        s1 = np.abs(rel).max(axis=(1, 2))
        s1 = np.where(s1 > 0, s1, 1.0)            # (a piece that is one point: speed 0, inf)
        ctrl = rel / s1[:, None, None]

        def unscaled(v: np.ndarray, at: np.ndarray) -> np.ndarray:
            return v / s1[at] / s0[at]            # (two divisions: the product may overflow)
        c, s = _parts_batch(ctrl)
        s_floor = 1e-12 * np.abs(s).max(axis=1)   # rounding level of each piece's speed^2
        # the velocity along each piece's main direction: where the cross product is exactly
        # 0 (a straight piece) and this keeps one sign, the piece runs on without turning
        # back, though it may nearly stop (then its speed^2 is below s_floor)
        hodo = (ctrl.shape[1] - 1) * np.diff(ctrl, axis=1)
        main = hodo[np.arange(len(hodo)), np.argmax(np.abs(hodo).max(axis=2), axis=1)]
        along = np.einsum("kid,kd->ki", hodo, main)
        seg = np.array(ks) + first               # segments are named as in the whole path
        pos = np.arange(len(ks))                  # row of each open interval's piece in ctrl
        lo = np.zeros(len(ks))
        hi = np.ones(len(ks))
        for depth in range(max_depth + 1):
            smin = s.min(axis=1)
            cmax = np.abs(c).max(axis=1)
            # (strictly: a velocity rounded to exactly 0 where a halving cut a turn back in two
            # would count for both signs)
            runs_on = (cmax == 0) & ((along.min(axis=1) > 0) | (along.max(axis=1) < 0))
            with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
                bound = unscaled(np.where(smin > s_floor[pos],
                                          cmax / np.maximum(smin, 1e-300) ** 1.5, np.inf), pos)
            bound[runs_on] = 0.0
            done = bound <= limit * slack
            if done.any():
                worst = max(worst, float(bound[done].max()))
            open_ = np.flatnonzero(~done)
            if not open_.size:
                break
            c, s, seg, lo, hi = c[open_], s[open_], seg[open_], lo[open_], hi[open_]
            pos, along = pos[open_], along[open_]
            mid = 0.5 * (lo + hi)
            with np.errstate(over="ignore"):
                kmid = unscaled(np.abs(_curvature_at(ctrl[pos], mid)), pos)
            bad = np.flatnonzero(kmid > limit * slack)
            if bad.size:
                i = int(bad[np.argmax(kmid[bad])])
                return CurvatureCertificate(False, float(kmid[i]) / unit,
                                            f"segment {int(seg[i])} curvature "
                                            f"{kmid[i] / unit:.6g} exceeds {limit / unit:.6g} "
                                            f"at t={mid[i]:.6f}", int(seg[i]))
            if depth == max_depth:
                return CurvatureCertificate(False, float("inf"),
                                            f"segment {int(seg[0])}: curvature bound undecided "
                                            f"near t={mid[0]:.6f}: treated as exceeding",
                                            int(seg[0]))
            cl, cr = _halves(c)
            sl, sr = _halves(s)
            al, ar = _halves(along)
            c, s = np.concatenate([cl, cr]), np.concatenate([sl, sr])
            along = np.concatenate([al, ar])
            seg = np.concatenate([seg, seg])
            pos = np.concatenate([pos, pos])
            lo, hi = np.concatenate([lo, mid]), np.concatenate([mid, hi])
    return CurvatureCertificate(True, worst / unit, f"|curvature| <= {worst / unit:.6g} proven")
