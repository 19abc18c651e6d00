"""The paper's genetic algorithm, faithfully (Song, Wang, Sheng, Sections III-C to IV).

Readings of the paper this module had to choose (also listed in the README):

* **Chromosome.** K control points (default 8) between the fixed start and goal, each an
  n-bit binary gene holding a cell number of the padded 2^n x 2^n square (8 bits on 16x16),
  genes concatenated, most significant bit first. The curve is ONE Bezier curve of degree K+1
  through start, the K decoded cell centres and goal (Fig. 3 draws a single convex hull).
* **Sampled points.** "penalty ... for each infeasible point of the Bezier curve path": the
  curve is evaluated at ``samples`` (default 100) parameters equally spaced in t on [0, 1],
  endpoints included. A point is infeasible when eq. (8) puts it in an occupied cell, a padding
  cell, or outside the square. For ``--curve polyline`` the same number of points is spread
  equally in a parameter that gives each of the K+1 straight pieces an equal share.
* **Objective.** ``L + penalty * hits`` (the reciprocal of eq. 9's fitness), L the arc length
  (16-point Gauss-Legendre on 4 pieces for the Bezier curve, exact for the polyline).
* **Generations.** Generation 0 is the random initial population (uniform random bits);
  each of the ``generations`` that follow is roulette selection of P parents (eq. 10),
  single-point crossover of consecutive pairs with probability 0.5, then a one-bit complement
  in each chromosome with probability 0.1. No elitism: the paper names none, so the
  population's best can be lost; the best chromosome ever seen is tracked and returned.
* **Minimal generation** (Table I) is the first generation whose best-so-far objective equals
  the final best.
* **Redundant control points** (Remark 3): in the returned result a control point that
  coincides with an earlier one (or with the start or goal) is removed. That changes the curve,
  so the exported length, curvature and feasibility are those of the reduced curve.
"""

from __future__ import annotations

from collections.abc import Generator, Iterator

import numpy as np

from bgtui.core.algorithms import operators
from bgtui.core.context import Context
from bgtui.core.curves import bezier
from bgtui.core.geometry.obstacles import RasterHits
from bgtui.core.model.grid import Grid
from bgtui.core.records import Candidate, Phase, Step


#: a gene's cell centre this close (cells) to the start or the goal is that end (Remark 3)
SAME_END = 1e-9
#: curve points (individuals x (samples + 64)) evaluated a step, at most: a population of
#: 100,000 took 0.4 s a generation in one step, which escape waited for
EVAL_POINTS = 2_000_000

def _polyline_params(count: int, pieces: int) -> tuple[np.ndarray, np.ndarray]:
    u = np.linspace(0.0, float(pieces), count)
    seg = np.minimum(np.floor(u).astype(np.int64), pieces - 1)
    return seg, u - seg


