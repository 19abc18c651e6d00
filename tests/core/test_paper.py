"""The paper's GA, faithfully: its settings, determinism, history, Remark 3, polyline baseline."""

import numpy as np
import pytest

from bgtui.core.curves import bezier
from bgtui.core.model.config import PlanConfig
from bgtui.core.engine import Planner
from bgtui.core.records import Candidate
from bgtui.core.model.grid import Grid
from bgtui.core.algorithms.paper import PaperGA
from bgtui.core.model.problem import Problem
from bgtui.io.bundled import path_of
from bgtui.io.maps import load_map

PAPER = load_map(path_of("paper_fig2.map"))


def small(**kw):
    return PlanConfig.for_algorithm("paper", population=30, generations=15, **kw)


def test_same_seed_same_run_bit_for_bit():
    prob = Problem(PAPER, PAPER.cell(0), PAPER.cell(15))
    a = Planner(prob, small(seed=4)).run_to_end()
    b = Planner(prob, small(seed=4)).run_to_end()
    assert a.history == b.history
    assert np.array_equal(a.control_points, b.control_points)
    c = Planner(prob, small(seed=5)).run_to_end()
    assert c.history != a.history


def test_history_has_one_row_per_generation_and_best_never_worsens():
    prob = Problem(PAPER, PAPER.cell(15), PAPER.cell(240))
    r = Planner(prob, small(seed=2)).run_to_end()
    assert [h.generation for h in r.history] == list(range(16))
    best = [h.best for h in r.history]
    assert all(b2 <= b1 for b1, b2 in zip(best, best[1:]))
    assert all(h.population_best >= h.best for h in r.history)
    # Table I's minimal generation: first generation at which the final best was reached
    assert best[r.generation_found] == best[-1]
    assert r.generation_found == 0 or best[r.generation_found - 1] > best[-1]


def paper_ga(prob, cfg):
    """The paper's GA on the planner's context (cell units), driven by hand."""
    return PaperGA(Planner(prob, cfg).context())


def finished(ga, points):
    """Drive Remark 3 (``ga.finish``) to its end: (its phases, the control points kept)."""
    gen = ga.finish(Candidate(0.0, 0.0, 0, points, 0))
    phases = []
    while True:
        try:
            phases.append(next(gen))
        except StopIteration as stop:
            return phases, stop.value


def test_objective_is_length_plus_penalty_per_infeasible_sample():
    grid = Grid.from_rows(["....", ".@@.", "....", "...."])
    prob = Problem(grid, (0, 0), (3, 3))
    ga = paper_ga(prob, PlanConfig.for_algorithm("paper", control_points=1, samples=11))
    # the control point at the centre of the occupied cell (1, 2): a quadratic through it
    ctrl = ga.control_polygons(np.array([[grid.gene_of(1, 2)]]))
    assert ctrl[0].tolist() == [[0.5, 0.5], [1.5, 2.5], [3.5, 3.5]]      # cell units
    length, hits = ga.evaluate(ctrl)
    pts = bezier.evaluate(ctrl[0], np.linspace(0, 1, 11))
    cells = np.floor(pts).astype(int)
    expected = sum(bool(grid.occupied[r, c]) for c, r in cells)
    assert hits[0] == expected > 0
    assert length[0] == pytest.approx(bezier.arc_length(ctrl[0]), rel=1e-9)


def test_polyline_mode_scores_the_straight_pieces_through_the_same_points():
    prob = Problem(PAPER, PAPER.cell(0), PAPER.cell(255))
    ga = paper_ga(prob, PlanConfig.for_algorithm("paper", curve="polyline"))
    ctrl = ga.control_polygons(np.array([[17, 34, 51, 68, 85, 102, 119, 136]]))
    length, _ = ga.evaluate(ctrl)
    assert length[0] == pytest.approx(np.linalg.norm(np.diff(ctrl[0], axis=0), axis=1).sum())
    path = ga.build_path(ctrl[0])
    assert all(len(s) == 2 for s in path.segments)


def test_remark_3_drops_coincident_control_points():
    prob = Problem(PAPER, PAPER.cell(0), PAPER.cell(15))
    ga = paper_ga(prob, PlanConfig.for_algorithm("paper", control_points=4))
    pts = np.array([[0.5, 0.5], [5.5, 5.5], [5.5, 5.5], [15.5, 0.5], [7.5, 3.5], [15.5, 0.5]])
    phases, final = finished(ga, pts)
    assert phases and final.tolist() == [[0.5, 0.5], [5.5, 5.5], [7.5, 3.5], [15.5, 0.5]]


