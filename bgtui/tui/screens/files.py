"""Open, save, new map, quit and export: the main screen's file actions.

A mixin of :class:`~bgtui.tui.screens.main.MainScreen`, kept apart so the screen's own module
reads as layout, editing and planning. It relies on the screen's ``editor``, ``result``,
``_stale``, ``_cursor_blink`` and ``_replace_document``. Every failure (a map that does not load,
a file that cannot be written) is a notification; nothing the user made is lost.
"""

from __future__ import annotations

import os
from pathlib import Path as FsPath
from typing import TYPE_CHECKING, Callable

from bgtui.core.model.grid import Grid, MapError
from bgtui.io.maps import MapDocument, load_document, save_document
from bgtui.tui.screens.dialogs import NewMapDialog, PromptDialog, UnsavedDialog

if TYPE_CHECKING:
    from bgtui.core.model.result import PlanResult


class FileActions:
    """Actions o, w, n, q, e and v (see the module docstring)."""

    def _guard_unsaved(self, action: str, proceed: Callable[[], None]) -> None:
        """Run ``proceed`` now, or after asking when there are unsaved edits."""
        if not self.editor.dirty:
            proceed()
            return
        name = FsPath(self.editor.path).name if self.editor.path else "This map"

        def chosen(choice: str | None) -> None:
            if choice == "discard":
                proceed()
            elif choice == "save":
                self._ask_save(then=proceed)

        self.app.push_screen(UnsavedDialog(name, action), chosen)

    def _default_save_path(self) -> str:
        path = self.editor.path
        if path and FsPath(path).suffix.lower() in (".json", ".map"):
            return path
        return str(self._beside_map(".json"))

    def _beside_map(self, suffix: str) -> FsPath:
        """``<mapstem><suffix>`` in the map's folder (the working folder for a new map)."""
        path = self.editor.path
        folder = FsPath(path).parent if path else FsPath(".")
        stem = FsPath(path).stem if path else (self.editor.grid.name or "map")
        return folder / f"{stem}{suffix}"

    def _prompt(self, title: str, value: str, done: Callable[[str], None], hint: str = "") -> None:
        def submitted(text: str | None) -> None:
            if text:
                done(os.path.expanduser(text))

        self.app.push_screen(PromptDialog(title, value, hint, cursor_blink=self._cursor_blink),
                             submitted)

    def action_save(self) -> None:
        self._ask_save()

    def _ask_save(self, then: Callable[[], None] | None = None) -> None:
        def save(path: str) -> None:
            try:
                save_document(self.editor.doc, path)
            except MapError as exc:
                self.notify(str(exc), severity="error", title="not saved")
                return
            self.editor.mark_saved(path)
            self._update_title()
            lost = ""
            doc = self.editor.doc
            if FsPath(path).suffix.lower() == ".map" and (doc.start or doc.goal):
                lost = " (a .map keeps no start or goal: use .json for those)"
            self.notify(f"saved {path}{lost}")
            if then is not None:
                then()

        self._prompt("Save the map as (.json or .map)", self._default_save_path(), save)

    def action_open(self) -> None:
        self._guard_unsaved("open another map", self._ask_open)

    def _ask_open(self) -> None:
        def open_(path: str) -> None:
            try:
                doc = load_document(path)
            except MapError as exc:
                self.notify(str(exc), severity="error", title="cannot open the map")
                return
            self._replace_document(doc, path)
            self.notify(f"opened {path}")

        folder = str(FsPath(self.editor.path).parent) + os.sep if self.editor.path else ""
        self._prompt("Open a map (.map, .json, .yaml)", folder, open_)

    def action_new(self) -> None:
        self._guard_unsaved("start a new map", self._ask_new)

    def _ask_new(self) -> None:
        g = self.editor.grid

        def create(size: tuple[int, int] | None) -> None:
            if size is None:
                return
            self._replace_document(MapDocument(Grid.empty(*size, cell_size=g.cell_size)), None)
            self.notify(f"new {size[0]}x{size[1]} map")

        self.app.push_screen(NewMapDialog(g.width, g.height, cursor_blink=self._cursor_blink),
                             create)

    def action_quit(self) -> None:
        self._guard_unsaved("quit", self.app.exit)

    # -- export ---------------------------------------------------------------------------------
    def _need_result(self) -> "PlanResult | None":
        if self.result is None:
            self.notify("nothing to export yet: plan first (r)", severity="warning")
        return self.result

    def action_export(self) -> None:
        result = self._need_result()
        if result is None:
            return

        def write(path: str) -> None:
            from bgtui.io import export

            try:
                export.write(result, path)
            except OSError as exc:
                self.notify(f"{path}: cannot write: {exc.strerror or exc}", severity="error",
                            title="not exported")
                return
            note = " (for the map before your last edits)" if self._stale else ""
            self.notify(f"exported {path}{note}")

        self._prompt("Export the path as JSON", str(self._beside_map(".path.json")), write)

    def action_export_svg(self) -> None:
        result = self._need_result()
        if result is None:
            return

        def write(path: str) -> None:
            try:
                from bgtui.io import svg
            except ImportError:
                self.notify("SVG export is not available in this build", severity="error")
                return
            base = path[:-4] if path.lower().endswith(".svg") else path
            base = base[:-5] if base.endswith(".path") else base
            files = [(path, svg.plan_svg), (f"{base}.convergence.svg", svg.convergence_svg),
                     (f"{base}.curvature.svg", svg.curvature_svg)]
            try:
                for target, make in files:
                    svg.write_svg(make(result), target)
            except OSError as exc:
                self.notify(f"{target}: cannot write: {exc.strerror or exc}", severity="error",
                            title="not exported")
                return
            self.notify("exported " + ", ".join(t for t, _ in files))

        self._prompt("Export SVG pictures (map + path; convergence and curvature beside it)",
                     str(self._beside_map(".path.svg")), write)
