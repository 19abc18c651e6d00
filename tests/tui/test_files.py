"""Opening, saving and exporting in the app, driven with Textual's Pilot (screens/files.py,
screens/open_dialog.py): a map that fails to load is an error in the Open dialog, which stays
open; a map that loads slowly (or never) freezes nothing; the unsaved-edits question comes once
the chosen map has loaded; a query the file puts on a wall is left off visibly; saves and
exports land where the user expects (never into the bundled maps), and an export is
certified."""

from __future__ import annotations

import json
import os
import threading
from pathlib import Path as FsPath

import numpy as np
import pytest

from bgtui.core.curves.bezier import Path
from bgtui.core.geometry.collision import certify
from bgtui.io.maps import load_document
from bgtui.tui.screens import files
from bgtui.tui.screens.dialogs import PromptDialog, UnsavedDialog
from bgtui.tui.screens.open_dialog import MapTree, OpenDialog, PathSuggester
from bgtui.tui.messages import RunFinished
from tui_helpers import (PAPER_MAP, SMALL_RUN, app_for, configure, notes, paper_doc, set_query,
                         settle, start_endless_run, status_text, tap)

RESCUE_SECONDS = 10.0  # a read that froze the app is released after this, to fail, not hang


async def open_path(pilot, path) -> None:
    """o, then the path typed into the Open dialog and enter."""
    await pilot.press("o")
    assert isinstance(pilot.app.screen, OpenDialog)
    pilot.app.screen.query_one("#open-path").value = str(path)
    await pilot.press("enter")


def dialog_error(app) -> str:
    """The error the Open dialog shows ('' if it is not open)."""
    return app.screen.error if isinstance(app.screen, OpenDialog) else ""


async def save_as(pilot, target) -> str:
    """Type ``target`` into the open save prompt and press enter: the prompt's error ('' when
    it closed)."""
    app = pilot.app
    app.screen.query_one("#prompt-input").value = str(target)
    await pilot.press("enter")
    await pilot.pause()
    return app.screen.error if isinstance(app.screen, PromptDialog) else ""


def release(fifo) -> bool:
    """Open ``fifo`` for writing and close it at once: a reader blocked opening it then reads
    end of file. False when nobody is reading it."""
    try:
        fd = os.open(fifo, os.O_WRONLY | os.O_NONBLOCK)
    except OSError:  # ENXIO: no reader
        return False
    os.close(fd)
    return True


class Gate:
    """Stands in for load_document: blocks until :meth:`release` (a slow disk, a FIFO that
    nobody writes), then reads the file. Remembers the threads it was called in."""

    def __init__(self) -> None:
        self._open = threading.Event()
        self.threads: list[threading.Thread] = []

    def __call__(self, path):
        self.threads.append(threading.current_thread())
        self._open.wait(RESCUE_SECONDS)
        return load_document(path)

    def release(self) -> None:
        self._open.set()


@pytest.fixture
def gate(monkeypatch):
    gate = Gate()
    monkeypatch.setattr(files, "load_document", gate)
    yield gate
    gate.release()


def wall_json(tmp_path, start, goal, name: str = "walled.json") -> str:
    """A 4x2 bgtui JSON map with one wall, at (2, 1), and the given start and goal."""
    path = tmp_path / name
    path.write_text(json.dumps({"format": "bgtui.map/1", "width": 4, "height": 2,
                                "rows": ["..@.", "...."], "start": start, "goal": goal}))
    return str(path)


def cell_glyphs(app, col: int, row: int) -> str:
    """The first two characters the grid view draws for a cell (the map fits the view
    unscrolled, at whatever zoom fits it)."""
    view = app.main.grid_view
    x, y, _, _ = view.zoom.region(col, row, view._grid.height)
    return view.render_line(y).text[x:x + 2]


