"""bgtui's default planner: a memetic GA over B-spline control points, seeded from the optimum.

The paper's GA searches cell-centre control points of one high-degree Bezier curve with a flat
penalty, which is cheaper than a detour, so it often cuts through walls and lands 8-16 % above
the shortest length. This planner keeps the paper's idea -- a GA whose genes are the control
points of a smooth curve -- and changes what the measurements said to change:

* **Curve.** A clamped cubic B-spline, i.e. a composite of cubic Bezier pieces with C2 joins
  (:mod:`bgtui.core.curves.spline`), with control points at sub-cell resolution (real numbers).
  Local control: moving one point bends four pieces, so the curve can hug a corner closely.
* **Seeding.** The exact shortest path (visibility graph, :mod:`bgtui.core.geometry.shortest`) is
  known, so the initial control polygon follows it, with control points concentrated near
  its corners; the rest of the population are perturbed copies.
* **Constraints, not a flat penalty.** Clearance (distance to occupied closed squares and the
  boundary, computed exactly near each sample) and curvature are hinge constraints
  ``max(0, g)^2`` weighted by a penalty that grows each generation; selection is
  feasibility-first (Deb's rules): feasible beats infeasible, then shorter beats longer.
* **Local refinement.** Every generation each child takes a few L-BFGS steps on the penalised
  length with the analytic gradient (Lamarckian: the improved genes are kept), and the elite
  keeps the best individual (elitism never worsens the best).
* **Certification loop.** The best curve is certified exactly (collision and curvature). If
  the exact certifier rejects it -- a constraint can be violated between samples -- the margin
  is doubled and the curve re-polished, a few times, before anything is reported.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Iterator

import numpy as np

from bgtui.core.curves import bezier, spline
from bgtui.core.geometry.obstacles import LocalDistance
from bgtui.core.model.config import PlanConfig
from bgtui.core.records import Candidate, Step
from bgtui.core.model.problem import Problem

# -- the penalised objective ------------------------------------------------------------------


@dataclass
class Objective:
    """Length plus ``weight * (clearance + curvature violations)`` of a B-spline, with gradient.

    Length is 16-point Gauss-Legendre per piece (exact to rounding for the cubic pieces'
    smooth speed, away from cusps). Constraints are checked at ``per_piece`` samples a piece.
    """

    n_ctrl: int
    clear: LocalDistance
    threshold: float  # required distance: clearance + margin
    kmax: float | None
    per_piece: int

    def __post_init__(self) -> None:
        gl_x, gl_w = np.polynomial.legendre.leggauss(16)
        u_len = (gl_x + 1.0) / 2.0
        u_con = np.linspace(0.0, 1.0, self.per_piece)
        d1 = bezier.derivative_basis(3, u_len)
        blocks = [d1, bezier.bernstein(3, u_con)]
        if self.kmax is not None:
            blocks += [bezier.derivative_basis(3, u_con),
                       bezier.bernstein(1, u_con) @ spline.SECOND_DIFF]
        basis = np.vstack(blocks)  # (S, 4): one piece's samples from its Bezier points
        pieces = self.n_ctrl - 3
        # per piece, samples from the four B-spline control points it depends on
        self.w = basis[None] @ spline.local_extraction(self.n_ctrl)  # (K, S, 4)
        self.wt = np.ascontiguousarray(self.w.transpose(0, 2, 1))
        self.idx = np.arange(pieces)[:, None] + np.arange(4)[None, :]
        self.wl = np.tile(gl_w / 2.0, pieces)
        self.nl, self.nc = 16, self.per_piece

    def _parts(self, q: np.ndarray) -> tuple[np.ndarray, ...]:
        y = self.w @ q[self.idx]  # (K, S, 2)
        nl, nc = self.nl, self.nc
        flat = lambda a: a.reshape(-1, 2)  # noqa: E731
        return (y, flat(y[:, :nl]), flat(y[:, nl : nl + nc]),
                flat(y[:, nl + nc : nl + 2 * nc]), flat(y[:, nl + 2 * nc :]))

    def length(self, q: np.ndarray) -> float:
        _, v, _, _, _ = self._parts(q)
        return float(np.hypot(v[:, 0], v[:, 1]) @ self.wl)

    def violation(self, q: np.ndarray) -> tuple[float, float, int]:
        """(sum of squared clearance shortfalls, sum of squared curvature excesses, number of
        samples violating either)."""
        _, _, pts, p1, p2 = self._parts(q)
        d, _, _ = self.clear.active(pts, self.threshold)
        short = np.maximum(self.threshold - d, 0.0)
        bad = short > 0
        k = 0.0
        if self.kmax is not None:
            excess = np.maximum(np.abs(_kappa(p1, p2)[0]) - self.kmax, 0.0)
            k = float(excess @ excess)
            bad |= excess > 0
        return float(short @ short), k, int(bad.sum())

    def value_grad(self, q: np.ndarray, weight: float,
                   kweight: float) -> tuple[float, np.ndarray]:
        y, v, pts, p1, p2 = self._parts(q)
        pieces, nl, nc = len(y), self.nl, self.nc
        gy = np.zeros_like(y)
        sp = np.maximum(np.hypot(v[:, 0], v[:, 1]), 1e-300)
        f = float(sp @ self.wl)
        gy[:, :nl] = (v * (self.wl / sp)[:, None]).reshape(pieces, nl, 2)
        d, act, dg = self.clear.active(pts, self.threshold)
        if len(act):
            short = self.threshold - d[act]
            f += weight * float(short @ short)
            gc = np.zeros((pieces * nc, 2))
            gc[act] = (-2.0 * weight * short)[:, None] * dg
            gy[:, nl : nl + nc] = gc.reshape(pieces, nc, 2)
        if self.kmax is not None:
            kap, cross, s2 = _kappa(p1, p2)
            ex = np.maximum(np.abs(kap) - self.kmax, 0.0)
            hot = np.flatnonzero(ex)
            if len(hot):
                e, c, s, a1, a2 = ex[hot], cross[hot], s2[hot], p1[hot], p2[hot]
                f += kweight * float(e @ e)
                coef = (2.0 * kweight * e * np.sign(kap[hot]))[:, None]
                s15 = s[:, None] ** 1.5
                g1 = np.zeros((pieces * nc, 2))
                g2 = np.zeros((pieces * nc, 2))
                g1[hot] = coef * (np.stack([a2[:, 1], -a2[:, 0]], axis=1) / s15
                                  - 3.0 * (c / s**2.5)[:, None] * a1)
                g2[hot] = coef * np.stack([-a1[:, 1], a1[:, 0]], axis=1) / s15
                gy[:, nl + nc : nl + 2 * nc] = g1.reshape(pieces, nc, 2)
                gy[:, nl + 2 * nc :] = g2.reshape(pieces, nc, 2)
        gw = self.wt @ gy  # (K, 4, 2)
        g = np.zeros((self.n_ctrl, 2))
        for j in range(4):
            g[j : j + pieces] += gw[:, j]
        return f, g


def _kappa(p1: np.ndarray, p2: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Signed curvature (eq. 5), the cross product and the squared speed at samples."""
    cross = p1[:, 0] * p2[:, 1] - p1[:, 1] * p2[:, 0]
    s2 = np.maximum(p1[:, 0] ** 2 + p1[:, 1] ** 2, 1e-300)
    return cross / s2**1.5, cross, s2


