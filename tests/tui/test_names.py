"""A file name, or what the user typed, is shown as it is: never read as markup (``[/]``
raised and ended the app), never obeyed by the terminal (an escape in a name went to it raw:
``\\x1b[7m`` turned the title to reverse video), driven with Textual's Pilot."""

from __future__ import annotations

import json

from textual.geometry import Region
from textual.notifications import Notify
from textual.widgets import Input, Static

from bgtui.tui.screens.dialogs import UnsavedDialog
from bgtui.tui.screens.open_dialog import MapTree, OpenDialog
from tui_helpers import app_for, paper_doc, settle

NAME = "[red]a\x1b[7m[b].json"                   # markup, an escape, and markup again
SHOWN = "[red]a\\x1b[7m[b].json"


def small_map(path) -> None:
    path.write_text(json.dumps({"format": "bgtui.map/1", "width": 3, "height": 2,
                                "rows": ["...", ".@."], "start": [0, 0], "goal": [2, 1]}))


async def test_a_map_name_is_its_title_and_its_note_as_it_is(tmp_path):
    target = tmp_path / NAME
    small_map(target)
    seen: list = []
    app = app_for(paper_doc())
    async with app.run_test(message_hook=seen.append) as pilot:
        await pilot.press("o")
        assert isinstance(app.screen, OpenDialog)
        app.screen.query_one("#open-path").value = str(target)
        await pilot.press("enter")
        await settle(pilot, lambda: app.main.editor.path == str(target))
        view = app.main.grid_view
        top = "".join(seg.text for seg in view.render_lines(Region(0, 0, view.size.width + 2,
                                                                  1))[0])
        assert f" {SHOWN} " in top
        (opened,) = [m.notification for m in seen if isinstance(m, Notify)
                     and m.notification.message.startswith("opened")]
        assert opened.message == f"opened {tmp_path}/{SHOWN}" and not opened.markup


async def test_markup_typed_in_a_field_is_an_error_beside_it_not_a_crash():
    app = app_for(paper_doc())
    async with app.run_test() as pilot:
        await pilot.click("#param-population")
        for key in ("left_square_bracket", "slash", "right_square_bracket"):
            await pilot.press(key)
        error = app.main.query_one("#error-population", Static)
        assert str(error.render()) == "--population must be an integer, got '[/]'"
        assert app.is_running


async def test_the_file_tree_and_the_fields_show_control_characters_escaped(tmp_path):
    small_map(tmp_path / NAME)
    app = app_for(paper_doc())
    async with app.run_test() as pilot:
        await pilot.press("o")
        tree = app.screen.query_one(MapTree)
        tree.path = tmp_path
        await settle(pilot, lambda: any(node.label.plain == SHOWN
                                        for node in tree.root.children))
        assert tree.process_label("two\nlines.map").plain == "two\\nlines.map"
        field = app.screen.query_one("#open-path", Input)
        field.value = "a\x1b[2Jb"
        await pilot.pause()
        drawn = "".join(seg.text for seg in field.render_line(0))
        assert "\x1b" not in drawn and drawn.startswith("a\ufffd[2Jb")
        assert field.value == "a\x1b[2Jb"                      # the value itself is kept


async def test_the_unsaved_edits_question_names_the_map_as_it_is():
    app = app_for(paper_doc())
    async with app.run_test() as pilot:
        app.push_screen(UnsavedDialog(NAME, "quit"))
        await pilot.pause()
        title = app.screen.query_one(".dialog-title", Static)
        assert str(title.render()) == f"{SHOWN} has unsaved edits."


async def test_the_unsaved_edits_question_names_the_action_as_it_is():
    """Opening a map with unsaved edits asks before you 'open NAME': the name went into the
    question raw, and its escape cleared the screen above the dialog."""
    app = app_for(paper_doc())
    async with app.run_test() as pilot:
        app.push_screen(UnsavedDialog("paper_fig2.map", f"open {NAME}"))
        await pilot.pause()
        question = [str(s.render()) for s in app.screen.query(Static)][1]
        assert question == f"Save them before you open {SHOWN}? Discard loses them."


async def test_a_field_draws_every_control_character_in_its_place(tmp_path):
    """Rich's Text drops \\r, \\b, \\a, \\v and \\f: 'a\\bb\\ac' was drawn 'abc', two
    characters short of the value, and the cursor stood off."""
    app = app_for(paper_doc())
    async with app.run_test() as pilot:
        await pilot.press("o")
        field = app.screen.query_one("#open-path", Input)
        field.value = "a\bb\ac\rd\ve\ff"
        await pilot.pause()
        drawn = "".join(seg.text for seg in field.render_line(0))
        assert drawn.startswith("a\ufffdb\ufffdc\ufffdd\ufffde\ufffdf")


async def test_textuals_own_toasts_keep_their_markup_and_bgtuis_are_plain():
    """bgtui's toasts are plain (they quote names and typed text); Textual's own, such as
    ctrl+c's 'Press [b]q[/b] to quit', showed their markup once every toast was made plain."""
    seen: list = []
    app = app_for(paper_doc())
    async with app.run_test(message_hook=seen.append) as pilot:
        await pilot.press("ctrl+c")
        app.say(f"saved {NAME}")
        await pilot.pause()
        toasts = {m.notification.message: m.notification.markup for m in seen
                  if isinstance(m, Notify)}
        textuals = [text for text in toasts if text.startswith("Press [b]")]
        assert textuals and all(toasts[text] for text in textuals)
        assert toasts[f"saved {SHOWN}"] is False
