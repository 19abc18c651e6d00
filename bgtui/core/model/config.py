"""Planner settings: one frozen, self-validating dataclass, with per-algorithm defaults.

``PlanConfig.for_algorithm("paper")`` gives the paper's Section IV settings: population 200,
100 generations, crossover probability 0.5, mutation probability 0.1, penalty 10 per infeasible
sampled point, eight control points. Every field can be overridden; ``validate`` raises a
:class:`ConfigError` whose message names the option the user typed.
"""

from __future__ import annotations

import math
import os
from dataclasses import asdict, dataclass, fields, replace
from typing import Any

ALGORITHMS = ("paper", "bgtui")
#: the paper GA's largest --penalty: far above any length, and penalty x hits stays finite
#: (at 1e308 the objective overflowed to inf and numpy printed warnings)
PAPER_PENALTY_MAX = 1e12
CELL = "cell"  # max_curvature: one turning radius of one cell (1 / cell_size)
CURVES = ("bezier", "polyline")
DEFAULT_ALGORITHM = "bgtui"
#: the most samples an algorithm takes: (paper, bgtui) -> (top, what they are); see validate
SAMPLES_MAX = {False: (10_000, "points along the curve"),
               True: (32, "constraint samples a B-spline piece")}
#: the least gain of the best objective (a share of it) that counts as progress over
#: --stall-generations generations, and the most penalty a best may carry (a share of its
#: length) for its objective to count as its length: 0.1 %. The final polish evens out what
#: the GA leaves: over 108 paired runs (random queries on four small maps, default, robot and
#: clearance profiles; far queries on three real maps) stopping after 3 such generations left
#: the length 0.0006 % longer on average, 0.054 % at worst, in 6.1 of 8 generations
STALL_TOLERANCE = 1e-3
SEED_MAX = 2**63 - 1  # numpy's generator takes any integer >= 0; exports keep it a JSON int64


class ConfigError(ValueError):
    """A setting out of range; the message is one line naming the option."""


def physical_memory() -> int | None:
    """Bytes of RAM on this machine, or None where the platform does not say: what a plan's
    :meth:`PlanConfig.memory_estimate` is held to, by ``--batch`` and by the app alike."""
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (AttributeError, ValueError, OSError):
        return None


def gib(n: int) -> str:
    """Bytes as GiB, for a message."""
    return f"{n / 2**30:,.0f} GiB" if n >= 10 * 2**30 else f"{n / 2**30:.1f} GiB"