def lbfgs(fun: Callable[[np.ndarray], tuple[float, np.ndarray]], x: np.ndarray,
          iters: int, memory: int = 8) -> tuple[np.ndarray, float]:
    """Minimise ``fun`` (value, gradient) from ``x`` by L-BFGS with Armijo backtracking."""
    f, g = fun(x)
    s_hist: list[np.ndarray] = []
    y_hist: list[np.ndarray] = []
    for _ in range(iters):
        # two-loop recursion
        qv = g.copy()
        alphas = []
        for s, y in zip(reversed(s_hist), reversed(y_hist)):
            rho = 1.0 / float(np.vdot(y, s))
            a = rho * float(np.vdot(s, qv))
            alphas.append((rho, a))
            qv -= a * y
        if s_hist:
            gamma = float(np.vdot(s_hist[-1], y_hist[-1]) / np.vdot(y_hist[-1], y_hist[-1]))
            qv *= gamma
        else:
            qv *= 1.0 / max(float(np.abs(g).max()), 1e-12)
        for (rho, a), s, y in zip(reversed(alphas), s_hist, y_hist):
            b = rho * float(np.vdot(y, qv))
            qv += (a - b) * s
        direction = -qv
        slope = float(np.vdot(g, direction))
        if slope >= 0:
            direction, slope = -g, -float(np.vdot(g, g))
            s_hist.clear()
            y_hist.clear()
        step = 1.0
        for _ in range(30):
            xn = x + step * direction
            fn, gn = fun(xn)
            if fn <= f + 1e-4 * step * slope:
                break
            step *= 0.5
        else:
            return x, f
        s, y = xn - x, gn - g
        if float(np.vdot(s, y)) > 1e-12:
            s_hist.append(s)
            y_hist.append(y)
            if len(s_hist) > memory:
                s_hist.pop(0)
                y_hist.pop(0)
        if f - fn < 1e-12 * max(1.0, abs(f)):
            x, f, g = xn, fn, gn
            break
        x, f, g = xn, fn, gn
    return x, f


