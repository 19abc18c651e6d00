"""The one engine loop: every phase a step (timed, reported, stoppable), one unit-free geometry,
the limits a query asks for, and a result after a stop."""

import math

import numpy as np
import pytest

from bgtui.core import algorithms
from bgtui.core.curves import bezier
from bgtui.core.engine import NoResult, Planner
from bgtui.core.model.config import STALL_TOLERANCE, ConfigError, PlanConfig
from bgtui.core.model.grid import MAX_CELL, MIN_CELL, Grid
from bgtui.core.model.problem import PlanError, Problem
from bgtui.io.bundled import path_of
from bgtui.core.records import Candidate, Step
from bgtui.io.maps import load_map

PAPER = load_map(path_of("paper_fig2.map"))
ROOM = Grid.from_rows([
    "..........",
    "..........",
    "....@@....",
    "....@@....",
    "..........",
    "..........",
], cell_size=10.0)
QUICK = {"population": 2, "generations": 2}


def plan(grid=ROOM, start=(0, 0), goal=(9, 5), algorithm="bgtui", **kw):
    prob = kw.pop("problem", None) or Problem(grid, start, goal)
    return Planner(prob, PlanConfig.for_algorithm(algorithm, **{**QUICK, **kw})).run_to_end()


def test_phases_come_in_order_and_their_times_add_up():
    planner = Planner(Problem(PAPER, PAPER.cell(0), PAPER.cell(15)),
                      PlanConfig.for_algorithm("bgtui", **QUICK))
    seen = [(p.phase, p.detail) for p in planner.run()]
    phases = [phase for phase, _ in seen]
    assert list(dict.fromkeys(phases)) == ["reach", "lower bound", "seed", "GA", "polish",
                                           "certify", "measure"]
    pieces = len(planner.result().path.segments)
    measuring = [d for phase, d in seen if phase == "measure" and "pieces" in d]
    assert measuring and all(f"(pieces 1-{pieces} of {pieces})" in d for d in measuring)
    r = planner.result()
    parts = {k: v for k, v in r.timings.items() if k != "total"}
    assert set(parts) == set(dict.fromkeys(phases))
    assert r.timings["total"] == pytest.approx(sum(parts.values()), rel=1e-12)


def test_a_step_that_changes_phase_charges_each_phase_its_part(monkeypatch):
    """The exact clearance bound's last stretch ran in the step that also laid the seed's
    first points, and was all charged to the seed (den312d: 'lower bound 0.00 s', seed
    0.5 s): time up to a change of phase is the old phase's."""
    import time as time_module

    from bgtui.core.geometry import tangent

    real = tangent.shortest_clearance_steps

    def slow_end(*args, **kw):
        found = yield from real(*args, **kw)
        time_module.sleep(0.3)                # in the step that goes on into the seed
        return found

    monkeypatch.setattr(tangent, "shortest_clearance_steps", slow_end)
    planner = Planner(Problem(PAPER, PAPER.cell(0), PAPER.cell(15)),
                      PlanConfig.for_algorithm("bgtui", clearance=2.0, **QUICK))
    r = planner.run_to_end()
    assert r.lower_bound_kind == "exact shortest path keeping the clearance"
    assert r.timings["lower bound"] >= 0.3 > r.timings["seed"]


def test_the_exact_clearance_bound_is_a_step_per_circle_it_expands():
    """The tangent graph's search yields after its set-up's pieces and every expansion (a
    2000 x 2000 map of 1,182 corners took 0.95 s in one step, which escape and Ctrl+C
    waited for), and finds what it finds in one go."""
    from bgtui.core.geometry import tangent

    occ = PAPER.occupied
    gen = tangent.shortest_clearance_steps(occ, (0.5, 0.5), (15.5, 15.5), 0.2)
    ticks = []
    while True:
        try:
            ticks.append(next(gen))
        except StopIteration as stop:
            found = stop.value
            break
    assert found == tangent.shortest_clearance(occ, (0.5, 0.5), (15.5, 15.5), 0.2)
    expanded = [t for t in ticks if t]
    assert expanded == list(range(1, len(expanded) + 1)) and len(expanded) >= 5
    assert len(ticks) >= len(expanded) + 3


