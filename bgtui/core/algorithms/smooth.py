"""bgtui's default planner: a memetic GA over B-spline control points, seeded from the optimum.

The paper's GA searches cell-centre control points of one high-degree Bezier curve with a flat
penalty, which is cheaper than a detour, so it often cuts through walls and lands 8-16 % above
the shortest length. This planner keeps the paper's idea -- a GA whose genes are the control
points of a smooth curve -- and changes what the measurements said to change:

* **Curve.** A clamped cubic B-spline, i.e. a composite of cubic Bezier pieces with C2 joins
  (:mod:`bgtui.core.curves.spline`), with control points at sub-cell resolution (real numbers).
  Local control: moving one point bends four pieces, so the curve can hug a corner closely.
* **Seeding** (:mod:`bgtui.core.algorithms.seeding`). The shortest path is known (the engine's
  lower bound; with a clearance also the path around obstacles grown by the square around the
  robot's disk, which keeps the clearance). With a turning radius the initial polygon follows
  legs and arcs of that radius round the path's corners, so the GA starts within the limits, in
  the right corridor and without loops; the rest of the population are perturbed copies.
* **Constraints, not a flat penalty** (:mod:`bgtui.core.algorithms.objective`). Clearance and
  curvature are hinge constraints ``max(0, g)^2`` weighted by a penalty that grows each
  generation; selection is feasibility-first (Deb's rules): feasible beats infeasible, then
  shorter beats longer.
* **Local refinement.** Every generation each child takes a few L-BFGS steps on the penalised
  length with the analytic gradient (Lamarckian: the improved genes are kept), and the elite
  keeps the best individual (elitism never worsens the best).
* **Certification loop.** The best curve is judged exactly (the engine's verdict: collision,
  clearance and curvature). If it is rejected -- a constraint can be violated between samples
  -- the margins grow and the curve is re-polished, a few times, before anything is reported.
* **Headings.** A start (goal) heading pins the second (second-last) control point to the ray
  along it, so the curve leaves (arrives) exactly along it; only the distance along the ray is
  free.

Everything is in cell units (:mod:`bgtui.core.context`).
"""

from __future__ import annotations

import math
from collections.abc import Generator, Iterator

import numpy as np

from bgtui.core.algorithms import seeding
from bgtui.core.algorithms.objective import Objective, lbfgs
from bgtui.core.context import Context
from bgtui.core.curves import bezier, spline
from bgtui.core.geometry import shortest
from bgtui.core.records import Candidate, Phase, Step

#: clearance margins (cells) tried in turn until the verdict accepts the polished curve
MARGINS = (0.02, 0.05, 0.1, 0.2, 0.4)
#: the curvature limit's share used by the objective at each of those tries
K_SHARE = (0.98, 0.96, 0.93, 0.9, 0.85)
#: seed turning radius over the limit's: the B-spline bends ~3 % harder than its polygon
SEED_SLACK = 1.1


class Layout:
    """Free variables of a control polygon: all but the end points, with a heading pinning the
    second (second-last) point to the ray from the start (goal) along it (log distance free)."""

    def __init__(self, q: np.ndarray, start_heading: float | None,
                 goal_heading: float | None) -> None:
        self.n = len(q)
        self.q0, self.qn = q[0].copy(), q[-1].copy()
        self.h0 = None if start_heading is None else np.array(
            [math.cos(start_heading), math.sin(start_heading)])
        self.h1 = None if goal_heading is None else np.array(
            [math.cos(goal_heading), math.sin(goal_heading)])
        self.lo = 2 if self.h0 is not None else 1
        self.hi = self.n - 2 if self.h1 is not None else self.n - 1

    def pack(self, q: np.ndarray) -> np.ndarray:
        parts = [q[self.lo:self.hi].ravel()]
        if self.h0 is not None:
            parts.append([math.log(max(float((q[1] - self.q0) @ self.h0), 1e-6))])
        if self.h1 is not None:
            parts.append([math.log(max(float((self.qn - q[-2]) @ self.h1), 1e-6))])
        return np.concatenate(parts)

    def unpack(self, x: np.ndarray) -> np.ndarray:
        q = np.empty((self.n, 2))
        q[0], q[-1] = self.q0, self.qn
        m = 2 * (self.hi - self.lo)
        q[self.lo:self.hi] = x[:m].reshape(-1, 2)
        k = m
        if self.h0 is not None:
            q[1] = self.q0 + math.exp(x[k]) * self.h0
            k += 1
        if self.h1 is not None:
            q[-2] = self.qn - math.exp(x[k]) * self.h1
        return q

    def grad(self, q: np.ndarray, g: np.ndarray) -> np.ndarray:
        """Gradient with respect to the packed variables from the gradient over all points."""
        parts = [g[self.lo:self.hi].ravel()]
        if self.h0 is not None:
            parts.append([float(g[1] @ self.h0) * float((q[1] - self.q0) @ self.h0)])
        if self.h1 is not None:
            parts.append([-float(g[-2] @ self.h1) * float((self.qn - q[-2]) @ self.h1)])
        return np.concatenate(parts)

    def pin(self, q: np.ndarray) -> np.ndarray:
        """q with its pinned points put back on their rays (after crossover or mutation)."""
        return self.unpack(self.pack(q))