# -- initial control polygon ------------------------------------------------------------------


def seed_polygon(waypoints: np.ndarray, spacing: float, corner: float) -> np.ndarray:
    """Control points along a polyline: every ``spacing`` on straight runs, and at ``corner``
    and ``2 * corner`` either side of each interior vertex, where the curve must bend tightly.
    """
    pts = [waypoints[0]]
    m = len(waypoints) - 1
    for i in range(m):
        a, b = waypoints[i], waypoints[i + 1]
        seg = b - a
        ln = float(np.hypot(*seg))
        if ln == 0:
            continue
        u = seg / ln
        lo = min(2 * corner, ln / 3) if i > 0 else 0.0
        hi = ln - (min(2 * corner, ln / 3) if i < m - 1 else 0.0)
        stops = []
        if i > 0:
            stops += [min(corner, ln / 6), lo]
        n_mid = max(int(math.ceil((hi - lo) / spacing)) - 1, 0)
        stops += list(np.linspace(lo, hi, n_mid + 2)[1:-1])
        if i < m - 1:
            stops += [hi, ln - min(corner, ln / 6)]
        for s in stops:
            pts.append(a + s * u)
        if i < m - 1:
            pts.append(b)
    pts.append(waypoints[-1])
    out = np.array(pts)
    keep = np.r_[True, np.hypot(*np.diff(out, axis=0).T) > 1e-9]
    out = out[keep]
    while len(out) < 4:  # a cubic B-spline needs four points: add midpoints
        i = int(np.argmax(np.hypot(*np.diff(out, axis=0).T)))
        out = np.insert(out, i + 1, 0.5 * (out[i] + out[i + 1]), axis=0)
    return out


# -- the planner ----------------------------------------------------------------------------


