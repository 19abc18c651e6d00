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
  shorter beats longer -- feasible to a tolerance, :data:`NEAR_FEASIBLE` (the
  epsilon-constrained method).
* **Local refinement.** Every generation each child takes a few L-BFGS steps on the penalised
  length with the analytic gradient (Lamarckian: the improved genes are kept), and the elite
  keeps the best individual (elitism never worsens the best).
* **Certification loop.** The best curve is polished by damped Gauss-Newton on a banded system
  (:mod:`bgtui.core.algorithms.newton`: linear time in the control points, and converged where
  L-BFGS would need hundreds of iterations on a long curve), the constraint weight raised in
  stages, and judged exactly (the engine's verdict: collision, clearance and curvature). If it
  is rejected -- a constraint can be violated between samples -- the margins grow and the
  points near the violation are polished again, a few times, before anything is reported.
* **Headings.** A start (goal) heading pins the second (second-last) control point to the ray
  along it, so the curve leaves (arrives) exactly along it; only the distance along the ray is
  free.

Everything is in cell units (:mod:`bgtui.core.context`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Generator, Iterator

import numpy as np

from bgtui.core.algorithms import departure, newton, seeding
from bgtui.core.algorithms.layout import Layout, near, pieces_moved_by
from bgtui.core.algorithms.objective import Objective, lbfgs_many_steps, sample_curvature
from bgtui.core.context import Context
from bgtui.core.curves import bezier, spline
from bgtui.core.geometry import collision, shortest
from bgtui.core.geometry.hulls import hull_lower_bounds
from bgtui.core.records import Candidate, Phase, Step
from bgtui.core.steps import relay


#: clearance margins (cells), widened in turn where the verdict finds a collision; no wider,
#: as in a one-cell corridor a robot of 0.2 cell has only 0.3 either side of the middle
MARGINS = (0.02, 0.05, 0.1, 0.2)
#: shares of the curvature limit the objective aims at, lowered in turn while the verdict finds
#: the curvature too high (constraints hold at samples; the curve between them may bend more)
K_SHARE = (0.99, 0.97, 0.94, 0.9)
#: the final polish and each repair: Gauss-Newton tries at rising shares of the weight
#: (a stiff penalty is reached by continuation: each stage starts where the last converged)
NEWTON_SCHEDULE = ((1e-3, 20), (1e-1, 6), (1.0, 6))
#: L-BFGS iterations a round of the fallback finish (see SmoothGA.finish)
LBFGS_ITERS = 100
#: local repairs after the final polish, at most
REPAIR_ROUNDS = 11
#: ... in the L-BFGS fallback when the samples see the defect: its first polish only (see
#: SmoothGA.finish)
SEEN_ROUNDS = 0
#: constraint samples a piece, over the GA's: the final polish twice as many (the verdict looks
#: between them too), a local repair six times (a few pieces: cheap), so that it closes the
#: gaps between samples rather than widening margins a narrow corridor does not have
POLISH_DENSITY = 2
REPAIR_DENSITY = 6
#: seed turning radius over the limit's: the B-spline bends ~3 % harder than its polygon
SEED_SLACK = 1.1
#: turning radii (cells) a heading's departure may take without a curvature limit
DEPARTURE_RADII = (1.0, 0.5, 0.25, 0.1)
#: the seed keeps at least this clearance (cells), so its legs do not graze corners
SEED_CLEARANCE = 0.05


#: a summed squared violation (cells^2; curvature relative to the limit) this small ranks as
#: none: with a curvature limit of exactly 1 / clearance, where hugging a corner needs just the
#: limit's curvature, the short curves all kept a few samples a hair over (3e-6) and the one
#: clear individual, a detour 19 % longer, ranked first and was polished (22 % over the bound
#: on the paper map, against 0.4 % at a limit of 0.45); the final polish and the exact verdict
#: decide feasibility, not the ranking
NEAR_FEASIBLE = 1e-4

#: the GA's constraint weight never exceeds this (it starts at ``--penalty`` and grows by
#: :attr:`SmoothGA.penalty_growth` each generation): beyond it the hinge terms only lose the
#: length's precision
MAX_WEIGHT = 1e7

#: curvature limits (1/cell) from this one on are no limit to the optimiser: its penalty's
#: weight, weight / K^2, is nothing already, and its turning radius too small to lay a seed by
KMAX_IN_EFFECT = 1e9

#: constraint samples the GA evaluates at once across individuals of one family, at most
#: (whole individuals, at least one): enough to share numpy's per-call overhead among a short
#: curve's children, few enough that a step stays short
BATCH_SAMPLES = 16384

#: individuals bred, set up for a polish or unpacked after it a step, at most (a population
#: of 20,000 was bred in one 1 s step, which escape waited for)
BREED_STEP = 256

#: control points either side of a bend (or a violation) that the optimiser may move
SPAN = 4
#: below this share of free points a polish evaluates only the pieces they bend
LOCAL_SHARE = 0.6


class Family:
    """Individuals grown from one seed polygon: same length, same free points (those near its
    bends -- straight legs between them are already where the optimum has them), and one
    objective over just the pieces those points bend. ``fixed_length`` is the rest."""

    @classmethod
    def grow(cls, ga: "SmoothGA", base: np.ndarray) -> Generator[Phase, None, "Family"]:
        """The family of ``base``, yielding between its objectives (on a long curve with many
        samples each takes a while: 0.33 s unstoppable on a 128x128 maze at --samples 32)."""
        fam = cls.__new__(cls)
        yield from fam._grow(ga, base)
        return fam

    def _grow(self, ga: "SmoothGA", base: np.ndarray) -> Generator[Phase, None, None]:
        step = Phase("seed", "laying the initial control points")
        ctx = ga.ctx
        n = len(base)
        self.n = n
        d = np.diff(base, axis=0)
        ang = np.abs(np.arctan2(d[:-1, 0] * d[1:, 1] - d[:-1, 1] * d[1:, 0],
                                np.einsum("ij,ij->i", d[:-1], d[1:])))
        bends = np.flatnonzero(ang > 1e-3) + 1
        full = ga.objective(n, MARGINS[0], K_SHARE[1])
        yield step
        bad = self._bad_pieces(full, base)
        self.bends_too_hard = full.kvec is not None and bool(
            (np.abs(sample_curvature(*full._parts(base)[3:])[0]) > full.kvec).any())
        yield step
        free = near(np.concatenate([bends, bad, bad + 3, [1, n - 2]]), n, SPAN)
        if free.mean() > LOCAL_SHARE:
            free[:] = True
        self.layout = Layout(base, ctx.start_heading, ctx.goal_heading, free)
        self.pieces = pieces_moved_by(self.layout.free, n) if not free.all() else None
        self.obj = ga.objective(n, MARGINS[0], K_SHARE[1], self.pieces)
        yield step
        if self.pieces is None:
            self.fixed_length = 0.0
        else:
            rest = np.setdiff1d(np.arange(n - 3), self.pieces)
            self.fixed_length = (ga.objective(n, MARGINS[0], K_SHARE[1], rest).length(base)
                                 if len(rest) else 0.0)

    @staticmethod
    def _bad_pieces(obj: Objective, q: np.ndarray) -> np.ndarray:
        """Pieces with a violated constraint sample."""
        _, _, pts, p1, p2 = obj._parts(q)
        d, _, _ = obj.clear.active(pts, obj.threshold)
        bad = d < obj.threshold
        if obj.kvec is not None:
            bad |= np.abs(sample_curvature(p1, p2)[0]) > obj.kvec
        return np.unique(np.flatnonzero(bad) // obj.nc)

    def score(self, q: np.ndarray) -> tuple[float, float, int]:
        """(summed squared violations, length, number of violating samples)."""
        length, (c, k, count) = self.obj.length_and_violation(q)
        return c + k, length + self.fixed_length, count


class SmoothGA:
    """The default algorithm; see the module docstring."""

    #: the constraint weight's factor per generation. It was 2: the weight ranking a
    #: generation reached 100 x 2^8 by the last, which put a near-feasible curve's last hair
    #: of violation (fixed by the polish anyway) above centimetres of length, so the GA bred
    #: towards curves that keep away from corners; the polish, started there, settled longer.
    #: In paired runs 1.25 was no worse on any group and better on most: paper map 60 runs,
    #: median gap 0.348 -> 0.297 %, worst 1.48 -> 0.90 %; with the robot (30) 0.478 -> 0.352 %;
    #: maze.map far queries the same (18 + 18); 84 random and far queries on seven maps 0.024 %
    #: shorter on average (0.17 % longer at worst). The stall rule then ends the GA sooner
    #: (4.3 of 8 generations, from 6.1). A constant weight (1) did as well on the paper map
    #: but worse on maze.map (worst 3.15 % against 2.94 %).
    penalty_growth = 1.25

    def __init__(self, ctx: Context) -> None:
        self.ctx = ctx
        self.config = ctx.config
        # the limit to optimise against: one whose turning radius is below a billionth of a
        # cell is none (1e308 per metre is inf per cell: the seed divided by its radius, 0;
        # at 1e306 a heading's way out overflowed), while the verdict still holds it
        self.kmax = ctx.kappa if ctx.kappa is not None and ctx.kappa < KMAX_IN_EFFECT else None
        self.reach = max(1, int(math.ceil(ctx.radius + MARGINS[-1])))
        self.clear = ctx.ws.obstacles.local(self.reach)
        self.families: list[Family] = []
        self._best_family = 0

    # -- seeds ---------------------------------------------------------------------------------
    def _families(self) -> Generator[Phase, None, list["Family"]]:
        """The seed families, each grown from the shortest path round obstacles grown by the
        square around the robot's disk (so it keeps the clearance everywhere):

        * at the robot's radius plus the GA's first margin (at least a hair's breadth): hugs
          every corner, best where the turns have room;
        * if that seed has to bend harder than the turning radius somewhere (corners too close
          for circles of that radius), also at a wider clearance (+0.3 cell, else +0.15): it
          keeps off the walls in narrow corridors, where turns that wide only fit near the
          middle;
        * the lower bound's own path when the square growth closes a route that the disk
          leaves open (squares are fatter) or makes it much longer.
        """
        ctx = self.ctx
        radius = max(ctx.radius + 2 * MARGINS[0], SEED_CLEARANCE)
        tight = yield from self._conservative(radius)
        fams: list[Family] = []
        if tight is not None:
            base = yield from self._polygon(np.array(tight.points), radius)
            fams.append((yield from Family.grow(self, base)))
        if self.kmax is not None and (not fams or fams[0].bends_too_hard):
            for r in (ctx.radius + 0.3, ctx.radius + 0.15):
                wide = yield from self._conservative(r)
                if wide is not None:
                    base = yield from self._polygon(np.array(wide.points), r)
                    fams.append((yield from Family.grow(self, base)))
                    break
        bound = ctx.bound
        if tight is None or tight.length > 1.01 * bound.length + 2 * radius:
            base = yield from self._polygon(np.array(bound.points, dtype=float))
            fams.append((yield from Family.grow(self, base)))
        return fams

    def _conservative(self, radius: float) -> Generator[Phase, None, shortest.ShortestPath | None]:
        ctx = self.ctx
        search = shortest.conservative_path(ctx.ws, ctx.start, ctx.goal, radius,
                                            np.asarray(ctx.bound.points, dtype=float))
        while True:
            yield Phase("seed", f"the shortest path keeping {radius:.3g} "
                                f"cell{'s' if radius > 1 else ''}")
            try:
                next(search)
            except StopIteration as stop:
                return stop.value

    def _polygon(self, waypoints: np.ndarray, grown: float = 0.0
                 ) -> Generator[Phase, None, np.ndarray]:
        """The seed polygon along ``waypoints`` (a generator: a heading's way out may take a
        search, which yields so that it can be stopped)."""
        ctx, cfg = self.ctx, self.config
        headings = (ctx.start_heading, ctx.goal_heading)
        if self.kmax is None and headings == (None, None):
            base = seeding.corner_polygon(waypoints, 1.0, 0.25)
        else:
            rho = SEED_SLACK / self.kmax if self.kmax is not None else 1.0
            keep = ctx.radius + 2 * MARGINS[0] if grown > 0 else 0.0
            if headings == (None, None):
                pieces = seeding.turning_path(waypoints, rho, grown=grown, keep=keep)
            else:
                search = departure.headed_path(waypoints, rho, *headings, self._radii(),
                                               self._clear_test(waypoints), grown, keep,
                                               widest=self.kmax is not None)
                pieces = yield from relay(search, Phase("seed", "a way out along the heading"))
            base = seeding.polygon_along(pieces)
        if cfg.control_points:
            base = seeding.resample(base, cfg.control_points + 2)
        return base

    def _radii(self) -> tuple[float, ...]:
        """Turning radii a heading's departure (arrival) may take, widest first: the seed's,
        then the limit's own; without a limit, tighter and tighter."""
        if self.kmax is None:
            return DEPARTURE_RADII
        return (SEED_SLACK / self.kmax, 1.0 / self.kmax)

    def _clear_test(self, waypoints: np.ndarray) -> Callable[[np.ndarray], np.ndarray]:
        """Whether points keep the seed's clearance (the robot's radius and twice the first
        margin, at least SEED_CLEARANCE), or what the start and goal themselves have if less."""
        obstacles = self.ctx.ws.obstacles
        want = max(self.ctx.radius + 2 * MARGINS[0], SEED_CLEARANCE)
        ends = obstacles.distance(np.asarray(waypoints, dtype=float)[[0, -1]], cap=want + 1.0)[0]
        need = min(want, 0.999 * float(ends.min()))

        def clear(pts: np.ndarray) -> np.ndarray:
            return obstacles.distance(pts, cap=need + 1.0)[0] >= need
        return clear

    # -- objective -----------------------------------------------------------------------------
    def objective(self, n: int, margin: float | np.ndarray, share: float | np.ndarray,
                  pieces: np.ndarray | None = None, per_piece: int | None = None) -> Objective:
        return Objective(n, self.clear, self.ctx.radius + np.asarray(margin),
                         None if self.kmax is None else self.kmax * np.asarray(share),
                         per_piece or self.config.samples, pieces)

    def _polish(self, obj: Objective, layout: Layout, q: np.ndarray, weight: float,
                iters: int, phase: str, detail: str) -> Generator[Phase, None, np.ndarray]:
        """L-BFGS on the free points; yields ``Phase(phase, detail)`` every few hundredths of
        a second so the driver can report it and stop it."""
        (out,) = yield from self._polish_many(obj, layout, [q], weight, iters, phase, detail)
        return out

    def _polish_many(self, obj: Objective, layout: Layout, qs: list[np.ndarray],
                     weight: float, iters: int, phase: str, detail: str
                     ) -> Generator[Phase, None, list[np.ndarray]]:
        """:meth:`_polish` of several polygons over one objective and free set, each exactly
        as alone, in lockstep (:func:`lbfgs_many_steps`): polygons of a short curve are
        evaluated together, :data:`BATCH_SAMPLES` constraint samples at a time, since alone
        an evaluation is mostly numpy's overhead (a GA's four children on a 256 x 256 map:
        about 1,000 samples each)."""
        # curvature excess is measured relative to the limit, so its weight is scaled
        kweight = _curvature_weight(weight, obj.kmax)
        group = max(1, BATCH_SAMPLES // max(1, len(obj.threshold)))
        layouts, starts = [], []
        for i, q in enumerate(qs):           # (20,000 individuals took 0.2 s to set up)
            if i % BREED_STEP == BREED_STEP - 1:
                yield Phase(phase, detail)
            layouts.append(layout.rebase(q))
            starts.append(layouts[-1].pack(q))

        def fun(runs: list[int], xs: list[np.ndarray]) -> list[tuple[float, np.ndarray]]:
            full = np.stack([layouts[r].unpack(x) for r, x in zip(runs, xs)])
            f, g = obj.value_grad_many(full, weight, kweight)
            return [(f[j], layouts[r].grad(full[j], g[j])) for j, r in enumerate(runs)]

        found = yield from relay(lbfgs_many_steps(fun, starts, iters, group=group),
                                 Phase(phase, detail))
        out = []
        for i, (lay, (x, _)) in enumerate(zip(layouts, found)):
            if i % BREED_STEP == BREED_STEP - 1:
                yield Phase(phase, detail)
            out.append(lay.unpack(x))
        return out

    def _polish_family_wise(self, pop: list[tuple[int, np.ndarray]], weight: float,
                            iters: int, phase: str, detail: str
                            ) -> Generator[Phase, None, list[tuple[int, np.ndarray]]]:
        """:meth:`_polish_many` of each family's individuals of ``pop`` ((family, points)),
        which come back in their order."""
        out: list[tuple[int, np.ndarray] | None] = [None] * len(pop)
        for f in sorted({f for f, _ in pop}):
            at = [i for i, (g, _) in enumerate(pop) if g == f]
            fam = self.families[f]
            done = yield from self._polish_many(fam.obj, fam.layout, [pop[i][1] for i in at],
                                                weight, iters, phase, detail)
            for i, q in zip(at, done):
                out[i] = (f, q)
            yield Phase(phase, detail)
        return [item for item in out if item is not None]

    def _newton(self, obj: Objective, layout: Layout, q: np.ndarray, weight: float,
                phase: str, detail: str) -> Generator[Phase, None, np.ndarray]:
        """Damped Gauss-Newton (:mod:`bgtui.core.algorithms.newton`) on the free points, with
        the same weights as :meth:`_polish`; yields ``Phase(phase, detail)`` as it goes."""
        for share, tries in NEWTON_SCHEDULE:
            w = weight * share
            kweight = _curvature_weight(w, obj.kmax)
            q = yield from relay(newton.gauss_newton_steps(obj, layout, q, w, kweight, tries),
                                 Phase(phase, detail))
        return q

    # -- the GA --------------------------------------------------------------------------------
    def steps(self, rng: np.random.Generator) -> Iterator[Step | Phase]:
        cfg = self.config
        yield Phase("seed", "laying the initial control points")
        self.families = yield from self._families()
        fams = self.families
        weight = min(cfg.penalty, MAX_WEIGHT)
        report = reporting_weight(cfg.penalty, self.penalty_growth, cfg.generations)
        sigma = 0.15
        pop: list[tuple[int, np.ndarray]] = []          # (family, control points)
        while len(pop) < cfg.population:
            if len(pop) % BREED_STEP == BREED_STEP - 1:    # a big population: a step a batch
                yield Phase("seed", "the initial population")
            f = len(pop) % len(fams)
            base = fams[f].layout.base
            if len(pop) < len(fams):
                pop.append((f, base.copy()))
                continue
            free = fams[f].layout.free
            noisy = base.copy()
            noisy[free] += rng.normal(0.0, sigma, (len(free), 2))
            pop.append((f, noisy))
        yield Phase("seed", "first polish of the population")
        pop = yield from self._polish_family_wise(pop, weight, 15, "seed",
                                                  "first polish of the population")
        scores = []
        for f, q in pop:
            scores.append(fams[f].score(q))
            # scoring is a step of its own: a long curve's four took 0.13 s
            yield Phase("seed", "first polish of the population")
        best: Candidate | None = None
        best_key: tuple[int, float, float] | None = None
        for gen in range(cfg.generations + 1):
            if gen > 0:
                weight = min(weight * self.penalty_growth, MAX_WEIGHT)
                children, child_scores = [], []
                for _ in range(cfg.population):
                    if len(children) % BREED_STEP == BREED_STEP - 1:
                        yield Phase("GA", f"generation {gen}: breeding the children")
                    a, b = _tournament(scores, rng, report), _tournament(scores, rng, report)
                    f, child = pop[a][0], pop[a][1].copy()
                    if rng.random() < cfg.crossover and pop[b][0] == f:
                        w = rng.random(len(child))[:, None]
                        child = w * pop[a][1] + (1 - w) * pop[b][1]
                    fam = fams[f]
                    if rng.random() < cfg.mutation and len(fam.layout.free):
                        i = int(fam.layout.free[rng.integers(len(fam.layout.free))])
                        lo, hi = max(i - 2, 1), min(i + 3, fam.n - 1)
                        child[lo:hi] += rng.normal(0.0, sigma, (hi - lo, 2))
                    children.append((f, child))
                children = yield from self._polish_family_wise(
                    children, weight, 6, "GA", f"generation {gen}: polishing the children")
                for f, child in children:
                    # scoring is a step of its own: a long curve's four took 0.13 s
                    child_scores.append(fams[f].score(child))
                    yield Phase("GA", f"generation {gen}: child {len(child_scores)}")
                merged = pop + children
                merged_scores = scores + child_scores
                order = sorted(range(len(merged)),
                               key=lambda i: _rank_key(merged_scores[i], report))
                pop = [merged[i] for i in order[: cfg.population]]
                scores = [merged_scores[i] for i in order[: cfg.population]]
                sigma *= 0.85
            viol = np.array([s[0] for s in scores])
            lengths = np.array([s[1] for s in scores])
            objective = lengths + report * viol      # (see reporting_weight)
            i = int(min(range(len(pop)), key=lambda j: _rank_key(scores[j], report)))
            if best_key is None or _rank_key(scores[i], report) < best_key:
                best_key = _rank_key(scores[i], report)
                self._best_family = pop[i][0]
                best = Candidate(objective=float(objective[i]), length=float(lengths[i]),
                                 hits=scores[i][2], points=pop[i][1].copy(), generation=gen,
                                 feasible=best_key[0] == 0)     # within NEAR_FEASIBLE
            yield Step(generation=gen, best=best, population_best=float(objective.min()),
                       mean=float(objective.mean()), feasible_share=float(np.mean(viol == 0)))

    def finish(self, best: Candidate) -> Generator[Phase, None, np.ndarray]:
        """Polish the best curve and have it judged. Where the verdict (or a dense check) finds
        a collision the clearance margin of those pieces grows, where it finds the curvature too
        high they aim lower, and only the points near them are polished again.

        The polish is Gauss-Newton; should its curve still be rejected after every repair
        (it can settle on a near-cusp between constraint samples that the samples never see,
        or stall on a curvature excess at a heading's end), the whole finish runs again with
        L-BFGS from the same best, whose smaller steps take another way. Where the samples do
        see what is wrong, the repairs have aimed at it already, and the fallback gets
        :data:`SEEN_ROUNDS` repairs, not all: of 20 such fallbacks measured (14 in 320 random
        maps' plans, 6 in the shared maps' heading queries) one rescued its plan, with its
        first polish, while the full run on a hopeless heading took 24 s on a 128 x 128 maze.
        Returns the first accepted curve, or else the Gauss-Newton one."""
        q, feasible = yield from self._finish(best, self._newton)
        if feasible:
            return q
        rounds = SEEN_ROUNDS if self._samples_see_defects(q) else REPAIR_ROUNDS
        q2, feasible = yield from self._finish(best, self._lbfgs, rounds)
        return q2 if feasible else q

    def _samples_see_defects(self, q: np.ndarray) -> bool:
        """Whether :meth:`_dense_violations` finds a collision or a curvature excess on the
        curve of ``q``."""
        bad_c, bad_k = self._dense_violations(q)
        return bool(len(bad_c) or len(bad_k))

    def _lbfgs(self, obj: Objective, layout: Layout, q: np.ndarray, weight: float,
               phase: str, detail: str) -> Generator[Phase, None, np.ndarray]:
        return (yield from self._polish(obj, layout, q, weight, LBFGS_ITERS, phase, detail))

    def _finish(self, best: Candidate, polish: Callable[..., Generator[Phase, None, np.ndarray]],
                rounds: int = REPAIR_ROUNDS) -> Generator[Phase, None, tuple[np.ndarray, bool]]:
        ctx = self.ctx
        q = best.points
        n = len(q)
        fam = self.families[self._best_family] if self.families else None
        if fam is not None and fam.n != n:
            fam = None
        layout = fam.layout if fam is not None else Layout(q, ctx.start_heading,
                                                           ctx.goal_heading)
        pieces = fam.pieces if fam is not None else None
        m_level = np.zeros(n - 3, dtype=np.int64)
        k_level = np.zeros(n - 3, dtype=np.int64)
        for round_ in range(1 + rounds):
            yield Phase("polish", f"polishing {n - 3 if pieces is None else len(pieces)} pieces")
            density = POLISH_DENSITY if round_ == 0 else REPAIR_DENSITY
            obj = self.objective(n, np.take(MARGINS, m_level), np.take(K_SHARE, k_level),
                                 pieces, density * self.config.samples)
            q = yield from polish(obj, layout, q, 1e5, "polish", "polishing the best path")
            yield Phase("polish", "judging the polished path")
            verdict = yield from relay(ctx.judge(q), Phase("polish", "judging the polished path"))
            if verdict.feasible:
                return q, True
            bad_c, bad_k = self._dense_violations(q)
            if not verdict.collision_free and verdict.collision.segment is not None:
                bad_c = np.union1d(bad_c, [verdict.collision.segment])
            if not verdict.curvature_ok and verdict.curvature.segment is not None:
                bad_k = np.union1d(bad_k, [verdict.curvature.segment])
            bad = np.union1d(bad_c, bad_k).astype(np.int64)
            if not len(bad):
                break
            for which, level, cap in ((bad_c, m_level, len(MARGINS)),
                                      (bad_k, k_level, len(K_SHARE))):
                if len(which):
                    grow = near(np.asarray(which, dtype=np.int64), n - 3, 2)
                    level[grow] = np.minimum(level[grow] + 1, cap - 1)
            free = near(np.concatenate([bad, bad + 3]), n, SPAN)
            layout = Layout(q, ctx.start_heading, ctx.goal_heading, free)
            pieces = pieces_moved_by(layout.free, n)
        return q, False

    def _dense_violations(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Pieces that collide (decided exactly, piece by piece, for those that 24 samples
        find within a tenth of a cell of the clearance and whose hull does not keep it: a
        curve that grazes a corner between samples is found too, not one verdict at a time)
        and pieces where 24 samples find the curvature over the limit."""
        ctx = self.ctx
        blocks = spline.local_extraction(len(q))
        idx = np.arange(len(blocks))[:, None] + np.arange(4)[None, :]
        ctrl = blocks @ q[idx]                                      # (K, 4, 2)
        t = np.linspace(0.0, 1.0, 24)
        pts = bezier.evaluate(ctrl, t).reshape(-1, 2)
        d = ctx.ws.obstacles.distance(pts, cap=ctx.radius + 1.0)[0].reshape(len(ctrl), -1)
        close = np.flatnonzero(d.min(axis=1) <= ctx.radius + 0.1)
        if len(close):          # a piece whose control polygon's hull keeps clear is clear
            lb = hull_lower_bounds(ctx.ws.obstacles, ctrl[close], ctx.radius + 1.0)
            close = close[lb <= ctx.radius]
        bad_c = np.array([k for k in close.tolist() if not collision.certify(
            bezier.Path.single(ctrl[k]), ctx.ws.obstacles, ctx.radius).feasible],
            dtype=np.int64)
        bad_k = np.empty(0, dtype=np.int64)
        if self.kmax is not None:
            k = np.abs(bezier.curvature(ctrl, t))
            bad_k = np.unique(np.flatnonzero((k > self.kmax).ravel()) // len(t))
        return bad_c, bad_k

    def build_path(self, points: np.ndarray) -> bezier.Path:
        return spline.to_path(points)


def reporting_weight(penalty: float, growth: float, generations: int) -> float:
    """The constraint weight of the GA's last generation, at which every generation's
    objectives are reported (Fig. 4, the history, the result's ``objective``). The weight the
    GA works with grows each generation, so objectives taken at it do not compare: on
    maze-128, when it doubled, the best stayed at its generation-0 value while the
    population's best and mean doubled, though the violation fell 922 -> 321 over the run."""
    weight = min(penalty, MAX_WEIGHT)
    for _ in range(generations):          # as the GA grows it, so the figures are its own
        grown = min(weight * growth, MAX_WEIGHT)
        if grown == weight:               # at the cap (within ~3,200 generations of any start)
            break
        weight = grown
    return weight


def _curvature_weight(weight: float, kmax: float | None) -> float:
    """The curvature penalty's weight: ``weight / kmax^2`` (the excess is measured against the
    limit). Divided twice, not by the square: a limit of 1e200 (a turning radius of 1e-200,
    no limit in effect) overflowed squaring it, where its weight is simply 0."""
    k = max(kmax or 1.0, 1e-9)
    return weight / k / k


def _rank_key(score: tuple[float, float, int], weight: float) -> tuple[int, float, float]:
    """Feasibility first, to a tolerance (the epsilon-constrained method): a violation of at
    most :data:`NEAR_FEASIBLE` counts as none, and those rank by their objective at ``weight``
    (the reporting weight, so the best's reported objective never rises while it stays in
    that class; for no violation it is the length); others by less violation, then length."""
    viol, length, _ = score
    if viol <= NEAR_FEASIBLE:
        return (0, 0.0, length + weight * viol)
    return (1, viol, length)


def _tournament(scores: list[tuple[float, float, int]], rng: np.random.Generator,
                weight: float) -> int:
    i, j = rng.integers(0, len(scores), 2)
    return int(i if _rank_key(scores[i], weight) <= _rank_key(scores[j], weight) else j)