class TestFiles:
    async def test_open_a_broken_map_keeps_the_dialog_and_the_map(self, paper, tmp_path):
        """A map that fails to load is an error in the Open dialog, which stays open for
        another try; the edited map is untouched."""
        bad = tmp_path / "bad.map"
        bad.write_text("type octile\nheight x\n")
        app = app_for(paper)
        async with app.run_test() as pilot:
            await pilot.press("space")  # an edit
            shown = status_text(app)
            await open_path(pilot, bad)  # no question yet: nothing is chosen
            await settle(pilot, lambda: dialog_error(app))
            assert dialog_error(app).startswith(f"{bad}: ")
            assert isinstance(app.screen, OpenDialog)
            assert app.main.editor.is_occupied((0, 0))  # nothing lost
            assert status_text(app).startswith("not opened: ")
            await pilot.press("escape")                 # the dialog closes on its error
            assert not isinstance(app.screen, OpenDialog)
            assert shown and status_text(app) == shown  # not the error any more

    async def test_open_replaces_the_map(self, paper, tmp_path):
        """A map that loads closes the dialog and replaces the current one, with its query,
        and counts as saved."""
        target = tmp_path / "other.json"
        target.write_text(json.dumps({"format": "bgtui.map/1", "width": 3, "height": 2,
                                      "rows": ["...", ".@."], "start": [0, 0],
                                      "goal": [2, 1]}))
        seen: list = []
        app = app_for(paper)
        async with app.run_test(message_hook=seen.append) as pilot:
            await open_path(pilot, target)
            await settle(pilot, lambda: app.main.editor.path == str(target))
            editor = app.main.editor
            assert (editor.grid.width, editor.grid.height) == (3, 2)
            assert editor.doc.start == (0, 0) and editor.doc.goal == (2, 1)
            assert not editor.dirty and f"opened {target}" in notes(seen)
            assert app.main.grid_view.border_title == "other.json"
            assert not isinstance(app.screen, OpenDialog)

    async def test_the_unsaved_question_comes_after_the_file_is_chosen(self, paper,
                                                                       paper_copy):
        """o with unsaved edits opens the browser at once; the question comes once the map
        has loaded, and cancel keeps the edited map -- and the status says so (it said the
        other map was loaded)."""
        app = app_for(paper)
        async with app.run_test() as pilot:
            await pilot.press("space")
            await open_path(pilot, paper_copy)
            await settle(pilot, lambda: isinstance(app.screen, UnsavedDialog))
            await pilot.press("escape")
            assert app.main.editor.dirty and app.main.editor.is_occupied((0, 0))
            assert app.main.editor.path is None
            name = FsPath(paper_copy).name
            assert app.main.status.run_text == f"{name} not opened: the unsaved edits are kept"
            await open_path(pilot, paper_copy)                 # save, then cancel the save
            await settle(pilot, lambda: isinstance(app.screen, UnsavedDialog))
            await pilot.press("s")
            await settle(pilot, lambda: isinstance(app.screen, PromptDialog))
            await pilot.press("escape")
            await settle(pilot, lambda: not isinstance(app.screen, PromptDialog))
            assert app.main.editor.dirty and app.main.editor.path is None
            assert app.main.status.run_text == f"{name} not opened: the unsaved edits are kept"
            await open_path(pilot, paper_copy)
            await settle(pilot, lambda: isinstance(app.screen, UnsavedDialog))
            await pilot.press("d")
            await settle(pilot, lambda: app.main.editor.path == paper_copy)
            assert not app.main.editor.is_occupied((0, 0))

    async def test_a_file_picked_in_the_tree_opens(self, paper, paper_copy):
        """The dialog's DirectoryTree starts in the map's folder and lists map files; picking
        one opens it."""
        app = app_for(load_document(paper_copy), paper_copy)
        async with app.run_test() as pilot:
            await pilot.press("o")
            tree = app.screen.query_one(MapTree)
            assert FsPath(tree.path) == FsPath(paper_copy).parent
            other = FsPath(paper_copy).with_name("other.map")
            other.write_text("type octile\nheight 1\nwidth 3\nmap\n..@\n")
            (other.parent / "notes.txt").write_text("not a map")
            listed = [p.name for p in tree.filter_paths(other.parent.iterdir())]
            assert "other.map" in listed and "notes.txt" not in listed
            tree.post_message(MapTree.FileSelected(tree.root, other))
            await settle(pilot, lambda: app.main.editor.path == str(other))
            assert app.main.editor.grid.width == 3

    async def test_enter_on_a_folder_browses_it(self, paper, tmp_path):
        """A folder typed in the path field becomes the tree's folder; nothing is opened."""
        (tmp_path / "sub").mkdir()
        app = app_for(paper)
        async with app.run_test() as pilot:
            await open_path(pilot, tmp_path / "sub")
            assert isinstance(app.screen, OpenDialog)
            assert FsPath(app.screen.query_one(MapTree).path) == tmp_path / "sub"
            assert app.screen.query_one("#open-path").value == str(tmp_path / "sub") + os.sep

    async def test_browsing_a_folder_clears_the_last_files_error(self, paper, tmp_path):
        """A file that failed, then a folder typed: the tree moved, and the failed file's
        error stayed under it as if the folder had failed."""
        (tmp_path / "junk.map").write_bytes(b"\xff\xfe junk")
        (tmp_path / "sub").mkdir()
        app = app_for(paper)
        async with app.run_test() as pilot:
            await open_path(pilot, tmp_path / "junk.map")
            await settle(pilot, lambda: dialog_error(app) != "")
            assert "junk.map" in dialog_error(app)
            app.screen.query_one("#open-path").value = str(tmp_path / "sub")
            await pilot.press("enter")
            await pilot.pause()
            assert FsPath(app.screen.query_one(MapTree).path) == tmp_path / "sub"
            assert dialog_error(app) == ""

    async def test_path_completion(self, tmp_path):
        """The path field completes the last part from the folder; a folder gets a slash."""
        (tmp_path / "maze.map").write_text("")
        (tmp_path / "maps").mkdir()
        suggest = PathSuggester().get_suggestion
        assert await suggest(str(tmp_path / "maz")) == str(tmp_path / "maze.map")
        assert await suggest(str(tmp_path / "mapz")) is None
        assert await suggest(str(tmp_path / "map")) == str(tmp_path / "maps") + os.sep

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

    async def test_enter_on_an_emptied_name_says_what_to_do_and_keeps_the_dialog(self, paper):
        """The dialog closed without a word when the name was cleared and enter pressed: the
        user could not tell a save from a cancel."""
        app = app_for(paper)
        async with app.run_test() as pilot:
            await pilot.press("space", "w")
            app.screen.query_one("#prompt-input").value = "   "
            await pilot.press("enter")
            await pilot.pause()
            assert isinstance(app.screen, PromptDialog)
            assert app.screen.error == "type a file name, or press escape to cancel"
            assert app.main.editor.dirty
            await pilot.press("escape")
            await pilot.pause()
            assert not isinstance(app.screen, PromptDialog) and app.main.editor.dirty

    async def test_save_asks_before_replacing_another_file_but_not_its_own(self, paper_copy):
        """w onto another existing map asks (enter again); onto the map's own file it saves."""
        other = FsPath(paper_copy).with_name("corridor.map")
        other.write_text("type octile\nheight 1\nwidth 2\nmap\n..\n")
        before = other.read_bytes()
        app = app_for(load_document(paper_copy), paper_copy)
        async with app.run_test() as pilot:
            await pilot.press("space", "w")
            app.screen.query_one("#prompt-input").value = str(other)
            await pilot.press("enter")
            await pilot.pause()
            assert app.screen.error == (
                f"{other} exists: enter again to replace it, or change the name")
            assert other.read_bytes() == before and app.main.editor.dirty
            app.screen.query_one("#prompt-input").value = str(paper_copy)
            await pilot.press("enter")
            await pilot.pause()
            assert not isinstance(app.screen, PromptDialog) and not app.main.editor.dirty
            edited = app.main.editor.grid
        assert other.read_bytes() == before
        assert load_document(paper_copy).grid == edited

    async def test_a_save_through_a_link_to_the_map_in_another_format_is_refused(
            self, paper_copy):
        """``link.json`` -> the open ``.map``: one enter wrote JSON into the map (it is its own
        file, so nothing asked), and the map no longer opened. Refused however often enter is
        pressed; saving under the map's own name still works."""
        before = FsPath(paper_copy).read_bytes()
        link = FsPath(paper_copy).with_name("link.json")
        link.symlink_to(paper_copy)
        app = app_for(load_document(paper_copy), paper_copy)
        async with app.run_test() as pilot:
            await pilot.press("space", "w")
            for _ in range(2):
                assert await save_as(pilot, link) == (
                    f"{link} is the open map's file {paper_copy} under another name: saving it "
                    f"as .json would replace the map with another format; save as "
                    f"paper_fig2.map, or under a new name")
            assert FsPath(paper_copy).read_bytes() == before and app.main.editor.dirty
        assert load_document(paper_copy).grid.occupied.tolist() == \
            load_document(PAPER_MAP).grid.occupied.tolist()

    async def test_a_save_onto_a_hard_link_to_the_map_is_refused(self, paper_copy):
        """A hard link under another name is another file to the user, and the atomic write
        would replace the link, not the map: refused as the open map's file, not saved as if
        it were its own."""
        twin = FsPath(paper_copy).with_name("twin.map")
        os.link(paper_copy, twin)
        app = app_for(load_document(paper_copy), paper_copy)
        async with app.run_test() as pilot:
            await pilot.press("space", "w")
            for _ in range(2):
                assert "would overwrite the open map's file" in await save_as(pilot, twin)
            assert app.main.editor.path == paper_copy and app.main.editor.dirty

    async def test_a_save_never_replaces_a_read_only_map(self, paper_copy):
        """w on a map file nobody may write (chmod a-w) replaced it, saying only "saved" (a
        review). The prompt says why not; the edits stay, unsaved, for a save elsewhere."""
        FsPath(paper_copy).chmod(0o444)
        before = FsPath(paper_copy).read_bytes()
        app = app_for(load_document(paper_copy), paper_copy)
        async with app.run_test() as pilot:
            await pilot.press("space", "w")
            error = await save_as(pilot, paper_copy)
            assert "it is read-only (mode 0444); refusing to replace it" in error
            assert app.main.editor.dirty and FsPath(paper_copy).read_bytes() == before
            other = FsPath(paper_copy).with_name("elsewhere.map")
            assert await save_as(pilot, other) == "" and other.exists()

    async def test_a_save_never_replaces_the_open_ros_maps_image(self, tmp_path):
        """A save onto a link to the open ROS map's image asked once and then wrote the JSON
        map into the image, read-only as it was; it is refused like an export onto it."""
        image = tmp_path / "tiny.pgm"
        image.write_bytes(b"P5\n8 4\n255\n" + bytes([254] * 32))
        image.chmod(0o444)
        (tmp_path / "tiny.yaml").write_text("image: tiny.pgm\nresolution: 0.05\n"
                                            "origin: [0.0, 0.0, 0.0]\nnegate: 0\n"
                                            "occupied_thresh: 0.65\nfree_thresh: 0.196\n")
        link = tmp_path / "link.json"
        link.symlink_to(image)
        before = image.read_bytes()
        path = str(tmp_path / "tiny.yaml")
        app = app_for(load_document(path), path)
        async with app.run_test() as pilot:
            await pilot.press("space", "w")
            for _ in range(2):
                assert "would overwrite the open map's file" in await save_as(pilot, link)
        assert image.read_bytes() == before

    async def test_saving_the_file_being_opened_shows_what_the_save_wrote(self, paper_copy):
        """Edit, open the map's own file, and answer the unsaved-edits question with Save: the
        file read before the save was shown (the edit gone, though on disk), and the next w
        wrote it back over the edit. Now it is read again after the save."""
        app = app_for(load_document(paper_copy), paper_copy)
        async with app.run_test() as pilot:
            main = app.main
            main.grid_view.move_cursor(1, 0)
            await pilot.press("space")
            edited = main.editor.grid.occupied.copy()
            await open_path(pilot, paper_copy)
            await settle(pilot, lambda: isinstance(app.screen, UnsavedDialog))
            await pilot.press("s")
            await settle(pilot, lambda: isinstance(app.screen, PromptDialog))
            assert app.screen.query_one("#prompt-input").value == paper_copy
            await pilot.press("enter")
            await settle(pilot, lambda: not main.editor.dirty
                         and not isinstance(app.screen, (PromptDialog, UnsavedDialog))
                         and main._open_worker is None)
            await pilot.pause(0.1)
            assert main.editor.grid.occupied.tolist() == edited.tolist()
            assert main.grid_view.border_title == "paper_fig2.map"
        assert load_document(paper_copy).grid.occupied.tolist() == edited.tolist()

    async def test_saving_a_ros_map_as_map_says_what_it_drops(self, tmp_path):
        """A .map has no cell size or origin: a ROS map saved as one reopens with 10-unit cells
        from (0, 0), which the save now says (it was silent)."""
        (tmp_path / "tiny.pgm").write_bytes(b"P5\n8 4\n255\n" + bytes([254] * 32))
        (tmp_path / "tiny.yaml").write_text("image: tiny.pgm\nresolution: 0.05\n"
                                            "origin: [-1.0, -2.0, 0.0]\nnegate: 0\n"
                                            "occupied_thresh: 0.65\nfree_thresh: 0.196\n")
        path = str(tmp_path / "tiny.yaml")
        target = tmp_path / "tiny.map"
        seen: list = []
        app = app_for(load_document(path), path)
        async with app.run_test(message_hook=seen.append) as pilot:
            await pilot.press("w")
            app.screen.query_one("#prompt-input").value = str(target)
            await pilot.press("enter")
            await pilot.pause()
        assert notes(seen, "warning") == [
            f"{target}: a .map keeps no cell size or origin: reopened, its cells are 10 wide "
            f"from (0, 0), not 0.05 from (-1, -2); .json keeps them"]
        grid = load_document(str(target)).grid
        assert (grid.cell_size, grid.origin) == (10.0, (0.0, 0.0))

    async def test_a_ros_map_saved_as_json_reopens_in_metres(self, tmp_path):
        """A ROS map saved as a bgtui JSON map reopened in map units: "clearance u", cursor
        and results in u (a review). The JSON says "m", and the app opens it in metres; a new
        map made from it is saved in metres too."""
        (tmp_path / "tiny.pgm").write_bytes(b"P5\n8 4\n255\n" + bytes([254] * 32))
        (tmp_path / "tiny.yaml").write_text("image: tiny.pgm\nresolution: 0.05\n"
                                            "origin: [-1.0, -2.0, 0.0]\nnegate: 0\n"
                                            "occupied_thresh: 0.65\nfree_thresh: 0.196\n")
        path = str(tmp_path / "tiny.yaml")
        app = app_for(load_document(path), path)
        async with app.run_test() as pilot:
            await pilot.press("w")
            assert await save_as(pilot, tmp_path / "tiny.json") == ""
            await pilot.press("n")
            app.screen.query_one("#new-width").value = "6"
            app.screen.query_one("#new-height").value = "3"
            await pilot.press("enter")
            await pilot.pause()
            assert app.main.editor.grid.width == 6
            await pilot.press("w")
            assert await save_as(pilot, tmp_path / "new.json") == ""
        for name in ("tiny.json", "new.json"):
            saved = str(tmp_path / name)
            assert load_document(saved).units == "m"
            app = app_for(load_document(saved), saved)
            async with app.run_test() as pilot:
                await pilot.pause()
                assert str(app.main.query_one("#label-clearance").render()) == "clearance m"
                assert app.main.units.length == "m"

    async def test_a_save_refuses_a_heading_field_that_is_not_a_number(self, paper, tmp_path):
        """The query keeps the last heading that was a number: a save with 'abc' in the field
        wrote that one (or none) while the field showed another. It says so in the prompt."""
        target = tmp_path / "h.json"
        app = app_for(paper)
        async with app.run_test() as pilot:
            await set_query(pilot)
            app.main.params.set_value("start_heading", "abc")
            await pilot.press("w")
            app.screen.query_one("#prompt-input").value = str(target)
            await pilot.press("enter")
            await pilot.pause()
            assert app.screen.error == ("--start-heading must be a number, got 'abc': fix it "
                                        "or clear it before saving")
            assert not target.exists()
            app.main.params.set_value("start_heading", "30")
            await pilot.press("enter")
            await pilot.pause()
        assert load_document(target).start_heading == 30.0

    async def test_failed_write_keeps_the_prompt_with_the_error(self, paper, tmp_path):
        """Saving into a folder that does not exist says why in the prompt, which stays open
        for another name; the edits stay unsaved."""
        app = app_for(paper)
        async with app.run_test() as pilot:
            await pilot.press("space", "w")
            target = tmp_path / "no" / "such.json"
            app.screen.query_one("#prompt-input").value = str(target)
            await pilot.press("enter")
            await pilot.pause()
            assert isinstance(app.screen, PromptDialog)
            assert app.screen.error.startswith(f"{target}: cannot write")
            assert app.main.editor.dirty
            app.screen.query_one("#prompt-input").value = str(tmp_path / "such.json")
            await pilot.press("enter")
            await pilot.pause()
            assert not isinstance(app.screen, PromptDialog) and not app.main.editor.dirty

    @pytest.mark.parametrize("typed", ["1e3", "-1", "abc", "1_0", "\u0663"])
    async def test_a_new_maps_size_is_refused_as_typed(self, paper, typed):
        """What is typed stays in the field and is named in the error (an integer field
        dropped the letters: 1e3 became a 13-wide map)."""
        app = app_for(paper)
        async with app.run_test() as pilot:
            await pilot.press("n")
            app.screen.query_one("#new-width").value = ""
            await pilot.press(*typed)
            await pilot.press("enter")
            await pilot.pause()
            assert app.screen.query_one("#new-width").value == typed
            error = str(app.screen.query_one("#new-error").render())
            assert error == f"width must be a whole number, got {typed!r}"
            assert app.main.editor.grid.width == 16

    async def test_a_pasted_size_of_thousands_of_digits_is_an_error_not_a_crash(self, paper):
        """int() refuses more than 4,300 digits: a pasted width ended the app with a
        traceback, and the unsaved edits with it."""
        app = app_for(paper)
        async with app.run_test() as pilot:
            await pilot.press("n")
            app.screen.query_one("#new-width").value = "9" * 5000
            await pilot.press("enter")
            await pilot.pause()
            error = str(app.screen.query_one("#new-error").render())
            assert error == "width must be between 1 and 4096, got 999999999999… (5000 digits)"
            assert app.is_running and app.main.editor.grid.width == 16

    @staticmethod
    async def _new_map(pilot, width: str, height: str) -> None:
        """n, the size typed into the dialog, enter."""
        await pilot.press("n")
        pilot.app.screen.query_one("#new-width").value = width
        pilot.app.screen.query_one("#new-height").value = height
        await pilot.press("enter")
        await pilot.pause()

    async def test_a_size_with_leading_zeros_is_that_size(self, paper):
        app = app_for(paper)
        async with app.run_test() as pilot:
            await self._new_map(pilot, "0000000064", "8")
            assert (app.main.editor.grid.width, app.main.editor.grid.height) == (64, 8)

    async def test_a_new_map_from_a_wider_map_offers_the_largest_size(self):
        """With a map wider than a new one may be open, n offered its size, and enter refused
        it (a review): it offers the largest a new map may have."""
        from bgtui.core.model.grid import Grid
        from bgtui.io.maps import MapDocument
        from bgtui.tui.screens.dialogs import MAX_SIDE

        app = app_for(MapDocument(Grid.empty(MAX_SIDE + 904, 5)))
        async with app.run_test() as pilot:
            await pilot.press("n")
            await pilot.pause()
            await pilot.press("enter")
            await pilot.pause()
            grid = app.main.editor.grid
            assert (grid.width, grid.height) == (MAX_SIDE, 5)

    async def test_new_map_of_a_chosen_size(self, paper):
        """n asks for the size and replaces the map with an empty one."""
        app = app_for(paper)
        async with app.run_test() as pilot:
            await self._new_map(pilot, "40", "20")
            grid = app.main.editor.grid
            assert (grid.width, grid.height) == (40, 20) and not grid.occupied.any()
            # the size of the real maps the app opens (1024 a side at most refused the nav2
            # warehouse's 1006 x 1674: a review)
            await self._new_map(pilot, "1006", "1674")
            grid = app.main.editor.grid
            assert (grid.width, grid.height) == (1006, 1674) and not grid.occupied.any()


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
        assert "units" not in data["map"]               # map units: no name
        ox, oy = data["map"]["origin"]
        segments = tuple(np.array(s) - [ox, oy] for s in data["segments"])
        cert = certify(Path(segments), paper_doc().grid,
                       clearance=data["planner"]["parameters"]["clearance"])
        assert cert.feasible == data["collision_free"]
        assert data["feasible"] == (cert.feasible and data["curvature_ok"])

    async def test_an_export_of_a_map_in_metres_says_so(self, tmp_path):
        """The app shows a ROS map's lengths in metres; its export said nothing of them."""
        (tmp_path / "tiny.pgm").write_bytes(b"P5\n8 4\n255\n" + bytes([254] * 32))
        (tmp_path / "tiny.yaml").write_text("image: tiny.pgm\nresolution: 0.05\n"
                                            "origin: [-1.0, -2.0, 0.0]\n")
        path = str(tmp_path / "tiny.yaml")
        app = app_for(load_document(path), path)
        async with app.run_test() as pilot:
            configure(pilot, SMALL_RUN)
            await set_query(pilot, (0, 0), (7, 3))
            await pilot.press("r")
            await app.workers.wait_for_complete()
            await settle(pilot, lambda: app.main.result is not None)
            await pilot.press("e")
            await pilot.press("enter")
            await pilot.pause()
        data = json.loads((tmp_path / "tiny.path.json").read_text())
        assert data["map"]["units"] == "m" and data["map"]["cell_size"] == 0.05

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
        for name in ("paper_fig2.path.svg", "paper_fig2.path.convergence.svg",
                     "paper_fig2.path.curvature.svg"):
            assert (folder / name).read_text().lstrip().startswith("<")

    @pytest.mark.parametrize("key, what", [("e", "path as JSON"), ("v", "SVG pictures")])
    async def test_an_export_during_a_run_says_it_is_the_last_finished_one(self, paper, key,
                                                                           what):
        """During a run the map shows its best so far, and e wrote the last finished run's
        result with nothing to say so."""
        seen: list = []
        app = app_for(paper)
        async with app.run_test(message_hook=seen.append) as pilot:
            await self._planned(pilot, app)
            await pilot.press(key)
            assert str(app.screen.query_one(".dialog-title").render()).startswith(
                f"Export {what}")
            await pilot.press("escape")
            await start_endless_run(pilot, seen)
            await pilot.press(key)
            assert str(app.screen.query_one(".dialog-title").render()).startswith(
                f"Export the last finished run's {what}")
            # enter writes the last run finished then, which may be the one running now
            assert " when enter is pressed, not a running one's" in str(
                app.screen.query_one(".dialog-title").render())

    @pytest.mark.parametrize("key", ["e", "v"])
    async def test_a_run_that_finishes_while_the_prompt_is_open_is_the_one_exported(
            self, paper_copy, tmp_path, key):
        """The prompt was opened during run B, B finished while it was open, and enter wrote
        run A, the screen showing B (a review). Enter writes the last finished run as it is
        then -- the one on screen -- and the note names its seed."""
        seen: list = []
        app = app_for(load_document(paper_copy), paper_copy)
        async with app.run_test(message_hook=seen.append) as pilot:
            await self._planned(pilot, app)                      # run A, seed 0
            configure(pilot, {**SMALL_RUN, "generations": 400, "seed": 7})
            mark = len(seen)
            await tap(pilot, "r")
            await settle(pilot, lambda: app.main.running)
            await tap(pilot, key)
            await settle(pilot, lambda: isinstance(app.screen, PromptDialog))
            assert app.main.running                              # B is still going
            await settle(pilot, lambda: any(isinstance(m, RunFinished)
                                            for m in seen[mark:]), timeout=60)
            assert app.main.result.config.seed == 7
            out = tmp_path / ("b.json" if key == "e" else "b.svg")
            assert await self._enter(pilot, app, out) == ""
            if key == "e":
                doc = json.loads(out.read_text())
                assert doc["planner"]["seed"] == 7
                assert doc["length"] == pytest.approx(app.main.result.length, rel=1e-12)
            else:
                assert f"{app.main.result.length:.1f}"[:4] in out.read_text()
            assert "(paper, seed 7)" in notes(seen)[-1]

    async def _planned(self, pilot, app) -> None:
        configure(pilot, SMALL_RUN)
        await set_query(pilot)
        await pilot.press("r")
        await app.workers.wait_for_complete()
        await settle(pilot, lambda: app.main.result is not None)

    async def _enter(self, pilot, app, path) -> str:
        """``path`` typed into the open prompt and enter; the prompt's error ('' if closed)."""
        app.screen.query_one("#prompt-input").value = str(path)
        await pilot.press("enter")
        await pilot.pause()
        return app.screen.error if isinstance(app.screen, PromptDialog) else ""

    @pytest.mark.parametrize("key", ["e", "v"])
    async def test_an_export_never_replaces_the_open_maps_file(self, paper_copy, key):
        """e or v onto the map's own file (or a symlink to it) is refused in the prompt, however
        often enter is pressed; the map is untouched."""
        before = FsPath(paper_copy).read_bytes()
        link = FsPath(paper_copy).with_name("link.map")
        link.symlink_to(paper_copy)
        app = app_for(load_document(paper_copy), paper_copy)
        async with app.run_test() as pilot:
            await self._planned(pilot, app)
            await pilot.press(key)
            for target in (paper_copy, paper_copy, link):
                error = await self._enter(pilot, app, target)
                assert "would overwrite the open map's file" in error
                assert error.startswith(str(target))
        assert FsPath(paper_copy).read_bytes() == before

    async def test_an_export_asks_before_replacing_a_file(self, paper_copy):
        """An existing file is replaced only on a second enter with the same name; a new name
        in between asks again."""
        folder = FsPath(paper_copy).parent
        mine, other = folder / "notes.txt", folder / "other.txt"
        mine.write_text("mine")
        other.write_text("other")
        app = app_for(load_document(paper_copy), paper_copy)
        async with app.run_test() as pilot:
            await self._planned(pilot, app)
            await pilot.press("e")
            assert await self._enter(pilot, app, mine) == (
                f"{mine} exists: enter again to replace it, or change the name")
            assert "exists" in await self._enter(pilot, app, other)
            assert "exists" in await self._enter(pilot, app, mine)
            assert mine.read_text() == "mine" and other.read_text() == "other"
            assert await self._enter(pilot, app, mine) == ""
            assert not isinstance(app.screen, PromptDialog)
        assert json.loads(mine.read_text())["format"] == "bgtui.path/1"
        assert other.read_text() == "other"

    async def test_an_svg_export_asks_when_any_of_its_three_files_exists(self, paper_copy):
        folder = FsPath(paper_copy).parent
        plot = folder / "pic.curvature.svg"
        plot.write_text("keep")
        app = app_for(load_document(paper_copy), paper_copy)
        async with app.run_test() as pilot:
            await self._planned(pilot, app)
            await pilot.press("v")
            assert await self._enter(pilot, app, folder / "pic.svg") == (
                f"{plot} exists: enter again to replace it, or change the name")
            assert not (folder / "pic.svg").exists() and plot.read_text() == "keep"
            assert await self._enter(pilot, app, folder / "pic.svg") == ""
        assert plot.read_text().lstrip().startswith("<")

    @pytest.mark.parametrize("key, make", [
        ("e", lambda f: (f / "adir").mkdir() or (f / "adir", "is a folder; give a file name")),
        ("e", lambda f: os.mkfifo(f / "p.json") or (f / "p.json", "is a FIFO (named pipe)")),
        ("v", lambda f: (f / "pic.convergence.svg").mkdir() or (f / "pic.svg",
                                                                "is a folder; give a file name")),
        ("e", lambda f: (f / "gone" / "p.json", "no such folder")),
    ])
    async def test_an_export_onto_what_it_cannot_write_is_refused_at_once(self, paper_copy,
                                                                         key, make):
        """A folder or a FIFO was offered for replacing ("exists: enter again") and refused
        only then; v onto a set whose second name was a folder wrote the first picture and
        then failed. Now the first enter refuses, and nothing is written, however often."""
        folder = FsPath(paper_copy).parent
        target, words = make(folder)
        def files() -> list[str]:      # (the app's settings go to a config-home here)
            return sorted(n for n in os.listdir(folder) if n != "config-home")

        before = files()
        app = app_for(load_document(paper_copy), paper_copy)
        async with app.run_test() as pilot:
            await self._planned(pilot, app)
            await pilot.press(key)
            for _ in range(2):
                error = await self._enter(pilot, app, target)
                assert words in error and "exists" not in error
        assert files() == before

    async def test_an_svg_export_is_all_three_files_or_none(self, paper_copy, monkeypatch):
        """A write that fails part-way (a full disk at the third picture) leaves every file as
        it was: the first two were replaced already."""
        from bgtui.io import atomic

        folder = FsPath(paper_copy).parent
        (folder / "pic.svg").write_text("old picture")
        real, calls = os.fsync, []

        def fsync(fd):
            calls.append(fd)
            if len(calls) == 3:
                raise OSError(28, "No space left on device")
            real(fd)

        app = app_for(load_document(paper_copy), paper_copy)
        async with app.run_test() as pilot:
            await self._planned(pilot, app)
            await pilot.press("v")
            assert "exists" in await self._enter(pilot, app, folder / "pic.svg")
            monkeypatch.setattr(atomic.os, "fsync", fsync)
            error = await self._enter(pilot, app, folder / "pic.svg")
            # (the error names the file it concerns: the third, whose write filled the disk)
            assert error.startswith(f"cannot write the SVG export: {folder}/pic.curvature.svg: "
                                    f"No space left on device")
            assert error.endswith("nothing was written")
        assert (folder / "pic.svg").read_text() == "old picture"
        assert not (folder / "pic.convergence.svg").exists()
        assert not [n for n in os.listdir(folder) if n.endswith(".tmp")]

    @pytest.mark.parametrize("key", ["e", "v"])
    async def test_no_export_after_the_walls_changed_until_planned_again(self, paper_copy, key):
        """An export's `feasible` is a certificate for the walls it was planned on: after a
        wall is painted it is refused (a warning, no prompt); undoing the edit, or moving the
        goal (the export keeps its own), makes it exportable again."""
        seen: list = []
        app = app_for(load_document(paper_copy), paper_copy)
        async with app.run_test(message_hook=seen.append) as pilot:
            await self._planned(pilot, app)
            app.main.grid_view.move_cursor(3, 3)
            await pilot.press("space")                       # a cell toggled: the walls differ
            await pilot.press(key)
            assert not isinstance(app.screen, PromptDialog)
            assert notes(seen, "warning")[-1] == (
                "the map was edited since this plan, and its certificate is for the map "
                "before: plan again (r), or undo (u) or redo (U) the edits back to the walls "
                "it was planned on, to export it")
            await pilot.press("u")                           # undo: the walls as planned
            app.main.grid_view.move_cursor(14, 15)
            app.main.action_set_goal()
            await pilot.pause()
            await pilot.press(key)
            assert isinstance(app.screen, PromptDialog)
            # the plan of the query before: the title says which, and that the goal moved
            title = str(app.screen.query_one(".dialog-title").render())
            assert title.endswith("the plan 0 -> 255 (paper, seed 0), length "
                                  f"{app.main.units.of_length(app.main.result.length)} "
                                  "(the start, goal or a heading changed since)")

    async def test_export_before_a_run_says_so(self, paper):
        """e with no result yet is a warning, not a prompt."""
        seen: list = []
        app = app_for(paper)
        async with app.run_test(message_hook=seen.append) as pilot:
            await pilot.press("e")
            assert not isinstance(app.screen, PromptDialog)
            assert notes(seen, "warning")


