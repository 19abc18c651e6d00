"""Planner settings: the paper's defaults, validation naming the option, JSON round trip."""

import math

import pytest

from bgtui.core.model.config import ConfigError, PlanConfig


def test_paper_mode_defaults_are_the_papers_settings():
    c = PlanConfig.for_algorithm("paper")
    assert (c.population, c.generations, c.crossover, c.mutation, c.penalty,
            c.control_points, c.curve) == (200, 100, 0.5, 0.1, 10.0, 8, "bezier")


@pytest.mark.parametrize("override, option", [
    ({"population": 1}, "--population"), ({"generations": 0}, "--generations"),
    ({"crossover": 1.5}, "--crossover"), ({"mutation": -0.1}, "--mutation"),
    ({"penalty": -1.0}, "--penalty"), ({"control_points": 0}, "--control-points"),
    ({"curve": "spline"}, "--curve"), ({"max_curvature": 0.0}, "--max-curvature"),
    ({"clearance": -1.0}, "--clearance"), ({"seed": -3}, "--seed"),
    ({"population": 2.5}, "--population"), ({"stall_generations": -1}, "--stall-generations"),
    ({"stall_generations": 1.5}, "--stall-generations"),
    ({"stall_generations": True}, "--stall-generations")])
def test_nonsense_settings_are_refused_naming_the_option(override, option):
    with pytest.raises(ConfigError, match=option):
        PlanConfig.for_algorithm("paper", **override)


def test_only_bgtui_stops_when_its_best_stalls():
    """The paper's GA runs every generation it is given; bgtui's stops after 3 without gain,
    unless told 0. An export written before the setting existed reads as 0: what it did."""
    assert PlanConfig.for_algorithm("paper").stall_generations == 0
    assert PlanConfig.for_algorithm("bgtui").stall_generations == 3
    assert PlanConfig.for_algorithm("bgtui", stall_generations=0).stall_generations == 0
    old = PlanConfig.for_algorithm("bgtui").to_json()
    del old["stall_generations"]
    assert PlanConfig.from_json(old).stall_generations == 0


def test_the_default_planner_needs_a_positive_penalty():
    """In bgtui mode the penalty is the constraints' starting weight, grown each generation:
    0 would keep them out of the GA for good (paper mode: 0 is a fitness without a penalty)."""
    with pytest.raises(ConfigError, match="--penalty must be a number > 0"):
        PlanConfig.for_algorithm("bgtui", penalty=0.0)
    assert PlanConfig.for_algorithm("paper", penalty=0.0).penalty == 0.0


def test_the_papers_penalty_stays_where_its_fitness_is_finite():
    """fitness = 1 / (length + penalty x hits): at --penalty 1e308 the objective overflowed to
    inf (numpy printed two RuntimeWarnings) and the GA compared infinities."""
    import warnings

    from bgtui.core.engine import Planner
    from bgtui.core.model.problem import Problem
    from bgtui.io.bundled import path_of
    from bgtui.io.maps import load_map

    with pytest.raises(ConfigError, match=r"--penalty must be a number in \[0, 1e\+12\]"):
        PlanConfig.for_algorithm("paper", penalty=1e308)
    grid = load_map(path_of("paper_fig2.map"))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        cfg = PlanConfig.for_algorithm("paper", penalty=1e12, generations=20, seed=1)
        r = Planner(Problem(grid, grid.cell(0), grid.cell(15)), cfg).run_to_end()
    assert all(math.isfinite(h.best) and math.isfinite(h.mean) for h in r.history)


def test_unknown_algorithm_is_refused():
    with pytest.raises(ConfigError, match="--algorithm"):
        PlanConfig.for_algorithm("astar")


def test_none_overrides_keep_the_defaults():
    assert PlanConfig.for_algorithm("paper", population=None) == PlanConfig.for_algorithm("paper")


def test_json_round_trip_and_unknown_keys():
    c = PlanConfig.for_algorithm("paper", seed=5, max_curvature=0.1)
    assert PlanConfig.from_json(c.to_json()) == c
    with pytest.raises(ConfigError, match="unknown"):
        PlanConfig.from_json({**c.to_json(), "speed": 3})


