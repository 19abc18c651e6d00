"""The first minute (issue 8): the bundled map opens with the paper's query ready, a JSON map
with its own, and a start or goal set on a ``.map`` is a query the app remembers for the file,
never an edit that asks to be saved."""

from __future__ import annotations

import json

from bgtui.io.maps import load_document
from bgtui.tui.messages import RunFinished
from bgtui.tui.screens.dialogs import PromptDialog, UnsavedDialog
from tui_helpers import (PAPER_MAP, SMALL_RUN, app_for, configure, notes, paper_doc, settle,
                         status_text)



def json_map(folder, **query):
    """``folder/q.json``: a free 5x3 bgtui JSON map, with ``query`` (start, goal, ...)."""
    path = folder / "q.json"
    path.write_text(json.dumps({"format": "bgtui.map/1", "width": 5, "height": 3,
                                "rows": ["....."] * 3, **query}))
    return path


class TestReadyOnOpen:
    async def test_the_bundled_paper_map_plans_at_once(self):
        """``bgtui`` with no argument: cell 0 to cell 255 (the paper's Fig. 3(a)) is set, the
        status says so, and r plans without asking for anything."""
        seen: list = []
        app = app_for(paper_doc(), PAPER_MAP)
        async with app.run_test(message_hook=seen.append) as pilot:
            doc = app.main.editor.doc
            assert (doc.start, doc.goal) == ((0, 0), (15, 15))
            assert status_text(app) == "ready: r plans 0 -> 255 (Fig. 3(a)); ? help"
            assert not app.main.editor.dirty
            configure(pilot, SMALL_RUN)
            await pilot.press("r")
            await settle(pilot, lambda: any(isinstance(m, RunFinished) for m in seen))
            assert not notes(seen, "error")

    async def test_a_json_map_opens_with_its_start_and_goal(self, tmp_path):
        path = json_map(tmp_path, start=[1, 0], goal=[4, 2])
        app = app_for(load_document(path), str(path))
        async with app.run_test():
            doc = app.main.editor.doc
            assert (doc.start, doc.goal) == ((1, 0), (4, 2))
            assert app.main.grid_view.cursor == (1, 0)

    async def test_a_map_of_the_users_own_opens_without_a_query(self, paper_copy):
        """Only the bundled maps get the corners: a user's .map has no query until one is
        set (or remembered)."""
        app = app_for(load_document(paper_copy), paper_copy)
        async with app.run_test():
            assert app.main.editor.doc.start is None
            assert status_text(app) == "ready: s start, g goal, r run; ? help"

    async def test_the_ready_line_follows_the_query(self, paper_copy):
        """With both ends placed it says r plans (it kept asking for s and g); with one taken
        back by undo it asks again."""
        app = app_for(load_document(paper_copy), paper_copy)
        async with app.run_test() as pilot:
            await pilot.press("s")
            assert status_text(app) == "ready: s start, g goal, r run; ? help"
            app.main.grid_view.move_cursor(15, 15)
            await pilot.press("g")
            assert status_text(app) == "ready: r plans; ? help"
            await pilot.press("u")
            assert app.main.editor.doc.goal is None
            assert status_text(app) == "ready: s start, g goal, r run; ? help"

    async def test_a_refused_r_says_so_in_the_status_line(self, paper_copy):
        """r refused (no goal; settings the run cannot take) left "ready: ..." on the line."""
        app = app_for(load_document(paper_copy), paper_copy)
        async with app.run_test() as pilot:
            await pilot.press("s", "r")
            assert status_text(app) == ("not planned (cannot plan): put a goal (g) on the map "
                                        "first")
            app.main.grid_view.move_cursor(15, 15)
            await pilot.press("g")
            assert status_text(app) == "ready: r plans; ? help"
            configure(pilot, {"algorithm": "paper"})
            app.main.params.set_value("start_heading", "90")
            await pilot.press("r")
            assert status_text(app).startswith("not planned (check the settings): "
                                               "--start-heading needs --algorithm bgtui")


