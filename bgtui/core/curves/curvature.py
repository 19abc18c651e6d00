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
"""

from __future__ import annotations

from dataclasses import dataclass
from math import comb

import numpy as np

from bgtui.core.curves.bezier import Path, curvature, split


@dataclass(frozen=True)
class CurvatureCertificate:
    ok: bool  # proven |kappa| <= limit on the whole path
    bound: float  # the largest proven upper bound (or the violating value) found
    reason: str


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


def certify_curvature(path: Path, limit: float, max_depth: int = 30) -> CurvatureCertificate:
    worst = 0.0
    slack = 1.0 + 1e-9
    for k, seg in enumerate(path.segments):
        if len(seg) < 3:
            continue
        cross, s2 = bernstein_parts(seg)
        stack = [(cross[:, None], s2[:, None], 0.0, 1.0, 0)]
        while stack:
            c, s, a, b, depth = stack.pop()
            smin = float(s.min())
            if smin > 0:
                bound = float(np.abs(c).max()) / smin**1.5
                if bound <= limit * slack:
                    worst = max(worst, bound)
                    continue
            mid = 0.5 * (a + b)
            kmid = abs(float(curvature(seg, np.array([mid]))[0]))
            if kmid > limit * slack:
                return CurvatureCertificate(False, kmid,
                                            f"segment {k} curvature {kmid:.6g} exceeds "
                                            f"{limit:.6g} at t={mid:.6f}")
            if depth >= max_depth:
                return CurvatureCertificate(False, float("inf"),
                                            f"segment {k}: curvature bound undecided near "
                                            f"t={mid:.6f}: treated as exceeding")
            cl, cr = split(c)
            sl, sr = split(s)
            stack.append((cl, sl, a, mid, depth + 1))
            stack.append((cr, sr, mid, b, depth + 1))
    return CurvatureCertificate(True, worst, f"|curvature| <= {worst:.6g} proven")