def test_seed_message_states_the_real_range():
    from bgtui.core.model.config import SEED_MAX

    assert PlanConfig.for_algorithm("paper", seed=SEED_MAX).seed == 2**63 - 1
    with pytest.raises(ConfigError, match=r"--seed must be an integer in 0\.\.9223372036854775807"
                                          r", got 9223372036854775808"):
        PlanConfig.for_algorithm("paper", seed=2**63)


def test_memory_estimate_grows_with_the_settings_and_flags_the_absurd():
    paper = PlanConfig.for_algorithm("paper")
    small = paper.memory_estimate(16, 16)
    assert small < 16 * 2**20  # the paper's own settings need a few MB
    bigger = PlanConfig.for_algorithm("paper", population=2000).memory_estimate(16, 16)
    assert bigger > small
    absurd = PlanConfig.for_algorithm("paper", population=100_000, samples=10_000)
    assert absurd.memory_estimate(16, 16) > 30 * 2**30  # ~37 GiB
    smooth = PlanConfig.for_algorithm("bgtui")
    assert smooth.memory_estimate(16, 16) < smooth.memory_estimate(1024, 1024)
    unlimited = PlanConfig.for_algorithm("bgtui", max_curvature="none")
    assert unlimited.max_curvature is None
    assert smooth.memory_estimate(16, 16) > unlimited.memory_estimate(16, 16)


@pytest.mark.parametrize("name, start, goal, kw", [
    ("maze.map", None, None, {}), ("cluttered64.map", None, None, {"clearance": 2.0})])
def test_memory_estimate_covers_a_real_plan(name, start, goal, kw):
    """The estimate is what a run is refused on: it must not be below what a plan takes
    (traced peak of the whole plan, from its first phase to the measured result)."""
    import tracemalloc
    from pathlib import Path

    from bgtui.core.engine import Planner
    from bgtui.core.model.problem import Problem
    from bgtui.io.maps import load_document

    doc = load_document(Path(__file__).resolve().parents[2] / "maps" / name)
    grid = doc.grid
    free = [(c, r) for r in range(grid.height) for c in range(grid.width)
            if not grid.occupied[r, c]]
    config = PlanConfig.for_algorithm("bgtui", **kw)
    tracemalloc.start()
    try:
        Planner(Problem(grid, free[0], free[-1]), config).run_to_end()
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert config.memory_estimate(grid.width, grid.height) > peak


def test_only_the_paper_pays_for_the_padded_square():
    """A long thin map: bgtui never builds the 2^n square (a 2 x 40000 map's is 65536 cells a
    side), so its estimate stays with the map's own cells; the paper's GA builds it."""
    smooth = PlanConfig.for_algorithm("bgtui").memory_estimate(2, 40_000)
    assert smooth < 2**30
    assert PlanConfig.for_algorithm("paper").memory_estimate(2, 40_000) > 16 * 2**30


def test_memory_estimate_covers_a_plan_on_a_long_thin_map():
    import tracemalloc

    import numpy as np

    from bgtui.core.engine import Planner
    from bgtui.core.model.grid import Grid
    from bgtui.core.model.problem import Problem

    grid = Grid(np.zeros((3000, 2), dtype=bool))
    config = PlanConfig.for_algorithm("bgtui")
    tracemalloc.start()
    try:
        result = Planner(Problem(grid, (0, 0), (1, 2999)), config).run_to_end()
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert result.feasible
    assert config.memory_estimate(grid.width, grid.height) > peak


def test_a_polyline_is_the_paper_gas_alone():
    assert PlanConfig.for_algorithm("paper", curve="polyline").curve == "polyline"
    with pytest.raises(ConfigError, match=r"--curve must be bezier with --algorithm bgtui "
                                          r"\(polyline is the paper GA's non-smooth comparison\)"):
        PlanConfig.for_algorithm("bgtui", curve="polyline")


@pytest.mark.parametrize("algorithm, top", [("paper", 10_000), ("bgtui", 32)])
def test_samples_are_capped_where_more_only_lengthen_a_step(algorithm, top):
    """100000 samples made one step of bgtui's take 7 s on a 16x16 map (escape waited for it)
    and the paper GA's first 1.8 s: each algorithm takes what still has a use."""
    assert PlanConfig.for_algorithm(algorithm, samples=top).samples == top
    with pytest.raises(ConfigError, match=rf"samples must be an integer in 2\.\.{top} \("):
        PlanConfig.for_algorithm(algorithm, samples=top + 1)
