"""Reading the result (issue 8): the status line's words, the result panel's verdict and units,
the plots' series and ticks, the clock that ticks during a long engine step."""

from __future__ import annotations

import dataclasses
import math
import re
import threading
import time

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bgtui.core import records
from bgtui.core.model.problem import Problem
from bgtui.io.maps import load_document
from bgtui.tui import planning
from bgtui.tui.app import make_app
from bgtui.tui.messages import RunFinished
from bgtui.tui.screens.running import samples_text
from bgtui.tui.units import METRES, units_for
from bgtui.tui.widgets.params import FIELDS
from bgtui.tui.widgets.plots import (ConvergencePlot, CurvaturePlot, clip_band, min_max_thin,
                                     peak_marker)
from bgtui.tui.widgets.result import result_rows, verdict_text
from tui_helpers import (PAPER_MAP, SMALL_RUN, app_for, configure, notes, set_query, settle,
                         status_text)


async def finished(pilot, seen) -> RunFinished:
    configure(pilot, SMALL_RUN)
    await set_query(pilot)
    await pilot.press("r")
    await settle(pilot, lambda: any(isinstance(m, RunFinished) for m in seen))
    await settle(pilot, lambda: pilot.app.main.settled)
    return next(m for m in seen if isinstance(m, RunFinished))


class TestStatusLine:
    def test_samples_say_what_they_are(self):
        assert samples_text("paper", 7) == "7 samples in walls"
        assert samples_text("bgtui", 1) == "1 sample over a limit"
        assert samples_text("paper", 0) == "samples clear"

    async def test_the_status_during_and_after_a_run(self, paper):
        """During a run: the generation, the best length with its unit, and how its samples
        fare; at the end the verdict, never a bare 'clear' beside NOT FEASIBLE."""
        seen: list = []
        texts: list[str] = []
        app = app_for(paper, size=(120, 34))
        async with app.run_test(message_hook=seen.append) as pilot:
            status = app.main.status
            original = status.set_run

            def spy(text, clock=None):
                texts.append(text)
                original(text, clock)

            status.set_run = spy
            # generations enough that the UI handles some of them: a newer Progress replaces
            # a queued one, so an 8-generation paper GA on a busy machine could show none
            configure(pilot, {**SMALL_RUN, "generations": 400})
            await set_query(pilot)
            await pilot.press("r")
            await settle(pilot, lambda: any(isinstance(m, RunFinished) for m in seen))
            await settle(pilot, lambda: app.main.settled)
            done = next(m for m in seen if isinstance(m, RunFinished))
            ga = [t for t in texts if t.startswith("gen ")]
            assert ga and all(re.match(r"gen \d+/400  best \d+\.\d\d u, "
                                       r"(samples clear|\d+ samples? in walls)$", t) for t in ga)
            final = status_text(app)
            assert final == (f"done: {verdict_text(done.result)}, length "
                             f"{done.result.length:.2f} u, gen 400")

    async def test_the_clock_ticks_during_a_long_engine_step(self, paper, monkeypatch):
        """A step that takes long (a lower bound on a big map) still shows the time moving:
        the clock has its own timer."""
        gate = threading.Event()

        class Slow:
            def __init__(self, problem, config):
                pass

            def run(self):
                yield records.Progress("lower bound", "visibility graph", -1, 8, None, None,
                                       records.HistoryView([], 0), 0.0)
                gate.wait(10)

            def result(self):
                raise RuntimeError("stopped")

        monkeypatch.setattr(planning, "Planner", Slow)
        app = make_app(paper, None, size_hint=(80, 24), clock=time.monotonic,
                       cursor_blink=False)
        async with app.run_test() as pilot:
            await set_query(pilot)
            await pilot.press("r")
            await settle(pilot, lambda: status_text(app).startswith("lower bound"))
            first = app.main.status.clock
            await pilot.pause(0.5)
            assert app.main.status.clock != first and app.main.status.clock.endswith(" s")
            gate.set()
            await settle(pilot, lambda: not app.main.running)

    async def test_a_check_that_breaks_is_a_message_not_a_crash(self, paper, monkeypatch):
        """r with a query check that raises something other than PlanError: an error notice,
        the app keeps running."""
        def broken(self):
            raise ZeroDivisionError("division by zero")

        monkeypatch.setattr(Problem, "validate", broken)
        seen: list = []
        app = app_for(paper)
        async with app.run_test(message_hook=seen.append) as pilot:
            await set_query(pilot)
            await pilot.press("r")
            assert notes(seen, "error") == ["planning failed: ZeroDivisionError: division by "
                                            "zero"]
            assert app.is_running and not app.main.running


