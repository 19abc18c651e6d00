"""The conventions of a polished Textual app (issue 8): the command palette, themes that are
remembered, visible focus, tab to the settings, a footer that says how to leave a field, a help
screen that scrolls, toasts that keep the status line readable, settings that belong to a map."""

from __future__ import annotations

import json

from textual.command import CommandPalette
from textual.widgets import Input
from textual.widgets._toast import Toast
from textual.widgets._footer import FooterKey

from bgtui.core.model.grid import Grid
from bgtui.io.maps import MapDocument
from bgtui.tui.app import make_app
from bgtui.tui.commands import COMMANDS
from bgtui.tui.screens.help import CLOSE_HINT, HelpScreen
from bgtui.tui.screens.main import MainScreen
from bgtui.tui.widgets.footer import RankedFooter
from tui_helpers import PAPER_MAP, app_for, notes, paper_doc, settle


def footer_keys(app) -> dict[str, str]:
    return {k.key: k.description for k in app.screen.query(FooterKey)}


class TestCommandPalette:
    async def test_every_action_is_a_command(self, paper):
        """Each binding of the main screen has a palette entry; Textual's theme chooser is
        there too, and its quit-at-once is replaced by ours."""
        app = app_for(paper)
        async with app.run_test():
            commands = list(app.get_system_commands(app.main))
            titles = [c.title for c in commands]
            for binding in MainScreen.BINDINGS:
                assert binding.action in COMMANDS, binding.action
                assert COMMANDS[binding.action][0] in titles
            assert "Theme" in titles and titles.count("Quit") == 0
            assert "Quit bgtui" in titles

    async def test_a_command_runs_its_action(self, paper):
        """ctrl+p opens the palette; choosing 'Overview / detail view' switches the view."""
        app = app_for(paper)
        async with app.run_test() as pilot:
            await pilot.press("ctrl+p")
            assert CommandPalette.is_open(app)
            await pilot.press(*"overview")
            await pilot.pause(0.3)
            await pilot.press("enter")
            await pilot.pause(0.1)
            assert not app.main.grid_view.zoom.detail

    async def test_the_palette_dismissed_twice_leaves_the_app_running(self, paper):
        """An escape and a pick sent together each dismissed Textual's palette; the second
        found the map's screen alone on the stack, and the app ended in ScreenStackError
        (a review's random bursts: 3 times in 6 on one of them)."""
        app = app_for(paper)
        async with app.run_test() as pilot:
            await pilot.press("ctrl+p")
            palette = app.screen
            assert isinstance(palette, CommandPalette)
            palette.dismiss()
            palette.dismiss()
            await pilot.pause()
            assert app.is_running and app.screen is app.main

    async def test_help_asked_for_as_the_app_quits_ends_it_cleanly(self, paper):
        """q and ? sent together: the help screen mounted empty as the app closed, its
        query for its body failed, and the app ended in a traceback."""
        from textual import events

        app = app_for(paper)
        async with app.run_test() as pilot:
            await pilot.pause()
            app._driver.send_message(events.Key("q", "q"))
            app._driver.send_message(events.Key("question_mark", "?"))
            await pilot.pause(0.3)
        assert app.return_code == 0

    async def test_quit_from_the_palette_asks_about_unsaved_edits(self, paper):
        from bgtui.tui.screens.dialogs import UnsavedDialog

        app = app_for(paper)
        async with app.run_test() as pilot:
            await pilot.press("space")
            [quit_] = [c for c in app.get_system_commands(app.main) if c.title == "Quit bgtui"]
            quit_.callback()
            await pilot.pause()
            assert isinstance(app.screen, UnsavedDialog)


