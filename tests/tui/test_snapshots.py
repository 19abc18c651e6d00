"""Snapshot tests of the app's screens (pytest-textual-snapshot).

The apps come from :func:`bgtui.tui.app.make_app`, the CLI's own factory, with the terminal size,
theme (textual-dark unless a test says textual-light), seed (the settings' default, 0), clock
(frozen: elapsed times read 0.0 s) and cursor blink pinned. Runs are seeded and small, and each
test waits for the planner before the screenshot. The sizes are the issue's: 60x20, 80x24,
120x34 and 200x60. Regenerate with ``pytest tests/tui --snapshot-update`` and look at the
report before committing.
"""

from __future__ import annotations

import json

import numpy as np

from bgtui.core.curves.bezier import Path
from bgtui.io.maps import load_document
from bgtui.tui import planning, raster
from bgtui.tui.app import make_app
from tui_helpers import PAPER_MAP, app_for, frozen_clock, large_doc, paper_doc

WIDE = (120, 34)
HUGE = (200, 60)
SMALLEST = (60, 20)


def light_app(doc, path=None, size=(80, 24)):
    """The app in the light theme (everything else pinned as app_for does)."""
    return make_app(doc, path, size_hint=size, clock=frozen_clock, cursor_blink=False,
                    theme="textual-light")


def app_at(size, doc=None, path=PAPER_MAP):
    return app_for(doc or paper_doc(), path, size)
# the paper's algorithm, whose results change least as the engine evolves; small and seeded
SMALL = {"algorithm": "paper", "population": 40, "generations": 12}


async def wait_for_result(pilot, timeout: float = 20.0) -> None:
    """Wait until the planning worker has finished and its result is on the screen."""
    waited = 0.0
    main = pilot.app.main
    while main.result is None or not main.settled:
        assert waited < timeout, "the run did not finish"
        await pilot.pause(0.05)
        waited += 0.05
    await pilot.app.workers.wait_for_complete()
    await pilot.pause()


async def seeded_run(pilot, *keys: str) -> None:
    """Start (0,0), goal (15,15), a small seeded run of the paper's GA, then ``keys``."""
    await pilot.pause()  # the screen is composed
    main = pilot.app.main
    for name, value in SMALL.items():
        main.params.set_value(name, value)
    await pilot.press("s")
    main.grid_view.move_cursor(15, 15)
    await pilot.press("g", "r")
    await wait_for_result(pilot)
    if keys:
        await pilot.press(*keys)


class TestFirstScreen:
    """The bundled paper map as ``bgtui`` opens it: the query 0 -> 255 ready, the map whole."""

    def test_paper_map_60x20(self, snap_compare):
        """The smallest size: the whole map, the settings tab, and a footer that keeps Help
        and Quit."""
        assert snap_compare(app_at(SMALLEST), terminal_size=SMALLEST)

    def test_paper_map_80x24(self, snap_compare):
        """The classic terminal: the map, the settings tab, status (clock, cursor) and footer."""
        assert snap_compare(app_at((80, 24)), terminal_size=(80, 24))

    def test_paper_map_120x34(self, snap_compare):
        """From 120x34 on, the settings, the result and both plots are shown together."""
        assert snap_compare(app_at(WIDE), terminal_size=WIDE)

    def test_paper_map_200x60(self, snap_compare):
        """A big terminal: the map zooms to fit (zoom 3: 6 x 3 characters a cell)."""
        assert snap_compare(app_at(HUGE), terminal_size=HUGE)

    def test_paper_map_light_80x24(self, snap_compare):
        """The light theme: the map's background follows it."""
        assert snap_compare(light_app(paper_doc(), PAPER_MAP), terminal_size=(80, 24))


