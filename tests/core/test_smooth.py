"""The default planner: certified feasible, near the exact lower bound, limits honoured."""

import math

import numpy as np
import pytest

from bgtui.core.geometry.collision import certify
from bgtui.core.geometry.obstacles import point_clearance
from bgtui.core.model.config import PlanConfig
from bgtui.core.curves.curvature import certify_curvature
from bgtui.core.engine import Planner
from bgtui.core.model.grid import Grid
from bgtui.core.model.problem import Problem
from bgtui.core.geometry.nearby import LocalDistance
from bgtui.io.bundled import path_of
from bgtui.io.maps import load_map

PAPER = load_map(path_of("paper_fig2.map"))


@pytest.mark.parametrize("start, goal", [(0, 15), (15, 255)])
def test_paper_queries_are_certified_and_within_one_percent(start, goal):
    prob = Problem(PAPER, PAPER.cell(start), PAPER.cell(goal))
    r = Planner(prob, PlanConfig.for_algorithm("bgtui", seed=1)).run_to_end()
    assert r.feasible and certify(r.path, PAPER).feasible
    assert 0.0 <= r.gap + 1e-12 and r.gap < 0.01


def test_curvature_limit_is_certified_on_the_paper_map():
    prob = Problem(PAPER, PAPER.cell(0), PAPER.cell(240))
    r = Planner(prob, PlanConfig.for_algorithm("bgtui", seed=3,
                                               max_curvature=0.1)).run_to_end()
    assert r.feasible and r.max_curvature <= 0.1
    assert certify_curvature(r.path, 0.1).ok
    assert r.length < 247.8467  # the paper's Table I value for this query
    assert r.gap < 0.03


def test_clearance_is_kept_from_every_square_and_the_boundary():
    prob = Problem(PAPER, PAPER.cell(0), PAPER.cell(255))
    r = Planner(prob, PlanConfig.for_algorithm("bgtui", seed=0, clearance=2.0)).run_to_end()
    assert r.feasible
    assert certify(r.path, PAPER, clearance=2.0).feasible
    s = r.path.sample(0.5)
    assert point_clearance(PAPER, np.column_stack([s["x"], s["y"]])).min() >= 2.0


def test_joins_are_c2():
    prob = Problem(PAPER, PAPER.cell(15), PAPER.cell(240))
    r = Planner(prob, PlanConfig.for_algorithm("bgtui", seed=0)).run_to_end()
    from bgtui.core.curves.bezier import derivative
    one, zero = np.array([1.0]), np.array([0.0])
    for a, b in zip(r.path.segments, r.path.segments[1:]):
        assert np.allclose(derivative(a, one), derivative(b, zero), atol=1e-7)
        assert np.allclose(derivative(a, one, 2), derivative(b, zero, 2), atol=1e-6)


def test_elitism_never_worsens_the_best():
    prob = Problem(PAPER, PAPER.cell(0), PAPER.cell(15))
    r = Planner(prob, PlanConfig.for_algorithm("bgtui", seed=2)).run_to_end()
    best = [h.best for h in r.history]
    assert all(b2 <= b1 + 1e-9 for b1, b2 in zip(best, best[1:]))


def test_same_seed_same_result():
    prob = Problem(PAPER, PAPER.cell(240), PAPER.cell(255))
    cfg = PlanConfig.for_algorithm("bgtui", seed=7, generations=3, population=4)
    a, b = Planner(prob, cfg).run_to_end(), Planner(prob, cfg).run_to_end()
    assert np.array_equal(a.control_points, b.control_points) and a.history == b.history


