"""Damped Gauss-Newton on a B-spline's free control points, in time linear in their number.

Each piece of a cubic B-spline depends on four consecutive control points, so the Hessian of
the objective (:meth:`~bgtui.core.algorithms.objective.Objective.value_grad_hess`) couples a
point only with the three either side of it: ordered by point, it is banded. Cut into blocks of
:data:`BLOCK` variables it is block-tridiagonal, and one block-Thomas sweep solves it in
``O(N)``. A first-order method needs hundreds of iterations on a long curve whose clearance
penalties are stiff and whose length is soft along it: on a 128x128 maze's final polish (2,231
pieces, from the GA's best, weight 100) L-BFGS reached an objective of 936.2 in 160 iterations
(1.2 s), these steps 912.8 in 20 tries (0.8 s), and the paths came out 0.4 % shorter.

The variables are :class:`~bgtui.core.algorithms.layout.Layout`'s: the free points' coordinates
and, for a start (goal) heading, the log distance of the second (second-last) point along its
ray. Steps are damped (Levenberg-Marquardt) and kept only where the true objective went down,
so no step ever raises it.
"""

from __future__ import annotations

import math
import time
from collections.abc import Generator

import numpy as np

from bgtui.core.algorithms.layout import Layout
from bgtui.core.algorithms.objective import Objective
from bgtui.core.steps import relay

#: the distances along a heading's ray that its log variable can reach (Layout's bounds)
_HANDLE = (1e-4, 100.0)
#: the damping's start and the most it may grow to (then the step is given up)
LAMBDA0 = 1e-3
LAMBDA_MAX = 1e8
#: the damping's factor after a step that did not lower the objective
GROW = 10.0
#: a proximal term (per cell squared) added to the Hessian's diagonal: the length barely
#: changes when control points slide along a straight stretch, and without it those moves
#: would be unbounded
PROXIMAL = 0.5
#: variables per block of the block-tridiagonal system: a point couples with the three either
#: side, up to 7 variables away, so a block must hold at least 8
BLOCK = 48