class TestQueriesOnAMovingAIMap:
    async def test_setting_start_and_goal_asks_no_save_question(self, paper_copy):
        """On a .map the start and goal are a query: the title shows no edit mark and q quits
        at once."""
        app = app_for(load_document(paper_copy), paper_copy)
        async with app.run_test() as pilot:
            exits: list = []
            app.exit = lambda *a, **k: exits.append(a)
            await pilot.press("s")
            app.main.grid_view.move_cursor(15, 15)
            await pilot.press("g")
            assert app.main.editor.doc.goal == (15, 15)
            assert not app.main.editor.dirty and "*" not in app.main.grid_view.border_title
            await pilot.press("q")
            assert exits and not isinstance(app.screen, UnsavedDialog)

    async def test_the_query_is_back_when_the_map_is_opened_again(self, paper_copy,
                                                                  config_home):
        """Quit, start again on the same file: the start and goal are where they were, and a
        note says where they came from."""
        app = app_for(load_document(paper_copy), paper_copy)
        async with app.run_test() as pilot:
            app.main.grid_view.move_cursor(3, 0)
            await pilot.press("s")
            app.main.grid_view.move_cursor(12, 15)
            await pilot.press("g")
        assert (config_home / "queries.json").is_file()
        again = app_for(load_document(paper_copy), paper_copy)
        async with again.run_test():
            doc = again.main.editor.doc
            assert (doc.start, doc.goal) == ((3, 0), (12, 15))
            assert "as you last set them" in status_text(again)

    async def test_a_remembered_query_is_not_put_on_another_map(self, paper_copy,
                                                                tmp_path):
        """The file changed size since: the remembered query is not used."""
        app = app_for(load_document(paper_copy), paper_copy)
        async with app.run_test() as pilot:
            await pilot.press("s")
        with open(paper_copy, "w") as f:
            f.write("type octile\nheight 2\nwidth 2\nmap\n..\n..\n")
        again = app_for(load_document(paper_copy), paper_copy)
        async with again.run_test():
            assert again.main.editor.doc.start is None

    async def test_saving_walls_as_map_keeps_the_query_and_says_how(self, paper_copy):
        """w on a .map with a query: the walls are saved, the query stays (remembered), and the
        message says .json would keep it in the file."""
        seen: list = []
        app = app_for(load_document(paper_copy), paper_copy)
        async with app.run_test(message_hook=seen.append) as pilot:
            await pilot.press("s", "right", "space", "w")
            assert isinstance(app.screen, PromptDialog)
            await pilot.press("enter")
            await pilot.pause()
            assert not app.main.editor.dirty and app.main.editor.doc.start == (0, 0)
            [saved] = [n for n in notes(seen) if n.startswith("saved")]
            assert ".json keeps them in the file" in saved
        again = app_for(load_document(paper_copy), paper_copy)
        async with again.run_test():
            assert again.main.editor.doc.start == (0, 0)
            assert again.main.editor.is_occupied((1, 0))

    async def test_on_a_json_map_the_query_is_part_of_the_file(self, tmp_path):
        """A JSON map holds its query: moving the start is an unsaved edit."""
        path = json_map(tmp_path, start=[1, 0], goal=[4, 2])
        app = app_for(load_document(path), str(path))
        async with app.run_test() as pilot:
            await pilot.press("right", "s")
            assert app.main.editor.dirty
            await pilot.press("q")
            assert isinstance(app.screen, UnsavedDialog)

    async def test_an_unreadable_queries_file_is_a_warning(self, paper_copy, config_home):
        config_home.mkdir(parents=True)
        (config_home / "queries.json").write_text("{not json")
        seen: list = []
        app = app_for(load_document(paper_copy), paper_copy)
        async with app.run_test(message_hook=seen.append) as pilot:
            await pilot.pause()
            assert any("queries.json: not valid JSON" in n for n in notes(seen, "warning"))

    async def test_an_unreadable_queries_file_is_kept_aside_not_written_over(self, paper_copy,
                                                                              config_home):
        """A queries.json the app cannot use may be the user's, half edited: setting a start
        wrote a new one over it and every remembered query in it was gone. It is kept as
        queries.json.bad (then .bad.1, ...), and the warning says so."""
        config_home.mkdir(parents=True)
        mine = '{"/maps/berlin.map": {"size": [256, 256], "start": [1, 2]},'   # cut short
        (config_home / "queries.json").write_text(mine)
        (config_home / "queries.json.bad").write_text("an older one")
        seen: list = []
        app = app_for(load_document(paper_copy), paper_copy)
        async with app.run_test(message_hook=seen.append) as pilot:
            await pilot.press("s")                    # a query to remember
            await pilot.pause()
            assert any("kept as queries.json.bad.1" in n for n in notes(seen, "warning"))
        assert (config_home / "queries.json.bad.1").read_text() == mine
        assert (config_home / "queries.json.bad").read_text() == "an older one"
        entry = next(iter(json.loads((config_home / "queries.json").read_text()).values()))
        assert entry["start"] == [0, 0]