class TestOpenNeverFreezes:
    """A map is read off the event loop: nothing the file does can freeze the app (issue 7)."""

    async def test_keys_and_ctrl_q_work_while_a_read_blocks(self, paper, paper_copy, gate):
        """While the file is being read the status and the dialog say so, the dialog takes
        keys, and ctrl+q quits at once; the read's thread is a daemon, so it cannot keep the
        app from exiting."""
        app = app_for(paper)
        async with app.run_test() as pilot:
            await open_path(pilot, paper_copy)
            await settle(pilot, lambda: gate.threads)
            assert status_text(app) == f"opening {paper_copy} ... (escape stops waiting)"
            state = str(app.screen.query_one("#open-state").render())
            assert state == f"opening {paper_copy} ... (escape stops waiting)"
            await pilot.press("x")
            assert app.screen.query_one("#open-path").value == paper_copy + "x"
            await pilot.press("ctrl+q")
        assert not app.is_running and app.return_code == 0
        assert gate.threads[0].daemon and gate.threads[0].is_alive()  # still blocked

    async def test_escape_stops_waiting_and_the_late_map_is_dropped(self, paper, paper_copy,
                                                                   gate):
        """escape while a map loads closes the dialog and gives up on the map; when the read
        ends later, nothing changes."""
        seen: list = []
        app = app_for(paper)
        async with app.run_test(message_hook=seen.append) as pilot:
            doc = app.main.editor.doc
            await open_path(pilot, paper_copy)
            await settle(pilot, lambda: gate.threads)
            await pilot.press("escape")
            assert not isinstance(app.screen, OpenDialog)
            assert status_text(app) == (f"stopped waiting for {paper_copy}; "
                                        f"the map is unchanged")
            gate.release()
            gate.threads[0].join(5)
            await pilot.pause(0.1)
            assert app.main.editor.doc is doc and app.main.editor.path is None
            assert not any(n.startswith("opened") for n in notes(seen))

    async def test_a_fifo_is_an_error_in_the_dialog(self, paper, tmp_path):
        """A FIFO given as the map: an error naming it, the map unchanged, no freeze (a reader
        left blocked on it is released when the test ends)."""
        fifo = tmp_path / "pipe.map"
        os.mkfifo(fifo)
        rescue = threading.Timer(RESCUE_SECONDS, release, (fifo,))
        rescue.daemon = True
        rescue.start()
        try:
            app = app_for(paper)
            async with app.run_test() as pilot:
                doc = app.main.editor.doc
                await open_path(pilot, fifo)
                await settle(pilot, lambda: dialog_error(app))
                assert not rescue.finished.is_set()  # the app answered by itself
                error = dialog_error(app)
                assert error.startswith(f"{fifo}: ")
                assert status_text(app) == f"not opened: {error}"
                assert app.main.editor.doc is doc
        finally:
            rescue.cancel()
            release(fifo)

    async def test_dev_zero_is_an_error_in_the_dialog(self, paper, tmp_path):
        """A map that is /dev/zero (through a link named like a map) is refused with a
        message; the app keeps running with its map."""
        zero = tmp_path / "zero.map"
        zero.symlink_to("/dev/zero")
        app = app_for(paper)
        async with app.run_test() as pilot:
            doc = app.main.editor.doc
            await open_path(pilot, zero)
            await settle(pilot, lambda: dialog_error(app))
            assert dialog_error(app).startswith(f"{zero}: ")
            assert app.is_running and app.main.editor.doc is doc

    async def test_a_reader_that_breaks_is_an_error_in_the_dialog(self, paper, paper_copy,
                                                                  monkeypatch):
        """An error no reader foresaw (here MemoryError) is a message too, not a crash."""

        def starve(path):
            raise MemoryError

        monkeypatch.setattr(files, "load_document", starve)
        app = app_for(paper)
        async with app.run_test() as pilot:
            await open_path(pilot, paper_copy)
            await settle(pilot, lambda: dialog_error(app))
            assert dialog_error(app) == f"{paper_copy}: cannot read it: out of memory"
            assert app.is_running

    async def test_a_failure_showing_the_map_is_a_message(self, paper, paper_copy,
                                                          monkeypatch):
        """Even an error after the read, while the screen takes the new map, is a message."""
        from bgtui.tui.screens.main import MainScreen

        def broken(self, doc, path, source=""):
            raise RuntimeError("no room for the overlay")

        monkeypatch.setattr(MainScreen, "_replace_document", broken)
        seen: list = []
        app = app_for(paper)
        async with app.run_test(message_hook=seen.append) as pilot:
            await open_path(pilot, paper_copy)
            await settle(pilot, lambda: notes(seen, "error"))
            assert notes(seen, "error") == [
                f"{paper_copy}: cannot open it: RuntimeError: no room for the overlay"]
            assert app.is_running