def test_remark_3_drops_a_gene_on_the_goal_on_cells_of_any_size():
    """On a ROS map of 0.37 m cells the goal went through metres and back, 6.5 * 0.37 / 0.37 =
    6.499999999999999, so a gene decoding to the goal cell was kept: a doubled end point, speed
    0 at the goal, and an export whose curvature there was 2.4e31 (3 runs in 12)."""
    grid = Grid.empty(13, 7, cell_size=0.37)
    prob = Problem(grid, (0, 0), (11, 6))
    ga = paper_ga(prob, PlanConfig.for_algorithm("paper", control_points=2))
    pts = ga.control_polygons(np.array([[grid.gene_of(4, 3), grid.gene_of(11, 6)]]))[0]
    _, final = finished(ga, pts)
    assert final.tolist() == [[0.5, 0.5], [4.5, 3.5], [11.5, 6.5]]
    # and the goal typed as the centre's point in the map frame (@x,y): 6.499999999999999
    at = Problem(grid, (0, 0), (11, 6), goal_point=grid.center(11, 6))
    ga = paper_ga(at, PlanConfig.for_algorithm("paper", control_points=2))
    pts = ga.control_polygons(np.array([[grid.gene_of(11, 6), grid.gene_of(4, 3)]]))[0]
    assert pts[-1].tolist() != [11.5, 6.5]                  # the case: not the centre exactly
    _, final = finished(ga, pts)
    assert final[:-1].tolist() == [[0.5, 0.5], [4.5, 3.5]] and len(final) == 3


def test_padding_genes_decode_to_occupied_cells_of_a_non_square_map():
    grid = Grid.empty(5, 3)  # padded to 8x8
    prob = Problem(grid, (0, 0), (4, 2))
    ga = paper_ga(prob, PlanConfig.for_algorithm("paper", control_points=1, samples=3))
    # gene 63 is cell (7, 7) of the padded square: outside the map, so occupied
    ctrl = ga.control_polygons(np.array([[63]]))
    assert tuple(ctrl[0, 1]) == (7.5, 7.5)
    _, hits = ga.evaluate(ctrl)
    assert hits[0] >= 1


def test_the_result_is_certified_not_trusted():
    # a tiny population on the paper map usually cuts a wall; the export must say so
    prob = Problem(PAPER, PAPER.cell(0), PAPER.cell(240))
    r = Planner(prob, PlanConfig.for_algorithm("paper", population=4, generations=2,
                                               seed=0)).run_to_end()
    from bgtui.core.geometry.collision import certify
    assert r.collision_free == certify(r.path, PAPER).feasible
    if r.sampled_hits > 0:
        assert not r.feasible


def test_each_progress_sees_exactly_the_generations_so_far():
    prob = Problem(PAPER, PAPER.cell(0), PAPER.cell(15))
    seen = [(p.generation, p.history) for p in Planner(prob, small(seed=1)).run()
            if p.phase == "GA"]
    for gen, hist in seen:
        assert len(hist) == gen + 1 and hist[-1].generation == gen
        assert [h.generation for h in hist] == list(range(gen + 1))
    final = seen[-1][1]
    assert seen[3][1] == tuple(final[:4])  # an early view did not grow with the run


def test_a_big_population_is_evaluated_a_step_at_a_time(monkeypatch):
    """A population of 100,000 took 0.4 s a generation in one step (escape waited, and the
    status said 'lower bound' all through the initial population): the population is built
    in the seed phase and evaluated a few individuals a step, to the same figures."""
    from bgtui.core.algorithms import paper

    cfg = PlanConfig.for_algorithm("paper", seed=3, population=30, generations=4)
    prob = Problem(PAPER, PAPER.cell(0), PAPER.cell(255))
    whole = Planner(prob, cfg).run_to_end()
    monkeypatch.setattr(paper, "EVAL_POINTS", 7 * (cfg.samples + 64))   # 7 individuals
    planner = Planner(prob, cfg)
    seen = [(p.phase, p.detail) for p in planner.run()]
    parts = planner.result()
    assert ("seed", "the initial population") in seen
    ga = [d for ph, d in seen if ph == "GA" and d.startswith("generation 1")]
    assert len(ga) >= 1 + -(-15 // 7)           # about half the children are new, a step each 7
    assert [h.best for h in parts.history] == pytest.approx([h.best for h in whole.history],
                                                             rel=1e-12)
    assert parts.length == pytest.approx(whole.length, rel=1e-12)