class TestResultPanel:
    async def test_curvature_failure_is_said_as_such(self, paper):
        """Only the curvature limit failed: the verdict says so; the collision row says the
        curve was certified clear -- the two are never confused."""
        seen: list = []
        app = app_for(paper)
        async with app.run_test(message_hook=seen.append) as pilot:
            done = await finished(pilot, seen)
            bad = dataclasses.replace(done.result, collision_free=True, curvature_ok=False,
                                      curvature_limit=0.01,
                                      certificate="clear of obstacles, but |curvature| "
                                                  "reaches 2.5 > 0.01")
            app.main.result_panel.show_result(bad, units=app.main.units)
            lines = app.main.result_panel.plain.splitlines()
            assert lines[1] == "NOT FEASIBLE: curvature over the limit"
            assert lines[2] == "collision: certified clear"
            assert lines[3].endswith("limit 0.01 1/u: EXCEEDED")

    async def test_collision_failure_gives_the_certifiers_reason(self, paper):
        seen: list = []
        app = app_for(paper)
        async with app.run_test(message_hook=seen.append) as pilot:
            done = await finished(pilot, seen)
            bad = dataclasses.replace(done.result, collision_free=False,
                                      certificate="segment 0 enters occupied cell (3, 4)")
            rows = dict(result_rows(bad, app.main.units))
            assert verdict_text(bad) == "NOT FEASIBLE: collision not cleared"
            assert rows["collision"] == "NOT certified: segment 0 enters occupied cell (3, 4)"

    async def test_a_clearance_a_hair_under_the_robot_is_not_written_as_the_robot(self, paper):
        """A cancelled warehouse run kept 0.299665 m from a wall for a 0.3 m robot: the panel
        read "min 0.3 m" beside NOT FEASIBLE (a review). It takes the digits that tell them
        apart, and no more where the figures differ anyway."""
        seen: list = []
        app = app_for(paper)
        async with app.run_test(message_hook=seen.append) as pilot:
            done = await finished(pilot, seen)
            config = dataclasses.replace(done.result.config, clearance=3.0)
            for value, shown in ((2.99967, "min 2.9997 u"), (3.0000004, "min 3.000000400 u"),
                                 (3.0, "min 3.00 u"), (3.5, "min 3.50 u"), (0.3, "min 0.3 u"),
                                 (2.9999999, "min 2.999999900 u")):
                r = dataclasses.replace(done.result, config=config, min_clearance=value)
                assert dict(result_rows(r, app.main.units))["clearance"] == shown, value

    async def test_a_path_shorter_than_the_shortest_says_it_is_not_clear(self, paper):
        """A failed plan through walls read "gap -2.69 %" as if it beat the shortest path."""
        seen: list = []
        app = app_for(paper)
        async with app.run_test(message_hook=seen.append) as pilot:
            done = await finished(pilot, seen)
            r = done.result
            bad = dataclasses.replace(r, collision_free=False, length=0.9731 * r.lower_bound,
                                      certificate="segment 0 enters occupied cell (3, 4)")
            assert dict(result_rows(bad, app.main.units))["gap"] == (
                "-2.69 % (below the shortest clear path: this one is not clear)")
            assert dict(result_rows(done.result, app.main.units))["gap"].endswith(" %")

    async def test_a_converged_run_says_so_and_the_stall_field_can_turn_it_off(self, paper):
        """bgtui's GA stops once its best stalls (on 0 -> 255 before its 8th generation): the
        panel says where it converged. 0 typed in the stall field runs every generation."""
        seen: list = []
        app = app_for(paper)
        async with app.run_test(message_hook=seen.append) as pilot:
            await set_query(pilot)
            await pilot.press("r")
            await settle(pilot, lambda: any(isinstance(m, RunFinished) for m in seen))
            first = app.main.result
            assert first.config.stall_generations == 3 and first.generations_run < 8
            rows = dict(result_rows(first, app.main.units))
            assert rows["found at"] == f"generation {first.generation_found}"
            assert rows["converged"] == f"at {first.generations_run} of 8 generations"
            await pilot.click("#plan")                 # the Settings tab
            await pilot.click("#param-stall_generations")
            await pilot.press("0", "enter")
            seen.clear()
            await pilot.press("r")
            await settle(pilot, lambda: any(isinstance(m, RunFinished) for m in seen))
            second = app.main.result
            assert second.config.stall_generations == 0 and second.generations_run == 8
            rows = dict(result_rows(second, app.main.units))
            assert "converged" not in rows
            assert rows["found at"] == f"generation {second.generation_found} of 8"

    async def test_every_figure_has_its_unit(self, paper):
        seen: list = []
        app = app_for(paper)
        async with app.run_test(message_hook=seen.append) as pilot:
            done = await finished(pilot, seen)
            rows = dict(result_rows(done.result, app.main.units))
            for name in ("length", "shortest"):
                assert rows[name].endswith(" u"), name
            assert rows["clearance"].endswith(" u") and "1/u" in rows["curvature"]
            assert rows["gap"].endswith(" %")

    async def test_the_panel_wraps_at_60x20(self, paper):
        """A narrow panel shows every figure whole: nothing is cut off at its right edge."""
        seen: list = []
        app = app_for(paper, size=(60, 20))
        async with app.run_test(message_hook=seen.append) as pilot:
            await finished(pilot, seen)
            body = app.main.result_panel.query_one("#result-body")
            assert app.main.query_one("#side-tabs").active == "result"
            shown = " ".join(body.render_line(y).text.strip()
                             for y in range(body.size.height))
            gap = dict(result_rows(app.main.result, app.main.units))["gap"]
            assert gap in shown and "…" not in shown


    async def test_a_result_taller_than_the_panel_scrolls_to_its_last_row(self, paper):
        """At 120x34 the panel has 15 rows; a cancelled plan with a changed query and a long
        certificate has more, and its last rows were cut off with no way to see them. The
        panel scrolls: tab reaches it (only then) and end shows its last row."""
        seen: list = []
        app = app_for(paper, size=(120, 34))
        async with app.run_test(message_hook=seen.append) as pilot:
            done = await finished(pilot, seen)
            panel = app.main.result_panel
            await pilot.pause()
            assert panel.max_scroll_y == 0 and not panel.allow_focus()   # a plain result fits
            long = dataclasses.replace(
                done.result, cancelled=True, collision_free=False,
                certificate="segment 12 comes within 1.049 of occupied cell (10, 11), "
                            "and within 1.2 of occupied cells (3, 4), (5, 6) and (7, 8)")
            panel.show_result(long, stale="the start, goal or a heading changed since",
                              units=app.main.units, elapsed="3.1 s")
            await pilot.pause()
            assert panel.max_scroll_y > 0 and panel.allow_focus()

            for _ in range(len(FIELDS) + 1):
                await pilot.press("tab")
                if app.focused is panel:
                    break
            assert app.focused is panel
            await pilot.press("end")
            await pilot.pause()
            assert panel.scroll_y == panel.max_scroll_y > 0
            body = panel.query_one("#result-body")
            last = body.render_line(body.size.height - 1).text.strip()
            assert last.split() == ["app", "time", "3.1", "s"]
            assert panel.region.y < body.region.bottom <= panel.region.bottom  # on screen
            # a new theme redraws it where it was (it went back to the top: a review)
            app.theme = "textual-light"
            await pilot.pause()
            await pilot.pause()
            assert panel.scroll_y == panel.max_scroll_y > 0
            # short again (a new run's hint), it gives the focus back to the map: it kept it,
            # and the arrows did nothing
            panel.show_hint("Planning...")
            await settle(pilot, lambda: app.focused is app.main.grid_view, timeout=2)

    async def test_a_pane_hidden_with_the_focus_in_it_gives_it_to_the_map(self, paper):
        """Below 120x34, with the tall result focused (shift+tab from the map), t hid it and
        the focus went nowhere: keys were dropped until tab (a review)."""
        seen: list = []
        app = app_for(paper, size=(60, 20))
        async with app.run_test(message_hook=seen.append) as pilot:
            done = await finished(pilot, seen)
            panel = app.main.result_panel
            tall = dataclasses.replace(done.result, cancelled=True, collision_free=False,
                                       certificate="far too close " * 12)
            panel.show_result(tall, units=app.main.units)
            app.main.show_pane("result")
            await pilot.pause()
            app.main.grid_view.focus()
            await pilot.pause()
            await pilot.press("shift+tab")
            assert app.focused is panel and panel.max_scroll_y > 0
            await pilot.press("t")                       # the plots come forward
            await pilot.pause()
            assert not panel.display and app.focused is app.main.grid_view


