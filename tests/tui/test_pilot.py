"""The app's behaviour, driven with Textual's Pilot: mouse and keys edit the map, a run posts its
messages and can be cancelled, quitting asks about unsaved edits. (Opening, saving and exporting:
test_files.py.)"""

from __future__ import annotations

import json
import threading
import time

import pytest
from textual.widgets import Select
from textual.worker import WorkerState

from bgtui.core.model.config import ConfigError
from bgtui.core.model.grid import MIN_CELL
from bgtui.io.maps import load_document
from bgtui.tui import planning
from bgtui.tui.screens import running
from bgtui.tui.messages import Progress, RunFailed, RunFinished
from bgtui.tui.screens.dialogs import PromptDialog, UnsavedDialog
from bgtui.tui.screens.help import HelpScreen
from bgtui.tui.widgets.params import _BY_NAME, FIELDS, parse
from bgtui.tui.widgets.plots import ConvergencePlot
from bgtui.tui.widgets.result import verdict_text
from bgtui.tui.widgets.safe_input import SafeInput
from bgtui.tui.widgets.status import StatusLine
from tui_helpers import (ENDLESS_RUN, SMALL_RUN, app_for, cell_offset, configure, notes,
                         set_query, settle, start_endless_run, status_text, tap)



def hold_certification(monkeypatch) -> threading.Event:
    """Make a stopped run's certification take its time, until the event returned is set."""
    release = threading.Event()
    real = planning.Planner.result_steps

    def held(planner):
        for step in real(planner):
            release.wait(10)
            yield step
        return planner.result()

    monkeypatch.setattr(planning.Planner, "result_steps", held)
    return release

class TestMouse:
    async def test_click_toggles_a_cell(self, paper):
        """A click makes a free cell occupied, a second click frees it again."""
        app = app_for(paper)
        async with app.run_test() as pilot:
            assert not app.main.editor.is_occupied((2, 3))
            await pilot.click("#grid", offset=cell_offset(app, 2, 3))
            assert app.main.editor.is_occupied((2, 3))
            assert app.main.grid_view.cursor == (2, 3)
            await pilot.click("#grid", offset=cell_offset(app, 2, 3))
            assert not app.main.editor.is_occupied((2, 3))

    async def test_drag_paints_from_a_free_cell(self, paper):
        """Dragging from a free cell paints every cell passed over, as one undo step."""
        app = app_for(paper)
        async with app.run_test() as pilot:
            row = 3
            assert not paper.grid.occupied[row, 0:4].any()
            await pilot.mouse_down("#grid", offset=cell_offset(app, 0, row))
            await pilot.hover("#grid", offset=cell_offset(app, 3, row))
            await pilot.mouse_up("#grid", offset=cell_offset(app, 3, row))
            await pilot.pause()
            assert app.main.editor.grid.occupied[row, 0:4].all()
            await pilot.press("u")
            assert not app.main.editor.grid.occupied[row, 0:4].any()

    async def test_drag_erases_from_an_occupied_cell(self, paper):
        """Dragging from an occupied cell erases."""
        app = app_for(paper)
        async with app.run_test() as pilot:
            row = 10  # "@@@@@@@@...." on the screen
            assert paper.grid.occupied[row, 0:8].all()
            await pilot.mouse_down("#grid", offset=cell_offset(app, 0, row))
            await pilot.hover("#grid", offset=cell_offset(app, 7, row))
            await pilot.mouse_up("#grid", offset=cell_offset(app, 7, row))
            await pilot.pause()
            assert not app.main.editor.grid.occupied[row, 0:8].any()

    async def test_paint_never_covers_the_start(self, paper):
        """A stroke over the start leaves it free and says why, once."""
        seen: list = []
        app = app_for(paper)
        async with app.run_test(message_hook=seen.append) as pilot:
            await set_query(pilot, start=(1, 3))
            await pilot.mouse_down("#grid", offset=cell_offset(app, 0, 3))
            await pilot.hover("#grid", offset=cell_offset(app, 3, 3))
            await pilot.mouse_up("#grid", offset=cell_offset(app, 3, 3))
            await pilot.pause()
            occ = app.main.editor.grid.occupied
            assert occ[3, 0] and not occ[3, 1] and occ[3, 2] and occ[3, 3]
            assert len([n for n in notes(seen, "warning") if "start" in n]) == 1


class TestKeys:
    async def test_keys_set_start_and_goal(self, paper):
        """s and g put the start and the goal on the cursor's cell."""
        app = app_for(paper)
        async with app.run_test() as pilot:
            await pilot.press("right", "right", "up", "s")
            assert app.main.editor.doc.start == (2, 1)
            app.main.grid_view.move_cursor(2, 15)
            await pilot.press("g")
            assert app.main.editor.doc.goal == (2, 15)
            assert app.main.editor.dirty

    async def test_start_refused_on_an_occupied_cell(self, paper):
        """The start cannot go on an occupied cell; a warning says so and nothing changes."""
        seen: list = []
        app = app_for(paper)
        async with app.run_test(message_hook=seen.append) as pilot:
            app.main.grid_view.move_cursor(0, 10)  # occupied
            await pilot.press("s")
            assert app.main.editor.doc.start is None
            assert any("occupied" in n for n in notes(seen, "warning"))

    async def test_space_toggles_undo_redo(self, paper):
        """space toggles, u undoes, U redoes."""
        app = app_for(paper)
        async with app.run_test() as pilot:
            await pilot.press("space")
            assert app.main.editor.is_occupied((0, 0))
            await pilot.press("u")
            assert not app.main.editor.is_occupied((0, 0))
            await pilot.press("U")
            assert app.main.editor.is_occupied((0, 0))
            await pilot.press("u", "ctrl+r")
            assert app.main.editor.is_occupied((0, 0))

    async def test_arrows_scroll_a_large_map(self):
        """On a map larger than the view the grid scrolls to keep the cursor visible."""
        from tui_helpers import large_doc

        app = app_for(large_doc())
        async with app.run_test() as pilot:
            view = app.main.grid_view
            await pilot.press(*(["shift+up"] * 5), *(["shift+right"] * 4), "pageup", "end")
            assert view.cursor[0] == 255 and view.cursor[1] > 40
            assert view.cursor_visible and view.scroll_offset.y > 0 and view.scroll_offset.x > 0
            assert view.scroll_offset.y > 0 and view.scroll_offset.x > 0

    async def test_help_lists_every_binding(self, paper):
        """? opens the help screen and it names each key of the main screen."""
        from bgtui.tui.screens.help import KEYS
        from bgtui.tui.screens.main import MainScreen

        app = app_for(paper)
        async with app.run_test() as pilot:
            await pilot.press("question_mark")
            assert isinstance(app.screen, HelpScreen)
            listed = " ".join(k for k, _ in KEYS)
            for binding in MainScreen.BINDINGS:
                for key in binding.key.split(","):
                    shown = {"question_mark": "?", "plus": "+", "minus": "-",
                             "equals_sign": "="}.get(key, key)
                    assert shown in listed, key
            await pilot.press("escape")
            assert not isinstance(app.screen, HelpScreen)