class TestThemes:
    async def test_the_theme_is_remembered(self, paper, config_home):
        """A theme chosen (here the light one) is written to config.json, atomically, and the
        next start uses it."""
        app = make_app(paper, None, size_hint=(80, 24), cursor_blink=False)
        async with app.run_test() as pilot:
            assert app.theme == "textual-dark"
            app.theme = "textual-light"
            await pilot.pause()
        assert json.loads((config_home / "config.json").read_text()) == {
            "theme": "textual-light"}
        again = make_app(paper, None, size_hint=(80, 24), cursor_blink=False)
        async with again.run_test():
            assert again.theme == "textual-light"

    async def test_starting_writes_nothing(self, paper, config_home):
        """No choice made, no file written."""
        app = make_app(paper, None, size_hint=(80, 24), cursor_blink=False)
        async with app.run_test() as pilot:
            await pilot.pause()
        assert not (config_home / "config.json").exists()

    async def test_a_bad_config_is_a_warning_and_the_default(self, paper, config_home):
        config_home.mkdir(parents=True)
        (config_home / "config.json").write_text('{"theme": "no-such-theme"}')
        seen: list = []
        app = make_app(paper, None, size_hint=(80, 24), cursor_blink=False)
        async with app.run_test(message_hook=seen.append) as pilot:
            await pilot.pause()
            assert app.theme == "textual-dark"
            assert any("no theme 'no-such-theme'" in n for n in notes(seen, "warning"))

    async def test_the_map_follows_a_light_theme(self, paper):
        """No hard-coded dark background: in the light theme the map's background is light."""
        app = app_for(paper, PAPER_MAP)
        async with app.run_test() as pilot:
            app.theme = "textual-light"
            await pilot.pause()
            view = app.main.grid_view
            strip = view.render_line(0)
            backgrounds = {seg.style.bgcolor for seg in strip if seg.style and seg.style.bgcolor}
            assert backgrounds
            for colour in backgrounds:
                r, g, b = colour.get_truecolor()
                if (r, g, b) != (0, 0, 0):
                    assert (r + g + b) / 3 > 128, colour


class TestFocus:
    async def test_tab_reaches_the_settings_from_the_result_panel(self, paper):
        """Below 120x34 with the Result tab in front, tab from the map brings the settings
        forward and focuses their first field; tab goes on to the next field."""
        app = app_for(paper, size=(80, 24))
        async with app.run_test() as pilot:
            app.main.show_pane("result")
            await pilot.pause()
            assert app.focused is app.main.grid_view
            await pilot.press("tab")
            await pilot.pause()
            assert app.main.query_one("#side-tabs").active == "plan"
            assert app.focused is app.main.params.first_field()
            await pilot.press("tab")
            assert app.focused.id == "param-population"

    async def test_the_tab_bar_never_takes_the_focus(self, paper):
        app = app_for(paper, size=(80, 24))
        async with app.run_test() as pilot:
            for _ in range(len(app.main.query("#params Input, #params Select")) + 2):
                await pilot.press("tab")
                assert app.focused is not None and app.focused.id != "side-tabs"

    async def test_inside_a_field_the_footer_says_how_to_leave(self, paper):
        """In a settings field the footer offers esc (back to the map) and tab, not the map's
        letter keys, which would type into the field."""
        app = app_for(paper, size=(80, 24))
        async with app.run_test() as pilot:
            await pilot.click("#param-population")
            await pilot.pause()
            assert isinstance(app.focused, Input)
            # (the footer shows new bindings a frame or more later, longer when loaded)
            await settle(pilot, lambda: footer_keys(app).get("escape") == "Map")
            keys = footer_keys(app)
            assert keys.get("tab") == "Next"
            assert "r" not in keys and "s" not in keys
            await pilot.press("escape")
            assert app.focused is app.main.grid_view
            await settle(pilot, lambda: footer_keys(app).get("r") == "Run")

    async def test_a_focused_field_is_marked(self, paper):
        """The focused field's label turns to the accent colour, bold."""
        app = app_for(paper, size=(80, 24))
        async with app.run_test() as pilot:
            label = app.main.query_one("#label-population")
            before = label.rich_style
            await pilot.click("#param-population")
            await pilot.pause()
            after = label.rich_style
            assert after.bold and not before.bold and after.color != before.color

    async def test_the_map_border_changes_with_focus(self, paper):
        app = app_for(paper, size=(80, 24))
        async with app.run_test() as pilot:
            view = app.main.grid_view
            focused = view.styles.border_top
            await pilot.click("#param-population")
            await pilot.pause()
            assert view.styles.border_top[0] != focused[0]  # heavy <-> round, not a shade


