"""Modal dialogs: unsaved edits, a file name, a new map's size."""

from __future__ import annotations

import os
from typing import Callable

from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Horizontal, Vertical
from textual.screen import ModalScreen
from textual.widgets import Button, Input, Label, Static

from bgtui.io.values import quoted
from bgtui.printable import printable
from bgtui.tui.widgets.safe_input import SafeInput

#: a new map's side, at most: real maps are 256 to 2,000 cells a side, and the app opens
#: 5000 x 5000 (benchmarks/tui_latency.py); 1024 refused a new map the size of the nav2
#: warehouse it had just opened (a review)
MAX_SIDE = 4096


class UnsavedDialog(ModalScreen[str]):
    """Unsaved edits: dismisses with "save", "discard" or "cancel"."""

    BINDINGS = [
        Binding("escape,c", "choose('cancel')", "Cancel"),
        Binding("s", "choose('save')", "Save"),
        Binding("d", "choose('discard')", "Discard"),
    ]

    def __init__(self, what: str, action: str) -> None:
        super().__init__()
        self._what = what
        self._action = action

    def compose(self) -> ComposeResult:
        with Vertical(classes="dialog"):
            yield Static(f"{printable(self._what)} has unsaved edits.", classes="dialog-title",
                         markup=False)
            yield Static(f"Save them before you {printable(self._action)}? Discard loses them.",
                         markup=False)
            with Horizontal(classes="dialog-buttons"):
                yield Button("Save (s)", id="save", variant="primary", compact=True)
                yield Button("Discard (d)", id="discard", variant="error", compact=True)
                yield Button("Cancel (esc)", id="cancel", compact=True)

    def on_button_pressed(self, event: Button.Pressed) -> None:
        event.stop()
        self.dismiss(event.button.id or "cancel")

    def action_choose(self, choice: str) -> None:
        self.dismiss(choice)


class PromptDialog(ModalScreen[str | None]):
    """Ask for one line of text (a file name); dismisses with it, or None if cancelled.

    With ``act``, the text is handed to it on enter: it returns None when done (the dialog
    closes) or a one-line error, shown in the dialog, which stays open to try again.
    """

    BINDINGS = [Binding("escape", "cancel", "Cancel")]

    def __init__(self, title: str, value: str = "", hint: str = "",
                 cursor_blink: bool = True,
                 act: Callable[[str], str | None] | None = None) -> None:
        super().__init__()
        self._title = title
        self._value = value
        self._hint = hint
        self._cursor_blink = cursor_blink
        self._act = act

    def compose(self) -> ComposeResult:
        with Vertical(classes="dialog"):
            yield Static(printable(self._title), classes="dialog-title", markup=False)
            inp = SafeInput(self._value, id="prompt-input", compact=True, select_on_focus=False)
            inp.cursor_blink = self._cursor_blink
            yield inp
            yield Static("", id="prompt-error", classes="dialog-error", markup=False)
            yield Static(self._hint or "enter: ok   esc: cancel", classes="dialog-hint")

    def on_mount(self) -> None:
        inp = self.query_one(Input)
        inp.focus()
        inp.cursor_position = len(inp.value)

    @property
    def error(self) -> str:
        return str(self.query_one("#prompt-error", Static).render())

    def on_input_submitted(self, event: Input.Submitted) -> None:
        event.stop()
        text = os.path.expanduser(event.value.strip())
        if not text:        # (enter on an emptied field closed the dialog without a word)
            self.query_one("#prompt-error", Static).update(
                "type a file name, or press escape to cancel")
            return
        error = self._act(text) if self._act is not None else None
        if error:
            self.query_one("#prompt-error", Static).update(printable(error))
        else:
            self.dismiss(text)

    def action_cancel(self) -> None:
        self.dismiss(None)


class NewMapDialog(ModalScreen[tuple[int, int] | None]):
    """Width and height of a new, empty map."""

    BINDINGS = [Binding("escape", "cancel", "Cancel")]

    def __init__(self, width: int, height: int, cursor_blink: bool = True) -> None:
        super().__init__()
        self._initial = (width, height)
        self._cursor_blink = cursor_blink

    def compose(self) -> ComposeResult:
        with Vertical(classes="dialog"):
            yield Static("New empty map", classes="dialog-title")
            for name, value in zip(("width", "height"), self._initial):
                with Horizontal(classes="dialog-row"):
                    yield Label(f"{name} (cells)", classes="dialog-label")
                    # a text field: an integer one drops what is not a digit as it is typed
                    # (1e3 became 13), where the user should see what they typed refused
                    inp = SafeInput(str(value), id=f"new-{name}", compact=True)
                    inp.cursor_blink = self._cursor_blink
                    yield inp
            yield Static("", id="new-error", classes="dialog-error", markup=False)
            yield Static("enter: create   tab: next field   esc: cancel", classes="dialog-hint")

    def on_mount(self) -> None:
        self.query_one("#new-width", Input).focus()

    def _size_or_error(self) -> tuple[int, int] | str:
        out = []
        for name in ("width", "height"):
            text = self.query_one(f"#new-{name}", Input).value.strip()
            if not (text.isascii() and text.isdigit()):    # int() also takes 1_0 and "٣"
                return f"{name} must be a whole number, got {quoted(text)}"
            # (int() refuses more than 4,300 digits: a pasted one ended the app)
            value = int(text) if len(text.lstrip("0")) <= 9 else None
            if value is None or not 1 <= value <= MAX_SIDE:
                shown = text if len(text) <= 12 else f"{text[:12]}… ({len(text)} digits)"
                return f"{name} must be between 1 and {MAX_SIDE}, got {shown}"
            out.append(value)
        return out[0], out[1]

    def on_input_submitted(self, event: Input.Submitted) -> None:
        event.stop()
        result = self._size_or_error()
        if isinstance(result, str):
            self.query_one("#new-error", Static).update(result)
        else:
            self.dismiss(result)

    def action_cancel(self) -> None:
        self.dismiss(None)
