"""Opening, saving and exporting in the app, driven with Textual's Pilot (screens/files.py):
a map that fails to load is a message, saves and exports land where the user expects, and an
export is certified."""

from __future__ import annotations

import json
from pathlib import Path as FsPath

import numpy as np

from bgtui.core.curves.bezier import Path
from bgtui.core.geometry.collision import certify
from bgtui.io.maps import load_document
from bgtui.tui.screens.dialogs import PromptDialog, UnsavedDialog
from tui_helpers import SMALL_RUN, app_for, configure, notes, paper_doc, set_query, settle


class TestFiles:
    async def test_open_a_broken_map_keeps_the_current_one(self, paper, tmp_path):
        """A map that fails to load is an error message; the edited map is untouched."""
        bad = tmp_path / "bad.map"
        bad.write_text("type octile\nheight x\n")
        seen: list = []
        app = app_for(paper)
        async with app.run_test(message_hook=seen.append) as pilot:
            await pilot.press("space", "o", "d")  # edited: discard when asked
            assert isinstance(app.screen, PromptDialog)
            app.screen.query_one("#prompt-input").value = str(bad)
            await pilot.press("enter")
            await pilot.pause()
            assert any("bad.map" in n for n in notes(seen, "error"))
            assert app.main.editor.is_occupied((0, 0))  # nothing lost

    async def test_open_asks_about_unsaved_edits(self, paper):
        """o with unsaved edits asks first; cancel keeps everything."""
        app = app_for(paper)
        async with app.run_test() as pilot:
            await pilot.press("space", "o")
            assert isinstance(app.screen, UnsavedDialog)
            await pilot.press("escape")
            assert app.main.editor.dirty

    async def test_save_json_keeps_start_and_goal(self, paper, tmp_path):
        """w writes a bgtui JSON map; reopening it gives the same map and query."""
        target = tmp_path / "edited.json"
        app = app_for(paper)
        async with app.run_test() as pilot:
            await set_query(pilot)
            await pilot.press("w")
            app.screen.query_one("#prompt-input").value = str(target)
            await pilot.press("enter")
            await pilot.pause()
            assert not app.main.editor.dirty
        doc = load_document(target)
        assert doc.start == (0, 0) and doc.goal == (15, 15)
        assert doc.grid.occupied.tolist() == paper.grid.occupied.tolist()

    async def test_failed_write_is_an_error_message(self, paper, tmp_path):
        """Saving into a folder that does not exist says so and keeps the edits unsaved."""
        seen: list = []
        app = app_for(paper)
        async with app.run_test(message_hook=seen.append) as pilot:
            await pilot.press("space", "w")
            app.screen.query_one("#prompt-input").value = str(tmp_path / "no" / "such.json")
            await pilot.press("enter")
            await pilot.pause()
            assert notes(seen, "error") and app.main.editor.dirty

    async def test_new_map_of_a_chosen_size(self, paper):
        """n asks for the size and replaces the map with an empty one."""
        app = app_for(paper)
        async with app.run_test() as pilot:
            await pilot.press("n")
            app.screen.query_one("#new-width").value = "40"
            app.screen.query_one("#new-height").value = "20"
            await pilot.press("enter")
            await pilot.pause()
            grid = app.main.editor.grid
            assert (grid.width, grid.height) == (40, 20) and not grid.occupied.any()


class TestExport:
    async def test_export_writes_a_file_the_certifier_accepts(self, paper_copy):
        """e writes <mapstem>.path.json beside the map; its `feasible` agrees with certify()."""
        app = app_for(load_document(paper_copy), paper_copy)
        async with app.run_test() as pilot:
            configure(pilot, SMALL_RUN)
            await set_query(pilot)
            await pilot.press("r")
            await app.workers.wait_for_complete()
            await settle(pilot, lambda: app.main.result is not None)
            await pilot.press("e")
            prompt = app.screen.query_one("#prompt-input")
            expected = str(FsPath(paper_copy).with_name("paper_fig2.path.json"))
            assert prompt.value == expected
            await pilot.press("enter")
            await pilot.pause()
        data = json.loads(FsPath(expected).read_text())
        ox, oy = data["map"]["origin"]
        segments = tuple(np.array(s) - [ox, oy] for s in data["segments"])
        cert = certify(Path(segments), paper_doc().grid,
                       clearance=data["planner"]["parameters"]["clearance"])
        assert cert.feasible == data["collision_free"]
        assert data["feasible"] == (cert.feasible and data["curvature_ok"])

    async def test_export_svg_writes_three_pictures(self, paper_copy):
        """v writes the map+path picture and the convergence and curvature charts beside it."""
        app = app_for(load_document(paper_copy), paper_copy)
        async with app.run_test() as pilot:
            configure(pilot, SMALL_RUN)
            await set_query(pilot)
            await pilot.press("r")
            await app.workers.wait_for_complete()
            await settle(pilot, lambda: app.main.result is not None)
            await pilot.press("v", "enter")
            await pilot.pause()
        folder = FsPath(paper_copy).parent
        for name in ("paper_fig2.path.svg", "paper_fig2.convergence.svg",
                     "paper_fig2.curvature.svg"):
            assert (folder / name).read_text().lstrip().startswith("<")

    async def test_export_before_a_run_says_so(self, paper):
        """e with no result yet is a warning, not a prompt."""
        seen: list = []
        app = app_for(paper)
        async with app.run_test(message_hook=seen.append) as pilot:
            await pilot.press("e")
            assert not isinstance(app.screen, PromptDialog)
            assert notes(seen, "warning")