class PaperGA:
    """Drives the paper's GA one generation at a time; see the module docstring."""

    def __init__(self, ctx: Context) -> None:
        config = ctx.config
        self.config = config
        # cell units: genes decode to cell centres (c + 1/2, r + 1/2); the penalty per sampled
        # point is the paper's (map units) over the cell size, so the objective is the paper's
        # divided by the cell size and roulette draws exactly as it would in map units
        self.grid = Grid(ctx.ws.occ, cell_size=1.0)
        self.penalty = config.penalty / ctx.problem.grid.cell_size
        self.bits = self.grid.bits
        self.k = config.control_points
        self.occ = self.grid.padded()
        self._hits = RasterHits(self.occ, 1.0)  # eq. 8 on the padded square, cell units
        self.start = np.array(ctx.start)
        self.goal = np.array(ctx.goal)
        t = np.linspace(0.0, 1.0, config.samples)
        nodes, self._gl_w = bezier.gauss_nodes()
        # sample points and Gauss-Legendre velocities from one matrix, (S + 64, K + 2), applied
        # to the x and the y coordinates of the whole population at once
        self._basis = np.vstack([bezier.bernstein(self.k + 1, t),
                                 bezier.derivative_basis(self.k + 1, nodes)])
        self._basis_t = np.ascontiguousarray(self._basis.T)
        self._s = len(t)
        self._poly = _polyline_params(config.samples, self.k + 1)

    # -- evaluation -------------------------------------------------------------------------
    def control_polygons(self, genes: np.ndarray) -> np.ndarray:
        """(P, K+2, 2): start, decoded cell centres, goal."""
        p = len(genes)
        pts = np.empty((p, self.k + 2, 2))
        pts[:, 0] = self.start
        pts[:, -1] = self.goal
        pts[:, 1:-1] = self.grid.gene_centers(genes)
        return pts

    def evaluate(self, ctrl: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Length (P,) and sampled infeasible-point counts (P,) of each individual's path."""
        if self.config.curve == "bezier":
            # x and y apart: one GEMM each on contiguous rows, no interleaved copy
            bt, s = self._basis_t, self._s
            x = np.ascontiguousarray(ctrl[..., 0]) @ bt
            y = np.ascontiguousarray(ctrl[..., 1]) @ bt
            length = np.sqrt(x[:, s:] ** 2 + y[:, s:] ** 2) @ self._gl_w
            return length, self._hits.of_xy(x[:, :s], y[:, :s])
        seg, frac = self._poly
        a, b = ctrl[:, seg], ctrl[:, seg + 1]
        samples = a + (b - a) * frac[None, :, None]
        length = np.linalg.norm(np.diff(ctrl, axis=1), axis=2).sum(axis=1)
        return length, self._hits(samples)

    # -- the loop ---------------------------------------------------------------------------
    def evaluate_steps(self, genes: np.ndarray, phase: Phase
                       ) -> Generator[Phase, None, tuple[np.ndarray, np.ndarray]]:
        """:meth:`evaluate` of the decoded ``genes``, :data:`EVAL_POINTS` curve points a step
        (yielding ``phase`` between them); one step for a population that small."""
        rows = max(1, EVAL_POINTS // (self._s + len(self._gl_w)))
        if len(genes) <= rows:
            return self.evaluate(self.control_polygons(operators.decode(genes, self.k,
                                                                        self.bits)))
        lengths, hits = [], []
        for lo in range(0, len(genes), rows):
            part = self.evaluate(self.control_polygons(
                operators.decode(genes[lo : lo + rows], self.k, self.bits)))
            lengths.append(part[0])
            hits.append(part[1])
            yield phase
        return np.concatenate(lengths), np.concatenate(hits)

    def steps(self, rng: np.random.Generator) -> Iterator[Step | Phase]:
        cfg = self.config
        first = Phase("seed", "the initial population")
        yield first
        pop = rng.integers(0, 2, size=(cfg.population, self.k * self.bits), dtype=np.uint8)
        length, hits = yield from self.evaluate_steps(pop, first)
        best: Candidate | None = None
        gen = 0
        while True:
            objective = length + self.penalty * hits
            i = int(np.argmin(objective))
            if best is None or objective[i] < best.objective:
                points = self.control_polygons(operators.decode(pop[i:i + 1], self.k,
                                                                self.bits))[0]
                best = Candidate(objective=float(objective[i]), length=float(length[i]),
                                 hits=int(hits[i]), points=points, generation=gen)
            yield Step(generation=gen, best=best, population_best=float(objective[i]),
                       mean=float(objective.mean()),
                       feasible_share=np.count_nonzero(hits == 0) / len(hits))
            if gen == cfg.generations:
                return
            # the next generation: roulette on fitness 1 / objective (eq. 9, 10), then operators
            picks = operators.roulette(1.0 / objective, cfg.population, rng)
            parents = pop[picks]
            pop = operators.single_point_crossover(parents, cfg.crossover, rng)
            pop = operators.bit_flip_mutation(pop, cfg.mutation, rng)
            length, hits = yield from self._evaluate_children(
                pop, parents, picks, length, hits, Phase("GA", f"generation {gen + 1}"))
            gen += 1

    def _evaluate_children(self, pop: np.ndarray, parents: np.ndarray, picks: np.ndarray,
                           length: np.ndarray, hits: np.ndarray, phase: Phase
                           ) -> Generator[Phase, None, tuple[np.ndarray, np.ndarray]]:
        """Lengths and hits of the new population ``pop``.

        A child that neither crossover nor mutation changed (about half of them with the
        paper's probabilities, more as the population converges) is its parent, already
        evaluated: it takes the parent's figures, and only the changed children are decoded
        and evaluated. The random stream is untouched. The figures are the same up to the
        last bits: a BLAS product's rounding depends a little on the batch it is computed in,
        so a history value may differ by about 1e-14 from evaluating everyone again.
        """
        length, hits = length[picks], hits[picks]
        new = np.flatnonzero((pop != parents).any(axis=1))
        if len(new):
            length[new], hits[new] = yield from self.evaluate_steps(pop[new], phase)
        return length, hits

    def finish(self, best: Candidate) -> Generator[Phase, None, np.ndarray]:
        """Remark 3: drop interior control points coinciding with an earlier point or the goal.

        Genes decode to cell centres exactly; the start and the goal may be points given in
        the map frame, which come to cells through a division (a centre typed as ``@x,y`` on
        0.37 m cells is 6.499999999999999, not 6.5), so they are matched to within
        :data:`SAME_END` of a cell."""
        yield Phase("polish", "Remark 3: removing coincident control points")
        pts = best.points
        start, goal = pts[0], pts[-1]
        keep = [start]
        seen: set[tuple[float, ...]] = set()
        for p in pts[1:-1]:
            at_end = min(np.abs(p - start).max(), np.abs(p - goal).max()) <= SAME_END
            if not at_end and tuple(p) not in seen:
                keep.append(p)
                seen.add(tuple(p))
        keep.append(goal)
        return np.array(keep)

    def build_path(self, points: np.ndarray) -> bezier.Path:
        if self.config.curve == "bezier":
            return bezier.Path.single(points)
        return bezier.Path.polyline(points)

