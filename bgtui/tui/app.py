"""The bgtui terminal app: a thin App; the main screen holds the behaviour.

``bgtui [MAP]`` calls :func:`make_app`; the tests and the screenshot script use the same
factory, pinning what varies (terminal size, theme, clock, cursor blink).

The command palette (ctrl+p) lists every action (:mod:`bgtui.tui.commands`) and Textual's
themes, light ones included; the theme chosen is remembered for the next start
(:mod:`bgtui.tui.userstate`).
"""

from __future__ import annotations

import gc
import time
from typing import Any, Callable, Iterable

from textual import events
from textual.app import App, SystemCommand
from textual.command import CommandPalette
from textual.notifications import SeverityLevel
from textual.binding import Binding
from textual.screen import Screen

from bgtui.io.maps import MapDocument
from bgtui.printable import printable
from bgtui.tui import userstate
from bgtui.tui.commands import main_commands
from bgtui.tui.screens.main import MainScreen
from bgtui.tui.screens.palette import Palette
from bgtui.tui.widgets.safe_input import SafeInput

DEFAULT_THEME = "textual-dark"


class BgtuiApp(App[None]):
    """Edit a grid map, plan a smooth path with the GA live, look at it, export it."""

    CSS_PATH = "app.tcss"
    TITLE = "bgtui"
    NOTIFICATION_TIMEOUT = 5
    BINDINGS = [
        # Textual's own ctrl+q quits at once; ours asks first when there are unsaved edits.
        Binding("ctrl+q", "quit_checked", "Quit", show=False, priority=True),
    ]

    def __init__(self, doc: MapDocument, path: str | None = None, *,
                 size_hint: tuple[int, int] | None = None,
                 clock: Callable[[], float] = time.monotonic,
                 theme: str | None = None, cursor_blink: bool = True) -> None:
        super().__init__()
        self._doc = doc
        self._path = path
        self.size_hint = size_hint
        self._clock = clock
        self._cursor_blink = cursor_blink
        self._theme_note = ""
        if theme is None:
            theme, self._theme_note = userstate.load_theme()
            if theme is not None and theme not in self.available_themes:
                self._theme_note = (f"{userstate.config_dir() / 'config.json'}: no theme "
                                    f"{theme!r}; using {DEFAULT_THEME}")
                theme = None
        self._saved_theme = theme or DEFAULT_THEME
        self.theme = self._saved_theme

    async def _on_key(self, event: events.Key) -> None:
        """A key that came back up from the widget it was sent to. A field's character is
        typed here, into the field that has the focus now, so that it keeps its place among
        the keys bound to something, which Textual runs here too (see
        :mod:`bgtui.tui.widgets.safe_input`)."""
        focused = self.focused
        if not isinstance(focused, SafeInput):
            return
        focused.before_key()
        if event.is_printable and event.character:
            event.prevent_default()
            event.stop()
            focused.type_character(event.character)

    def action_command_palette(self) -> None:
        """Textual's own, with :class:`Palette`."""
        if self.use_command_palette and not CommandPalette.is_open(self):
            self.push_screen(Palette(id="--command-palette"))

    def _on_paste(self, event: events.Paste) -> None:
        """A paste that came back up from the field it was sent to: pasted into the field that
        has the focus now, in its turn among the keys, as a character is typed."""
        focused = self.focused
        if isinstance(focused, SafeInput):
            event.stop()
            focused.before_key()
            focused.paste_text(event.text)

    def on_mount(self) -> None:
        self.theme_changed_signal.subscribe(self, self._remember_theme)
        if self._theme_note:
            self.say(self._theme_note, severity="warning", title="bgtui settings")
        # Everything built so far lives as long as the app: keep it out of the cyclic garbage
        # collector's full passes, which otherwise stall a frame for ~100 ms now and then.
        self.call_after_refresh(gc.freeze)

    def _remember_theme(self, theme) -> None:
        if theme.name == self._saved_theme:
            return
        self._saved_theme = theme.name
        note = userstate.save_theme(theme.name)
        if note:
            self.say(note, severity="warning", title="bgtui settings")

    def say(self, message: str, *, title: str = "", severity: SeverityLevel = "information",
            timeout: float | None = None) -> None:
        """A toast of bgtui's own: shown as it is, never as markup (it quotes file names and
        what the user typed: ``[/]`` read as markup ended the app), its control characters
        escaped. Textual's own toasts keep their markup (ctrl+c's "Press [b]q[/b] to quit")."""
        more = {} if timeout is None else {"timeout": timeout}
        self.notify(printable(message, lines=True), title=printable(title), severity=severity,
                    markup=False, **more)

    def on_unmount(self) -> None:
        gc.unfreeze()

    def get_default_screen(self) -> MainScreen:
        return MainScreen(self._doc, self._path, clock=self._clock,
                          cursor_blink=self._cursor_blink)

    def get_system_commands(self, screen: Screen) -> Iterable[SystemCommand]:
        for command in super().get_system_commands(screen):
            if command.title != "Quit":  # ours asks about unsaved edits
                yield command
        if isinstance(screen, MainScreen):
            yield from main_commands(screen)

    @property
    def main(self) -> MainScreen:
        """The main screen (whatever dialog is on top of it)."""
        return next(s for s in self.screen_stack if isinstance(s, MainScreen))

    def action_quit_checked(self) -> None:
        self.main.action_quit()

    def run_test(self, **kwargs: Any):
        """As App.run_test; the terminal size defaults to ``size_hint`` when one was given."""
        if self.size_hint is not None:
            kwargs.setdefault("size", self.size_hint)
        return super().run_test(**kwargs)


def make_app(doc: MapDocument, path: str | None = None, *,
             size_hint: tuple[int, int] | None = None,
             clock: Callable[[], float] | None = None, theme: str | None = None,
             cursor_blink: bool = True) -> BgtuiApp:
    """The app on ``doc`` (read from ``path``, if it came from a file).

    ``size_hint`` is the terminal size used when run headless (tests, screenshots); ``clock``
    replaces ``time.monotonic`` for the elapsed times shown, so snapshots can freeze it;
    ``theme`` None is the one remembered from the last session (or textual-dark).
    """
    return BgtuiApp(doc, path, size_hint=size_hint, clock=clock or time.monotonic,
                    theme=theme, cursor_blink=cursor_blink)