class TestQueryOnAWall:
    """A bgtui JSON map whose start or goal sits on a wall (issue 7): the walls are what the
    file says, so they stay and are drawn; the start or goal is left off, and the user is told
    which and how to put it back."""

    async def test_opened_start_on_a_wall_is_left_off_and_said(self, paper, tmp_path):
        path = wall_json(tmp_path, start=[2, 1], goal=[3, 0])
        seen: list = []
        app = app_for(paper)
        async with app.run_test(message_hook=seen.append) as pilot:
            await open_path(pilot, path)
            await settle(pilot, lambda: app.main.editor.path == path)
            doc = app.main.editor.doc
            assert doc.start is None and doc.goal == (3, 0)
            assert doc.grid.occupied[1, 2]
            assert notes(seen, "warning") == [
                "the start (cell 6, at 2,1) is on an occupied cell, so it was left off: "
                "s puts one on a free cell"]
            assert cell_glyphs(app, 2, 1) == "██"  # the wall, not an S
            assert not app.main.editor.dirty

    async def test_map_given_at_start_up_with_its_goal_on_a_wall(self, tmp_path):
        """The same for the map the app starts on (``bgtui walled.json``)."""
        path = wall_json(tmp_path, start=[0, 0], goal=[2, 1])
        seen: list = []
        app = app_for(load_document(path), path)
        async with app.run_test(message_hook=seen.append) as pilot:
            await pilot.pause()
            assert app.main.editor.doc.goal is None and app.main.editor.doc.start == (0, 0)
            assert notes(seen, "warning") == [
                "the goal (cell 6, at 2,1) is on an occupied cell, so it was left off: "
                "g puts one on a free cell"]
            assert cell_glyphs(app, 2, 1) == "██"
            await pilot.press("r")
            assert any("goal" in n for n in notes(seen, "error"))  # nothing to plan yet


    async def test_what_the_reader_noted_is_shown(self, paper, tmp_path):
        """A MovingAI header that counts fewer rows than the file has: the map opens with the
        rows the header counts, and the reader's warning is shown, not dropped."""
        path = tmp_path / "short.map"
        path.write_text("type octile\nheight 1\nwidth 2\nmap\n..\n.@\n")
        seen: list = []
        app = app_for(paper)
        async with app.run_test(message_hook=seen.append) as pilot:
            await open_path(pilot, path)
            await settle(pilot, lambda: app.main.editor.path == str(path))
            assert app.main.editor.grid.height == 1
            assert notes(seen, "warning") == [
                f"{path}: line 6: the header says height 1, but a map row follows; "
                f"only the first row is used"]