def test_a_run_stopped_in_the_ga_keeps_its_best_and_one_stopped_before_has_none():
    prob = Problem(PAPER, PAPER.cell(0), PAPER.cell(15))
    planner = Planner(prob, PlanConfig.for_algorithm("bgtui", **QUICK))
    for p in planner.run():
        if p.phase == "GA":
            break
    r = planner.result()
    assert r.cancelled and r.generations_run == 0 and r.length > 0
    early = Planner(prob, PlanConfig.for_algorithm("bgtui", **QUICK))
    for p in early.run():
        assert p.best is None
        break
    with pytest.raises(NoResult):
        early.result()


@pytest.mark.parametrize("phase", ["certify", "measure"])
def test_a_run_stopped_after_its_polish_has_the_finished_plan(phase):
    """Stopped while its polished plan was certified or measured, a run re-certified the GA's
    raw best instead -- slower than finishing, a worse path, and labelled cancelled (a review).
    It has the plan the finished run has, not cancelled; stopped in the polish, the raw best,
    cancelled."""
    prob = Problem(PAPER, PAPER.cell(0), PAPER.cell(255))
    whole = Planner(prob, PlanConfig.for_algorithm("bgtui", **QUICK)).run_to_end()
    stopped = Planner(prob, PlanConfig.for_algorithm("bgtui", **QUICK))
    for p in stopped.run():
        if p.phase == phase:
            break
    r = stopped.result()
    assert not r.cancelled and r.feasible
    assert np.array_equal(r.control_points, whole.control_points) and r.length == whole.length
    assert r.generations_run == whole.generations_run
    polishing = Planner(prob, PlanConfig.for_algorithm("bgtui", **QUICK))
    for p in polishing.run():
        if p.phase == "polish":
            break
    raw = polishing.result()
    assert raw.cancelled and not np.array_equal(raw.control_points, whole.control_points)


def test_a_stopped_run_is_certified_in_steps_that_can_be_abandoned():
    """result_steps yields the certify and measure phases one step at a time and returns what
    result() returns; a caller that gives up between steps leaves no result behind."""
    prob = Problem(PAPER, PAPER.cell(0), PAPER.cell(255))
    planner = Planner(prob, PlanConfig.for_algorithm("bgtui", **QUICK))
    for p in planner.run():
        if p.phase == "GA":
            break
    steps = planner.result_steps()
    first = next(steps)
    assert first.phase == "certify" and first.best is not None
    steps.close()                                          # abandoned: nothing concluded
    phases = [first.phase]
    steps = planner.result_steps()
    while True:
        try:
            phases.append(next(steps).phase)
        except StopIteration as stop:
            r = stop.value
            break
    assert set(phases) == {"certify", "measure"} and r.cancelled
    assert planner.result() is r and r.timings["measure"] > 0
    assert r.timings["total"] == pytest.approx(sum(v for k, v in r.timings.items()
                                                   if k != "total"))


@pytest.mark.parametrize("cs", [2.0**-29, 2.0**-10, 1.0, 2.0**20, 2.0**29])  # MIN..MAX_CELL
def test_the_geometry_does_not_depend_on_the_unit(cs):
    # powers of two scale exactly, so the engine sees the very same query in cell units
    grid = Grid(ROOM.occupied, cell_size=cs)
    ref = plan(ROOM, clearance=2.0)                       # cs 10, clearance 0.2 cell
    r = plan(grid, clearance=0.2 * cs)
    assert r.feasible == ref.feasible and r.certificate.split(";")[0] == "clear"
    assert r.length / cs == pytest.approx(ref.length / 10.0, rel=1e-12)
    assert r.max_curvature * cs == pytest.approx(ref.max_curvature * 10.0, rel=1e-12)
    assert r.lower_bound / cs == pytest.approx(ref.lower_bound / 10.0, rel=1e-12)


@pytest.mark.parametrize("cs", [MIN_CELL, MAX_CELL])
def test_extreme_cell_sizes_plan_like_any_other(cs):
    r = plan(Grid(ROOM.occupied, cell_size=cs), clearance=0.2 * cs)
    ref = plan(ROOM, clearance=2.0)
    assert r.feasible and math.isfinite(r.length)
    assert r.length / cs == pytest.approx(ref.length / 10.0, rel=1e-3)


