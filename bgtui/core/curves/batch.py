"""Path measurements batched over all pieces of one degree: length, samples, max |curvature|.

A default plan on a big map is a composite of thousands of cubic pieces; measuring them one at a
time in Python took seconds. Here every piece of one degree is one array ``(K, n + 1, 2)`` and
each step is one vectorised evaluation over all of them. The methods of
:class:`~bgtui.core.curves.bezier.Path` call these.

* :func:`lengths` -- adaptive 16-point Gauss-Legendre per piece, cut at the speed's local minima
  (the same rule as :func:`bezier.arc_length`: bisect until an interval and its halves agree to
  ``rtol`` times the control polygon's length, intervals wider than 1/8 always split);
* :func:`sample` -- points about ``spacing`` apart in arc length with exact arc length, heading
  and signed curvature;
* :func:`max_abs_curvature` -- a grid, then zooming in on each piece's highest peaks and its
  slowest points (where a spike can hide between grid points); ``inf`` at a cusp or where two
  pieces meet at an angle.
"""

from __future__ import annotations

from math import comb

import numpy as np

from bgtui.core.curves import bezier


def groups(segments: tuple[np.ndarray, ...]) -> dict[int, tuple[np.ndarray, np.ndarray]]:
    """``{points per piece: (indices, stacked control points)}``."""
    by: dict[int, list[int]] = {}
    for k, seg in enumerate(segments):
        by.setdefault(len(seg), []).append(k)
    return {m: (np.array(ks), np.stack([segments[k] for k in ks])) for m, ks in by.items()}