class TestUnits:
    def test_a_ros_map_is_in_metres(self):
        assert units_for("site/warehouse.yaml") is METRES
        assert units_for("maps/paper_fig2.map").length == "u"
        assert METRES.of_curvature(0.5) == "0.5 1/m"
        assert METRES.of_length(28.7) == "28.70 m" and METRES.of_length(0.00423) == "0.00423 m"

    async def test_a_ros_map_shows_metres_everywhere(self, tmp_path):
        """Opened from a ROS yaml: the cursor's coordinates, the settings' clearance and
        curvature fields and the result's figures are in m and 1/m."""
        (tmp_path / "tiny.pgm").write_bytes(b"P5\n8 4\n255\n" + bytes([254] * 32))
        (tmp_path / "tiny.yaml").write_text("image: tiny.pgm\nresolution: 0.05\n"
                                            "origin: [-1.0, -2.0, 0.0]\nnegate: 0\n"
                                            "occupied_thresh: 0.65\nfree_thresh: 0.196\n")
        path = str(tmp_path / "tiny.yaml")
        seen: list = []
        app = app_for(load_document(path), path)
        async with app.run_test(message_hook=seen.append) as pilot:
            main = app.main
            assert str(main.status.query_one("#cursor-status").render()).rstrip().endswith(" m")
            assert str(main.query_one("#label-clearance").render()) == "clearance m"
            assert str(main.query_one("#label-max_curvature").render()) == "max curv 1/m"
            await set_query(pilot, start=(0, 0), goal=(7, 3))
            configure(pilot, SMALL_RUN)
            await pilot.press("r")
            await settle(pilot, lambda: main.result is not None and main.settled)
            rows = dict(result_rows(main.result, main.units))
            assert rows["length"].endswith(" m") and "1/m" in rows["curvature"]
            assert re.search(r"best [\d.]+ m", status_text(app)) is None  # it is done
            assert " m, " in status_text(app)


