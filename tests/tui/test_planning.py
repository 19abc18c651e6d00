"""The planning worker's body and its messages, without an app: what it posts, and when."""

from __future__ import annotations

from types import SimpleNamespace

from bgtui.core.model.config import PlanConfig
from bgtui.core.model.problem import Problem
from bgtui.tui.messages import Progress, RunFailed, RunFinished
from bgtui.tui import planning
from bgtui.tui.planning import Ticket, drive
from tui_helpers import paper_doc

CONFIG = PlanConfig.for_algorithm("paper", population=20, generations=5)
CONFIG_LONG = PlanConfig.for_algorithm("paper", population=20, generations=40)  # new bests


def problem(goal=(15, 15)) -> Problem:
    return Problem(paper_doc().grid, (0, 0), goal)


class TestDrive:
    def test_one_progress_per_step_then_the_result(self):
        """Every phase posts Progress, generation 0 and each of the 5 that follow one each,
        then RunFinished."""
        posted: list = []
        drive(problem(), CONFIG, Ticket(1), posted.append, lambda: False)
        assert all(type(m) is Progress for m in posted[:-1]) and type(posted[-1]) is RunFinished
        phases = [m.progress.phase for m in posted[:-1]]
        assert list(dict.fromkeys(phases)) == ["reach", "lower bound", "seed", "GA",
                                               "polish", "certify", "measure"]
        gens = [m.progress.generation for m in posted[:-1] if m.progress.phase == "GA"]
        assert gens == list(range(6))
        assert all(m.progress.best is None for m in posted[:-1] if m.progress.generation < 0)
        assert not posted[-1].result.cancelled

    def test_cancel_keeps_the_partial_result(self):
        """Cancelled after the first generation, the best so far is certified and marked."""
        posted: list = []
        drive(problem(), CONFIG, Ticket(1), posted.append,
              lambda: any(m.progress.phase == "GA" for m in posted))
        assert [m.progress.phase for m in posted[:-1]][-1] == "GA"
        assert type(posted[-1]) is RunFinished and posted[-1].result.cancelled
        assert posted[-1].result.generations_run == 0

    def test_steps_of_one_phase_and_generation_are_posted_at_most_every_interval(
            self, monkeypatch):
        """With an interval longer than the run, a step is posted only when its phase, its
        generation or the drawing of the best changed: every phase and generation still
        arrives, in order, and fewer posts than the engine's steps (each post wakes the UI
        thread, which takes the interpreter from the engine)."""
        monkeypatch.setattr(planning, "POST_INTERVAL", 1e9)
        steps: list = []
        real = planning.Planner

        class Counted(real):
            def run(self):
                for progress in super().run():
                    steps.append((progress.phase, progress.generation))
                    yield progress

        monkeypatch.setattr(planning, "Planner", Counted)
        posted: list = []
        drive(problem(), CONFIG, Ticket(1), posted.append, lambda: False)
        sent = [m for m in posted if type(m) is Progress]
        kinds = [(m.progress.phase, m.progress.generation) for m in sent]
        assert list(dict.fromkeys(kinds)) == list(dict.fromkeys(steps))
        assert len(sent) < len(steps)
        for a, b in zip(sent, sent[1:]):
            assert (a.progress.phase, a.progress.generation) != (
                b.progress.phase, b.progress.generation) or a.overlay is not b.overlay
        assert type(posted[-1]) is RunFinished

    def test_a_covered_screen_gets_one_progress_a_covered_interval(self, monkeypatch):
        """While a dialog is over the screen (Ticket.covered), Textual draws the screen under
        it again whole for each message it takes: the worker posts its progress once a
        COVERED_INTERVAL, whatever changed, and the result as ever. Here the interval is
        longer than the run: the first step only; uncovered, every phase and generation."""
        monkeypatch.setattr(planning, "COVERED_INTERVAL", 1e9)
        posted: list = []
        drive(problem(), CONFIG, Ticket(1, covered=True), posted.append, lambda: False)
        assert [type(m) for m in posted] == [Progress, RunFinished]
        assert posted[0].progress.phase == "reach" and not posted[1].result.cancelled
        ticket, posted = Ticket(1, covered=True), []
        real = planning.Planner

        class Uncovered(real):
            def run(self):
                for progress in super().run():
                    if progress.phase == "GA":     # the dialog closes mid-run
                        ticket.covered = False
                    yield progress

        monkeypatch.setattr(planning, "Planner", Uncovered)
        drive(problem(), CONFIG, ticket, posted.append, lambda: False)
        gens = [m.progress.generation for m in posted[:-1] if m.progress.phase == "GA"]
        assert posted[0].progress.phase == "reach" and gens == list(range(6))
        assert not any(m.progress.phase in ("lower bound", "seed") for m in posted[:-1])

    def test_nothing_is_drawn_or_posted_once_cancelled(self, monkeypatch):
        """Escape pressed while the engine computes a step: the step that ends is neither
        drawn nor posted; only the result's own curve is rasterised after the cancel."""
        drawn: list[int] = []
        real = planning.raster.overlay
        posted: list = []
        monkeypatch.setattr(planning.raster, "overlay",
                            lambda *a: drawn.append(len(posted)) or real(*a))
        asked = {"after GA": 0}

        def is_cancelled():
            if any(m.progress.phase == "GA" for m in posted):
                asked["after GA"] += 1
            return asked["after GA"] > 1   # pressed just after the check that follows a post

        drive(problem(), CONFIG_LONG, Ticket(1), posted.append, is_cancelled)
        gens = [m.progress.generation for m in posted[:-1] if m.progress.phase == "GA"]
        assert gens == [0] and type(posted[-1]) is RunFinished
        first_ga = next(i for i, m in enumerate(posted) if m.progress.phase == "GA")
        assert drawn == [first_ga, len(posted) - 1]   # the first best, then the result

    def test_a_new_best_is_drawn_at_most_every_interval(self, monkeypatch):
        """With an interval longer than the run, the curve is drawn for the first best and the
        result only, though the best improves in between; every Progress still carries a
        curve once there is one."""
        monkeypatch.setattr(planning, "RASTER_INTERVAL", 1e9)
        calls: list = []
        real = planning.raster.overlay
        monkeypatch.setattr(planning.raster, "overlay", lambda *a: calls.append(1) or real(*a))
        posted: list = []
        drive(problem(), CONFIG_LONG, Ticket(1), posted.append, lambda: False)
        bests = {id(m.progress.best) for m in posted[:-1] if m.progress.best is not None}
        assert len(bests) > 1 and len(calls) == 2
        assert all(m.overlay is not None for m in posted[:-1] if m.progress.best is not None)

    def test_cancel_before_any_path_says_so(self):
        """Cancelled while the engine still prepares: no result, a message that says why."""
        posted: list = []
        drive(problem(), CONFIG, Ticket(1), posted.append, lambda: bool(posted))
        assert [type(m) for m in posted] == [Progress, RunFailed]
        assert "before any path" in posted[-1].error

    def test_superseded_run_posts_no_result(self):
        """A run cancelled because it was superseded does not certify anything."""
        posted: list = []
        drive(problem(), CONFIG, Ticket(1, keep_partial=False), posted.append,
              lambda: bool(posted))
        assert [type(m) for m in posted] == [Progress]

    def test_impossible_query_is_a_failure_message(self):
        """An occupied goal is the engine's PlanError, posted as RunFailed."""
        posted: list = []
        drive(problem(goal=(0, 10)), CONFIG, Ticket(3), posted.append, lambda: False)
        assert len(posted) == 1 and isinstance(posted[0], RunFailed)
        assert posted[0].run_id == 3 and "occupied" in posted[0].error


    def test_any_error_building_the_planner_is_a_failure_message(self, monkeypatch):
        """Not only PlanError and ConfigError: whatever the planner raises while it is built
        is posted as RunFailed, named (a map with cell size 1e-12 raised ValueError)."""

        class Broken:
            def __init__(self, problem, config):
                raise ValueError("attempt to get argmax of an empty sequence")

        monkeypatch.setattr(planning, "Planner", Broken)
        posted: list = []
        drive(problem(), CONFIG, Ticket(4), posted.append, lambda: False)
        assert [type(m) for m in posted] == [RunFailed]
        assert posted[0].run_id == 4
        assert posted[0].error == ("planning failed: ValueError: "
                                   "attempt to get argmax of an empty sequence")

    def test_running_out_of_memory_mid_run_is_a_failure_message(self, monkeypatch):
        """An error after some generations still ends the run with one RunFailed."""
        real = planning.Planner

        class Starved(real):
            def run(self):
                it = super().run()
                yield next(it)
                raise MemoryError

        monkeypatch.setattr(planning, "Planner", Starved)
        posted: list = []
        drive(problem(), CONFIG, Ticket(5), posted.append, lambda: False)
        assert [type(m) for m in posted] == [Progress, RunFailed]
        assert posted[-1].error == "planning failed: out of memory"


    def test_cancelled_while_preparing_is_said_so(self, monkeypatch):
        """Cancelled before the engine had any candidate (its progress has no best yet), the
        run ends as a cancellation with nothing to show, not as a failure."""

        class Preparing:
            def __init__(self, problem, config):
                pass

            def run(self):
                while True:
                    yield SimpleNamespace(best=None, path=None, phase="reach", generation=-1)

            def result(self):
                raise AssertionError("there is no result to ask for")

        monkeypatch.setattr(planning, "Planner", Preparing)
        posted: list = []
        drive(problem(), CONFIG, Ticket(6), posted.append, lambda: bool(posted))
        assert [type(m) for m in posted] == [Progress, RunFailed]
        assert posted[0].overlay is None and posted[0].curvature is None
        assert posted[1].cancelled
        assert posted[1].error == "cancelled before any path was found"


class TestMessages:
    def test_progress_replaces_progress_of_the_same_run(self):
        """A queued Progress may be superseded by a newer one of its run, nothing else."""
        posted: list = []
        drive(problem(), CONFIG, Ticket(1), posted.append, lambda: False)
        a, b, finished = posted[0], posted[1], posted[-1]
        other = Progress(2, b.progress, b.overlay, b.curvature)
        assert a.can_replace(b)
        assert not a.can_replace(other)
        assert not a.can_replace(finished)

    def test_each_progress_carries_the_whole_history(self):
        """Dropping intermediate messages loses nothing the plots need."""
        posted: list = []
        drive(problem(), CONFIG, Ticket(1), posted.append, lambda: False)
        last = [m for m in posted if isinstance(m, Progress)][-1]
        assert len(last.progress.history) == CONFIG.generations + 1