class _System:
    """Where each piece Hessian's entries go in the block-tridiagonal system of a layout's
    variables (ordered by point), and how the layout's packed vector maps onto that order."""

    def __init__(self, layout: Layout, pieces: np.ndarray) -> None:
        n = layout.n
        self.pieces = pieces
        # slot 2p + i is point p's coordinate i; a heading's point keeps slot 2p (its ray)
        slot_var = np.full(2 * n, -1, dtype=np.int64)
        free = layout.free
        packed = np.arange(2 * len(free))          # Layout.pack: the free points' x, y in turn
        slots = (2 * free[:, None] + np.arange(2)[None, :]).ravel()
        extra = []
        k = 2 * len(free)
        self.rays: list[tuple[int, np.ndarray, np.ndarray]] = []  # (point, origin, direction)
        if layout.h0 is not None:
            extra.append((2 * 1, k))
            self.rays.append((1, layout.q0, layout.h0))
            k += 1
        if layout.h1 is not None:
            extra.append((2 * (n - 2), k))
            self.rays.append((n - 2, layout.qn, -layout.h1))
            k += 1
        if extra:
            slots = np.concatenate([slots, [s for s, _ in extra]])
            packed = np.concatenate([packed, [p for _, p in extra]])
        point_of = slots // 2
        order = np.argsort(slots, kind="stable")
        slots, packed = slots[order], packed[order]
        slot_var[slots] = np.arange(len(slots))
        self.perm = packed                       # variable v is packed entry perm[v]
        self.var_point = point_of[order]         # and moves this point
        self.nvar = len(slots)
        self.nb = max(1, -(-self.nvar // BLOCK))
        # piece entries (K, 8, 8): row slot 2 (k + a) + i, column slot 2 (k + b) + j
        loc = (2 * np.arange(4)[:, None] + np.arange(2)[None, :]).ravel()    # 8 local slots
        sl = 2 * pieces[:, None] + loc[None, :]                              # (K, 8)
        var = slot_var[sl]
        r = np.broadcast_to(var[:, :, None], (len(pieces), 8, 8))
        c = np.broadcast_to(var[:, None, :], (len(pieces), 8, 8))
        ok = (r >= 0) & (c >= 0)
        rb, cb = r // BLOCK, c // BLOCK
        m = BLOCK
        diag = ok & (rb == cb)
        upper = ok & (cb == rb + 1)
        self.diag_src = np.flatnonzero(diag.ravel())
        self.diag_dst = (rb * m * m + (r % m) * m + (c % m))[diag]
        self.up_src = np.flatnonzero(upper.ravel())
        self.up_dst = (rb * m * m + (r % m) * m + (c % m))[upper]
        self.ray_rows = [(int(slot_var[2 * p]), p, o, h) for p, o, h in self.rays]

    def assemble(self, h: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Diagonal and upper blocks of the Hessian over the variables, from piece Hessians
        over point coordinates (a heading's point: chain rule onto its log distance)."""
        h = h.copy()
        if self.rays:
            h = self._chain(h, q)
        m, nb = BLOCK, self.nb
        flat = h.ravel()
        d = np.bincount(self.diag_dst, weights=flat[self.diag_src],
                        minlength=nb * m * m).reshape(nb, m, m)
        u = np.bincount(self.up_dst, weights=flat[self.up_src],
                        minlength=nb * m * m).reshape(nb, m, m)[:-1]
        pad = nb * m - self.nvar                 # the last block's unused rows: identity
        if pad:
            idx = np.arange(m - pad, m)
            d[-1, idx, idx] = 1.0
        return d, u

    def _chain(self, h: np.ndarray, q: np.ndarray) -> np.ndarray:
        """Replace a heading point's two coordinate rows and columns by one along its ray,
        scaled by its distance (the variable is the log distance); the other slot is unused
        (no variable refers to it, so its entries are dropped)."""
        pieces = self.pieces
        for _, p, origin, direction in self.ray_rows:
            t = float((q[p] - origin) @ direction)
            # Layout keeps the distance within its bounds: past them the variable is inert
            jac = t * direction if _HANDLE[0] < t < _HANDLE[1] else 0.0 * direction
            for kk in np.flatnonzero((pieces <= p) & (pieces >= p - 3)).tolist():
                a = p - int(pieces[kk])
                rows = h[kk, 2 * a : 2 * a + 2, :]
                h[kk, 2 * a, :] = jac @ rows
                cols = h[kk, :, 2 * a : 2 * a + 2]
                h[kk, :, 2 * a] = cols @ jac
        return h


def solve_block_tridiagonal(d: np.ndarray, u: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Solve ``A x = r`` for the symmetric block-tridiagonal ``A`` with diagonal blocks ``d``
    (nb, m, m) and upper blocks ``u`` (nb - 1, m, m) (the lower ones their transposes); ``r`` is
    (nb * m,). Block Thomas elimination: one sweep down, one back."""
    nb, m, _ = d.shape
    rr = r.reshape(nb, m)
    ys: list[np.ndarray] = []
    yr: list[np.ndarray] = []
    dp, rp = d[0], rr[0]
    for b in range(nb):
        if b:
            ut = u[b - 1].T
            dp = d[b] - ut @ ys[-1]
            rp = rr[b] - ut @ yr[-1]
        if b < nb - 1:
            sol = np.linalg.solve(dp, np.concatenate([u[b], rp[:, None]], axis=1))
            ys.append(sol[:, :m])
            yr.append(sol[:, m])
        else:
            x_last = np.linalg.solve(dp, rp)
    out = np.empty((nb, m))
    out[-1] = x_last
    for b in range(nb - 2, -1, -1):
        out[b] = yr[b] - ys[b] @ out[b + 1]
    return out.ravel()


def gauss_newton_steps(obj: Objective, layout: Layout, q: np.ndarray, weight: float,
                       kweight: float, iters: int, tick: float = 0.05
                       ) -> Generator[int, None, np.ndarray]:
    """Up to ``iters`` Levenberg-Marquardt steps on ``obj`` over ``layout``'s free variables,
    from ``q``; yields whenever ``tick`` seconds have passed (for progress and cancelling) and
    returns the improved control points.

    A step solves ``(H + P + lam * (diag(H) + P)) s = -g`` (``P`` the proximal term on the
    diagonal) and is kept only if the objective went down (then ``lam`` falls); otherwise
    ``lam`` grows and the step is solved again, so each try costs one solve and one
    evaluation."""
    layout = layout.rebase(q)
    system = _System(layout, obj.pieces)
    if system.nvar == 0:
        return q
    x = layout.pack(q)
    lam = LAMBDA0
    f, g, h = yield from relay(obj.value_grad_hess_steps(q, weight, kweight), 0)
    yield 0                                            # the set-up was a step's worth of work
    last = time.perf_counter()
    tries = 0
    while tries < iters:
        if not (math.isfinite(f) and np.isfinite(g).all() and np.isfinite(h).all()):
            break
        gx = layout.grad(q, g)
        d, u = system.assemble(h, q)
        dia0 = np.einsum("bii->bi", d).copy()
        rhs = np.zeros(system.nb * BLOCK)
        rhs[: system.nvar] = -gx[system.perm]
        moved = False
        while tries < iters and lam < LAMBDA_MAX:
            if time.perf_counter() - last >= tick:
                yield tries
                last = time.perf_counter()
            tries += 1
            dd = d.copy()
            # the damping scales the proximal term too, so a variable the Hessian does not see
            # (a heading's handle at its bound) also takes shorter steps as lam grows
            np.einsum("bii->bi", dd)[...] = (dia0 + PROXIMAL) * (1.0 + lam)
            try:
                step_v = solve_block_tridiagonal(dd, u, rhs)[: system.nvar]
            except np.linalg.LinAlgError:
                lam *= GROW
                continue
            if not np.isfinite(step_v).all():
                lam *= GROW
                continue
            step = np.zeros_like(x)
            step[system.perm] = step_v
            xn = x + step
            qn = layout.unpack(xn)
            fn = yield from relay(obj.value_steps(qn, weight, kweight), tries)
            if fn < f:
                moved = True
                lam = max(lam / 3.0, LAMBDA0)
                break
            lam *= GROW
        if not moved:
            break
        done = f - fn < 1e-10 * max(1.0, abs(f))
        x, q = xn, qn
        if done:
            break
        if time.perf_counter() - last >= tick:       # a long curve: report before the Hessian
            yield tries
            last = time.perf_counter()
        # the clock restarts at the evaluation's own yields (between its chunks), not after
        # it: restarted after each one, a stage of 20 quick iterations never yielded (a
        # warehouse robot's polish: 180 ms in one step)
        hessian = obj.value_grad_hess_steps(q, weight, kweight)
        while True:
            try:
                next(hessian)
            except StopIteration as stop:
                f, g, h = stop.value
                break
            yield tries
            last = time.perf_counter()
    return q