def y_labels(text: str) -> list[float]:
    return [float(m.group(1)) for m in re.finditer(r"^\s*(-?[\d.]+)[┤├]", text, re.M)]


def history(values: list[tuple[float, float, float]]) -> tuple[records.HistoryRow, ...]:
    return tuple(records.HistoryRow(i, b, p, m, 0.5) for i, (b, p, m) in enumerate(values))


class TestPlots:
    ROWS = [(300.0, 300.0, 900.0), (250.0, 260.0, 700.0), (250.0, 255.0, 400.0),
            (221.5, 221.5, 300.0), (221.5, 230.0, 290.0), (219.0, 219.0, 280.0),
            (219.0, 222.0, 260.0)]

    async def test_fig4_labels_its_three_series_with_whole_generations(self, paper):
        """A tall Fig. 4: best so far, generation best and mean are labelled; the x ticks are
        whole generations; the y labels are evenly spaced."""
        app = app_for(paper, PAPER_MAP, size=(120, 34))
        async with app.run_test() as pilot:
            plot = app.main.query_one(ConvergencePlot)
            plot.show_history(history(self.ROWS))
            await pilot.pause()
            text = plot.render().plain
            for label in ("best so far", "generation best", "mean"):
                assert label in text
            bottom = [line for line in text.splitlines() if re.fullmatch(r"[\s\d]+", line)]
            assert bottom and all(t.isdigit() for t in bottom[-1].split())
            labels = y_labels(text)
            steps = np.diff(labels)
            assert len(labels) >= 3 and np.allclose(steps, steps[0])

    async def test_fig4_plots_the_best_so_far_which_never_rises(self, paper):
        """The engine's best (best so far) is what is drawn as 'best so far': finished runs'
        histories never rise."""
        seen: list = []
        app = app_for(paper, PAPER_MAP)
        async with app.run_test(message_hook=seen.append) as pilot:
            done = await finished(pilot, seen)
            best = [row.best for row in done.result.history]
            assert all(b <= a for a, b in zip(best, best[1:]))
            plot = app.main.query_one(ConvergencePlot)
            assert [row.best for row in plot._args[0]] == best

    async def test_a_small_fig4_says_it_shows_the_best_so_far_alone(self, paper):
        app = app_for(paper, PAPER_MAP, size=(60, 20))
        async with app.run_test() as pilot:
            app.main.show_pane("plots")
            plot = app.main.query_one(ConvergencePlot)
            plot.show_history(history(self.ROWS))
            await pilot.pause()
            text = plot.render().plain
            assert "mean" not in text and text.lstrip().startswith("Fig. 4")

    @pytest.mark.parametrize("peak", [None, 0.31])
    def test_the_max_marker_stands_at_the_value_it_states(self, peak):
        s = np.linspace(0, 10, 11)
        kappa = np.array([0, 0.1, -0.2, -0.3, 0.1, 0, 0, 0, 0, 0, 0.0])
        x, y, value = peak_marker(s, kappa, peak)
        assert x == 3.0 and y == -value and value == (0.3 if peak is None else 0.31)

    @staticmethod
    async def _fig5_text(paper, limit: float | None, samples: int = 50, height: float = 0.05,
                         peak: float = 0.0512) -> str:
        """Fig. 5 of a sine profile of ``height`` over ``samples`` points (certified peak
        ``peak``) under ``limit``, as the panel renders it."""
        app = app_for(paper, PAPER_MAP, size=(120, 34))
        async with app.run_test() as pilot:
            plot = app.main.query_one(CurvaturePlot)
            s = np.linspace(0, 100, samples)
            plot.show_profile(s, height * np.sin(s / 10), limit, peak)
            await pilot.pause()
            return plot.render().plain

    async def test_fig5_titles_say_the_unit(self, paper):
        text = await self._fig5_text(paper, 0.1)
        assert "max |k| 0.0512 1/u" in text and "arc length (u)" in text
        assert not math.isnan(y_labels(text)[0])

    async def test_fig5_without_a_limit_has_the_certified_peak_on_its_axis(self, paper):
        """The paper GA's curve with no limit: samples within 0.03, a certified peak of 420
        between two of them. The axis ran over the samples only, and the marker the title
        names was off the plot."""
        text = await self._fig5_text(paper, None, samples=82, height=0.03, peak=419.8)
        assert "max |k| 420 1/u" in text
        labels = y_labels(text)                    # the sample of largest |k| is negative
        assert min(labels) <= -400 and "*" in "".join(text.splitlines()[1:])

    async def test_fig5_with_a_limit_beyond_any_plot(self, paper):
        """A limit of 1e308 took the plot's range past floating point: its ticks overflowed."""
        text = await self._fig5_text(paper, 1e308)
        labels = y_labels(text)
        assert "max |k| 0.0512 1/u" in text
        assert labels and max(abs(v) for v in labels) < 1.0

    @pytest.mark.parametrize("width", range(14, 61, 3))
    async def test_fig5_shows_the_longest_title_plotext_has_room_for(self, width):
        """plotext centres a title on the canvas and drops one that runs past the plot's edge:
        at 60x20 a peak of 0.0999 (a digit more than 0.142) left Fig. 5 with no title. The
        title shown is the longest candidate plotext draws; every longer one it drops."""
        from textual.app import App

        class One(App):
            def compose(self):
                yield CurvaturePlot()

        app = One()
        async with app.run_test(size=(width, 9)) as pilot:
            plot = app.query_one(CurvaturePlot)
            s = np.linspace(0, 9000, 3000)
            plot.show_profile(s, 0.099 * np.sin(s / 30), 0.1, 0.0999)
            await pilot.pause()
            first = plot.render().plain.splitlines()[0]
            titles = ["Fig. 5: curvature max |k| 0.0999 1/u", "Fig. 5 max |k| 0.0999 1/u",
                      "Fig. 5 curvature (1/u)", "Fig. 5"]
            shown = next((t for t in titles if f" {t} " in f" {first} "), first.strip())
            assert shown in titles or (shown and "Fig. 5".startswith(shown))  # cut when tiny
            for longer in titles[: titles.index(shown)] if shown in titles else titles:
                plot.plt.title(longer)
                assert longer not in plot.render().plain.splitlines()[0]