class TestParams:
    @pytest.mark.parametrize("name, text, words", [
        ("population", "1_000", "--population must be an integer, got '1_000'"),
        ("population", "\u0663", "--population must be an integer, got '\u0663'"),
        ("generations", "1e3", "--generations must be an integer, got '1e3'"),
        ("crossover", "0_5", "--crossover must be a number, got '0_5'"),
        ("clearance", "\u0661.5", "--clearance must be a number, got '\u0661.5'"),
        ("start_heading", "inf", "--start-heading must be a number, got 'inf'"),
    ])
    def test_fields_take_ascii_numbers_only(self, name, text, words):
        """As on the command line and in the New-map dialog: int() and float() also read
        "1_000" and Arabic-Indic digits, and the settings took "\u0663" as a population of 3."""
        with pytest.raises(ConfigError) as err:
            parse(_BY_NAME[name], text)
        assert str(err.value) == words
        assert parse(_BY_NAME["population"], " 12 ") == 12
        assert parse(_BY_NAME["seed"], "9223372036854775807") == 2**63 - 1   # 19 digits
        assert parse(_BY_NAME["clearance"], "-1.5e-1") == -0.15

    @pytest.mark.parametrize("size", [(40, 12), (80, 16), (50, 15)])
    async def test_every_field_tab_reaches_is_on_screen(self, paper, size):
        """On a short terminal the settings stopped scrolling two rows early (the tabs' two):
        tab focused the heading fields below the screen, and typing went there unseen."""
        app = app_for(paper)
        async with app.run_test(size=size) as pilot:
            await pilot.press("tab")
            seen = []
            for _ in range(len(FIELDS)):      # the algorithm's Select, then every Input
                await pilot.pause()
                focused = app.focused
                seen.append(focused.id)
                top, bottom = focused.region.y, focused.region.bottom
                side = app.main.query_one("#side").region
                assert side.y <= top and bottom <= side.bottom <= size[1] - 2, focused.id
                await pilot.press("tab")
            assert {"param-start_heading", "param-goal_heading"} <= set(seen)

    @pytest.mark.parametrize("size,pane", [((120, 34), None), ((80, 24), "result")])
    async def test_tabs_typed_fast_from_the_map_each_move_on(self, paper, size, pane):
        """Twelve tabs sent at once from the map reached only the first field: its focus came
        after the next refresh, behind the other tabs, which each found the map focused and
        went to the first field again. Below the wide layout the settings were also still
        hidden while another pane was in front. Five tabs at once reach the fifth field."""
        from textual import events

        app = app_for(paper, size=size)
        async with app.run_test() as pilot:
            await pilot.pause()
            if pane is not None:
                app.main.show_pane(pane)
                await pilot.pause()
            assert app.focused is app.main.grid_view
            for _ in range(5):
                app._driver.send_message(events.Key("tab", None))
            await settle(pilot, lambda: app.focused is not app.main.grid_view)
            await pilot.pause(0.1)
            assert app.focused.id == f"param-{FIELDS[4].name}"

    @pytest.mark.parametrize("keys,typed", [
        # "9", backspace, "0.9" gave "90."
        (["9", "backspace", "0", ".", "9"], {"crossover": "0.9"}),
        # the arrows, home, end, delete and ctrl+k among characters
        (["9", "backspace", "0", ".", "9", "left", "left", "backspace", "7"],
         {"crossover": "7.9"}),
        (["1", "2", "home", "3", "end", "4", "left", "delete", "5", "home", "ctrl+k", "6"],
         {"crossover": "6"}),
        # characters behind a tab went into the field it left: 74561 in one field
        (["7", "tab", "4", "5", "backspace", "6", "tab", "1"],
         {"crossover": "7", "mutation": "46", "penalty": "1"}),
        (["9", "backspace", "0", ".", "9", "tab", "0", ".", "2", "shift+tab", "ctrl+u", "5"],
         {"crossover": "5", "mutation": "0.2"}),
    ])
    async def test_keys_typed_fast_in_a_field_go_in_in_their_order(self, paper, keys, typed):
        """Keys that come together (an SSH link sends them in one packet) ran out of order:
        Textual ran a key the Input binds (backspace, an arrow) once it had bubbled up to the
        app, after the characters behind it (Textual's issue 6605)."""
        from textual import events

        app = app_for(paper)
        async with app.run_test() as pilot:
            await pilot.pause()
            for _ in range(5):                 # to the crossover field, one key at a time
                await pilot.press("tab")
            assert app.focused.id == "param-crossover"
            for key in keys:
                name = {".": "full_stop"}.get(key, key)
                app._driver.send_message(events.Key(name, key if len(key) == 1 else None))
            await pilot.pause(0.3)

            def text(name: str) -> str:
                return app.main.params.query_one(f"#param-{name}").value

            assert {name: text(name) for name in typed} == typed
            untouched = {f.name for f in FIELDS if f.kind != "choice"} - set(typed)
            assert all(text(name) == "" for name in untouched)

    async def test_keys_typed_fast_from_the_map_reach_the_fields_and_come_back(self, paper):
        """From the map, two settings and back, all in one burst; the keys behind the escape
        are the map's again (an "s" behind it went into the field: a population of 12s)."""
        from textual import events

        app = app_for(paper)
        async with app.run_test() as pilot:
            await pilot.pause()
            app.main.grid_view.move_cursor(3, 2)
            keys = ["tab", "tab", "4", "0", "tab", "1", "2", "escape", "s"]
            for key in keys:
                app._driver.send_message(events.Key(key, key if len(key) == 1 else None))
            await settle(pilot, lambda: app.main.editor.doc.start == (3, 2))
            await pilot.pause(0.1)
            fields = app.main.params
            assert fields.query_one("#param-population").value == "40"
            assert fields.query_one("#param-generations").value == "12"
            assert app.focused is app.main.grid_view

    @pytest.mark.parametrize("keys,size", [
        (["ctrl+u", "3", "2", "tab", "ctrl+u", "8", "enter"], (32, 8)),
        (["3", "2", "tab", "8", "enter"], (32, 8)),
        (["tab", "8", "9", "enter"], (16, 89)),
        (["tab", "right", "5", "enter"], (16, 165)),
        (["end", "1", "tab", "home", "2", "enter"], (161, 216)),
        (["3", "tab", "tab", "5", "6", "enter"], (56, 16)),
    ])
    async def test_a_new_map_typed_fast_has_the_size_typed(self, paper, keys, size):
        """Reviews found "ctrl+u 3 2 tab ctrl+u 8 enter" sent at once made a 8 x 16 map
        without a word, and "3 2 tab 8 enter" one of 328 x 16: the height's keys went into the
        width. Then 32 x 168: the 8 came before the height had selected its value (taking the
        focus selects it); then 16 x 5 for "tab right 5", the selection made after the arrow;
        and 356 x 16 for "3 tab tab 5 6", the width the focus came back to not selected. Each
        is what the same keys make typed one at a time (the map is 16 x 16)."""
        from textual import events

        app = app_for(paper)
        async with app.run_test() as pilot:
            await pilot.press("n")
            await settle(pilot, lambda: isinstance(app.focused, SafeInput))
            for key in keys:
                app._driver.send_message(events.Key(key, key if len(key) == 1 else None))
            await settle(pilot, lambda: app.screen is app.main)
            await pilot.pause(0.2)
            grid = app.main.editor.grid
            assert (grid.width, grid.height) == size

    async def test_a_paste_among_keys_typed_fast_goes_in_in_its_turn(self, paper):
        """A paste went into the field at once, ahead of the keys before it, and into the
        field a tab had left: it takes its turn among the keys now, its first line only, as
        Textual's Input pastes."""
        from textual import events

        app = app_for(paper)
        async with app.run_test() as pilot:
            await pilot.pause()
            for _ in range(5):
                await pilot.press("tab")
            assert app.focused.id == "param-crossover"
            for event in (events.Key("1", "1"), events.Paste("2\n3"), events.Key("4", "4"),
                          events.Key("tab", None), events.Paste("5")):
                app._driver.send_message(event)
            await pilot.pause(0.3)
            fields = app.main.params
            assert fields.query_one("#param-crossover").value == "124"
            assert fields.query_one("#param-mutation").value == "5"

    async def test_a_dropdown_opens_picks_and_closes_with_its_keys(self, paper):
        """A review of the first fix for keys typed fast: with the dropdown open, its keys went
        round between the list and the field for ever (100 % CPU); enter picked nothing and
        escape closed nothing. Enter opens it, down and enter pick, escape closes it."""
        app = app_for(paper)
        async with app.run_test() as pilot:
            await pilot.press("tab")
            field = app.main.params.query_one("#param-algorithm", Select)
            assert app.focused is field and not field.expanded
            await pilot.press("enter")
            assert field.expanded
            await pilot.press("down", "enter")
            await pilot.pause()
            assert field.value == "paper" and not field.expanded
            await pilot.press("enter")
            assert field.expanded
            await pilot.press("escape")
            await pilot.pause()
            assert not field.expanded and field.value == "paper"

    @pytest.mark.parametrize("keys,dialog", [(["o", "escape", "escape"], "OpenDialog"),
                                             (["n", "escape", "escape"], "NewMapDialog"),
                                             (["o", "escape", "right"], "OpenDialog")])
    async def test_a_dialog_closed_by_the_keys_behind_it_does_not_crash(self, paper, keys,
                                                                       dialog):
        """The same review: "o" and an escape in one burst ran the dialog's escape before the
        dialog had mounted, and the app died of NoMatches. Sent together, they open it and
        close it (or leave it open), and the app goes on."""
        from textual import events

        app = app_for(paper)
        async with app.run_test() as pilot:
            await pilot.pause()
            for key in keys:
                app._driver.send_message(events.Key(key, key if len(key) == 1 else None))
            await pilot.pause(0.5)
            assert app.is_running and app.main.editor.grid.width == 16
            assert type(app.screen).__name__ in ("MainScreen", dialog)

    async def test_bad_value_is_shown_beside_its_field(self, paper):
        """A population of 1 shows the engine's message under the field and blocks the run."""
        seen: list = []
        app = app_for(paper)
        async with app.run_test(message_hook=seen.append) as pilot:
            await pilot.click("#param-population")
            await pilot.press("1")
            error = app.main.query_one("#error-population")
            assert "--population must be an integer in 2..100000, got 1" in str(error.render())
            assert error.has_class("-shown")
            await pilot.press("enter")  # back to the map
            assert app.focused is app.main.grid_view
            await set_query(pilot)
            await pilot.press("r")
            assert any("--population" in n for n in notes(seen, "error"))
            assert not app.workers

    def test_a_huge_paste_is_quoted_short(self):
        """A pasted value was quoted whole: 2,000,000 digits filled the panel, and a 2 MB
        toast froze the app for 12 s."""
        with pytest.raises(ConfigError) as err:
            parse(_BY_NAME["population"], "7" * 2_000_000)
        assert str(err.value) == (f"--population must be an integer, got {'7' * 40!r}… "
                                  f"(2000000 characters)")

    async def test_empty_field_means_the_default(self, paper):
        """Untouched fields give the algorithm's defaults."""
        from bgtui.core.model.config import DEFAULT_ALGORITHM, PlanConfig

        app = app_for(paper)
        async with app.run_test() as pilot:
            assert app.main.params.config() == PlanConfig.for_algorithm(DEFAULT_ALGORITHM)
            app.main.params.set_value("algorithm", "paper")
            await pilot.pause()
            assert app.main.params.config() == PlanConfig.for_algorithm("paper")


    async def test_a_heading_typed_in_its_field_is_kept_by_the_plan(self, paper):
        """A start heading typed in the app (degrees, map frame) goes with the query: the
        curve leaves exactly along it; with the paper's algorithm the field shows the engine's
        refusal and r does not plan."""
        import math

        seen: list = []
        app = app_for(paper)
        async with app.run_test(message_hook=seen.append) as pilot:
            configure(pilot, {"generations": 3})            # the default planner, quickly
            app.main.params.set_value("start_heading", "100")
            await set_query(pilot)
            await pilot.press("r")
            await settle(pilot, lambda: app.main.result is not None)
            r = app.main.result
            assert r.feasible and r.problem.start_heading == math.radians(100)
            # the map draws it: the arrow after the start's S, none after the goal's G
            assert app.main.grid_view.headings == (math.radians(100), None)
            view = app.main.grid_view
            shown = "".join(view.render_line(y).text for y in range(view.size.height))
            assert "S↑" in shown and not any(f"G{a}" in shown for a in "→↗↑↖←↙↓↘")
            seg = r.path.segments[0]
            d = seg[1] - seg[0]
            assert math.atan2(d[1], d[0]) == pytest.approx(math.radians(100), abs=1e-9)
            app.main.params.set_value("algorithm", "paper")
            await pilot.pause()
            error = app.main.query_one("#error-start_heading")
            assert "--start-heading needs --algorithm bgtui" in str(error.render())
            await pilot.press("r")
            assert any("--start-heading needs --algorithm bgtui" in n
                       for n in notes(seen, "error"))
            assert not app.main.running and app.main.result is r