class TestHelp:
    async def test_help_says_how_to_close_it_at_the_top_and_has_a_footer(self, paper):
        app = app_for(paper, size=(80, 24))
        async with app.run_test() as pilot:
            await pilot.press("question_mark")
            screen = app.screen
            assert isinstance(screen, HelpScreen)
            title = str(screen.query_one("#help-title").render())
            assert CLOSE_HINT in title
            assert screen.query_one("#help-title").region.y <= 2
            assert screen.query(RankedFooter)
            await settle(pilot, lambda: footer_keys(app).get("escape") == "Close")

    async def test_held_keys_scroll_the_help(self, paper):
        app = app_for(paper, size=(80, 24))
        async with app.run_test() as pilot:
            await pilot.press("question_mark")
            body = app.screen.query_one("#help-body")
            assert body.max_scroll_y > 0 and body.scroll_y == 0
            await pilot.press("down", "down", "down")
            await pilot.pause()
            assert body.scroll_y == 3
            await pilot.press("pagedown", "end")
            await pilot.pause()
            assert body.scroll_y == body.max_scroll_y


class TestToasts:
    async def test_toasts_leave_the_status_line_readable(self, paper):
        app = app_for(paper, size=(80, 24))
        async with app.run_test(notifications=True) as pilot:
            app.notify("a long message that would cover the coordinates on the status line")
            await pilot.pause(0.3)
            toast = app.screen.query_one(Toast)
            status = app.main.status
            assert toast.region.bottom <= status.region.y

    async def test_a_toast_about_an_undone_edit_goes_away(self, paper):
        """c clears the map with a toast saying u undoes it; u takes the toast back too."""
        app = app_for(paper, size=(80, 24))
        async with app.run_test(notifications=True) as pilot:
            await pilot.press("c")
            await pilot.pause()
            messages = [n.message for n in app._notifications]
            assert any("cleared" in m for m in messages)
            await pilot.press("u")
            await pilot.pause()
            assert not any("cleared" in n.message for n in app._notifications)
            assert app.main.editor.grid.occupied.any()


class TestMapSettings:
    async def test_settings_of_the_last_map_are_not_carried_to_a_bigger_one(self, paper):
        """Population and generations typed for the 16x16 map go back to their defaults when a
        map of another size comes, and the app says which; the seed stays."""
        seen: list = []
        app = app_for(paper, size=(80, 24))
        async with app.run_test(message_hook=seen.append) as pilot:
            params = app.main.params
            params.set_value("population", 200)
            params.set_value("generations", 200)
            params.set_value("seed", 7)
            app.main._replace_document(MapDocument(Grid.empty(1024, 1024)), None)
            await pilot.pause()
            assert params.raw("population") is None and params.raw("generations") is None
            assert params.raw("seed") == 7
            [note] = [n for n in notes(seen) if n.startswith("settings back")]
            assert "population (was 200)" in note and "1024x1024" in note

    async def test_the_same_size_keeps_them(self, paper):
        app = app_for(paper, size=(80, 24))
        async with app.run_test() as pilot:
            app.main.params.set_value("population", 50)
            app.main._replace_document(MapDocument(Grid.empty(16, 16)), None)
            await pilot.pause()
            assert app.main.params.raw("population") == 50


def test_every_palette_command_names_an_action():
    for action in COMMANDS:
        assert hasattr(MainScreen, f"action_{action}"), action


def test_paper_doc_is_the_bundled_one():
    assert paper_doc().grid.width == 16
