"""The one engine loop that ``bgtui --batch``, the TUI's worker, ``reproduce`` and the
benchmarks all drive.

>>> planner = Planner(problem, config)      # validates both (cheap checks only)
>>> for progress in planner.run():          # a Progress at every step of every phase
...     if cancelled: break                 # stop pulling at any moment
>>> result = planner.result()               # certified; also after a break (the best so far)

``run`` is a plain generator. Every phase of the work is a step of it, so every phase is timed
(``planner.timings``), reported (``Progress.phase``) and can be stopped between two steps,
none of which takes long:

``reach``        can the robot get from start to goal at all (raises PlanError if not)
``lower bound``  the shortest length any plan can have, for the query actually asked
``seed`` ...     the algorithm's own preparation
``GA``           one step per generation (all of them, or until the best stops gaining:
                 ``stall_generations``)
``polish``       the algorithm's last touches on its best candidate
``certify``      the exact verdicts (:mod:`bgtui.core.verdict`)
``measure``      length, curvature, clearance and samples of the final curve

Internally everything is in cell units (:mod:`bgtui.core.context`); what comes out --
``Progress`` and :class:`~bgtui.core.model.result.PlanResult` -- is in the map's units.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Generator, Iterator
from typing import TYPE_CHECKING

import numpy as np

from bgtui.core import algorithms
from bgtui.core.context import Context
from bgtui.core.curves.bezier import Path
from bgtui.core.geometry import reach, shortest
from bgtui.core.geometry.workspace import Workspace
from bgtui.core.model.config import CELL, STALL_TOLERANCE, PlanConfig
from bgtui.core.model.problem import PlanError, Problem
from bgtui.core.records import Algorithm, Candidate, HistoryRow, HistoryView, Phase, Progress, Step
from bgtui.core.verdict import Verdict, judge_steps

if TYPE_CHECKING:
    from bgtui.core.model.result import PlanResult


#: a turning radius over this many times the map's diagonal cannot turn within the map
STRAIGHT_ONLY = 1000.0


class NoResult(RuntimeError):
    """The run was stopped before any candidate path existed."""


class Planner:
    """One planning run: validated query and settings, the phases, the result."""

    def __init__(self, problem: Problem, config: PlanConfig) -> None:
        config.validate()
        problem.validate()
        self.problem = problem
        self.config = config
        self._make = algorithms.lookup(config.algorithm)
        algorithms.check_headings(config.algorithm, problem.start_heading, problem.goal_heading)
        self.cs = problem.grid.cell_size
        self.history: list[HistoryRow] = []
        self.best: Candidate | None = None
        self.timings: dict[str, float] = {}
        self._mark: float | None = None      # when the step being run was last charged
        self._phase = "reach"
        self.finished = False
        self._detail = ""
        self._algorithm: Algorithm | None = None
        self._ctx: Context | None = None
        self._best_path: Path | None = None  # the best so far, map units, for drivers
        self._best_shown: Candidate | None = None
        self._result: "PlanResult | None" = None
        self._verdict: tuple[np.ndarray, Verdict] | None = None
        #: the polished points, once the algorithm's finish has made them: a run stopped after
        #: that (certifying, measuring) has the finished plan, not the GA's raw best
        self._finished_points: np.ndarray | None = None
        self._inner: Iterator[Progress] | None = None  # the one pipeline run() drives
        self._failed: Exception | None = None           # what ended it, if it raised

    # -- what the query asks, in cells --------------------------------------------------------
    def curvature_limit(self) -> tuple[float | None, str]:
        """The curvature limit every result is held to (1/cell) and where it comes from.

        The setting (``"cell"``: one turning radius of one cell). With a clearance R, no
        limit of the robot's own (none, or the one-cell default) and no heading, at most 1/R:
        the shortest path with clearance bends on arcs of radius R, so a sharper bend would be
        a defect of the optimiser, not something the query needs. A limit the user gives is
        the robot's and stands, even above 1/R; so does any limit when a heading is pinned,
        since leaving or arriving along it may need a turn that tight (held to 1/R, such
        plans were reported not feasible, and the headings' own check used the setting).
        """
        cfg = self.config
        k = self._set_limit()
        src = ("default: a turning radius of one cell" if cfg.max_curvature == CELL
               else "none" if k is None else "--max-curvature")
        radius = cfg.clearance / self.cs
        own = cfg.max_curvature not in (None, CELL)
        headed = self.problem.start_heading is not None or self.problem.goal_heading is not None
        if (radius > 0 and cfg.algorithm != "paper" and not own and not headed
                and (k is None or 1.0 / radius < k)):
            k, src = 1.0 / radius, "1 / clearance: the radius of the shortest path's arcs"
        return k, src

    def _set_limit(self) -> float | None:
        """The curvature limit the settings ask for (1/cell), before any the clearance adds."""
        cfg = self.config
        if cfg.max_curvature is None:
            return None
        return 1.0 if cfg.max_curvature == CELL else float(cfg.max_curvature) * self.cs

    def check_turning_radius(self) -> None:
        """PlanError if the turning radius the settings ask for is over :data:`STRAIGHT_ONLY`
        map diagonals: inside the map such a robot turns by less than a thousandth of a radian
        (a curve of curvature <= 1/rho that stays in a map of diagonal D is at most ~D long),
        so it can only drive straight across, and curves held to so tiny a limit are a
        numerical question, not a planning one (at 1e-30 the curvature penalty, scaled by
        1/K^2, threw the control points off to a million map units and the samples of that
        curve filled the memory)."""
        k = self._set_limit()
        grid = self.problem.grid
        diagonal = math.hypot(grid.width, grid.height)              # cells
        if k is None or k * diagonal * STRAIGHT_ONLY >= 1.0:
            return
        cs = self.cs
        turn = math.degrees(diagonal * k * 1.00001)
        rho = 1.0 / k * cs
        u = self._unit()
        # (a radius beyond a float is given as one over its curvature, per map unit)
        per = f"1/({k / cs:.4g} 1/{u[1:]})" if u else f"1/{k / cs:.4g}"
        rho_text = f"{rho:.4g}{u}" if math.isfinite(rho) else per
        raise PlanError(f"a turning radius of {rho_text} is more than "
                        f"{STRAIGHT_ONLY:g} times the map's diagonal ({diagonal * cs:.4g}{u}): "
                        f"such a robot turns at most {turn:.2g} deg inside the map, so it can "
                        f"only drive straight across it; bgtui plans robots that turn")

    def _headings_possible(self, ws: Workspace, start: tuple[float, float],
                           goal: tuple[float, float], radius: float
                           ) -> Generator[str, None, None]:
        """Raise PlanError if a heading faces walls too near for the turning radius the query
        sets and the robot's radius (:func:`reach.heading_blocked`: a proof, not a failed
        search). The goal is the same question backwards: a curve arriving along a heading,
        run in reverse, leaves along the opposite one with the same curvature. A generator:
        it yields ``"start"`` or ``"goal"`` before each proof it tries (a few hundredths of a
        second each on a big map)."""
        problem = self.problem
        k = self._set_limit()
        if k is None or k >= 1e9:   # a turning radius under a billionth of a cell: no limit
            return
        far = math.dist(start, goal)
        for what, p, h in (("start", start, problem.start_heading),
                           ("goal", goal, problem.goal_heading)):
            if h is None:
                continue
            yield what
            back = what == "goal"
            found = reach.heading_blocked(ws.occ, p, h + math.pi if back else h, 1.0 / k, far,
                                          clearance=radius, obstacles=ws.obstacles)
            if found is not None:
                s, blocker = found
                cs, (ox, oy) = self.cs, problem.grid.origin
                at = f"({p[0] * cs + ox:.6g}, {p[1] * cs + oy:.6g})"
                side, verb, when = (("behind", "arrive", "before") if back
                                    else ("ahead of", "leave", "after"))
                pronoun = "it" if blocker == "the map border" else "them"
                u = self._unit()
                meets = (f"meets {pronoun}" if radius == 0 else
                         f"comes within the robot's radius {radius * cs:.4g}{u} of {pronoun}")
                raise PlanError(
                    f"the {what} {at} has {blocker} too near {side} it to {verb} along its "
                    f"heading of {math.degrees(h):.4g} deg: turning no tighter than a radius "
                    f"of {cs / k:.4g}{u}, every such path {meets} {s * cs:.3g}{u} {when} "
                    f"the {what}")

    def _unit(self) -> str:
        """What follows a length in a message: ' m' on a map in metres, else nothing."""
        return f" {self.problem.units}" if self.problem.units else ""

    # -- the loop --------------------------------------------------------------------------
    def run(self) -> Iterator[Progress]:
        """The plan, a Progress at every step. A planner plans once: a later call goes on
        from where the last one was left (after :meth:`context`, or a driver that stopped
        early), yields nothing once the plan is done, and raises again what ended it."""
        if self._failed is not None:
            raise self._failed
        if self._inner is None:
            self._inner = self._pipeline()
        inner = self._inner
        while True:
            self._mark = time.perf_counter()
            try:
                progress = next(inner)
            except StopIteration:
                self._charge()
                self._settle_timings()
                return
            except Exception as exc:
                self._charge()
                self._failed = exc
                raise
            except BaseException:
                self._charge()
                raise
            self._charge()
            yield progress

    @property
    def phase(self) -> str:
        """The phase being run (``planner.timings``' keys)."""
        return self._phase

    @phase.setter
    def phase(self, name: str) -> None:
        # a step that ends one phase and begins the next is charged to each for its part (the
        # exact lower bound's last stretch and the seed's set-up were all charged to the seed)
        if self._mark is not None:
            now = time.perf_counter()
            self._add(self._phase, now - self._mark)
            self._mark = now
        self._phase = name

    def _charge(self) -> None:
        """The running step's time since its last charge, to the phase it is in now."""
        if self._mark is not None:
            self._add(self._phase, time.perf_counter() - self._mark)
            self._mark = None

    def _add(self, phase: str, seconds: float) -> None:
        self.timings[phase] = self.timings.get(phase, 0.0) + seconds

    def _settle_timings(self) -> None:
        """Seconds per phase and their total, into the result too."""
        self.timings["total"] = math.fsum(v for k, v in self.timings.items() if k != "total")
        if self._result is not None:
            self._result.timings.clear()
            self._result.timings.update(self.timings)

    def _progress(self, detail: str = "") -> Progress:
        self._detail = detail
        gen = self.history[-1].generation if self.history else -1
        return Progress(self.phase, detail, gen, self.config.generations, self._best_shown,
                        self._best_path, HistoryView(self.history, len(self.history)),
                        sum(v for k, v in self.timings.items() if k != "total"))

    def _ticks(self, name: str, gen: Generator, what: str):
        """Drive a geometry generator, one Progress per tick; return its value."""
        while True:
            try:
                tick = next(gen)
            except StopIteration as stop:
                return stop.value
            yield self._progress(f"{what} ({tick})" if isinstance(tick, int) and tick else what)

    def _pipeline(self) -> Iterator[Progress]:
        problem, cfg, cs = self.problem, self.config, self.cs
        # reach: can a robot of this radius get there at all?
        self.phase = "reach"
        yield self._progress("checking start and goal")
        ws = yield from self._ticks("reach", Workspace.build_steps(problem.grid.occupied),
                                    "checking start and goal")
        start, goal = problem.ends_in_cells()
        radius = cfg.clearance / cs
        for step in reach.check(ws, start, goal, radius, unit=cs, origin=problem.grid.origin,
                                units=problem.units):
            yield self._progress(f"checking {step}")
        self.check_turning_radius()
        for what in self._headings_possible(ws, start, goal, radius):
            yield self._progress(f"checking the {what}'s heading")
        # the lower bound for the query actually asked
        self.phase = "lower bound"
        yield self._progress("searching the shortest path")
        bound = yield from self._ticks(
            "lower bound", shortest.lower_bound_path(ws, start, goal, radius),
            "searching the shortest path")
        if bound is None:
            raise PlanError(f"no route keeps a clearance of {cfg.clearance:g}{self._unit()} "
                            f"between start "
                            f"and goal")
        kappa, self._limit_source = self.curvature_limit()
        self._ctx = Context(problem, cfg, ws, start, goal, problem.start_heading,
                            problem.goal_heading, radius, kappa, bound, self.verdict)
        algorithm = self._make(self._ctx)
        self._algorithm = algorithm
        rng = np.random.default_rng(cfg.seed)
        steps = algorithm.steps(rng)
        for item in steps:
            if isinstance(item, Phase):
                self.phase = item.name
                yield self._progress(item.detail)
                continue
            self._record(item)
            self.phase = "GA"
            yield self._progress(f"generation {item.generation}/{cfg.generations}")
            if self._stalled():
                steps.close()
                break
        # the last touches, the verdicts, the measurements
        self.phase = "polish"
        yield self._progress("polishing the best path")
        points = yield from self._phases(algorithm.finish(self.best))
        self._finished_points = points
        self._result = yield from self._conclude(points, cancelled=False)
        self.finished = True

    def _phases(self, gen: Generator[Phase, None, np.ndarray]):
        while True:
            try:
                item = next(gen)
            except StopIteration as stop:
                return stop.value
            self.phase = item.name
            yield self._progress(item.detail)

    def _stalled(self) -> bool:
        """Whether the best is feasible at its samples (as its algorithm counts it), its
        objective is its length (its penalty under :data:`STALL_TOLERANCE` of it), and that
        objective has gained less than that share of itself over the last
        ``stall_generations`` generations (Fig. 4's best, which never rises), so that the GA
        stops there (``--stall-generations``; 0: never). A best that is not feasible, or whose
        objective is mostly penalty, is never a stall: 0.1 % of such an objective can be
        several path lengths (a review found a maze run stopped at a best of 1.2e6 that fell
        to 6.1e5 by its 8th generation), and with a tiny ``--penalty`` a best through a wall
        has next to no penalty (another stopped on 20 colliding samples at --penalty 1e-6)."""
        n = self.config.stall_generations
        best = self.best
        if not n or len(self.history) <= n or best is None or not best.clear:
            return False
        if not best.objective - best.length <= STALL_TOLERANCE * best.length:
            return False
        then, now = self.history[-1 - n].best, self.history[-1].best
        return then - now <= STALL_TOLERANCE * abs(now)

    def _record(self, step: Step) -> None:
        cs = self.cs
        if step.best is not self.best:
            b = step.best
            self._best_path = self._algorithm.build_path(b.points).scaled(cs)
            self._best_shown = Candidate(b.objective * cs, b.length * cs, b.hits,
                                         np.asarray(b.points) * cs, b.generation, b.feasible)
        self.best = step.best
        # Fig. 4's "best objective" is the best so far: it never rises, even when an algorithm
        # re-weighs its objective from one generation to the next
        best = step.best.objective * cs
        if self.history:
            best = min(best, self.history[-1].best)
        self.history.append(HistoryRow(step.generation, best, step.population_best * cs,
                                       step.mean * cs, step.feasible_share))

    def verdict(self, points: np.ndarray) -> Generator[int, None, Verdict]:
        """The verdict on the curve of ``points`` (cells), decided once per set of points; a
        generator (a long path is judged a few hundred pieces a step), the verdict its value."""
        if self._verdict is not None and self._verdict[0] is points:
            return self._verdict[1]
        ctx = self._ctx
        path = self._algorithm.build_path(points)
        v = yield from judge_steps(path, ctx.ws.obstacles, ctx.radius, ctx.kappa, unit=self.cs,
                                   origin=self.problem.grid.origin)
        self._verdict = (points, v)
        return v

    def _conclude(self, points: np.ndarray, cancelled: bool):
        from bgtui.core.model.result import measure

        ctx = self._ctx
        self.phase = "certify"
        yield self._progress("certifying the path")
        judging = self.verdict(points)
        while True:
            try:
                done = next(judging)
            except StopIteration as stop:
                verdict = stop.value
                break
            yield self._progress(f"certifying the path ({done} pieces)")
        self.phase = "measure"
        path = self._algorithm.build_path(points)
        steps = measure(self.problem, self.config, path, points, verdict, ctx.ws.obstacles,
                        self._best_shown, tuple(self.history), ctx.bound.lower_bound,
                        ctx.bound.kind, ctx.bound.exact, ctx.kappa, self._limit_source,
                        dict(self.timings), cancelled)
        while True:
            try:
                what = next(steps)
            except StopIteration as stop:
                return stop.value
            yield self._progress(f"measuring the {what}")

    def context(self) -> Context:
        """The algorithm's context: runs the phases up to it (reach, lower bound) if needed.

        For tools and tests that drive an algorithm by hand; a plan just calls :meth:`run`."""
        if self._ctx is None:
            for _ in self.run():
                if self._ctx is not None:
                    break
        return self._ctx

    # -- results -----------------------------------------------------------------------------
    def run_to_end(self, between: Callable[[], None] | None = None) -> "PlanResult":
        """The plan driven to its end, ``between`` called after every step (the batch raises
        there a Ctrl+C whose exception was lost)."""
        for _ in self.run():
            if between is not None:
                between()
        return self.result()

    def result(self) -> "PlanResult":
        """The certified result: of the finished run, or of the best candidate so far when the
        run was stopped early (not polished; certified and measured here)."""
        steps = self.result_steps()
        while True:
            try:
                next(steps)
            except StopIteration as stop:
                return stop.value

    def result_steps(self) -> Generator[Progress, None, "PlanResult"]:
        """:meth:`result` as a generator: certifying and measuring a stopped run's best takes a
        while on a long path, so it yields a Progress per step (the caller may give up between
        them) and returns the result. Raises NoResult if there is no candidate.

        A run stopped once its plan was polished (while certifying or measuring it) has that
        plan, and it is not cancelled: only what was still to be measured was left, and is
        done here (its verdict, if given, is reused). Stopped before, it has the GA's best
        so far, unpolished, cancelled. (A stop in the measuring re-certified the raw best,
        taking longer than finishing and reporting a worse path as cancelled: a review.)"""
        if self._result is not None:
            return self._result
        if self.best is None or self._algorithm is None:
            raise NoResult("stopped before any path was found")
        if self._finished_points is not None:
            gen = self._conclude(self._finished_points, cancelled=False)
        else:
            gen = self._conclude(self.best.points, cancelled=True)
        while True:
            self._mark = time.perf_counter()
            try:
                progress = next(gen)
            except StopIteration as stop:
                self._result = stop.value
                break
            finally:
                self._charge()
            yield progress
        self._settle_timings()
        return self._result