def test_the_default_limit_is_one_turn_per_cell_and_a_clearance_caps_it_at_its_radius():
    r = plan()
    assert r.curvature_limit == pytest.approx(0.1) and r.feasible
    assert r.max_curvature <= 0.1
    assert "one cell" in r.curvature_limit_source
    free = plan(max_curvature="none", clearance=4.0)      # arcs of radius R = 4 at most
    assert free.curvature_limit == pytest.approx(0.25) and free.max_curvature <= 0.25
    assert plan(algorithm="paper").curvature_limit is None


def test_a_turning_radius_the_user_gives_stands_even_when_it_is_tighter_than_the_clearance():
    """A robot of radius 4 that turns on a radius of 2 (the TurtleBot3 Burger's proportions:
    0.105 m and 0.2 m, or a 0.3 m robot on 0.2 m): facing away from the goal it turns round
    tighter than 1 / clearance, and within its own limit. That limit is the verdict's; held to
    1 / clearance (0.25), the plan was NOT FEASIBLE and --strict exited 6."""
    prob = Problem(ROOM, (2, 2), (9, 5), start_heading=math.pi)
    r = plan(problem=prob, clearance=4.0, max_curvature=0.5)
    assert r.curvature_limit == 0.5 and r.curvature_limit_source == "--max-curvature"
    assert r.feasible and 0.25 < r.max_curvature <= 0.5


def test_with_a_heading_no_limit_is_capped_at_the_clearance():
    """Leaving along a heading may need a turn tighter than the robot's radius: with one, the
    one-cell default and --max-curvature none are not capped at 1 / clearance (a review: on
    the TurtleBot map, 3 of 4 such plans were NOT FEASIBLE against 1 / 0.3 m that a typed
    limit equal to the default certified). Without one they are."""
    def limit(problem, **kw):
        return Planner(problem, PlanConfig.for_algorithm("bgtui", **kw)).curvature_limit()
    plain = Problem(ROOM, (2, 2), (9, 5))
    headed = Problem(ROOM, (2, 2), (9, 5), start_heading=math.pi)
    arriving = Problem(ROOM, (2, 2), (9, 5), goal_heading=0.0)
    assert limit(plain, clearance=20.0) == (0.5, "1 / clearance: the radius of the shortest "
                                                 "path's arcs")     # 20 units: 2 cells
    assert limit(headed, clearance=20.0) == (1.0, "default: a turning radius of one cell")
    assert limit(arriving, clearance=20.0)[0] == 1.0
    assert limit(plain, clearance=4.0, max_curvature="none")[0] == 2.5
    assert limit(headed, clearance=4.0, max_curvature="none") == (None, "none")


def test_clearance_and_turning_radius_together_are_certified():
    r = plan(clearance=3.0, max_curvature=0.08, generations=4)
    assert r.feasible and r.min_clearance > 3.0 and r.max_curvature <= 0.08
    assert r.lower_bound_exact and "clearance" in r.lower_bound_kind
    d = np.hypot(r.samples()["x"][:, None] - 50.0, r.samples()["y"][:, None] - 30.0)
    assert d.min() > 3.0                                 # the block's corners are (40..60, 20..40)


def test_headings_are_left_and_arrived_along_exactly():
    prob = Problem(ROOM, (0, 0), (9, 5), start_heading=math.pi / 2, goal_heading=0.0)
    r = plan(problem=prob)
    first, last = r.path.segments[0], r.path.segments[-1]
    d0 = bezier.derivative(first, np.array([0.0]))[0]
    d1 = bezier.derivative(last, np.array([1.0]))[0]
    assert math.atan2(d0[1], d0[0]) == pytest.approx(math.pi / 2, abs=1e-12)
    assert math.atan2(d1[1], d1[0]) == pytest.approx(0.0, abs=1e-12)
    assert r.feasible


def test_a_point_anywhere_in_a_cell_is_where_the_path_starts():
    prob = Problem(ROOM, (0, 0), (9, 5), start_point=(2.0, 7.5), goal_point=(98.0, 51.0))
    r = plan(problem=prob)
    assert tuple(r.path.start) == (2.0, 7.5) and tuple(r.path.end) == (98.0, 51.0)


def test_an_impossible_robot_is_refused_in_the_first_phase():
    planner = Planner(Problem(PAPER, PAPER.cell(0), PAPER.cell(15)),
                      PlanConfig.for_algorithm("bgtui", clearance=6.0))
    with pytest.raises(PlanError, match="radius 6 does not fit"):
        for p in planner.run():
            assert p.phase == "reach"