@dataclass(frozen=True)
class PlanConfig:
    algorithm: str = "paper"  # the dataclass defaults are the paper mode's; see for_algorithm
    population: int = 200
    generations: int = 100
    # stop once the best is feasible, penalty-free and gained less than STALL_TOLERANCE
    # (relative) in this many generations (Planner._stalled); 0 runs every generation (the
    # paper's GA: all of them)
    stall_generations: int = 0
    crossover: float = 0.5
    mutation: float = 0.1
    penalty: float = 10.0
    control_points: int = 8
    curve: str = "bezier"
    samples: int = 100
    seed: int = 0
    max_curvature: float | str | None = None  # 1 / minimum turning radius; "cell": 1 / cell_size
    clearance: float = 0.0  # the robot's radius: distance kept from obstacles and the border

    @classmethod
    def for_algorithm(cls, algorithm: str = DEFAULT_ALGORITHM, **overrides: Any) -> "PlanConfig":
        """Defaults of ``algorithm`` with ``overrides`` applied. None values are ignored (not
        given); ``max_curvature="none"`` lifts the default curvature limit."""
        if algorithm not in ALGORITHMS:
            raise ConfigError(f"--algorithm must be one of {', '.join(ALGORITHMS)}, "
                              f"got {algorithm!r}")
        base = cls(algorithm=algorithm, **_ALGORITHM_DEFAULTS.get(algorithm, {}))
        given = {k: v for k, v in overrides.items() if v is not None}
        if given.get("max_curvature") == "none":                # --max-curvature none
            given["max_curvature"] = None
        cfg = replace(base, **given)
        cfg.validate()
        return cfg

    def validate(self) -> None:
        def need(cond: bool, option: str, rule: str, value: Any) -> None:
            if not cond:
                raise ConfigError(f"--{option} must be {rule}, got {value!r}")

        def is_int(v: Any) -> bool:
            return isinstance(v, int) and not isinstance(v, bool)

        def is_num(v: Any) -> bool:
            return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)

        need(self.algorithm in ALGORITHMS, "algorithm", "one of " + ", ".join(ALGORITHMS),
             self.algorithm)
        need(is_int(self.population) and 2 <= self.population <= 100_000, "population",
             "an integer in 2..100000", self.population)
        need(is_int(self.generations) and 1 <= self.generations <= 1_000_000, "generations",
             "an integer in 1..1000000", self.generations)
        need(is_int(self.stall_generations) and 0 <= self.stall_generations <= 1_000_000,
             "stall-generations", "an integer in 0..1000000 (0 = run every generation)",
             self.stall_generations)
        need(is_num(self.crossover) and 0.0 <= self.crossover <= 1.0, "crossover",
             "a probability in [0, 1]", self.crossover)
        need(is_num(self.mutation) and 0.0 <= self.mutation <= 1.0, "mutation",
             "a probability in [0, 1]", self.mutation)
        if self.algorithm == "bgtui":   # the constraints' starting weight, grown each step
            need(is_num(self.penalty) and self.penalty > 0.0, "penalty",
                 "a number > 0 (the constraints' starting weight)", self.penalty)
        else:   # the paper's fitness is 1 / (length + penalty x hits): more only overflows
            need(is_num(self.penalty) and 0.0 <= self.penalty <= PAPER_PENALTY_MAX, "penalty",
                 f"a number in [0, {PAPER_PENALTY_MAX:g}]", self.penalty)
        low = 0 if self.algorithm == "bgtui" else 1
        need(is_int(self.control_points) and low <= self.control_points <= 256,
             "control-points", f"an integer in {low}..256"
             + (" (0 = fitted to the map)" if low == 0 else ""), self.control_points)
        need(self.curve in CURVES, "curve", "one of " + ", ".join(CURVES), self.curve)
        # the polyline is the paper's non-smooth comparison (Table I); bgtui's curve is its
        # B-spline, always (a polyline asked of it was silently a B-spline)
        need(self.algorithm == "paper" or self.curve == "bezier", "curve",
             "bezier with --algorithm bgtui (polyline is the paper GA's non-smooth comparison)",
             self.curve)
        # more samples only slow a run, and lengthen its steps, which escape and Ctrl+C wait
        # for (the verdict is exact either way): 100000 made a step of bgtui's take 7 s on a
        # 16x16 map, and one of the paper GA's 1.8 s
        top, what = SAMPLES_MAX[self.algorithm == "bgtui"]
        need(is_int(self.samples) and 2 <= self.samples <= top, "samples",
             f"an integer in 2..{top} ({what})", self.samples)
        need(is_int(self.seed) and 0 <= self.seed <= SEED_MAX, "seed",
             f"an integer in 0..{SEED_MAX}", self.seed)
        need(self.max_curvature is None or self.max_curvature == CELL
             or (is_num(self.max_curvature) and self.max_curvature > 0),
             "max-curvature", "a number > 0, 'none' or 'cell' (one turn per cell)",
             self.max_curvature)
        need(is_num(self.clearance) and self.clearance >= 0.0, "clearance", "a number >= 0",
             self.clearance)

    def memory_estimate(self, width: int, height: int) -> int:
        """Rough peak memory in bytes of one run with these settings on a width x height map.

        Measured with tracemalloc on the paper's map and fitted with headroom, so that settings
        no machine can run are refused before they start (not a tight bound):

        * per-map tables: ~64 bytes per cell of the map (the exact distance's row tables, the
          navigation mesh, the obstacles grown by the robot's radius; measured 70-87 MB at peak
          on a 1024 x 1024 city map, 97 MB on a 1006 x 1674 ROS map);
        * ``paper``: ~16 bytes per cell of the padded ``2^n`` square, which only it builds
          (occupancy and the sampled collision look-up: a 2 x 40000 map is a 65536-cell
          square, 64 GiB, while bgtui planned it in 176 MB); and each generation evaluates the
          whole population at once, about five float64 arrays of ``population x (samples +
          64)`` (points, the 64 Gauss-Legendre velocities, cell indices, hits);
        * ``bgtui``: the constraint basis and its work arrays, about 14 float64 per piece and
          sample (``16 + 3 * samples`` rows a piece, ``+ 2 * samples`` with a curvature limit),
          plus the population's control polygons. With ``control_points`` 0 the pieces follow
          the path (dense at its corners), estimated as ``2 * (width + height)``.
        """
        side = 1
        while side < max(width, height):
            side *= 2
        # numpy's own working set, and per-map tables
        tables = 4_000_000 + 64 * width * height
        if self.algorithm == "paper":
            rows = self.samples + 64
            return (tables + 16 * side * side + 40 * self.population * rows
                    + 8 * rows * (self.control_points + 2))
        pieces = self.control_points + 1 if self.control_points else 2 * (width + height)
        rows = 16 + (5 if self.max_curvature is not None else 3) * self.samples
        return tables + 112 * pieces * rows + 64 * self.population * (pieces + 3)

    def curvature_limit(self, cell_size: float) -> float | None:
        """The curvature limit in map units: the setting, with ``"cell"`` read as 1 / cell_size
        (a turning radius of one cell)."""
        if self.max_curvature == CELL:
            return 1.0 / cell_size
        return None if self.max_curvature is None else float(self.max_curvature)

    def to_json(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> "PlanConfig":
        if not isinstance(data, dict):
            raise ConfigError("planner settings must be a JSON object")
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise ConfigError(f"unknown planner setting {unknown[0]!r}")
        cfg = cls(**data)
        cfg.validate()
        return cfg


_ALGORITHM_DEFAULTS: dict[str, dict[str, Any]] = {
    "paper": {},
    # control_points 0: chosen from the shortest path (dense at its corners); samples are the
    # constraint checks per cubic piece; penalty is the starting weight, x1.25 each generation
    # max_curvature "cell": smooth by default -- a turning radius of one cell, the paper's
    # Fig. 5 figure (curvature below 0.1 on its 10-unit cells)
    # stall_generations 3: the final polish, not the GA, takes the last 0.1 % (see
    # STALL_TOLERANCE); far queries on a 1024 x 1024 city map stop after 3 of 8 generations
    "bgtui": {"population": 4, "generations": 8, "stall_generations": 3, "crossover": 0.9,
              "mutation": 0.5, "penalty": 100.0, "control_points": 0, "samples": 8,
              "max_curvature": CELL},
}