class TestClipping:
    """A series is cut to the plot's band before plotext draws it (plotext draws a segment
    point by point even far outside its limits)."""

    @settings(max_examples=300, deadline=None)
    @given(st.lists(st.floats(-1e6, 1e6), min_size=1, max_size=30),
           st.floats(-1e3, 1e3), st.floats(1e-3, 1e3))
    def test_inside_the_band_the_line_is_drawn_as_it_is_and_outside_stays_outside(
            self, ys, lo, width):
        hi = lo + width
        xs = [float(i) for i in range(len(ys))]
        cx, cy = clip_band(xs, ys, lo, hi)
        tol = 1e-9 * (1 + width + abs(lo))
        assert all(lo - width - tol <= y <= hi + width + tol for y in cy)  # short for plotext
        assert all(b >= a for a, b in zip(cx, cx[1:]))          # left to right, as drawn
        probe = np.linspace(0.0, xs[-1], 97)
        line, drawn = np.interp(probe, xs, ys), np.interp(probe, cx, cy)
        inside = (line >= lo) & (line <= hi)
        assert np.allclose(drawn[inside], line[inside], rtol=0, atol=tol)
        assert np.all(drawn[line > hi + tol] >= hi - tol)
        assert np.all(drawn[line < lo - tol] <= lo + tol)

    def test_a_far_mean_comes_in_to_one_band_height_and_crosses_where_the_line_does(self):
        xs, ys = [0.0, 1.0, 2.0], [3.1e11, 2.2e7, 2.0e7]
        cx, cy = clip_band(xs, ys, 1.9e7, 2.3e7)
        assert (cx[0], cy[0]) == (0.0, 2.7e7)
        assert (cx[1], cy[1]) == (pytest.approx(1.0 - 1e6 / (3.1e11 - 2.2e7)), 2.3e7)
        assert (cx[2:], cy[2:]) == ([1.0, 2.0], [2.2e7, 2.0e7])


