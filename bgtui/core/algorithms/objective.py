"""The default planner's objective: length plus hinge penalties on clearance and curvature.

For control points ``Q`` of a clamped cubic B-spline (cell units) the objective is

    length(Q) + w * sum_i max(0, T - d(p_i))^2 + w_k * sum_j max(0, |kappa_j| - K)^2

with ``d`` the signed distance to the obstacles (:class:`~bgtui.core.geometry.obstacles.
LocalDistance`) at constraint samples ``p_i``, ``T`` the clearance plus a margin and ``K`` the
curvature limit. Every term is a constant matrix times ``Q`` (per piece, from its four control
points), so value and gradient are exact and cheap; :func:`lbfgs` minimises it.
"""

from __future__ import annotations

import copy
import math
import time
from collections.abc import Generator
from typing import Callable

import numpy as np

from bgtui.core.curves import bezier, spline
from bgtui.core.geometry.nearby import LocalDistance
from bgtui.core.steps import finish

#: Gauss-Legendre nodes per piece for the length: the pieces are short and smooth, and the
#: reported length is computed adaptively on the final curve anyway
GL_NODES = 8
#: constraint samples close to their limit enter the Gauss-Newton Hessian as if they had
#: reached it, so that a step which would push them over is modelled rather than found by
#: trying: curvature above this share of its limit, distance within this of the clearance
NEAR_LIMIT = 0.7
NEAR_CLEARANCE = 0.05
#: constraint samples a step of :meth:`Objective.value_steps` or
#: :meth:`Objective.value_grad_hess_steps` evaluates, at most (whole pieces, at least one): on
#: a 128x128 maze at ``--samples 32`` one evaluation with its Hessian took 0.2-1.3 s (2,231
#: pieces of 64 samples; 355 of 192 in a repair), which escape and Ctrl+C waited for
CHUNK_SAMPLES = 8192