def _eval(basis_deg: int, ctrl: np.ndarray, cid: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Points of curves ``ctrl[cid]`` (degree ``basis_deg``) at parameters t, shape (J, 2).

    Low degrees by Horner's rule on power-basis coefficients (far cheaper than powers of t and
    stable on [0, 1] for these degrees), higher ones in the Bernstein basis.
    """
    if basis_deg <= 4:
        coef = _power(ctrl)[cid]                           # (J, deg + 1, 2), lowest first
        out = coef[:, basis_deg].copy()
        tt = t[:, None]
        for i in range(basis_deg - 1, -1, -1):
            out *= tt
            out += coef[:, i]
        return out
    b = bezier.bernstein(basis_deg, t)                     # (J, deg + 1)
    return (b[:, None, :] @ ctrl[cid])[:, 0]


def _power(ctrl: np.ndarray) -> np.ndarray:
    """Power-basis coefficients (K, n + 1, 2), lowest degree first, of Bezier curves (K, n+1, 2)."""
    n = ctrl.shape[1] - 1
    m = np.zeros((n + 1, n + 1))
    for i in range(n + 1):
        for j in range(i, n + 1):
            m[j, i] = comb(n, j) * comb(j, i) * (-1) ** (j - i)
    return m @ ctrl


def _kinks_cubic(ctrl: np.ndarray) -> list[np.ndarray]:
    """Per cubic, the parameters in (0, 1) where the squared speed has a critical point."""
    h = 3.0 * np.diff(ctrl, axis=1)                        # hodograph, quadratic Bezier
    a = h[:, 0] - 2 * h[:, 1] + h[:, 2]                    # P'(t) = a t^2 + b t + c
    b = 2 * (h[:, 1] - h[:, 0])
    c = h[:, 0]
    # d/dt |P'|^2 / 2 = (a.a) 2t^3 + 3 (a.b) t^2 + (b.b + 2 a.c) t + b.c
    coef = np.stack([2 * np.einsum("kd,kd->k", a, a), 3 * np.einsum("kd,kd->k", a, b),
                     np.einsum("kd,kd->k", b, b) + 2 * np.einsum("kd,kd->k", a, c),
                     np.einsum("kd,kd->k", b, c)], axis=1)
    scale = np.abs(coef).max(axis=1)
    lead = np.abs(coef[:, 0]) > 1e-9 * np.where(scale > 0, scale, 1.0)
    roots = np.full((len(ctrl), 3), np.nan, dtype=complex)
    if lead.any():                       # true cubics: companion-matrix eigenvalues, batched
        c = coef[lead] / coef[lead, :1]
        comp = np.zeros((len(c), 3, 3))
        comp[:, 0, :] = -c[:, 1:]
        comp[:, 1, 0] = comp[:, 2, 1] = 1.0
        roots[lead] = np.linalg.eigvals(comp)
    # lower degree (straight-ish pieces, where a ~ 0): the quadratic formula, then linear
    quad = ~lead & (np.abs(coef[:, 1]) > 1e-13 * np.where(scale > 0, scale, 1.0))
    if quad.any():
        qa, qb, qc = coef[quad, 1], coef[quad, 2], coef[quad, 3]
        disc = np.sqrt((qb * qb - 4 * qa * qc).astype(complex))
        roots[quad, 0] = (-qb + disc) / (2 * qa)
        roots[quad, 1] = (-qb - disc) / (2 * qa)
    lin = ~lead & ~quad & (np.abs(coef[:, 2]) > 1e-13 * np.where(scale > 0, scale, 1.0))
    if lin.any():
        roots[lin, 0] = -coef[lin, 3] / coef[lin, 2]
    ok = (np.abs(roots.imag) < 1e-7) & (roots.real > 0) & (roots.real < 1)
    return [np.sort(roots[k].real[ok[k]]) for k in range(len(ctrl))]


def _gl(hodo: np.ndarray, cid: np.ndarray, lo: np.ndarray, hi: np.ndarray,
        power: np.ndarray | None = None) -> np.ndarray:
    """16-point Gauss-Legendre integrals of the speed of curves ``cid`` over [lo, hi].

    ``power`` (the hodographs' power-basis coefficients, :func:`_power`) lets a caller that
    integrates the same curves many times convert them once; the coefficients are gathered
    per interval, not per node, and evaluated by Horner's rule on all 16 nodes at once."""
    x, w = bezier._GL_X, bezier._GL_W
    t = lo[:, None] + (hi - lo)[:, None] * x[None, :]              # (J, 16)
    deg = hodo.shape[1] - 1
    if deg > 4:
        v = _eval(deg, hodo, np.repeat(cid, len(x)), t.ravel()).reshape(len(lo), len(x), 2)
    else:
        c = (_power(hodo) if power is None else power)[cid]         # (J, deg + 1, 2)
        v = np.broadcast_to(c[:, None, deg], (len(lo), len(x), 2)).copy()
        tt = t[..., None]
        for i in range(deg - 1, -1, -1):
            v *= tt
            v += c[:, None, i]
    sp = np.hypot(v[..., 0], v[..., 1])
    return (sp @ w) * (hi - lo)


def lengths(segments: tuple[np.ndarray, ...], rtol: float = 1e-10) -> np.ndarray:
    """Arc length of every piece, shape (len(segments),)."""
    out = np.zeros(len(segments))
    for m, (idx, ctrl) in groups(segments).items():
        if m == 2:
            d = ctrl[:, 1] - ctrl[:, 0]
            out[idx] = np.hypot(d[:, 0], d[:, 1])
        elif m > 2:
            cid = np.arange(len(ctrl))
            out[idx] = integrals(ctrl, cid, np.zeros(len(ctrl)), np.ones(len(ctrl)), rtol)
    return out


def integrals(ctrl: np.ndarray, cid: np.ndarray, lo: np.ndarray, hi: np.ndarray,
              rtol: float = 1e-10) -> np.ndarray:
    """Arc length of curve ``ctrl[cid[j]]`` (K curves of one degree >= 2) over ``[lo[j], hi[j]]``.

    Each interval is first cut at its curve's speed minima inside it, then bisected until an
    interval and its halves agree to ``rtol`` times the control polygon's length per unit of
    parameter (intervals wider than 1/8 always split), all intervals of a level evaluated at
    once.
    """
    m = ctrl.shape[1]
    hodo = (m - 1) * np.diff(ctrl, axis=1)
    kinks = (_kinks_cubic(ctrl) if m == 4 else [np.array(bezier._speed_kinks(c)) for c in ctrl])
    width = max((len(k) for k in kinks), default=0)
    own, lo, hi = np.arange(len(cid)), lo.astype(float), hi.astype(float)
    total_n = len(cid)
    if width:
        pad = np.full((len(kinks), width), np.nan)
        for k, kk in enumerate(kinks):
            pad[k, : len(kk)] = kk
        kk = pad[cid]
        cut = ((kk > lo[:, None]) & (kk < hi[:, None])).any(axis=1)
        if cut.any():                     # the few intervals a speed minimum falls inside
            o_l, c_l, lo_l, hi_l = [own[~cut]], [cid[~cut]], [lo[~cut]], [hi[~cut]]
            for j in np.flatnonzero(cut).tolist():
                inner = kk[j][(kk[j] > lo[j]) & (kk[j] < hi[j])]
                edges = np.concatenate([[lo[j]], np.sort(inner), [hi[j]]])
                o_l.append(np.full(len(edges) - 1, j))
                c_l.append(np.full(len(edges) - 1, cid[j]))
                lo_l.append(edges[:-1])
                hi_l.append(edges[1:])
            own, cid, lo, hi = (np.concatenate(v) for v in (o_l, c_l, lo_l, hi_l))
    chord = np.abs(np.diff(ctrl, axis=1)).sum(axis=(1, 2))
    tol = np.maximum(rtol * np.where(chord > 0, chord, 1.0), 1e-13)
    power = _power(hodo) if m - 2 <= 4 else None
    whole = _gl(hodo, cid, lo, hi, power)
    total = np.zeros(total_n)
    for _ in range(41):
        mid = 0.5 * (lo + hi)
        halves = _gl(hodo, np.concatenate([cid, cid]), np.concatenate([lo, mid]),
                     np.concatenate([mid, hi]), power)
        left, right = halves[: len(lo)], halves[len(lo):]
        both = left + right
        done = (hi - lo <= 0.125) & (np.abs(both - whole) <= tol[cid] * (hi - lo))
        np.add.at(total, own[done], both[done])
        todo = ~done
        if not todo.any():
            break
        own, cid, lo, mid, hi = own[todo], cid[todo], lo[todo], mid[todo], hi[todo]
        left, right = left[todo], right[todo]
        own, cid = np.concatenate([own, own]), np.concatenate([cid, cid])
        lo, hi = np.concatenate([lo, mid]), np.concatenate([mid, hi])
        whole = np.concatenate([left, right])
    else:
        np.add.at(total, own, whole)
    return total


def sample(segments: tuple[np.ndarray, ...], spacing: float, min_per_segment: int = 8,
           seg_len: np.ndarray | None = None,
           corners: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """Samples along the path about ``spacing`` apart: s, x, y, heading, curvature.

    ``corners``: pieces whose end is a corner (:meth:`Path.corners`); the curvature of the
    sample there is inf (a polyline's was 0, the curvature of the piece before it).

    Each piece gets ``max(min_per_segment, ceil(length / spacing) + 1)`` parameters nearly
    equally spaced in arc length (inverting a dense trapezoid estimate), the first one of every
    piece after the first dropped (it is the previous piece's last). ``s`` is exact arc length
    (Gauss-Legendre between consecutive samples); curvature is 0 on straight pieces.
    """
    if seg_len is None:                    # a caller that has the lengths passes them
        seg_len = lengths(segments)
    offsets = np.concatenate([[0.0], np.cumsum(seg_len)])
    counts = np.maximum(min_per_segment, np.ceil(seg_len / spacing).astype(np.int64) + 1)
    per_piece: list[dict[str, np.ndarray] | None] = [None] * len(segments)
    for m, (idx, ctrl) in groups(segments).items():
        cnt = counts[idx]
        dense_n = int(max(64, 8 * int(cnt.max())))
        grid = np.linspace(0.0, 1.0, dense_n)
        if m >= 2:
            hodo = (m - 1) * np.diff(ctrl, axis=1)
            v = bezier.bernstein(m - 2, grid) @ hodo
            sp = np.hypot(v[..., 0], v[..., 1])
        else:
            sp = np.zeros((len(idx), dense_n))
        cum = np.concatenate([np.zeros((len(idx), 1)),
                              np.cumsum(0.5 * (sp[:, 1:] + sp[:, :-1]) * np.diff(grid), axis=1)],
                             axis=1)
        for j, k in enumerate(idx.tolist()):
            n = int(cnt[j])
            if cum[j, -1] > 0:
                t = np.interp(np.linspace(0.0, cum[j, -1], n), cum[j], grid)
                t[0], t[-1] = 0.0, 1.0
            else:
                t = np.linspace(0.0, 1.0, n)
            per_piece[k] = {"t": t}
        # evaluate all of this group's samples at once
        cid = np.concatenate([np.full(int(c), j) for j, c in enumerate(cnt)])
        t_all = np.concatenate([per_piece[k]["t"] for k in idx.tolist()])
        pts = _eval(m - 1, ctrl, cid, t_all)
        ends = t_all == 1.0                       # the end points exactly, not Horner's sums
        pts[ends] = ctrl[cid[ends], -1]
        pts[t_all == 0.0] = ctrl[cid[t_all == 0.0], 0]
        if m >= 2:
            d1 = _eval(m - 2, (m - 1) * np.diff(ctrl, axis=1), cid, t_all)
        else:
            d1 = np.zeros_like(pts)
        if m >= 3:
            h2 = (m - 1) * (m - 2) * np.diff(ctrl, n=2, axis=1)
            d2 = _eval(m - 3, h2, cid, t_all)
            cross = d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]
            s2 = d1[:, 0] ** 2 + d1[:, 1] ** 2
            with np.errstate(divide="ignore", invalid="ignore"):
                kap = np.where(s2 > 0, cross / (s2 * np.sqrt(s2)), np.inf)
        else:
            kap = np.zeros(len(t_all))
        # arc length between consecutive samples of a piece, adaptively (exact to rounding)
        first = np.r_[True, cid[1:] != cid[:-1]]
        lo_t = np.where(first, t_all, np.r_[0.0, t_all[:-1]])
        if m == 2:
            d = ctrl[cid, 1] - ctrl[cid, 0]
            steps = np.hypot(d[:, 0], d[:, 1]) * (t_all - lo_t)
        elif m > 2:
            steps = integrals(ctrl, cid, lo_t, t_all)
        else:
            steps = np.zeros(len(t_all))
        steps[first] = 0.0
        bounds = np.r_[0, np.cumsum(cnt)]
        for j, k in enumerate(idx.tolist()):
            a, b = bounds[j], bounds[j + 1]
            per_piece[k].update(x=pts[a:b, 0], y=pts[a:b, 1],
                                heading=np.arctan2(d1[a:b, 1], d1[a:b, 0]), curvature=kap[a:b],
                                s=offsets[k] + np.cumsum(steps[a:b]))
    out: dict[str, list[np.ndarray]] = {key: [] for key in ("s", "x", "y", "heading", "curvature")}
    ends, count = [], 0
    for k, piece in enumerate(per_piece):
        cut = slice(1, None) if k > 0 else slice(None)
        for key in out:
            out[key].append(piece[key][cut])
        count += len(out["s"][-1])
        ends.append(count - 1)                      # the piece's last sample
    result = {key: np.concatenate(v) for key, v in out.items()}
    if corners is not None and len(corners):
        result["curvature"][np.asarray(ends)[np.asarray(corners, dtype=np.int64)]] = np.inf
    return result


def max_abs_curvature(segments: tuple[np.ndarray, ...], grid: int = 257,
                      rounds: int = 6) -> np.ndarray:
    """max |kappa| of every piece (0 for straight pieces; inf at a cusp on the grid, or where
    the piece turns back between two grid points: :func:`bezier.turns_back`): a grid, then
    zooming in on each place a peak can be (:func:`bezier.peak_places`), as
    :func:`bezier.max_abs_curvature` does for one curve."""
    out = np.zeros(len(segments))
    t = np.linspace(0.0, 1.0, grid)
    for m, (idx, ctrl) in groups(segments).items():
        if m < 3:
            continue
        k = np.abs(bezier.curvature(ctrl, t))              # (K, grid)
        finite = np.isfinite(k).all(axis=1) & ~bezier.turns_back(ctrl, t)
        h1 = (m - 1) * np.diff(ctrl, axis=1)
        h2 = (m - 2) * np.diff(h1, axis=1)
        v = bezier.bernstein(m - 2, t) @ h1                 # (K, grid, 2)
        piece, i, width = bezier.peak_places(np.where(np.isfinite(k), k, -1.0),
                                             v[..., 0] ** 2 + v[..., 1] ** 2, m - 1)
        best = k[piece, i]
        t0 = t[i]
        h = width / (grid - 1)
        rows = np.repeat(piece, 33)
        at = np.arange(len(piece))
        for _ in range(rounds):
            tt = np.clip(t0[:, None] + h[:, None] * np.linspace(-1.0, 1.0, 33)[None, :], 0, 1)
            # Horner's rule (low degrees), not Bernstein powers: t**i was most of the cost
            d1 = _eval(m - 2, h1, rows, tt.ravel()).reshape(len(piece), 33, 2)
            d2 = _eval(m - 3, h2, rows, tt.ravel()).reshape(len(piece), 33, 2)
            kk = bezier.zoomed_curvature(d1, d2)
            j = np.argmax(kk, axis=1)
            val = kk[at, j]
            better = val > best
            best = np.where(better, val, best)
            t0 = np.where(better, tt[at, j], t0)
            h = h / 16.0
        peak = k.max(axis=1, initial=0.0, where=np.isfinite(k))
        np.maximum.at(peak, piece, best)
        out[idx] = np.where(finite, peak, np.inf)
    return out