class TestEditing:
    def test_wall_start_goal_and_undo(self, snap_compare):
        """A wall drawn with space, a start and a goal set with s and g, the last cell undone:
        the title says the map is edited, the cursor sits on the goal."""

        async def edit(pilot):
            await pilot.pause()
            await pilot.press("right", "s")
            view = pilot.app.main.grid_view
            view.move_cursor(9, 2)
            await pilot.press("space", "up", "space", "up", "space", "up", "space", "u")
            view.move_cursor(14, 14)
            await pilot.press("g")

        assert snap_compare(app_for(paper_doc(), PAPER_MAP), terminal_size=(80, 24),
                            run_before=edit)

    def test_unsaved_edits_dialog(self, snap_compare):
        """q after an edit asks whether to save, discard or cancel."""
        assert snap_compare(app_for(paper_doc(), PAPER_MAP), terminal_size=(80, 24),
                            press=["right", "space", "q"])

    def test_new_map_dialog(self, snap_compare):
        """n asks for the size of the new map, prefilled with the current one."""
        assert snap_compare(app_for(paper_doc(), PAPER_MAP), terminal_size=(80, 24),
                            press=["n"])


class TestRun:
    def test_finished_seeded_run_60x20(self, snap_compare):
        """At 60x20 the result tab wraps every figure whole, with its unit."""
        assert snap_compare(app_at(SMALLEST), terminal_size=SMALLEST, run_before=seeded_run)

    def test_finished_seeded_run_80x24(self, snap_compare):
        """After a seeded run at 80x24 the result tab shows the verdict, collision and
        curvature apart, and the curve is drawn over the map in braille with its control
        points."""
        assert snap_compare(app_at((80, 24)), terminal_size=(80, 24), run_before=seeded_run)

    def test_plots_tab_80x24(self, snap_compare):
        """t brings the plots tab forward: Fig. 4 (the best so far, labelled series, whole
        generations) and Fig. 5 (curvature with its unit)."""

        async def run_then_plots(pilot):
            await seeded_run(pilot, "t")

        assert snap_compare(app_at((80, 24)), terminal_size=(80, 24), run_before=run_then_plots)

    def test_finished_run_120x34_with_hull(self, snap_compare):
        """At 120x34 with the convex hull on (h): map, settings, result and both plots."""

        async def run_with_hull(pilot):
            await seeded_run(pilot, "h")

        assert snap_compare(app_at(WIDE), terminal_size=WIDE, run_before=run_with_hull)

    def test_finished_run_200x60_without_control_points(self, snap_compare):
        """At 200x60 the map is at zoom 3 and p has hidden the control points: the curve
        alone, smooth at 12 x 12 dots a cell."""

        async def run_no_points(pilot):
            await seeded_run(pilot, "p")

        assert snap_compare(app_at(HUGE), terminal_size=HUGE, run_before=run_no_points)

    def test_finished_run_light_120x34(self, snap_compare):
        """The light theme after a run: map, curve, verdict colours and plots all readable."""
        assert snap_compare(light_app(paper_doc(), PAPER_MAP, WIDE), terminal_size=WIDE,
                            run_before=seeded_run)

    def test_a_result_taller_than_its_panel_scrolls_120x34(self, snap_compare):
        """A cancelled plan, stale, with a long certificate: more rows than the panel's 15.
        A scrollbar says there is more; tab reaches the panel and end shows the last rows."""
        import dataclasses

        async def tall_result(pilot):
            await seeded_run(pilot)
            main = pilot.app.main
            tall = dataclasses.replace(
                main.result, cancelled=True, collision_free=False,
                certificate="segment 12 comes within 1.049 of occupied cell (10, 11), "
                            "and within 1.2 of occupied cells (3, 4), (5, 6) and (7, 8)")
            main.result_panel.show_result(tall, stale="the start, goal or a heading changed "
                                          "since", units=main.units, elapsed="3.1 s")
            await pilot.pause()
            while pilot.app.focused is not main.result_panel:
                await pilot.press("tab")
            await pilot.press("end")
            await pilot.pause()

        assert snap_compare(app_at(WIDE), terminal_size=WIDE, run_before=tall_result)