class TestThinning:
    """A long series is drawn from each braille column's lowest and highest point."""

    @settings(max_examples=300, deadline=None)
    @given(st.lists(st.tuples(st.floats(0, 1e3), st.floats(-1e3, 1e3)), min_size=1,
                    max_size=400),
           st.integers(1, 60))
    def test_every_slice_keeps_its_extremes_in_order(self, pairs, columns):
        xs = np.sort(np.array([p[0] for p in pairs]))
        ys = np.array([p[1] for p in pairs])
        tx, ty = min_max_thin(xs, ys, columns)
        assert len(tx) <= max(len(xs), 2 * columns + 2)
        # a subsequence of the series, the first and the last points included
        idx = [i for i in range(len(xs))]
        kept = [j for j in idx if any(xs[j] == a and ys[j] == b for a, b in zip(tx, ty))]
        assert (tx[0], ty[0]) == (xs[0], ys[0]) and (tx[-1], ty[-1]) == (xs[-1], ys[-1])
        assert np.all(np.diff(tx) >= 0) and len(kept) >= len(tx)
        if len(tx) == len(xs):
            return
        lo, hi = xs[0], xs[-1]
        span = hi - lo if hi > lo else 1.0
        slices = np.minimum(((xs - lo) / span * columns).astype(int), columns - 1)
        kept_slices = np.minimum(((tx - lo) / span * columns).astype(int), columns - 1)
        for b in np.unique(slices):
            assert ty[kept_slices == b].min() == ys[slices == b].min()
            assert ty[kept_slices == b].max() == ys[slices == b].max()

    def test_a_short_series_is_drawn_whole(self):
        xs, ys = np.arange(10.0), np.arange(10.0) ** 2
        tx, ty = min_max_thin(xs, ys, 40)
        assert tx is xs or np.array_equal(tx, xs)
        assert np.array_equal(ty, ys)

    async def test_a_long_profile_draws_the_same_picture_from_few_points(self, paper,
                                                                          monkeypatch):
        """20,000 samples (a long path on a big map) and what is left of them draw the same
        plot, from a few hundred points."""
        s = np.linspace(0, 500, 20_000)
        kappa = 0.09 * np.sin(s / 7) * np.cos(s / 31)
        app = app_for(paper, PAPER_MAP, size=(120, 34))
        async with app.run_test() as pilot:
            plot = app.main.query_one(CurvaturePlot)
            drawn: list[int] = []
            original = plot.plt.plot

            def counting(*args, **kw):
                drawn.append(len(args[0]))
                return original(*args, **kw)

            monkeypatch.setattr(plot.plt, "plot", counting)
            plot.show_profile(s, kappa, 0.1, None)
            await pilot.pause()
            thinned = plot.render().plain
            assert drawn and drawn[-1] <= 2 * 2 * plot.size.width + 2
            monkeypatch.setattr("bgtui.tui.widgets.plots.min_max_thin",
                                lambda x, y, c: (np.asarray(x), np.asarray(y)))
            plot.show_profile(s, kappa, 0.1, None)
            await pilot.pause()
            assert drawn[-1] == len(s)
            full = plot.render().plain
        # the same picture: every braille dot drawn in one is within a dot of one in the other
        a, b = braille_dots(thinned), braille_dots(full)
        assert a.sum() > 200 and a.shape == b.shape
        assert not (a & ~grown(b)).any() and not (b & ~grown(a)).any()