class TestRun:
    async def test_run_without_start_is_an_error_message(self, paper):
        """r with no start or goal says what is missing and starts nothing."""
        seen: list = []
        app = app_for(paper)
        async with app.run_test(message_hook=seen.append) as pilot:
            await pilot.press("r")
            assert any("start" in n and "goal" in n for n in notes(seen, "error"))
            assert not app.workers

    async def test_unreachable_goal_is_an_error_message(self, paper):
        """A goal walled off from the start is refused with the engine's PlanError."""
        seen: list = []
        app = app_for(paper)
        async with app.run_test(message_hook=seen.append) as pilot:
            await set_query(pilot, start=(0, 0), goal=(0, 15))
            app.main.editor.paint([(col, 8) for col in range(16)], True)  # a wall across row 8
            app.main._edited()
            await pilot.press("r")
            assert any("unreachable" in n for n in notes(seen, "error"))

    async def test_run_posts_progress_and_a_result(self, paper):
        """A seeded run posts Progress messages, then RunFinished with a certified result."""
        seen: list = []
        app = app_for(paper)
        async with app.run_test(message_hook=seen.append) as pilot:
            configure(pilot, SMALL_RUN)
            await set_query(pilot)
            await pilot.press("r")
            await app.workers.wait_for_complete()
            await settle(pilot, lambda: any(isinstance(m, RunFinished) for m in seen))
            progress = [m for m in seen if isinstance(m, Progress)]
            assert progress and progress[-1].progress.generation <= SMALL_RUN["generations"]
            result = app.main.result
            assert result is not None and not result.cancelled
            assert len(result.history) == SMALL_RUN["generations"] + 1
            assert not app.main.grid_view.overlay.is_empty  # the curve is drawn
            lines = app.main.result_panel.plain.splitlines()
            assert verdict_text(result) in lines and lines[2].startswith("collision: ")

    async def test_the_status_line_takes_a_run_text_at_most_every_interval(
            self, paper, monkeypatch):
        """A run posts steps faster than anyone reads them: the status line takes the latest
        run text at most every STATUS_INTERVAL (each repaint took the engine's interpreter
        time), and a text still waiting when the run ends never covers the end's line."""
        monkeypatch.setattr(running, "STATUS_INTERVAL", 0.2)
        shown: list[tuple[float, str]] = []
        real = StatusLine.set_run

        def set_run(line, text, clock=None):
            shown.append((time.monotonic(), text))
            real(line, text, clock)

        monkeypatch.setattr(StatusLine, "set_run", set_run)
        seen: list = []
        app = app_for(paper)
        async with app.run_test(message_hook=seen.append) as pilot:
            await start_endless_run(pilot, seen)
            mark = len(shown)
            await pilot.pause(1.0)
            during = shown[mark:]
            steps = sum(isinstance(m, Progress) for m in seen)
            assert 2 <= len(during) < steps
            gaps = [b[0] - a[0] for a, b in zip(during, during[1:])]
            assert min(gaps) >= 0.15, gaps
            main = app.main
            main._run_line("a step's text, still waiting")    # within the interval
            await tap(pilot, "escape")
            await settle(pilot, lambda: any(isinstance(m, RunFinished) for m in seen))
            end = status_text(app)
            assert end.startswith("cancelled: ")
            await pilot.pause(0.4)
            assert status_text(app) == end

    async def test_a_plot_is_drawn_again_during_a_run_only_when_its_data_changed(
            self, paper, monkeypatch):
        """Fig. 4 is drawn again during a run only when a generation was added (a plotext
        plot took 44 ms to draw, and a polish adds none), however many steps arrive."""
        rows: list[int] = []
        real = ConvergencePlot.show_history
        app = app_for(paper)

        def show_history(plot, history):
            if app.main.running:
                rows.append(len(history))
            real(plot, history)

        monkeypatch.setattr(ConvergencePlot, "show_history", show_history)
        monkeypatch.setattr(running, "PLOT_INTERVAL", 0.0)     # every step may draw
        seen: list = []
        async with app.run_test(message_hook=seen.append) as pilot:
            configure(pilot, SMALL_RUN)
            await set_query(pilot)
            await pilot.press("r")
            await settle(pilot, lambda: any(isinstance(m, RunFinished) for m in seen))
            steps = sum(isinstance(m, Progress) for m in seen)
            assert rows and rows == sorted(set(rows)) and len(rows) < steps
            assert rows[-1] == SMALL_RUN["generations"] + 1

    async def test_cancel_stops_the_worker_and_keeps_the_partial_result(self, paper):
        """escape cancels the run; the best path so far is certified and marked cancelled."""
        seen: list = []
        app = app_for(paper)
        async with app.run_test(message_hook=seen.append) as pilot:
            await start_endless_run(pilot, seen)
            worker = app.main._worker
            await tap(pilot, "escape")
            await settle(pilot, lambda: any(isinstance(m, RunFinished) for m in seen))
            assert worker.state == WorkerState.CANCELLED
            result = app.main.result
            assert result.cancelled and result.generations_run < ENDLESS_RUN["generations"]
            count = len(seen)
            await pilot.pause(0.2)
            assert not any(isinstance(m, Progress) for m in seen[count:])  # the thread stopped

    async def test_a_dialog_over_a_run_slows_its_progress_and_stops_the_clock(self, paper):
        """With the help open over a run, Textual drew the screen under it again for every
        progress message and clock tick: a 7 s plan on the warehouse took 12-14 s (a review).
        While covered the run is told so (its ticket) and the clock stops; once the help
        closes both go back, and the run goes on."""
        seen: list = []
        app = app_for(paper)
        async with app.run_test(message_hook=seen.append) as pilot:
            await start_endless_run(pilot, seen)
            main = app.main
            ticket = main._ticket
            ticks: list[str] = []
            real = main.status.set_clock
            main.status.set_clock = lambda text: (ticks.append(text), real(text))[1]

            async def over(seconds: float) -> tuple[int, int]:
                count, clock = len(seen), len(ticks)
                await pilot.pause(seconds)
                return sum(isinstance(m, Progress) for m in seen[count:]), len(ticks) - clock

            await tap(pilot, "question_mark")
            await settle(pilot, lambda: app.screen is not main)
            await pilot.pause(0.3)                   # a status line already on its way
            progress, clock = await over(1.0)
            # once a second at most, and the clock moves only with a progress shown
            assert progress <= 2 and clock <= progress
            await tap(pilot, "escape")
            await settle(pilot, lambda: app.screen is main)
            assert main._ticket is ticket
            progress, clock = await over(0.6)
            assert progress >= 3 and clock >= 2
            main._supersede_run()

    async def test_escape_before_the_first_path_stops_the_run_and_says_so(self, paper,
                                                                         monkeypatch):
        """Escape while the engine checks the room for the robot (seconds on a big map) stops
        the run at its next step, and the status does not claim to certify a path that does
        not exist yet."""
        import time as _time

        from bgtui.core.geometry import reach

        def slow_check(*args, **kwargs):
            while True:                   # a reach check that never ends by itself
                _time.sleep(0.01)
                yield "room for the robot"

        monkeypatch.setattr(reach, "check", slow_check)
        seen: list = []
        app = app_for(paper)
        async with app.run_test(message_hook=seen.append) as pilot:
            main = app.main
            configure(pilot, SMALL_RUN)
            await set_query(pilot)
            await tap(pilot, "r")
            await settle(pilot, lambda: any(isinstance(m, Progress) and m.progress.phase
                                            == "reach" for m in seen))
            main.action_cancel()          # what escape does; read before the worker stops
            assert status_text(app) == "cancelling..."
            await settle(pilot, lambda: any(isinstance(m, RunFailed) for m in seen), 5.0)
            failed = next(m for m in seen if isinstance(m, RunFailed))
            assert failed.cancelled and failed.error == "cancelled before any path was found"
            await settle(pilot, lambda: not main.running)
            assert status_text(app) == "cancelled before any path was found"

    async def test_a_step_that_ends_after_escape_is_not_shown(self, paper, monkeypatch):
        """A Progress posted by the step under way when escape was pressed arrives after it:
        the status keeps saying the run is being cancelled, not a generation. (The worker's
        certification of the best so far is held back until the test has looked.)"""
        release = threading.Event()
        real = planning.Planner.result_steps

        def held(planner):
            release.wait(10)
            return (yield from real(planner))

        monkeypatch.setattr(planning.Planner, "result_steps", held)
        seen: list = []
        app = app_for(paper)
        async with app.run_test(message_hook=seen.append) as pilot:
            await start_endless_run(pilot, seen)
            await settle(pilot, lambda: any(isinstance(m, Progress) and m.progress.best
                                            is not None for m in seen))
            late = next(m for m in reversed(seen) if isinstance(m, Progress)
                        and m.progress.best is not None)
            app.main.action_cancel()      # what escape does, then the late step at once
            app.main.post_message(Progress(late.run_id, late.progress, late.overlay,
                                           late.curvature))
            await pilot.pause(0.05)
            try:
                assert status_text(app).startswith("cancelling")
            finally:
                release.set()
            await settle(pilot, lambda: any(isinstance(m, RunFinished) for m in seen))

    async def test_escape_again_drops_the_certification_of_the_best_so_far(self, paper,
                                                                           monkeypatch):
        """Escape keeps the best path so far and has it certified, which takes a second on a
        big map (a review: 0.6-1.35 s on the warehouse) and more escapes did nothing. A second
        escape ends the run at once, with nothing claimed: the screen goes back to what it
        showed before the run."""
        release = hold_certification(monkeypatch)
        seen: list = []
        app = app_for(paper)
        async with app.run_test(message_hook=seen.append) as pilot:
            main = app.main
            await start_endless_run(pilot, seen)
            await settle(pilot, lambda: main._ticket.has_best)
            await tap(pilot, "escape")
            assert status_text(app).startswith("cancelling, esc drops it: certifying the best")
            await tap(pilot, "escape")
            try:
                assert not main.running and main.result is None
                assert status_text(app) == ("run stopped: its best path was not certified "
                                            "(escape again)")
                # with no earlier result, the panel said "No plan yet", as if none had run
                await pilot.pause()
                shown = " ".join(main.result_panel.plain.split())
                assert shown.startswith("No plan to show: the last run was stopped before its "
                                        "best path was certified. r plans again.")
            finally:
                release.set()
            await pilot.pause(0.3)
            assert not any(isinstance(m, RunFinished) and main._current(m.run_id)
                           for m in seen) and main.result is None

    async def test_the_result_shown_after_escape_again_is_labelled_an_earlier_runs(
            self, paper, monkeypatch):
        """Back to the last finished run's result, it read as the dropped run's own."""
        seen: list = []
        app = app_for(paper)
        async with app.run_test(message_hook=seen.append) as pilot:
            main = app.main
            configure(pilot, SMALL_RUN)
            await set_query(pilot)
            await pilot.press("r")
            await settle(pilot, lambda: main.result is not None and not main.running)
            release = hold_certification(monkeypatch)
            await start_endless_run(pilot, seen)
            await settle(pilot, lambda: main._ticket.has_best)
            await tap(pilot, "escape")
            await tap(pilot, "escape")
            try:
                await pilot.pause()
                shown = " ".join(main.result_panel.plain.split())
                assert ("an earlier run's result: the last run was stopped before its best "
                        "path was certified") in shown
            finally:
                release.set()

    async def test_map_edit_cancels_the_run(self, paper):
        """Toggling a cell during a run stops it, and its late messages are ignored."""
        seen: list = []
        app = app_for(paper)
        async with app.run_test(message_hook=seen.append) as pilot:
            await start_endless_run(pilot, seen)
            worker = app.main._worker
            app.main.grid_view.move_cursor(5, 5)
            await tap(pilot, "space")     # (the key may take more than tap's pause, loaded)
            await settle(pilot, lambda: worker.is_cancelled and not app.main.running)
            await pilot.pause(0.2)
            assert app.main.result is None

    async def test_refused_edit_keeps_the_run(self, paper):
        """space on the goal and a click on the start are refused with a warning; the map is
        unchanged, so the run goes on (issue 7: they used to stop it)."""
        seen: list = []
        app = app_for(paper)
        async with app.run_test(message_hook=seen.append) as pilot:
            await start_endless_run(pilot, seen)
            worker, doc = app.main._worker, app.main.editor.doc
            app.main.grid_view.move_cursor(15, 15)  # the goal
            await tap(pilot, "space")
            await pilot.mouse_down("#grid", offset=cell_offset(app, 0, 0))  # the start
            await pilot.mouse_up("#grid", offset=cell_offset(app, 0, 0))
            warnings = notes(seen, "warning")
            assert any("the goal is on cell 255" in n for n in warnings)
            assert any("the start is on cell 0" in n for n in warnings)
            assert app.main.editor.doc is doc  # nothing changed
            assert app.main.running and not worker.is_cancelled
            count = len(seen)
            await settle(pilot, lambda: any(isinstance(m, Progress) for m in seen[count:]))
            assert status_text(app).startswith("gen ")

    async def test_new_run_replaces_the_running_one(self, paper):
        """r during a run cancels it (exclusive worker) and the new run's result is shown."""
        seen: list = []
        app = app_for(paper)
        async with app.run_test(message_hook=seen.append) as pilot:
            await start_endless_run(pilot, seen)
            first = app.main._worker
            app.main.params.set_value("generations", 5)
            await tap(pilot, "r")
            await settle(pilot, lambda: app.main.result is not None)
            assert first.is_cancelled
            assert not app.main.result.cancelled
            assert app.main.result.generations_run == 5


    async def test_escape_before_the_run_begins_ends_it_at_once(self, paper):
        """r r r escape in a burst: escape came before the last run's worker (launched after
        the next frame) or its thread had begun, and the screen said "cancelling" for ever,
        since a thread that never starts never posts the run's end. Now the run ends at once;
        a thread that begins after all finds itself cancelled and posts nothing."""
        seen: list = []
        app = app_for(paper)
        async with app.run_test(message_hook=seen.append) as pilot:
            configure(pilot, ENDLESS_RUN)
            await set_query(pilot)
            main = app.main
            main.action_run()
            main.action_run()
            main.action_run()              # launched after the next frame: not yet
            assert main.running and main._launched != main._ticket.run_id
            main.action_cancel()
            assert not main.running and status_text(app) == "cancelled before planning began"
            await pilot.pause(0.3)
            assert not main.running and main.result is None
            assert not any(isinstance(m, (RunFinished, RunFailed)) for m in seen)
            # launched, but its thread not begun
            main.action_run()
            await settle(pilot, lambda: main._launched == main._ticket.run_id)
            main._ticket.started = False      # as if the thread had not reached drive yet
            main.action_cancel()
            assert not main.running and status_text(app) == "cancelled before planning began"
            await settle(pilot, lambda: main._worker.is_finished or main._worker.is_cancelled)
            await pilot.pause(0.2)
            assert main.result is None and not main.running

    async def test_a_heading_change_makes_the_result_stale_and_stops_a_run(self, paper):
        """A heading is part of the query, as the start is: typing one after a plan marks the
        result stale (panel and status), and typing one during a run stops it."""
        seen: list = []
        app = app_for(paper)
        async with app.run_test(message_hook=seen.append) as pilot:
            main = app.main
            configure(pilot, {"generations": 2})
            await set_query(pilot)
            await pilot.press("r")
            await settle(pilot, lambda: main.result is not None and main.settled)
            assert "changed since" not in main.result_panel.plain
            main.params.set_value("start_heading", "90")
            await pilot.pause()
            assert "(the start, goal or a heading changed since)" in main.result_panel.plain
            assert status_text(app) == "the start, goal or a heading changed since: r plans again"
            main.params.set_value("start_heading", "")          # back to the planned query
            await pilot.pause()
            assert "changed since" not in main.result_panel.plain
            assert status_text(app).startswith("done: FEASIBLE")
            await start_endless_run(pilot, seen)
            worker = main._worker
            main.params.set_value("goal_heading", "45")
            await pilot.pause()
            assert worker.is_cancelled and not main.running
            # (the result shown is the earlier plan's, for another query: it says so)
            assert status_text(app) == ("the start, goal or a heading changed since: r plans "
                                        "again")

    async def test_undoing_an_edit_makes_the_result_fresh_again(self, paper):
        """A wall painted after a plan marks it stale; undoing it brings back the planned map,
        and the result is no longer marked (an export is allowed again, too)."""
        app = app_for(paper)
        async with app.run_test() as pilot:
            main = app.main
            configure(pilot, SMALL_RUN)
            await set_query(pilot)
            await pilot.press("r")
            await settle(pilot, lambda: main.result is not None and main.settled)
            done = status_text(app)
            main.grid_view.move_cursor(3, 3)
            await pilot.press("space")
            assert "(the map was edited since)" in main.result_panel.plain
            assert status_text(app) == "the map was edited since: r plans again"
            await pilot.press("u")
            assert "edited since" not in main.result_panel.plain
            assert status_text(app) == done
            await pilot.press("e")                       # and it may be exported again
            assert isinstance(app.screen, PromptDialog)