class TestLocalDistance:
    GRID = Grid.from_rows(["...", ".@.", "..."])

    def test_edge_corner_and_inside_distances(self):
        lc = LocalDistance(self.GRID.occupied, 10.0, 1)
        pts = np.array([[15.0, 5.0], [5.0, 5.0], [15.0, 15.0], [12.0, 15.0], [15.0, 25.5]])
        d, g = lc(pts)
        assert d[0] == pytest.approx(5.0)  # below the square: edge distance
        assert d[1] == pytest.approx(5.0)  # the bottom-left boundary is 5 away too
        assert d[2] == pytest.approx(-5.0)  # centre of the square: depth 5
        assert d[3] == pytest.approx(-2.0)
        assert g[3].tolist() == [-1.0, 0.0]  # pushed out through the nearest edge
        assert d[4] == pytest.approx(4.5)  # the top boundary at y = 30
        assert g[4].tolist() == [0.0, -1.0]

    def test_outside_the_map_is_the_border_distance_however_far(self):
        """A point outside the map is as deep as it is far from the border, and pushed back
        in: far out (or in the ring of cells round the map) it once read as clear, or was
        pushed further out, and an optimiser walked a curve off the map."""
        pts = np.array([[-9.0, 15.0], [-1000.0, 15.0], [15.0, 31.0], [45.0, 4000.0],
                        [-5.0, -20.0]])
        for reach in (1, 2):
            lc = LocalDistance(self.GRID.occupied, 10.0, reach)
            d, act, g = lc.active(pts, 0.5)
            assert d.tolist() == pytest.approx([-9.0, -1000.0, -1.0, -3970.0, -20.0])
            order = np.argsort(act)
            assert act[order].tolist() == [0, 1, 2, 3, 4]
            assert g[order].tolist() == [[1.0, 0.0], [1.0, 0.0], [0.0, -1.0], [0.0, -1.0],
                                         [0.0, 1.0]]

    @pytest.mark.parametrize("below", [0.2, 1.5, 4.0, "per point"])
    def test_active_is_exact_below_the_threshold_and_a_bound_above_it(self, below):
        """With a threshold the one-cell path skips points far from their own cell's edges:
        what is below the threshold is exact (against the general path) and active, with its
        gradient; what is not is reported at or above the threshold and is not active."""
        rng = np.random.default_rng(1)
        occ = rng.random((14, 11)) < 0.35
        fast = LocalDistance(occ, 10.0, 1)
        pts = rng.uniform(-3, 113, (5000, 2))
        limit = rng.uniform(0.0, 4.5, len(pts)) if below == "per point" else below
        d, act, g = fast.active(pts, limit)
        exact, grad = fast(pts)                      # no threshold: every distance exact
        lim = np.broadcast_to(limit, d.shape)
        want = np.flatnonzero(exact < np.minimum(lim, 10.0))
        assert np.array_equal(np.sort(act), want) and len(want) > 100
        order = np.argsort(act)
        assert np.array_equal(d[act], exact[act])
        assert np.array_equal(g[order], grad[act[order]])
        rest = np.setdiff1d(np.arange(len(pts)), act)
        assert np.all(d[rest] >= np.minimum(lim[rest], 10.0))
        assert np.all(d[rest] <= exact[rest] + 1e-12)  # a lower bound of the true distance
        skipped = rest[d[rest] < exact[rest] - 1e-12]
        assert len(skipped) > 30                      # the skip is taken, not only allowed

    def test_fast_and_general_paths_agree(self):
        rng = np.random.default_rng(0)
        occ = rng.random((12, 9)) < 0.3
        fast = LocalDistance(occ, 10.0, 1)
        pts = rng.uniform(-3, 100, (4000, 2))
        d1, g1 = fast(pts)
        d2, g2 = fast._general(pts)
        near = (d2 > 0) & (d2 < 10.0)          # free points within reach: one exact answer
        assert near.sum() > 1000
        assert np.allclose(d1[near], d2[near]) and np.allclose(g1[near], g2[near])
        # inside a square or outside the map both say so; the general path measures the
        # depth to the free space itself (the fast one stops at the padding cell's edge)
        assert np.array_equal(d1 <= 0, d2 <= 0)
        assert np.all(d2[d2 < 0] <= d1[d2 < 0] + 1e-12)


def _stuck(monkeypatch, lbfgs_too: bool = False):
    """Gauss-Newton replaced by a polish that returns the chord (it cuts the walls), L-BFGS
    too if ``lbfgs_too``, else counted; the calls made."""
    from bgtui.core.algorithms import smooth

    calls = {"newton": 0, "lbfgs": 0}

    def chord(which):
        def polish(self, obj, layout, q, weight, phase, detail):
            calls[which] += 1
            yield smooth.Phase(phase, detail)
            return np.linspace(q[0], q[-1], len(q))
        return polish

    real_lbfgs = smooth.SmoothGA._lbfgs

    def counted(self, *args):
        calls["lbfgs"] += 1
        return (yield from real_lbfgs(self, *args))

    monkeypatch.setattr(smooth.SmoothGA, "_newton", chord("newton"))
    monkeypatch.setattr(smooth.SmoothGA, "_lbfgs", chord("lbfgs") if lbfgs_too else counted)
    return calls