@pytest.mark.parametrize("algorithm", ["bgtui", "paper"])
@pytest.mark.parametrize("kmax", [1e-30, 1e-320])
def test_a_robot_that_cannot_turn_within_the_map_is_refused_in_the_first_phase(algorithm,
                                                                             kmax):
    """ROOM's diagonal is 116.6 units: a turning radius over 1000 of them is refused before any
    search (at 1e-30 the plan's samples filled the memory)."""
    planner = Planner(Problem(ROOM, (0, 0), (9, 5)),
                      PlanConfig.for_algorithm(algorithm, **QUICK, max_curvature=kmax))
    with pytest.raises(PlanError, match=r"is more than 1000 times the map's diagonal \(116.6\):"
                                        r" such a robot turns at most .* deg inside the map"):
        for p in planner.run():
            assert p.phase == "reach"


def test_a_turning_radius_just_under_a_thousand_diagonals_is_planned():
    diagonal = math.hypot(100.0, 60.0)
    r = plan(max_curvature=1.0 / (999.0 * diagonal))
    assert r.curvature_limit == pytest.approx(1.0 / (999.0 * diagonal))
    with pytest.raises(PlanError, match="1000 times"):
        plan(max_curvature=1.0 / (1001.0 * diagonal))


def test_an_unknown_algorithm_is_an_error_not_the_default():
    with pytest.raises(ConfigError, match="--algorithm must be one of"):
        algorithms.lookup("astar")


def test_a_planner_plans_once_and_a_later_run_goes_on_from_where_it_was_left():
    cfg = PlanConfig.for_algorithm("bgtui", seed=2, **QUICK)
    planner = Planner(Problem(ROOM, (0, 0), (9, 5)), cfg)
    planner.context()                        # stops as soon as the algorithm's context exists
    assert planner.history == []
    first = planner.run_to_end()
    assert [h.generation for h in planner.history] == [0, 1, 2]     # went on, not again
    assert list(planner.run()) == []          # done: nothing more to plan
    assert planner.run_to_end() is first and len(planner.history) == 3
    fresh = Planner(Problem(ROOM, (0, 0), (9, 5)), cfg).run_to_end()
    assert np.array_equal(first.control_points, fresh.control_points)


def test_what_ended_a_plan_is_raised_again():
    planner = Planner(Problem(PAPER, PAPER.cell(0), PAPER.cell(15)),
                      PlanConfig.for_algorithm("bgtui", clearance=6.0))
    for _ in range(2):
        with pytest.raises(PlanError, match="radius 6 does not fit"):
            planner.run_to_end()


def scripted(objectives: list[float], closed: list[bool], penalty: float = 0.0,
             feasible: bool | None = None):
    """bgtui's planner whose GA reports ``objectives`` (cells), one a generation, as its best,
    ``penalty`` of each its penalty: the real seed and generation 0 give the best's curve,
    which the real finish polishes."""
    from bgtui.core.algorithms.smooth import SmoothGA

    class Scripted(SmoothGA):
        def steps(self, rng):
            real = super().steps(rng)
            for item in real:
                if isinstance(item, Step):
                    break
                yield item
            real.close()
            try:
                for gen, value in enumerate(objectives):
                    best = Candidate(value, value - penalty, 0 if feasible is None else 7,
                                     item.best.points, gen, feasible)
                    yield Step(gen, best, value, value, 1.0)
            finally:
                closed.append(True)
    return Scripted


@pytest.mark.parametrize("stall, objectives, penalty, feasible, run", [
    # 99 -> 98.92 gains 0.08 < 0.1 % of 98.92 over two generations: stop at 3
    (2, [100.0, 99.0, 98.96, 98.92, 50.0, 40.0], 0.0, None, 3),
    (2, [100.0, 99.8, 99.6, 99.4, 99.2, 99.0], 0.0, None, 5),  # 0.2 % a generation: never
    (3, [100.0, 99.0, 98.96, 98.92, 98.91, 50.0], 0.0, None, 4),
    (0, [100.0] * 6, 0.0, None, 5),                          # 0: every generation
    (2, [100.0] * 6, 0.09, None, 2),                         # a penalty under 0.1 % of 99.91
    (2, [100.0] * 6, 0.11, None, 5),                         # ... and over: not a stall
    (2, [100.0] * 6, 0.0, False, 5),   # infeasible at its samples, with next to no penalty
    (2, [100.0] * 6, 0.0, True, 2),    # 7 hits, but within what its algorithm calls feasible
])
def test_the_ga_stops_once_its_best_gains_less_than_the_tolerance(monkeypatch, stall,
                                                                   objectives, penalty,
                                                                   feasible, run):
    assert STALL_TOLERANCE == 1e-3
    closed: list[bool] = []
    monkeypatch.setitem(algorithms.REGISTRY, "bgtui",
                        scripted(objectives, closed, penalty, feasible))
    cfg = PlanConfig.for_algorithm("bgtui", generations=len(objectives) - 1,
                                   stall_generations=stall)
    r = Planner(Problem(PAPER, PAPER.cell(0), PAPER.cell(15)), cfg).run_to_end()
    assert r.generations_run == run and not r.cancelled and closed == [True]
    assert [h.best for h in r.history] == [v * PAPER.cell_size for v in objectives[:run + 1]]
    assert r.feasible                          # the best so far is finished as any other


