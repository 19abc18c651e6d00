"""The bgtui terminal app: a thin App; the main screen holds the behaviour.

``bgtui [MAP]`` calls :func:`make_app`; the tests and the screenshot script use the same
factory, pinning what varies (terminal size, theme, clock, cursor blink).
"""

from __future__ import annotations

import gc
import time
from typing import Any, Callable

from textual.app import App
from textual.binding import Binding

from bgtui.io.maps import MapDocument
from bgtui.tui.screens.main import MainScreen

DEFAULT_THEME = "textual-dark"


class BgtuiApp(App[None]):
    """Edit a grid map, plan a smooth path with the GA live, look at it, export it."""

    CSS_PATH = "app.tcss"
    TITLE = "bgtui"
    ENABLE_COMMAND_PALETTE = False
    BINDINGS = [
        # Textual's own ctrl+q quits at once; ours asks first when there are unsaved edits.
        Binding("ctrl+q", "quit_checked", "Quit", show=False, priority=True),
    ]

    def __init__(self, doc: MapDocument, path: str | None = None, *,
                 size_hint: tuple[int, int] | None = None,
                 clock: Callable[[], float] = time.monotonic,
                 theme: str = DEFAULT_THEME, cursor_blink: bool = True) -> None:
        super().__init__()
        self._doc = doc
        self._path = path
        self.size_hint = size_hint
        self._clock = clock
        self._cursor_blink = cursor_blink
        self.theme = theme

    def on_mount(self) -> None:
        # Everything built so far lives as long as the app: keep it out of the cyclic garbage
        # collector's full passes, which otherwise stall a frame for ~100 ms now and then.
        self.call_after_refresh(gc.freeze)

    def on_unmount(self) -> None:
        gc.unfreeze()

    def get_default_screen(self) -> MainScreen:
        return MainScreen(self._doc, self._path, clock=self._clock,
                          cursor_blink=self._cursor_blink)

    @property
    def main(self) -> MainScreen:
        """The main screen (whatever dialog is on top of it)."""
        return next(s for s in self.screen_stack if isinstance(s, MainScreen))

    def action_quit_checked(self) -> None:
        if isinstance(self.screen, MainScreen):
            self.screen.action_quit()
        else:
            self.main.action_quit()

    def run_test(self, **kwargs: Any):
        """As App.run_test; the terminal size defaults to ``size_hint`` when one was given."""
        if self.size_hint is not None:
            kwargs.setdefault("size", self.size_hint)
        return super().run_test(**kwargs)


def make_app(doc: MapDocument, path: str | None = None, *,
             size_hint: tuple[int, int] | None = None,
             clock: Callable[[], float] | None = None, theme: str = DEFAULT_THEME,
             cursor_blink: bool = True) -> BgtuiApp:
    """The app on ``doc`` (read from ``path``, if it came from a file).

    ``size_hint`` is the terminal size used when run headless (tests, screenshots); ``clock``
    replaces ``time.monotonic`` for the elapsed times shown, so snapshots can freeze it.
    """
    return BgtuiApp(doc, path, size_hint=size_hint, clock=clock or time.monotonic,
                    theme=theme, cursor_blink=cursor_blink)