def test_a_rejected_newton_finish_falls_back_to_lbfgs(monkeypatch):
    """Should the Gauss-Newton polish leave a curve the verdict rejects after every repair, the
    finish runs again with L-BFGS from the GA's best, and its certified curve is returned."""
    from bgtui.core.algorithms import smooth

    calls = _stuck(monkeypatch)
    prob = Problem(PAPER, PAPER.cell(0), PAPER.cell(255))
    r = Planner(prob, PlanConfig.for_algorithm("bgtui", seed=0)).run_to_end()
    assert calls["newton"] == 1 + smooth.REPAIR_ROUNDS and calls["lbfgs"] >= 1
    assert r.feasible and certify(r.path, PAPER).feasible


@pytest.mark.parametrize("seen", [True, False])
def test_the_fallback_is_its_first_polish_for_a_defect_the_samples_see(monkeypatch, seen):
    """Where the samples see what is wrong (the chord through the walls), the repairs aimed at
    it already: the L-BFGS fallback gets SEEN_ROUNDS repairs (none: its first polish only),
    not all (its full run on a hopeless heading took 24 s); a defect they do not see (a
    near-cusp between them, modelled by telling the finish so) gets every round."""
    from bgtui.core.algorithms import smooth

    calls = _stuck(monkeypatch, lbfgs_too=True)
    if not seen:
        monkeypatch.setattr(smooth.SmoothGA, "_samples_see_defects", lambda self, q: False)
    prob = Problem(PAPER, PAPER.cell(0), PAPER.cell(255))
    r = Planner(prob, PlanConfig.for_algorithm("bgtui", seed=0)).run_to_end()
    assert calls["newton"] == 1 + smooth.REPAIR_ROUNDS
    assert calls["lbfgs"] == 1 + (smooth.SEEN_ROUNDS if seen else smooth.REPAIR_ROUNDS)
    assert not r.feasible and "enters occupied cell" in r.certificate


def test_every_generation_is_reported_at_the_last_generations_weight(monkeypatch):
    """The GA's constraint weight grows each generation; its objectives (Fig. 4, the
    history, the result) are all taken at the last generation's weight, so that generations
    compare. Checked on steps whose best is still infeasible, where weights tell apart."""
    from bgtui.core.algorithms import smooth

    seen = []
    real = smooth.SmoothGA.steps

    def spy(self, rng):
        for item in real(self, rng):
            if isinstance(item, smooth.Step):
                viol, length, _ = self.families[self._best_family].score(item.best.points)
                seen.append((item.best.objective, length, viol))
            yield item

    monkeypatch.setattr(smooth.SmoothGA, "steps", spy)
    maze = load_map(path_of("maze.map"))
    cfg = PlanConfig.for_algorithm("bgtui", seed=0, clearance=2.0, max_curvature=0.1)
    Planner(Problem(maze, (0, 0), (maze.width - 1, maze.height - 1)), cfg).run_to_end()
    weight = smooth.reporting_weight(cfg.penalty, smooth.SmoothGA.penalty_growth,
                                     cfg.generations)
    assert weight == pytest.approx(cfg.penalty * 1.25 ** cfg.generations, rel=1e-12)
    assert len(seen) == cfg.generations + 1 and seen[0][2] > 0
    for objective, length, viol in seen:
        assert objective == pytest.approx(length + weight * viol, rel=1e-12)


@pytest.mark.parametrize("penalty, generations, want", [
    (100.0, 8, 25600.0), (100.0, 1_000_000, 1e7), (1e9, 3, 1e7), (1e-300, 1_000_000, 1e7)])
def test_the_reporting_weight_is_the_last_generations_capped(penalty, generations, want):
    from bgtui.core.algorithms.smooth import reporting_weight

    assert reporting_weight(penalty, 2.0, generations) == pytest.approx(want)