class SmoothGA:
    """The default algorithm; see the module docstring. Yields one Step per generation."""

    penalty_growth = 2.0  # the constraint weight's factor per generation

    def __init__(self, problem: Problem, config: PlanConfig) -> None:
        from bgtui.core.geometry.shortest import shortest_path

        self.problem = problem
        self.config = config
        grid = problem.grid
        cs = grid.cell_size
        self.cs = cs
        # margins tried in turn until the exact certifier accepts the polished curve
        self.margins = tuple(f * cs for f in (0.02, 0.05, 0.1, 0.2, 0.4))
        clearance = config.clearance
        sp = shortest_path(grid, tuple(problem.start_xy), tuple(problem.goal_xy),
                           clearance=clearance)
        if sp is None:  # clearance makes it impossible; fall back to the plain optimum
            sp = shortest_path(grid, tuple(problem.start_xy), tuple(problem.goal_xy))
        self.waypoints = np.array(sp.points, dtype=float)
        reach = max(1, int(math.ceil((clearance + self.margins[-1]) / cs)))
        self.clear = LocalDistance(grid.occupied, cs, reach)
        corner = 0.25 * cs if config.max_curvature is None else max(
            0.25 * cs, 0.6 / config.max_curvature)
        base = seed_polygon(self.waypoints, cs, corner)
        if config.control_points:
            base = _resample(base, config.control_points + 2)
        self.base = base
        self.n = len(base)

    def objective(self, margin: float) -> Objective:
        return Objective(self.n, self.clear, self.config.clearance + margin,
                         None if self.config.max_curvature is None
                         else self.config.max_curvature * 0.98, self.config.samples)

    def _polish(self, obj: Objective, q: np.ndarray, weight: float, iters: int) -> np.ndarray:
        inner = q[1:-1].copy()
        ends = (q[0], q[-1])

        def fun(x: np.ndarray) -> tuple[float, np.ndarray]:
            full = np.vstack([ends[0], x.reshape(-1, 2), ends[1]])
            # curvature excess is measured relative to the limit, so its weight is scaled
            f, g = obj.value_grad(full, weight, weight / max(obj.kmax or 1.0, 1e-9) ** 2)
            return f, g[1:-1].ravel()

        x, _ = lbfgs(fun, inner.ravel(), iters)
        return np.vstack([ends[0], x.reshape(-1, 2), ends[1]])

    def _score(self, obj: Objective, q: np.ndarray) -> tuple[float, float, int]:
        """(summed squared violations, length, number of violating samples)."""
        c, k, count = obj.violation(q)
        return c + k, obj.length(q), count

    def steps(self, rng: np.random.Generator) -> Iterator[Step]:
        cfg = self.config
        obj = self.objective(self.margins[0])
        weight = cfg.penalty
        pop = [self.base]
        sigma = 0.15 * self.cs
        while len(pop) < cfg.population:
            noise = rng.normal(0.0, sigma, self.base.shape)
            noise[0] = noise[-1] = 0.0
            pop.append(self.base + noise)
        pop = [self._polish(obj, q, weight, 15) for q in pop]
        scores = [self._score(obj, q) for q in pop]
        best: Candidate | None = None
        best_key: tuple[int, float, float] | None = None
        for gen in range(cfg.generations + 1):
            if gen > 0:
                weight = min(weight * self.penalty_growth, 1e7)
                children = []
                for _ in range(cfg.population):
                    a, b = _tournament(scores, rng), _tournament(scores, rng)
                    child = pop[a].copy()
                    if rng.random() < cfg.crossover:
                        w = rng.random(len(child))[:, None]
                        child = w * pop[a] + (1 - w) * pop[b]
                    if rng.random() < cfg.mutation:
                        i = rng.integers(1, self.n - 1)
                        lo, hi = max(i - 2, 1), min(i + 3, self.n - 1)
                        child[lo:hi] += rng.normal(0.0, sigma, (hi - lo, 2))
                    children.append(self._polish(obj, child, weight, 6))
                merged = pop + children
                merged_scores = scores + [self._score(obj, q) for q in children]
                order = sorted(range(len(merged)), key=lambda i: _rank_key(merged_scores[i]))
                pop = [merged[i] for i in order[: cfg.population]]
                scores = [merged_scores[i] for i in order[: cfg.population]]
                sigma *= 0.85
            viol = np.array([s[0] for s in scores])
            lengths = np.array([s[1] for s in scores])
            objective = lengths + weight * viol
            i = int(min(range(len(pop)), key=lambda j: _rank_key(scores[j])))
            if best_key is None or _rank_key(scores[i]) < best_key:
                best_key = _rank_key(scores[i])
                best = Candidate(objective=float(objective[i]), length=float(lengths[i]),
                                 hits=scores[i][2], points=pop[i].copy(), generation=gen)
            yield Step(generation=gen, best=best, population_best=float(objective.min()),
                       mean=float(objective.mean()), feasible_share=float(np.mean(viol == 0)))

    def final_points(self, best: Candidate) -> np.ndarray:
        """Polish the best curve and certify it; widen the margin until the certifier agrees."""
        from bgtui.core.geometry.collision import certify
        from bgtui.core.curves.curvature import certify_curvature

        q = best.points
        for margin in self.margins:
            obj = self.objective(margin)
            q = self._polish(obj, q, 1e6, 60)
            path = spline.to_path(q)
            ok = certify(path, self.problem.grid, clearance=self.config.clearance).feasible
            if ok and self.config.max_curvature is not None:
                ok = certify_curvature(path, self.config.max_curvature).ok
            if ok:
                return q
        return q

    def build_path(self, points: np.ndarray) -> bezier.Path:
        return spline.to_path(points)


def _rank_key(score: tuple[float, float, int]) -> tuple[int, float, float]:
    """Feasibility first: no violation beats any violation; then less violation, then length."""
    viol, length, _ = score
    return (0, 0.0, length) if viol <= 0 else (1, viol, length)


def _tournament(scores: list[tuple[float, float, int]], rng: np.random.Generator) -> int:
    i, j = rng.integers(0, len(scores), 2)
    return int(i if _rank_key(scores[i]) <= _rank_key(scores[j]) else j)


def _resample(poly: np.ndarray, count: int) -> np.ndarray:
    seg = np.hypot(*np.diff(poly, axis=0).T)
    cum = np.r_[0.0, np.cumsum(seg)]
    s = np.linspace(0.0, cum[-1], max(count, 4))
    return np.column_stack([np.interp(s, cum, poly[:, 0]), np.interp(s, cum, poly[:, 1])])