def braille_dots(text: str) -> np.ndarray:
    """The braille dots of a rendered plot as a boolean raster (4 rows, 2 columns a cell)."""
    lines = text.splitlines()
    width = max(len(line) for line in lines)
    dots = np.zeros((4 * len(lines), 2 * width), dtype=bool)
    # bit of each dot: rows 0-2 of the left column, rows 0-2 of the right, then row 3 of both
    where = [(0, 0), (1, 0), (2, 0), (0, 1), (1, 1), (2, 1), (3, 0), (3, 1)]
    for r, line in enumerate(lines):
        for c, ch in enumerate(line):
            code = ord(ch) - 0x2800
            if 0 < code < 256:
                for bit, (dr, dc) in enumerate(where):
                    if code >> bit & 1:
                        dots[4 * r + dr, 2 * c + dc] = True
    return dots


def grown(dots: np.ndarray) -> np.ndarray:
    """The dots and their eight neighbours."""
    out = dots.copy()
    h, w = dots.shape
    for dr in (-1, 0, 1):
        for dc in (-1, 0, 1):
            out[max(dr, 0):h + min(dr, 0), max(dc, 0):w + min(dc, 0)] |= \
                dots[max(-dr, 0):h + min(-dr, 0), max(-dc, 0):w + min(-dc, 0)]
    return out


@pytest.mark.parametrize("text, width, lines", [
    ("max 0.09627 1/u, limit 0.1 1/u: ok", 30, ["max 0.09627 1/u,", "limit 0.1 1/u: ok"]),
    ("max 0.09627 1/u, limit 0.1 1/u: ok", 40, ["max 0.09627 1/u, limit 0.1 1/u: ok"]),
    ("certified clear by > 0.28 m", 25, ["certified clear by", "> 0.28 m"]),
    ("min 0.162 u", 9, ["min", "0.162 u"]),
    ("0.16 %", 3, ["0.1", "6 %"]),                  # wider than the row: folded, as ever
])
def test_a_wrapped_row_keeps_each_figure_with_its_unit(text, width, lines):
    """At 120x34 the panel wrapped "clear by > 0.28" / "m" and "limit 3.571" / "1/m: ok" (a
    review): a row breaks after a comma first, then at spaces, never before a unit."""
    import io

    from rich.console import Console

    from bgtui.tui.widgets.result import Figures

    buf = io.StringIO()
    Console(file=buf, width=width, color_system=None).print(Figures(text))
    assert [line.rstrip() for line in buf.getvalue().splitlines()] == lines