class TestHelp:
    def test_help_screen(self, snap_compare):
        """? says how to close it first, lists every key and glyph, and has a footer."""
        assert snap_compare(app_for(paper_doc(), PAPER_MAP), terminal_size=(80, 24),
                            press=["question_mark"])


class TestErrors:
    def test_run_without_start_and_goal(self, snap_compare):
        """r on a map with no start or goal (a new map, not the bundled one): an error
        notification, nothing else changes."""
        assert snap_compare(app_for(paper_doc()), terminal_size=(80, 24), press=["r"])

    def test_bad_setting_shown_beside_its_field(self, snap_compare):
        """A population of 1: the engine's message appears under the field, in red."""

        async def bad_population(pilot):
            await pilot.pause()
            await pilot.click("#param-population")
            await pilot.press("1", "enter")

        assert snap_compare(app_for(paper_doc(), PAPER_MAP), terminal_size=(80, 24),
                            run_before=bad_population)


    def test_start_on_a_wall_is_left_off(self, snap_compare, tmp_path):
        """A JSON map whose start sits on a wall: the wall is drawn (no S over it), the goal
        is in place, and a warning says the start was left off and how to put it back."""
        path = tmp_path / "walled.json"
        rows = ["." * 12] * 9 + ["...@@@......"] + ["." * 12] * 2
        path.write_text(json.dumps({"format": "bgtui.map/1", "width": 12, "height": 12,
                                    "rows": rows, "start": [4, 2], "goal": [10, 10]}))
        app = app_for(load_document(path), str(path))
        assert snap_compare(app, terminal_size=(80, 24))

    def test_planner_failure_is_shown(self, snap_compare, monkeypatch):
        """A planner that breaks at start-up: the status line leaves "planning", the Result
        tab and a notification give the error."""

        class Broken:
            def __init__(self, problem, config):
                raise ValueError("attempt to get argmax of an empty sequence")

        monkeypatch.setattr(planning, "Planner", Broken)

        async def run(pilot):
            await pilot.pause()
            await pilot.press("s")
            pilot.app.main.grid_view.move_cursor(15, 15)
            await pilot.press("g", "r")
            for _ in range(200):
                if not pilot.app.main.running and pilot.app.main.settled:
                    break
                await pilot.pause(0.05)
            await pilot.pause()

        assert snap_compare(app_for(paper_doc(), PAPER_MAP), terminal_size=(80, 24),
                            run_before=run)


class TestLargeMap:
    def test_256_map_scrolled(self, snap_compare):
        """A 256x256 map scrolled with the cursor (shift+arrows move 8 cells, pgdn a page),
        by whole cells."""
        async def scroll(pilot):
            await pilot.pause()
            pilot.app.main.grid_view.move_cursor(70, 92)
            await pilot.press("shift+up", "shift+right", "pagedown", "up", "right")

        assert snap_compare(app_for(large_doc()), terminal_size=(80, 24), run_before=scroll)

    def test_256_map_overview_with_a_curve(self, snap_compare):
        """z: the whole 256x256 map, 8 x 8 cells a braille dot, a curve drawn over it."""
        doc = large_doc()

        async def overview(pilot):
            await pilot.pause()
            ctrl = np.array([[5.0, 5.0], [2000.0, 300.0], [600.0, 2300.0], [2555.0, 2555.0]])
            pilot.app.main.grid_view.set_overlay(raster.overlay(Path.single(ctrl), ctrl,
                                                                doc.grid))
            await pilot.press("z")

        assert snap_compare(app_for(doc), terminal_size=(80, 24), run_before=overview)


class TestNoColor:
    def test_glyphs_without_colour(self, snap_compare, monkeypatch):
        """With NO_COLOR set the map still reads: free, occupied, start, goal, cursor, curve."""
        monkeypatch.setenv("NO_COLOR", "1")
        assert snap_compare(app_for(paper_doc(), PAPER_MAP), terminal_size=(80, 24),
                            run_before=seeded_run)