class TestHeadingsAreTheQuerys:
    """A heading typed in the settings belongs to the query, as the start and goal do: kept in
    a JSON map (which it makes unsaved), remembered for a file that cannot hold it."""

    async def test_a_heading_on_a_map_file_is_back_when_it_is_opened_again(self, paper_copy,
                                                                           config_home):
        app = app_for(load_document(paper_copy), paper_copy)
        async with app.run_test() as pilot:
            await pilot.press("s")
            app.main.grid_view.move_cursor(15, 15)
            await pilot.press("g")
            app.main.params.set_value("start_heading", "45")
            app.main.params.set_value("goal_heading", "-90.5")
            await pilot.pause()
            assert not app.main.editor.dirty                 # a query, not an edit
        entry = next(iter(json.loads((config_home / "queries.json").read_text()).values()))
        assert (entry["start_heading"], entry["goal_heading"]) == (45.0, -90.5)
        again = app_for(load_document(paper_copy), paper_copy)
        async with again.run_test() as pilot:
            await pilot.pause()
            params = again.main.params
            assert (params.raw("start_heading"), params.raw("goal_heading")) == (45.0, -90.5)
            assert again.main.grid_view.headings[0] is not None
            doc = again.main.editor.doc
            assert (doc.start_heading, doc.goal_heading) == (45.0, -90.5)

    async def test_a_heading_is_part_of_a_json_map(self, tmp_path):
        path = json_map(tmp_path, start=[1, 0], goal=[4, 2])
        app = app_for(load_document(path), str(path))
        async with app.run_test() as pilot:
            app.main.params.set_value("start_heading", "30")
            await pilot.pause()
            assert app.main.editor.dirty and "*" in app.main.grid_view.border_title
            await pilot.press("w")
            await pilot.press("enter")
            await pilot.pause()
            assert not app.main.editor.dirty
        assert json.loads(path.read_text())["start_heading"] == 30.0
        doc = load_document(path)
        assert (doc.start_heading, doc.goal_heading) == (30.0, None)
        again = app_for(doc, str(path))
        async with again.run_test() as pilot:
            await pilot.pause()
            assert again.main.params.raw("start_heading") == 30.0
            assert not again.main.editor.dirty

    async def test_a_heading_typed_before_its_end_joins_it_when_it_is_placed(self, tmp_path):
        path = json_map(tmp_path)
        app = app_for(load_document(path), str(path))
        async with app.run_test() as pilot:
            app.main.params.set_value("start_heading", "90")
            await pilot.pause()
            assert app.main.editor.doc.start_heading is None      # no start yet
            await pilot.press("s")
            await pilot.pause()
            assert app.main.editor.doc.start_heading == 90.0
            await pilot.press("u")                                 # the start taken back
            await pilot.pause()
            assert app.main.editor.doc.start_heading is None


def test_the_theme_file_is_not_written_over_either_and_a_fifo_neither_hangs_nor_is_replaced(
        config_home):
    import os

    from bgtui.tui import userstate

    config_home.mkdir(parents=True)
    (config_home / "config.json").write_text('["not", "an object"]')
    assert userstate.load_theme()[1].endswith("not a JSON object; using the defaults")
    note = userstate.save_theme("textual-light")
    assert "kept as config.json.bad" in note
    assert (config_home / "config.json.bad").read_text() == '["not", "an object"]'
    assert userstate.load_theme() == ("textual-light", "")
    fifo = config_home / "queries.json"
    os.mkfifo(fifo)
    q = userstate.Queries.load()                      # would block reading a FIFO
    assert "a FIFO (named pipe), not a regular file; using the defaults" in q.note
    assert "cannot write" in q.remember("/m.map", (4, 4), (0, 0), None)
    assert fifo.is_fifo()


def test_a_read_only_queries_file_is_kept_and_said_once(config_home, monkeypatch):
    """A settings file made read-only is not replaced (the atomic writes refuse it), and the
    app said so at every s or g (a review): once a session now."""
    from bgtui.tui import userstate

    monkeypatch.setattr(userstate, "_READ_ONLY", set())
    q = userstate.Queries.load()
    assert q.remember("/m.map", (4, 4), (0, 0), None) == ""
    path = config_home / "queries.json"
    path.chmod(0o444)
    kept = path.read_bytes()
    first = q.remember("/m.map", (4, 4), (1, 1), None)
    assert first == (f"{path}: not written: it is read-only (mode 0444); refusing to replace "
                     f"it (said once)")
    assert q.remember("/m.map", (4, 4), (2, 2), None) == "" and path.read_bytes() == kept


def test_queries_keep_a_heading_only_with_its_end_and_read_back_only_numbers(config_home):
    from bgtui.tui.userstate import Queries, Recalled

    q = Queries.load()
    assert q.remember("/m.map", (4, 4), (0, 0), None, 45.0, 90.0) == ""
    assert Queries.load().recall("/m.map", (4, 4)) == Recalled((0, 0), None, 45.0, None)
    data = json.loads((config_home / "queries.json").read_text())
    key = next(iter(data))
    assert "goal_heading" not in data[key]
    for bad in ("east", True, None, [1]):
        data[key]["start_heading"] = bad
        (config_home / "queries.json").write_text(json.dumps(data))
        assert Queries.load().recall("/m.map", (4, 4)) == Recalled((0, 0), None, None, None)