class Objective:
    """Length plus ``weight * (clearance + curvature violations)`` of a B-spline, with gradient.

    Only the pieces listed in ``pieces`` are evaluated (default: all), so a polish that moves a
    few control points pays for the pieces they bend, not for the whole path; the rest of the
    length is a constant. ``threshold`` (required distance: clearance plus margin) and ``kmax``
    may be per piece. Length is 8-point Gauss-Legendre per piece (to ~1e-9 for the short, smooth
    cubic pieces, away from cusps); constraints hold at ``per_piece`` samples.
    """

    def __init__(self, n_ctrl: int, clear: LocalDistance, threshold: float | np.ndarray,
                 kmax: float | np.ndarray | None, per_piece: int,
                 pieces: np.ndarray | None = None) -> None:
        self.n_ctrl = n_ctrl
        self.clear = clear
        total = n_ctrl - 3
        self.pieces = np.arange(total) if pieces is None else np.asarray(pieces, dtype=np.int64)
        k = len(self.pieces)
        self.per_piece = per_piece
        self.threshold = np.broadcast_to(np.asarray(threshold, dtype=float), (total,))[
            self.pieces].repeat(per_piece)
        if kmax is None:
            self.kmax = None
            self.kvec = None
        else:
            kv = np.broadcast_to(np.asarray(kmax, dtype=float), (total,))[self.pieces]
            self.kmax = float(kv.min())
            self.kvec = kv.repeat(per_piece)
        gl_x, gl_w = np.polynomial.legendre.leggauss(GL_NODES)
        u_len = (gl_x + 1.0) / 2.0
        u_con = np.linspace(0.0, 1.0, per_piece)
        blocks = [bezier.derivative_basis(3, u_len), bezier.bernstein(3, u_con)]
        if kmax is not None:
            blocks += [bezier.derivative_basis(3, u_con),
                       bezier.bernstein(1, u_con) @ spline.SECOND_DIFF]
        basis = np.vstack(blocks)  # (S, 4): one piece's samples from its Bezier points
        # per piece, samples from the four B-spline control points it depends on
        self.w = basis[None] @ spline.local_extraction(n_ctrl)[self.pieces]  # (K, S, 4)
        self.wt = np.ascontiguousarray(self.w.transpose(0, 2, 1))
        self.idx = self.pieces[:, None] + np.arange(4)[None, :]
        self._group()
        # pieces k0 .. k0 + K - 1 (the usual case): the gradient is gathered by slices
        self.first = (int(self.pieces[0]) if k and np.array_equal(
            self.pieces, np.arange(self.pieces[0], self.pieces[0] + k)) else None)
        self.wl = np.tile(gl_w / 2.0, k)
        self.nl, self.nc = GL_NODES, per_piece
        self._chunks: list[Objective] | None = None

    def chunks(self) -> list["Objective"]:
        """This objective cut into consecutive runs of its pieces with at most
        :data:`CHUNK_SAMPLES` constraint samples each (views of its arrays, nothing copied):
        their values, gradients and piece Hessians add up to this one's."""
        if self._chunks is None:
            k = len(self.pieces)
            run = max(1, CHUNK_SAMPLES // self.nc)
            self._chunks = ([self] if k <= run else
                            [self._view(lo, min(lo + run, k)) for lo in range(0, k, run)])
        return self._chunks

    def _view(self, lo: int, hi: int) -> "Objective":
        part = copy.copy(self)
        nl, nc = self.nl, self.nc
        part.pieces = self.pieces[lo:hi]
        part.w, part.wt, part.idx = self.w[lo:hi], self.wt[lo:hi], self.idx[lo:hi]
        part._group()
        part.threshold = self.threshold[lo * nc : hi * nc]
        if self.kvec is not None:
            part.kvec = self.kvec[lo * nc : hi * nc]
        part.wl = self.wl[lo * nl : hi * nl]
        part.first = None if self.first is None else self.first + lo
        part._chunks = [part]
        return part

    def value_steps(self, q: np.ndarray, weight: float, kweight: float
                    ) -> Generator[None, None, float]:
        """:meth:`value` a chunk at a time (see :meth:`chunks`), yielding between chunks."""
        parts = self.chunks()
        if len(parts) == 1:
            return self.value(q, weight, kweight)
        total = []
        for part in parts:
            total.append(part.piece_values(q, weight, kweight))
            yield
        return float(np.concatenate(total).sum())

    def value_grad_hess_steps(self, q: np.ndarray, weight: float, kweight: float
                              ) -> Generator[None, None, tuple[float, np.ndarray, np.ndarray]]:
        """:meth:`value_grad_hess` a chunk at a time, yielding between chunks."""
        parts = self.chunks()
        if len(parts) == 1:
            return self.value_grad_hess(q, weight, kweight)
        f, g, hs = 0.0, np.zeros((self.n_ctrl, 2)), []
        for part in parts:
            fi, gi, hi = part.value_grad_hess(q, weight, kweight)
            f += fi
            g += gi
            hs.append(hi)
            yield
        return f, g, np.concatenate(hs)

    def _group(self) -> None:
        """The pieces cut into runs that share a basis (S, 4): a uniform spline has one run for
        all pieces but the two at either end. The samples and the gradient are then products
        of a run's pieces with its basis (one per coordinate), where ``w @ q`` was a product of
        (S, 4) by (4, 2) per piece: five to seven times faster on 2,660 pieces."""
        k, rows = self.w.shape[:2]
        same = np.flatnonzero((self.w[1:] != self.w[:-1]).any(axis=(1, 2))) + 1
        edges = np.concatenate([[0], same, [k]]) if k else np.zeros(1, dtype=np.int64)
        runs = [(int(a), int(b)) for a, b in zip(edges[:-1], edges[1:])]
        # so that the samples, gradients and plans are bit for bit what the per-piece products
        # gave: a lone piece keeps its own product (numpy makes a (1, 4) by (4, S) one a
        # matrix-vector product, which rounds otherwise); and the gradient's sums over S are
        # taken in blocks of an even number of pieces, small enough for one thread, with an
        # odd run's last piece alone (OpenBLAS gives an odd last row of (K, S) by (S, 4) to an
        # edge kernel, and splits a big product between threads into blocks that may be odd)
        block = max(2, (1 << 16) // max(rows, 1) // 2 * 2)
        self._runs, self._even, lone, odd = [], [], [], []
        for a, b in runs:
            if b - a == 1:
                lone.append(a)
                continue
            basis = np.ascontiguousarray(self.w[a])
            self._runs.append((basis, slice(a, b)))
            even = a + (b - a) // 2 * 2
            self._even += [(basis, slice(lo, min(lo + block, even)))
                           for lo in range(a, even, block)]
            odd += [b - 1] if even < b else []
        self._lone = np.array(lone, dtype=np.int64)
        self._odd = np.array(sorted(lone + odd), dtype=np.int64)

    def _samples(self, qs: np.ndarray) -> np.ndarray:
        """``self.w @ qs[:, self.idx]``: every piece's samples (B, K, S, 2) of the polygons
        ``qs`` (B, N, 2), a run of pieces and a coordinate at a time."""
        qk = np.take(qs, self.idx, axis=1)                             # (B, K, 4, 2)
        qd = np.ascontiguousarray(np.moveaxis(qk, -1, 0))
        if len(self._runs) == 1 and not len(self._lone):
            return np.moveaxis(qd @ self._runs[0][0].T, 0, -1)
        y = np.empty(qd.shape[:3] + (self.w.shape[1],))             # (2, B, K, S)
        for basis, at in self._runs:           # out=: no temporary (its pages cost more)
            np.matmul(qd[:, :, at], basis.T, out=y[:, :, at])
        y = np.moveaxis(y, 0, -1)
        if len(self._lone):
            y[:, self._lone] = self.w[self._lone] @ qk[:, self._lone]
        return y

    def _gather(self, gy: np.ndarray) -> np.ndarray:
        """``self.wt @ gy``: the gradient (B, K, 4, 2) at each piece's four control points
        from the gradient at its samples ``gy`` (B, K, S, 2)."""
        gd = np.ascontiguousarray(np.moveaxis(gy, -1, 0))              # (2, B, K, S)
        gw = np.empty(gd.shape[:3] + (4,))
        for basis, at in self._even:
            np.matmul(gd[:, :, at], basis, out=gw[:, :, at])
        gw = np.moveaxis(gw, 0, -1)
        if len(self._odd):
            gw[:, self._odd] = self.wt[self._odd] @ gy[:, self._odd]
        return gw

    def _parts(self, q: np.ndarray) -> tuple[np.ndarray, ...]:
        y = self._samples(q[None])[0]  # (K, S, 2)
        nl, nc = self.nl, self.nc
        flat = lambda a: a.reshape(-1, 2)  # noqa: E731
        return (y, flat(y[:, :nl]), flat(y[:, nl : nl + nc]),
                flat(y[:, nl + nc : nl + 2 * nc]), flat(y[:, nl + 2 * nc :]))

    def length(self, q: np.ndarray) -> float:
        """Length of the evaluated pieces."""
        _, v, _, _, _ = self._parts(q)
        return self._length(v)

    def _length(self, v: np.ndarray) -> float:
        return float(np.hypot(v[:, 0], v[:, 1]) @ self.wl)

    def violation(self, q: np.ndarray) -> tuple[float, float, int]:
        """(sum of squared clearance shortfalls, sum of squared curvature excesses, number of
        samples violating either)."""
        return self._violation(self._parts(q))

    def length_and_violation(self, q: np.ndarray) -> tuple[float, tuple[float, float, int]]:
        """:meth:`length` and :meth:`violation` from one evaluation of the samples."""
        parts = self._parts(q)
        return self._length(parts[1]), self._violation(parts)

    def _violation(self, parts: tuple[np.ndarray, ...]) -> tuple[float, float, int]:
        _, _, pts, p1, p2 = parts
        d, _, _ = self.clear.active(pts, self.threshold)
        short = np.maximum(self.threshold - d, 0.0)
        bad = short > 0
        k = 0.0
        if self.kvec is not None:
            excess = np.maximum(np.abs(sample_curvature(p1, p2)[0]) - self.kvec, 0.0)
            k = float(excess @ excess)
            bad |= excess > 0
        return float(short @ short), k, int(bad.sum())

    def piece_values(self, q: np.ndarray, weight: float, kweight: float) -> np.ndarray:
        """The objective piece by piece (K,): each evaluated piece's length and the penalties
        of its samples (their sum is :meth:`value`)."""
        _, v, pts, p1, p2 = self._parts(q)
        k = len(self.pieces)
        out = (np.hypot(v[:, 0], v[:, 1]) * self.wl).reshape(k, self.nl).sum(axis=1)
        d, act, _ = self.clear.active(pts, self.threshold)
        if len(act):
            short = np.zeros(len(pts))
            short[act] = self.threshold[act] - d[act]
            out += weight * (short * short).reshape(k, self.nc).sum(axis=1)
        if self.kvec is not None:
            ex = np.maximum(np.abs(sample_curvature(p1, p2)[0]) - self.kvec, 0.0)
            out += kweight * (ex * ex).reshape(k, self.nc).sum(axis=1)
        return out

    def value(self, q: np.ndarray, weight: float, kweight: float) -> float:
        """The objective alone (what a line search compares)."""
        return float(self.piece_values(q, weight, kweight).sum())

    def value_grad(self, q: np.ndarray, weight: float,
                   kweight: float) -> tuple[float, np.ndarray]:
        f, g, _ = self._evaluate(q[None], weight, kweight, False)
        return f[0], g[0]

    def value_grad_many(self, qs: np.ndarray, weight: float,
                        kweight: float) -> tuple[list[float], np.ndarray]:
        """:meth:`value_grad` of several control polygons (B, N, 2) in one evaluation: the
        values (B) and gradients (B, N, 2), each exactly what :meth:`value_grad` gives it
        alone (every sum is still taken per polygon, in the same order). A GA's children are
        short curves, and an evaluation of one is mostly numpy's per-call overhead."""
        f, g, _ = self._evaluate(qs, weight, kweight, False)
        return f, g

    def value_grad_hess(self, q: np.ndarray, weight: float, kweight: float
                        ) -> tuple[float, np.ndarray, np.ndarray]:
        """Value, gradient (N, 2) and each evaluated piece's Gauss-Newton Hessian (K, 8, 8)
        over its four control points (rows ``2 * a + i``: point ``a``, coordinate ``i``).

        The length's Hessian is exact (``(I - t t^T) / |v|`` at each node, positive
        semi-definite); the hinge terms keep only their Gauss-Newton part (twice the weight
        times the outer product of the distance's or the curvature's gradient), which leaves
        out the distance's own curvature and so never understates the clearance term's."""
        f, g, h = self._evaluate(q[None], weight, kweight, True)
        return f[0], g[0], h

    def _evaluate(self, qs: np.ndarray, weight: float, kweight: float,
                  hess: bool) -> tuple[list[float], np.ndarray, np.ndarray | None]:
        """Values, gradients (B, N, 2) and (one polygon only) piece Hessians of ``qs``.

        The B polygons' pieces are laid end to end, polygon after polygon, so every
        per-sample step runs once over all of them; the sums that make a value are taken per
        polygon over its own samples, in the order one polygon alone would have them."""
        nb = len(qs)
        if hess and nb != 1:
            raise ValueError("piece Hessians are for one polygon at a time")
        k, nl, nc = len(self.pieces), self.nl, self.nc
        y = self._samples(qs).reshape(nb * k, -1, 2)  # (B K, S, 2)
        flat = lambda a: a.reshape(-1, 2)  # noqa: E731
        v, pts = flat(y[:, :nl]), flat(y[:, nl : nl + nc])
        p1, p2 = flat(y[:, nl + nc : nl + 2 * nc]), flat(y[:, nl + 2 * nc :])
        pieces = nb * k
        threshold = self.threshold if nb == 1 else np.tile(self.threshold, nb)
        gy = np.zeros_like(y)
        sp = np.maximum(np.hypot(v[:, 0], v[:, 1]), 1e-300)
        f = [float(part @ self.wl) for part in sp.reshape(nb, -1)]
        gy[:, :nl] = (v * (np.tile(self.wl, nb) / sp)[:, None]).reshape(pieces, nl, 2)
        # Gauss-Newton: the Hessian is sum over rows of r r^T, one row per sample of each term,
        # r = (the sample's basis row) x (a 2-vector u): u u^T is the term's 2x2 Hessian there
        # (the length's (I - t t^T) w / |v| is rank one in the plane: u along the normal)
        rows = None
        if hess:   # samples near the clearance enter the Hessian too (see NEAR_CLEARANCE)
            rows = np.zeros((pieces, nl + 2 * nc, 2))
            root = np.sqrt(self.wl / sp)
            rows[:, :nl] = (np.stack([-v[:, 1], v[:, 0]], axis=1) * (root / sp)[:, None]
                            ).reshape(pieces, nl, 2)
            d, act, dg = self.clear.active(pts, threshold + NEAR_CLEARANCE)
            if len(act):
                uc = np.zeros((pieces * nc, 2))
                uc[act] = math.sqrt(2.0 * weight) * dg
                rows[:, nl : nl + nc] = uc.reshape(pieces, nc, 2)
                on = d[act] < threshold[act]
                act, dg = act[on], dg[on]
        else:
            d, act, dg = self.clear.active(pts, threshold)
        if len(act):
            short = threshold[act] - d[act]
            for i, part in _per_polygon(short, act, nb, k * nc):
                f[i] += weight * float(part @ part)
            gc = np.zeros((pieces * nc, 2))
            gc[act] = (-2.0 * weight * short)[:, None] * dg
            gy[:, nl : nl + nc] = gc.reshape(pieces, nc, 2)
        kgrad = None
        if self.kvec is not None:
            kvec = self.kvec if nb == 1 else np.tile(self.kvec, nb)
            kap, cross, s2 = sample_curvature(p1, p2)
            ex = np.maximum(np.abs(kap) - kvec, 0.0)
            hot = np.flatnonzero(ex)
            if len(hot):
                e, c, s, a1, a2 = ex[hot], cross[hot], s2[hot], p1[hot], p2[hot]
                for i, part in _per_polygon(e, hot, nb, k * nc):
                    f[i] += kweight * float(part @ part)
                coef = (2.0 * kweight * e * np.sign(kap[hot]))[:, None]
                d1, rot, s15 = _curvature_gradient(a1, a2, c, s)
                g1 = np.zeros((pieces * nc, 2))
                g2 = np.zeros((pieces * nc, 2))
                g1[hot] = coef * d1
                g2[hot] = coef * rot / s15
                gy[:, nl + nc : nl + 2 * nc] = g1.reshape(pieces, nc, 2)
                gy[:, nl + 2 * nc :] = g2.reshape(pieces, nc, 2)
            if hess:
                # (see NEAR_LIMIT)
                near = np.flatnonzero(np.abs(kap) > NEAR_LIMIT * kvec)
                if len(near):
                    d1, rot, s15 = _curvature_gradient(p1[near], p2[near], cross[near],
                                                       s2[near])
                    sg = np.sign(kap[near])[:, None]
                    kgrad = (near, sg * d1, sg * rot / s15)
        gw = self._gather(gy.reshape(nb, k, -1, 2))  # (B, K, 4, 2)
        g = np.zeros((nb, self.n_ctrl, 2))
        k0 = self.first
        for j in range(4):                 # pieces are distinct, so each column's rows are too
            if k0 is not None:
                g[:, k0 + j : k0 + j + k] += gw[:, :, j]
            else:
                g[:, self.idx[:, j]] += gw[:, :, j]
        if not hess:
            return f, g, None
        # r = basis row (4) x u (2); a curvature sample's r is the sum of its two rows' parts
        big = self.w[:, : nl + nc, :, None] * rows[:, : nl + nc, None, :]      # (K, R, 4, 2)
        big = big.reshape(pieces, nl + nc, 8)
        if kgrad is not None:
            near, dk1, dk2 = kgrad
            w1 = self.w[:, nl + nc : nl + 2 * nc].reshape(-1, 4)[near]
            w2 = self.w[:, nl + 2 * nc :].reshape(-1, 4)[near]
            gk = np.zeros((pieces * nc, 8))
            gk[near] = math.sqrt(2.0 * kweight) * (
                w1[:, :, None] * dk1[:, None, :] + w2[:, :, None] * dk2[:, None, :]).reshape(-1, 8)
            big = np.concatenate([big, gk.reshape(pieces, nc, 8)], axis=1)
        h = big.transpose(0, 2, 1) @ big
        return f, g, h


def _per_polygon(values: np.ndarray, at: np.ndarray, nb: int, size: int
                 ) -> list[tuple[int, np.ndarray]]:
    """``values`` of the samples ``at`` (indices into ``nb`` polygons' samples laid end to
    end, ``size`` each) split by polygon, each part in the order ``at`` has them -- the order
    one polygon alone gets them in (not always sorted: points outside the map come last)."""
    if nb == 1:
        return [(0, values)]
    owner = at // size
    return [(i, values[owner == i]) for i in range(nb) if (owner == i).any()]


def _curvature_gradient(p1: np.ndarray, p2: np.ndarray, cross: np.ndarray, s2: np.ndarray
                        ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The curvature's gradient at samples: with respect to the first derivative (M, 2); with
    respect to the second, ``rot / s15`` (the rotated first derivative over the speed cubed),
    left as its two factors so callers scale it in the order that keeps their rounding."""
    s15 = s2[:, None] ** 1.5
    d1 = (np.stack([p2[:, 1], -p2[:, 0]], axis=1) / s15
          - 3.0 * (cross / s2**2.5)[:, None] * p1)
    return d1, np.stack([-p1[:, 1], p1[:, 0]], axis=1), s15


def sample_curvature(p1: np.ndarray, p2: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Signed curvature (eq. 5), the cross product and the squared speed at samples."""
    cross = p1[:, 0] * p2[:, 1] - p1[:, 1] * p2[:, 0]
    s2 = np.maximum(p1[:, 0] ** 2 + p1[:, 1] ** 2, 1e-300)
    return cross / s2**1.5, cross, s2


def lbfgs(fun: Callable[[np.ndarray], tuple[float, np.ndarray]], x: np.ndarray,
          iters: int, memory: int = 8) -> tuple[np.ndarray, float]:
    """Minimise ``fun`` (value, gradient) from ``x`` by L-BFGS with Armijo backtracking."""
    return finish(lbfgs_steps(fun, x, iters, memory))


def lbfgs_steps(fun: Callable[[np.ndarray], tuple[float, np.ndarray]], x: np.ndarray,
                iters: int, memory: int = 8,
                tick: float = 0.05) -> Generator[int, None, tuple[np.ndarray, float]]:
    """:func:`lbfgs` as a generator: it yields now and then (whenever ``tick`` seconds have
    passed), so a long polish can be reported and stopped; the result is its return value."""
    def many(_: list[int], xs: list[np.ndarray]) -> list[tuple[float, np.ndarray]]:
        return [fun(xs[0])]

    (out,) = yield from lbfgs_many_steps(many, [x], iters, memory, tick)
    return out


class _Run:
    """One minimisation of :func:`lbfgs_many_steps`: where it is, and the point it waits to
    have evaluated (``trial``; None once it is done)."""

    def __init__(self, x: np.ndarray, iters: int, memory: int) -> None:
        self.x, self.f, self.g = x, math.inf, None
        self.iters, self.memory = iters, memory
        self.it = 0
        self.s_hist: list[np.ndarray] = []
        self.y_hist: list[np.ndarray] = []
        self.trial: np.ndarray | None = x
        self.started = False
        self.direction = self.slope = None
        self.step, self.tries = 1.0, 0

    def take(self, fn: float, gn: np.ndarray) -> None:
        """The value and gradient at ``trial``: decide what to try next, if anything."""
        if not self.started:
            self.started = True
            self.f, self.g = fn, gn
            if not (math.isfinite(fn) and np.isfinite(gn).all()):
                self.trial = None                     # nothing to descend along
            else:
                self._iteration()
            return
        xn = self.trial
        if not (fn <= self.f + 1e-4 * self.step * self.slope and np.isfinite(gn).all()):
            self.step *= 0.5
            self._propose()
            return
        s, y = xn - self.x, gn - self.g
        if float(np.vdot(s, y)) > 1e-12:
            self.s_hist.append(s)
            self.y_hist.append(y)
            if len(self.s_hist) > self.memory:
                self.s_hist.pop(0)
                self.y_hist.pop(0)
        stuck = (self.f - fn < 1e-10 * max(1.0, abs(self.f))
                 or float(np.abs(xn - self.x).max()) < 1e-8)   # no longer getting anywhere
        self.x, self.f, self.g = xn, fn, gn
        self.it += 1
        if stuck:
            self.trial = None
        else:
            self._iteration()

    def _iteration(self) -> None:
        if self.it >= self.iters:
            self.trial = None
            return
        g = self.g
        # two-loop recursion
        qv = g.copy()
        alphas = []
        for s, y in zip(reversed(self.s_hist), reversed(self.y_hist)):
            rho = 1.0 / float(np.vdot(y, s))
            a = rho * float(np.vdot(s, qv))
            alphas.append((rho, a))
            qv -= a * y
        if self.s_hist:
            s, y = self.s_hist[-1], self.y_hist[-1]
            qv *= float(np.vdot(s, y) / np.vdot(y, y))
        else:
            qv *= 1.0 / max(float(np.abs(g).max()), 1e-12)
        for (rho, a), s, y in zip(reversed(alphas), self.s_hist, self.y_hist):
            b = rho * float(np.vdot(y, qv))
            qv += (a - b) * s
        self.direction = -qv
        self.slope = float(np.vdot(g, self.direction))
        if self.slope >= 0:
            self.direction, self.slope = -g, -float(np.vdot(g, g))
            self.s_hist.clear()
            self.y_hist.clear()
        self.step, self.tries = 1.0, 0
        self._propose()

    def _propose(self) -> None:
        """The next point along the direction that is worth evaluating (Armijo backtracking,
        30 tries an iteration), or the end of the run."""
        while self.tries < 30:
            self.tries += 1
            xn = self.x + self.step * self.direction
            if np.isfinite(xn).all():
                self.trial = xn
                return
            self.step *= 0.5                          # an overflowing step: shorter
        self.trial = None


def lbfgs_many_steps(fun: Callable[[list[int], list[np.ndarray]],
                                   list[tuple[float, np.ndarray]]],
                     xs: list[np.ndarray], iters: int, memory: int = 8, tick: float = 0.05,
                     group: int | None = None
                     ) -> Generator[int, None, list[tuple[np.ndarray, float]]]:
    """:func:`lbfgs_steps` from each of ``xs`` at once, in lockstep: each round ``fun`` gets
    the runs still going (their indices in ``xs``) and the point each wants evaluated next,
    ``group`` runs a call (default: all), and returns their values and gradients. Every run
    takes exactly the steps it would take alone; only the evaluations are shared. Yields (the
    round) whenever ``tick`` seconds have passed, between calls; returns each run's point and
    value."""
    runs = [_Run(x, iters, memory) for x in xs]
    last = time.perf_counter()
    rounds = 0
    while True:
        waiting = [i for i, r in enumerate(runs) if r.trial is not None]
        if not waiting:
            return [(r.x, r.f) for r in runs]
        size = group or len(waiting)
        for lo in range(0, len(waiting), size):
            if time.perf_counter() - last >= tick:
                yield rounds
                last = time.perf_counter()
            part = waiting[lo : lo + size]
            for i, (fn, gn) in zip(part, fun(part, [runs[i].trial for i in part])):
                runs[i].take(fn, gn)
        rounds += 1