class SmoothGA:
    """The default algorithm; see the module docstring."""

    penalty_growth = 2.0  # the constraint weight's factor per generation

    def __init__(self, ctx: Context) -> None:
        self.ctx = ctx
        self.config = ctx.config
        self.kmax = ctx.kappa
        self.reach = max(1, int(math.ceil(ctx.radius + MARGINS[-1])))
        self.clear = ctx.ws.obstacles.local(self.reach)

    # -- seeds ---------------------------------------------------------------------------------
    def _waypoint_paths(self) -> Generator[Phase, None, list[np.ndarray]]:
        ctx = self.ctx
        paths = [np.array(ctx.bound.points, dtype=float)]
        if ctx.radius > 0:
            yield Phase("seed", "the shortest path that keeps the clearance")
            search = shortest.conservative_path(ctx.ws, ctx.start, ctx.goal, ctx.radius)
            while True:
                try:
                    next(search)
                except StopIteration as stop:
                    cons = stop.value
                    break
                yield Phase("seed", "the shortest path that keeps the clearance")
            if cons is not None:
                paths.insert(0, np.array(cons.points, dtype=float))
        return paths

    def _polygon(self, waypoints: np.ndarray) -> np.ndarray:
        ctx, cfg = self.ctx, self.config
        headings = (ctx.start_heading, ctx.goal_heading)
        if self.kmax is None and headings == (None, None):
            base = seeding.corner_polygon(waypoints, 1.0, 0.25)
        else:
            rho = SEED_SLACK / self.kmax if self.kmax is not None else 1.0
            base = seeding.polygon_along(seeding.turning_path(waypoints, rho, *headings))
        if cfg.control_points:
            base = seeding.resample(base, cfg.control_points + 2)
        return base

    # -- objective -----------------------------------------------------------------------------
    def objective(self, n: int, margin: float, share: float) -> Objective:
        return Objective(n, self.clear, self.ctx.radius + margin,
                         None if self.kmax is None else self.kmax * share, self.config.samples)

    def _polish(self, obj: Objective, layout: Layout, q: np.ndarray, weight: float,
                iters: int) -> np.ndarray:
        # curvature excess is measured relative to the limit, so its weight is scaled
        kweight = weight / max(obj.kmax or 1.0, 1e-9) ** 2

        def fun(x: np.ndarray) -> tuple[float, np.ndarray]:
            full = layout.unpack(x)
            f, g = obj.value_grad(full, weight, kweight)
            return f, layout.grad(full, g)

        x, _ = lbfgs(fun, layout.pack(q), iters)
        return layout.unpack(x)

    @staticmethod
    def _score(obj: Objective, q: np.ndarray) -> tuple[float, float, int]:
        """(summed squared violations, length, number of violating samples)."""
        c, k, count = obj.violation(q)
        return c + k, obj.length(q), count

    # -- the GA --------------------------------------------------------------------------------
    def steps(self, rng: np.random.Generator) -> Iterator[Step | Phase]:
        cfg, ctx = self.config, self.ctx
        yield Phase("seed", "laying the initial control points")
        waypoints = yield from self._waypoint_paths()
        bases = [self._polygon(w) for w in waypoints]
        if len(bases) > 1 and len(bases[0]) == len(bases[1]) and np.allclose(bases[0], bases[1]):
            bases = bases[:1]
        headings = (ctx.start_heading, ctx.goal_heading)
        layouts = {len(b): Layout(b, *headings) for b in bases}
        objectives = {n: self.objective(n, MARGINS[0], K_SHARE[0]) for n in layouts}
        weight = cfg.penalty
        sigma = 0.15
        pop: list[np.ndarray] = []
        while len(pop) < cfg.population:
            base = bases[len(pop) % len(bases)]
            if len(pop) < len(bases):
                pop.append(base.copy())
                continue
            noise = rng.normal(0.0, sigma, base.shape)
            noise[0] = noise[-1] = 0.0
            pop.append(layouts[len(base)].pin(base + noise))
        yield Phase("seed", "first polish of the population")
        pop = [self._polish(objectives[len(q)], layouts[len(q)], q, weight, 15) for q in pop]
        scores = [self._score(objectives[len(q)], q) for q in pop]
        best: Candidate | None = None
        best_key: tuple[int, float, float] | None = None
        for gen in range(cfg.generations + 1):
            if gen > 0:
                weight = min(weight * self.penalty_growth, 1e7)
                children = []
                for _ in range(cfg.population):
                    a, b = _tournament(scores, rng), _tournament(scores, rng)
                    child = pop[a].copy()
                    if rng.random() < cfg.crossover and len(pop[b]) == len(child):
                        w = rng.random(len(child))[:, None]
                        child = w * pop[a] + (1 - w) * pop[b]
                    n = len(child)
                    if rng.random() < cfg.mutation:
                        i = rng.integers(1, n - 1)
                        lo, hi = max(i - 2, 1), min(i + 3, n - 1)
                        child[lo:hi] += rng.normal(0.0, sigma, (hi - lo, 2))
                    child = layouts[n].pin(child)
                    children.append(self._polish(objectives[n], layouts[n], child, weight, 6))
                merged = pop + children
                merged_scores = scores + [self._score(objectives[len(q)], q) for q in children]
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

    def finish(self, best: Candidate) -> Generator[Phase, None, np.ndarray]:
        """Polish the best curve and have it judged; widen the margins until the verdict holds.

        Returns the first accepted curve, or else the one judged last."""
        ctx = self.ctx
        q = best.points
        layout = Layout(q, ctx.start_heading, ctx.goal_heading)
        for margin, share in zip(MARGINS, K_SHARE):
            yield Phase("polish", f"polishing with a margin of {margin:g} cell")
            q = self._polish(self.objective(len(q), margin, share), layout, q, 1e6, 60)
            yield Phase("polish", "judging the polished path")
            if ctx.judge(q).feasible:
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