def test_a_big_population_is_bred_and_set_up_a_step_at_a_time(monkeypatch):
    """Polished in lockstep, a population was bred -- and set up for its polish -- in one
    step each: 1 s at 20,000 (a review), which escape waited for. A step takes at most
    BREED_STEP individuals."""
    from bgtui.core.algorithms import smooth

    monkeypatch.setattr(smooth, "BREED_STEP", 16)
    planner = Planner(Problem(PAPER, PAPER.cell(0), PAPER.cell(255)),
                      PlanConfig.for_algorithm("bgtui", population=40, generations=1,
                                               stall_generations=0))
    details = [(p.phase, p.detail) for p in planner.run()]
    assert details.count(("seed", "the initial population")) == 2          # at 16 and 32
    assert details.count(("GA", "generation 1: breeding the children")) == 2


def test_the_first_polish_of_the_population_yields_after_every_individual():
    """A polish yields only once its own 0.05 s tick has passed, so quick ones yield nothing:
    the population's first polish says so after each individual, or 200 of them on a 256 x
    256 map ran 1.5 s that escape could not stop."""
    planner = Planner(Problem(PAPER, PAPER.cell(0), PAPER.cell(255)),
                      PlanConfig.for_algorithm("bgtui", population=12, generations=1))
    details = [p.detail for p in planner.run() if p.phase == "seed"]
    assert details.count("first polish of the population") >= 1 + 12


def test_a_limit_of_one_over_the_clearance_is_met_without_a_detour():
    """With a curvature limit of exactly 1 / clearance, hugging a corner takes just the limit's
    curvature: the short curves all kept a few samples a hair over (3e-6), the one clear
    individual was a detour, and feasibility-first ranked it first (22 % over the bound).
    A violation that small now ranks as none; the exact verdict still decides."""
    prob = Problem(PAPER, PAPER.cell(0), PAPER.cell(15))
    cfg = PlanConfig.for_algorithm("bgtui", seed=0, clearance=2.0, max_curvature=0.5)
    r = Planner(prob, cfg).run_to_end()
    assert r.feasible and certify(r.path, PAPER, clearance=2.0).feasible
    assert certify_curvature(r.path, 0.5).ok
    assert r.gap < 0.01


@pytest.mark.parametrize("limit", [1e200, 1e300])
def test_a_limit_too_large_to_square_is_no_limit_in_effect(limit):
    """--max-curvature 1e200 (or --min-turn-radius 1e-300) squared the limit for the penalty's
    weight and overflowed: an internal error. Its weight is 0: the plan is as short as an
    unlimited one, and certified within the limit."""
    prob = Problem(PAPER, PAPER.cell(0), PAPER.cell(15))
    r = Planner(prob, PlanConfig.for_algorithm("bgtui", seed=0, max_curvature=limit)
                ).run_to_end()
    assert r.feasible and r.curvature_ok and r.curvature_limit == limit
    assert r.gap < 0.005


def test_a_limit_that_overflows_in_cell_units_is_reported_as_given():
    """1e308 per map unit is inf per 10-unit cell: the export said ``curvature_limit: null``
    (no limit) and the certificate "|curvature| <= inf proven"."""
    prob = Problem(PAPER, PAPER.cell(0), PAPER.cell(15))
    r = Planner(prob, PlanConfig.for_algorithm("bgtui", seed=0, max_curvature=1e308)
                ).run_to_end()
    assert r.feasible and r.curvature_limit == 1e308
    assert "inf" not in r.certificate and "no finite curvature limit" in r.certificate


@pytest.mark.parametrize("limit", [1e308, 1e306])
def test_a_limit_that_overflows_in_cell_units_takes_headings(limit):
    """With headings it was an internal error: the heading check and the seed divided by its
    turning radius, 0 (NaN), and at 1e306 (finite in cells) a heading's way out overflowed.
    No limit is in effect: the curve leaves and arrives along them."""
    prob = Problem(PAPER, PAPER.cell(0), PAPER.cell(15), start_heading=math.radians(45.0),
                   goal_heading=0.0)
    r = Planner(prob, PlanConfig.for_algorithm("bgtui", seed=0, max_curvature=limit)
                ).run_to_end()
    assert r.feasible and r.curvature_limit == limit
    segs = r.path.segments
    d0, d1 = segs[0][1] - segs[0][0], segs[-1][-1] - segs[-1][-2]
    assert math.atan2(d0[1], d0[0]) == pytest.approx(math.radians(45.0), abs=1e-9)
    assert math.atan2(d1[1], d1[0]) == pytest.approx(0.0, abs=1e-9)