class TestBundledMap:
    """With no map argument the app opens the bundled paper map; the user's saves and exports
    go to the current folder, never into the package (issue 7)."""

    async def test_save_defaults_to_the_current_folder(self, tmp_path, monkeypatch):
        """w offers paper_fig2.json here, not the bundled file; saving leaves that untouched."""
        monkeypatch.chdir(tmp_path)
        bundled = FsPath(PAPER_MAP).read_bytes()
        app = app_for(paper_doc(), PAPER_MAP)
        async with app.run_test() as pilot:
            await set_query(pilot)
            await pilot.press("w")
            assert app.screen.query_one("#prompt-input").value == "paper_fig2.json"
            await pilot.press("enter")
            await pilot.pause()
            assert not app.main.editor.dirty
        assert load_document(tmp_path / "paper_fig2.json").goal == (15, 15)
        assert FsPath(PAPER_MAP).read_bytes() == bundled

    async def test_exports_and_open_default_to_the_current_folder(self, tmp_path, monkeypatch):
        """e and v offer names in the current folder, and o does not start in the package."""
        monkeypatch.chdir(tmp_path)
        app = app_for(paper_doc(), PAPER_MAP)
        async with app.run_test() as pilot:
            configure(pilot, SMALL_RUN)
            await set_query(pilot)
            await pilot.press("r")
            await settle(pilot, lambda: app.main.result is not None)
            offered = []
            for key, field in (("e", "#prompt-input"), ("v", "#prompt-input"),
                               ("o", "#open-path")):
                await pilot.press(key)
                offered.append(app.screen.query_one(field).value)
                if key == "o":
                    assert FsPath(app.screen.query_one(MapTree).path) == tmp_path
                await pilot.press("escape")
        assert offered == ["paper_fig2.path.json", "paper_fig2.path.svg", ""]

    async def test_saving_onto_a_bundled_map_is_refused(self, tmp_path, monkeypatch):
        """Typing the bundled map's own path into the save prompt is refused in the prompt;
        the bundled file is untouched."""
        monkeypatch.chdir(tmp_path)
        bundled = FsPath(PAPER_MAP).read_bytes()
        app = app_for(paper_doc(), PAPER_MAP)
        async with app.run_test() as pilot:
            await pilot.press("right", "space", "w")
            app.screen.query_one("#prompt-input").value = PAPER_MAP
            await pilot.press("enter")
            await pilot.pause()
            assert isinstance(app.screen, PromptDialog)
            assert "bundled" in app.screen.error and app.main.editor.dirty
        assert FsPath(PAPER_MAP).read_bytes() == bundled

    async def test_a_map_of_the_users_own_still_saves_in_place(self, paper_copy):
        """The rule is for the bundled maps only: the user's own map is offered as itself."""
        app = app_for(load_document(paper_copy), paper_copy)
        async with app.run_test() as pilot:
            await pilot.press("w")
            assert app.screen.query_one("#prompt-input").value == paper_copy