class TestRunFailures:
    """Whatever breaks inside the planning worker reaches the user (issue 7)."""

    async def test_planner_failing_at_start_up_is_a_message(self, paper, monkeypatch):
        """A planner that raises something unforeseen while it is built (a map with cell size
        1e-12 did: ValueError from numpy) ends the run with the error shown; the status line
        leaves "planning"."""

        class Broken:
            def __init__(self, problem, config):
                raise ValueError("attempt to get argmax of an empty sequence")

        monkeypatch.setattr(planning, "Planner", Broken)
        seen: list = []
        app = app_for(paper)
        async with app.run_test(message_hook=seen.append) as pilot:
            await set_query(pilot)
            await pilot.press("r")
            await settle(pilot, lambda: not app.main.running)
            expected = "planning failed: ValueError: attempt to get argmax of an empty sequence"
            assert expected in notes(seen, "error")
            assert status_text(app) == "planning failed: see the Result panel"
            assert expected in app.main.result_panel.plain
            assert app.main.query_one("#side-tabs").active == "result"

    async def test_settings_this_machine_has_no_memory_for_are_refused_before_a_run(
            self, paper, monkeypatch):
        """As --batch does: the estimate against the machine's RAM, checked before r starts
        anything (a paper GA of population 100000 and 6000 samples needs ~23 GiB)."""
        monkeypatch.setattr(running, "physical_memory", lambda: 16 * 2**30)
        seen: list = []
        app = app_for(paper)
        async with app.run_test(message_hook=seen.append) as pilot:
            configure(pilot, {"algorithm": "paper", "population": 100000, "samples": 6000})
            await set_query(pilot)
            await pilot.press("r")
            await pilot.pause()
            assert not app.main.running and app.main.result is None
            (error,) = notes(seen, "error")
            assert error == ("these settings need about 23 GiB of memory (paper, population "
                             "100000, samples 6000 on a 16x16 map), more than this machine's "
                             "16 GiB: lower the population or the samples")
            configure(pilot, {"population": 200, "samples": 100})
            await pilot.press("r")
            await settle(pilot, lambda: app.main.running or app.main.result is not None)

    async def test_a_failed_run_says_the_map_shows_the_last_finished_one(self, paper):
        """A run, then one a robot cannot make (clearance 1000): the map still draws the
        first run's curve, and the Result panel said only why the second failed, as if the
        curve were its."""
        app = app_for(paper)
        async with app.run_test() as pilot:
            configure(pilot, SMALL_RUN)
            await set_query(pilot)
            await pilot.press("r")
            await settle(pilot, lambda: app.main.result is not None and not app.main.running)
            configure(pilot, {"clearance": 1000})
            await pilot.press("r")
            await settle(pilot, lambda: not app.main.running
                         and "does not fit" in app.main.result_panel.plain)
            assert "The map and plots show the last finished run's path." in \
                app.main.result_panel.plain

    async def test_a_worker_that_dies_is_a_message(self, paper, monkeypatch):
        """Even an error outside the engine loop (here the worker body itself) is shown."""

        def explode(*args, **kwargs):
            raise RuntimeError("the worker broke")

        monkeypatch.setattr(running, "drive", explode)
        seen: list = []
        app = app_for(paper)
        async with app.run_test(message_hook=seen.append) as pilot:
            await set_query(pilot)
            await pilot.press("r")
            await settle(pilot, lambda: not app.main.running)
            assert "planning failed: RuntimeError: the worker broke" in notes(seen, "error")
            assert status_text(app) == "planning failed: see the Result panel"

    async def test_a_run_cancelled_before_any_path_says_so(self, paper):
        """A run that ends cancelled with nothing to show (drive posts that when escape comes
        before the engine has a candidate) reads as a cancellation, not as an error."""
        seen: list = []
        app = app_for(paper)
        async with app.run_test(message_hook=seen.append) as pilot:
            await start_endless_run(pilot, seen)
            run_id = app.main._ticket.run_id
            app.main.post_message(RunFailed(run_id, "cancelled before any path was found",
                                            cancelled=True))
            await settle(pilot, lambda: not app.main.running)
            assert status_text(app) == "cancelled before any path was found"
            assert "cancelled before any path was found" in notes(seen, "information")
            assert not notes(seen, "error") and app.main.result is None

    async def test_a_cancelled_run_with_no_path_labels_the_earlier_result(self, paper):
        """After a finished run, a second one (other settings) cancelled before it had a path:
        the panel went back to the first run's result with nothing to say it was not this
        run's. It is labelled as an earlier run's, and the next finished run is not."""
        seen: list = []
        app = app_for(paper)
        async with app.run_test(message_hook=seen.append) as pilot:
            configure(pilot, SMALL_RUN)
            await set_query(pilot)
            await tap(pilot, "r")
            await settle(pilot, lambda: app.main.result is not None and app.main.settled)
            first = app.main.result
            assert "earlier run" not in app.main.result_panel.plain
            configure(pilot, ENDLESS_RUN)
            before = app.main._ticket
            await tap(pilot, "r")
            await settle(pilot, lambda: app.main._ticket not in (None, before))  # (loaded: later)
            run_id = app.main._ticket.run_id
            app.main.post_message(RunFailed(run_id, "cancelled before any path was found",
                                            cancelled=True))
            await settle(pilot, lambda: not app.main.running)
            assert app.main.result is first
            assert ("(an earlier run's result: the last run was cancelled before any path was "
                    "found)") in " ".join(app.main.result_panel.plain.split())
            configure(pilot, SMALL_RUN)
            await tap(pilot, "r")
            await settle(pilot, lambda: app.main.result is not first and app.main.settled)
            assert "earlier run" not in app.main.result_panel.plain

    async def test_a_tiny_cell_size_never_leaves_the_status_on_planning(self, tmp_path):
        """The real engine on a map of the smallest cell size a map may have: the run ends, as
        a result or as a message, and the status line says which."""
        path = tmp_path / "tiny.json"
        path.write_text(json.dumps({"format": "bgtui.map/1", "width": 4, "height": 2,
                                    "cell_size": MIN_CELL, "rows": ["..@.", "...."],
                                    "start": [0, 0], "goal": [3, 1]}))
        seen: list = []
        app = app_for(load_document(path), str(path))
        async with app.run_test(message_hook=seen.append) as pilot:
            await pilot.press("r")
            await settle(pilot, lambda: not app.main.running, timeout=30)
            assert status_text(app).startswith(("done:", "planning failed: see the Result panel"))
            assert app.main.result is not None or notes(seen, "error")