def test_bgtuis_default_run_stops_only_where_its_best_stalled():
    """On real runs, with and without a robot: the GA ran every generation, or stopped at the
    first generation whose best was penalty-free and gained less than the tolerance over the
    last three."""
    stops = []
    for start, goal, kw in ((0, 255, {}), (0, 15, {}), (15, 240, {}), (0, 240, {}),
                            (0, 255, {"clearance": 2.0}), (15, 240, {"clearance": 2.0})):
        cfg = PlanConfig.for_algorithm("bgtui", **kw)
        planner = Planner(Problem(PAPER, PAPER.cell(start), PAPER.cell(goal)), cfg)
        seen = {}                                # generation -> (objective, length) of the best
        for p in planner.run():
            if p.phase == "GA" and p.best is not None:
                seen[p.generation] = (p.best.objective, p.best.length)
        r = planner.result()
        best = [h.best for h in r.history]
        n = cfg.stall_generations
        stalled = [g for g in range(n, len(best))
                   if best[g - n] - best[g] <= STALL_TOLERANCE * best[g]
                   and seen[g][0] - seen[g][1] <= STALL_TOLERANCE * seen[g][1]]
        # (a stall at the last generation stops nothing)
        assert stalled[:1] == [r.generations_run] or (r.generations_run == 8 and not stalled)
        stops.append(r.generations_run)
    assert min(stops) < 8                         # some did stop early


def test_a_tiny_penalty_does_not_make_a_best_through_a_wall_a_stall():
    """(review) at --penalty 1e-6 a best with 20 colliding samples has next to no penalty; it
    stopped the GA at generation 3 and the plan came out infeasible, where every generation
    finds a clear one."""
    prob = Problem(PAPER, (8, 10), (0, 2))
    runs = [Planner(prob, PlanConfig.for_algorithm("bgtui", seed=1, penalty=1e-6,
                                                   stall_generations=n)).run_to_end()
            for n in (0, 3)]
    assert all(r.feasible for r in runs)
    assert runs[1].length == runs[0].length


def test_a_lower_bound_search_past_its_budget_reports_the_bound_it_proved(monkeypatch):
    """On a map of scattered cells the exact search is long: stopped at its budget, the plan's
    bound is that search's open list's least f, below the shortest length, the export says
    so, and the gap is taken against it; the seed follows weighted A*'s path."""
    from bgtui.core.geometry import shortest

    occ = np.random.default_rng(2).random((100, 100)) < 0.1
    occ[0, 0] = occ[-1, -1] = False
    grid = Grid(occ, cell_size=10.0)
    prob = Problem(grid, (0, 0), (99, 99))
    cfg = PlanConfig.for_algorithm("bgtui", **QUICK)
    whole = Planner(prob, cfg).run_to_end()
    assert whole.lower_bound_exact and whole.lower_bound_kind == "exact shortest path"
    monkeypatch.setattr(shortest, "SEARCH_NODES", 6000)
    cut = Planner(prob, cfg).run_to_end()
    assert not cut.lower_bound_exact
    assert cut.lower_bound_kind == ("a bound from the search for the exact shortest path, "
                                    "stopped after 6,000 nodes (the least f on its open list)")
    assert whole.lower_bound * (1 - 1e-2) < cut.lower_bound < whole.lower_bound
    assert cut.feasible and cut.gap == pytest.approx(cut.length / cut.lower_bound - 1, rel=1e-12)
    assert cut.length >= whole.lower_bound
