"""The Open dialog: a path with completion and a file browser (Textual's DirectoryTree).

Type a path (the right arrow accepts the completion shown in grey) and press enter, or pick a
file in the tree (tab moves there). The dialog stays open while the map loads; a map that cannot
be opened is an error in the dialog, so another file can be tried at once. Enter on a folder
shows that folder in the tree. Escape closes the dialog and stops waiting for a slow file.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Callable, Iterable

from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Vertical
from textual.screen import ModalScreen
from textual.suggester import Suggester
from rich.text import Text, TextType
from textual.widgets import DirectoryTree, Input, Static

from bgtui.printable import printable
from bgtui.tui.widgets.safe_input import SafeInput

MAP_SUFFIXES = (".map", ".json", ".yaml", ".yml")


class PathSuggester(Suggester):
    """Completes the last part of a path from the folder's entries (a folder gets a ``/``)."""

    def __init__(self) -> None:
        super().__init__(use_cache=False, case_sensitive=True)

    async def get_suggestion(self, value: str) -> str | None:
        if not value:
            return None
        folder, _, part = value.rpartition(os.sep)
        where = Path(os.path.expanduser(folder + os.sep if folder or value.startswith(os.sep)
                                        else "."))
        try:
            names = sorted(e.name for e in os.scandir(where) if e.name.startswith(part)
                           and not (e.name.startswith(".") and not part.startswith(".")))
        except OSError:
            return None
        for name in names:
            if name == part or printable(name) != name:   # (SafeInput would show a \ufffd)
                continue
            suffix = os.sep if (where / name).is_dir() else ""
            return value + name[len(part):] + suffix
        return None


class MapTree(DirectoryTree):
    """Folders and map files only; hidden entries left out. A name is shown as it is: not
    read as markup (``[red]a.map`` is that file, not ``a.map`` in red), cut at no newline, and
    with its control characters escaped."""

    def process_label(self, label: TextType) -> Text:
        return super().process_label(Text(printable(label)) if isinstance(label, str) else label)

    def filter_paths(self, paths: Iterable[Path]) -> Iterable[Path]:
        return [p for p in paths if not p.name.startswith(".")
                and (p.suffix.lower() in MAP_SUFFIXES or self._safe_is_dir(p))]


class OpenDialog(ModalScreen[None]):
    """``open_path(path)`` starts loading; the screen that opened this dialog then calls
    :meth:`show_error` or dismisses it. ``stop()`` is called when escape closes the dialog."""

    BINDINGS = [Binding("escape", "cancel", "Cancel")]  # its look is in app.tcss

    def __init__(self, start: str, root: str | Path, open_path: Callable[[str], None],
                 stop: Callable[[], None], cursor_blink: bool = True) -> None:
        super().__init__()
        self._start = start
        self._root = Path(root)
        self._open_path = open_path
        self._stop = stop
        self._cursor_blink = cursor_blink

    def compose(self) -> ComposeResult:
        with Vertical(classes="dialog open-dialog"):
            yield Static("Open a map (.map, .json, .yaml)", classes="dialog-title")
            inp = SafeInput(self._start, id="open-path", compact=True, select_on_focus=False,
                        suggester=PathSuggester(),
                        placeholder="a path, or pick a file below")
            inp.cursor_blink = self._cursor_blink
            yield inp
            yield MapTree(self._root, id="open-tree")
            yield Static("", id="open-error", classes="dialog-error", markup=False)
            yield Static("", id="open-state", markup=False)
            yield Static("enter: open   right arrow: complete   tab: the files   esc: cancel",
                         classes="dialog-hint")

    def on_mount(self) -> None:
        inp = self.query_one(Input)
        inp.focus()
        inp.cursor_position = len(inp.value)

    @property
    def error(self) -> str:
        return str(self.query_one("#open-error", Static).render())

    def show_error(self, message: str) -> None:
        """The map did not open: say why, and let the user try another."""
        self.query_one("#open-error", Static).update(printable(message))
        self.query_one("#open-state", Static).update("")

    def choose(self, text: str) -> None:
        path = os.path.expanduser(text.strip())
        if not path:
            return
        if os.path.isdir(path):  # a folder: browse it (the last file's error is no longer news)
            self.query_one("#open-error", Static).update("")
            tree = self.query_one(MapTree)
            tree.path = path
            inp = self.query_one(Input)
            inp.value = path.rstrip(os.sep) + os.sep
            inp.cursor_position = len(inp.value)
            return
        self.query_one("#open-error", Static).update("")
        self.query_one("#open-state", Static).update(
            f"opening {printable(path)} ... (escape stops waiting)")
        self._open_path(path)

    def on_input_submitted(self, event: Input.Submitted) -> None:
        event.stop()
        self.choose(event.value)

    def on_directory_tree_file_selected(self, event: DirectoryTree.FileSelected) -> None:
        event.stop()
        inp = self.query_one(Input)
        inp.value = str(event.path)
        self.choose(inp.value)

    def on_directory_tree_directory_selected(self,
                                             event: DirectoryTree.DirectorySelected) -> None:
        event.stop()
        inp = self.query_one(Input)
        inp.value = str(event.path).rstrip(os.sep) + os.sep
        inp.cursor_position = len(inp.value)

    def action_cancel(self) -> None:
        self._stop()
        self.dismiss(None)