class TestQuit:
    async def test_quit_without_edits_exits_at_once(self, paper):
        """q on an unedited map quits with no question."""
        app = app_for(paper)
        async with app.run_test() as pilot:
            await pilot.press("q")
            assert app.return_code == 0 or not app.is_running

    async def test_quit_during_a_run_drops_it(self, paper):
        """Left to finish, a quit run's thread went on to certify its best, and the process
        waited for it with the terminal blank (8-35 s on a 5000 x 5000 map)."""
        seen: list = []
        app = app_for(paper)
        async with app.run_test(message_hook=seen.append) as pilot:
            await start_endless_run(pilot, seen)
            ticket, worker = app.main._ticket, app.main._worker
            await pilot.press("q")                   # (the query is an unsaved edit)
            assert isinstance(app.screen, UnsavedDialog) and ticket.keep_partial
            await pilot.press("d")
            assert not ticket.keep_partial and worker.is_cancelled
            assert app.main._ticket is None

    async def test_quit_with_unsaved_edits_asks(self, paper):
        """q with unsaved edits asks; cancel keeps the app and the edit, discard quits."""
        app = app_for(paper)
        async with app.run_test() as pilot:
            exits: list = []
            app.exit = lambda *a, **k: exits.append(a)
            await pilot.press("space", "q")
            assert isinstance(app.screen, UnsavedDialog)
            await pilot.press("escape")
            assert not isinstance(app.screen, UnsavedDialog) and not exits
            assert app.main.editor.is_occupied((0, 0))
            await pilot.press("q", "d")
            assert exits

    async def test_save_then_quit(self, paper_copy):
        """Choosing save asks for the file, writes it, then quits."""
        app = app_for(load_document(paper_copy), paper_copy)
        async with app.run_test() as pilot:
            exits: list = []
            app.exit = lambda *a, **k: exits.append(a)
            await pilot.press("space", "q", "s")
            assert isinstance(app.screen, PromptDialog)
            await pilot.press("enter")
            await pilot.pause()
            assert exits
            assert load_document(paper_copy).grid.occupied[0, 0]

    async def test_ctrl_q_asks_too(self, paper):
        """Textual's ctrl+q is routed through the same question."""
        app = app_for(paper)
        async with app.run_test() as pilot:
            await pilot.press("space", "ctrl+q")
            assert isinstance(app.screen, UnsavedDialog)
