"""Open, save, new map, quit and export: the main screen's file actions.

A mixin of :class:`~bgtui.tui.screens.main.MainScreen`, kept apart so the screen's own module
reads as layout, editing and planning. It relies on the screen's ``editor``, ``result``,
``status``, ``_cursor_blink`` and ``_replace_document``. Every failure (a map that
does not load, a file that cannot be written) is a notification; nothing the user made is lost.

* A map is read off the event loop, in a daemon thread (:mod:`bgtui.tui.threads`), so a file
  that takes long, or forever (a FIFO nobody writes to), never freezes the screen: keys, ctrl+q
  and escape (stop waiting) keep working. If the map was edited while it loaded, the unsaved
  edits question is asked again before it is replaced.
* What the reader noted about the file (``MapDocument.warnings``: a MovingAI header that counts
  fewer rows than the file has, say) is shown as a warning, and so is a start or goal that the
  file puts on a wall, which is left off (:func:`~bgtui.tui.editor.placeable`); the walls stay
  as the file says.
* The bundled maps (the map ``bgtui`` opens with no argument) are not the user's files: saves and
  exports default to the current folder instead of theirs, and a save onto one is refused, so
  nothing is written into the installed package. A bundled map opens with a query ready: its
  bottom-left cell to its top-right one (on the paper's map, Fig. 3(a): cell 0 to cell 255).
* A start and goal on a map whose file cannot hold them (``.map``, ROS ``.yaml``) are a query,
  not an edit: the app remembers them for that file (:mod:`bgtui.tui.userstate`) and puts them
  back when it is opened again, so they are never lost and never a reason to ask about saving.
* Open is a dialog (:mod:`bgtui.tui.screens.open_dialog`): the unsaved-edits question comes
  once the chosen map has loaded, and a map that fails keeps the dialog open with the error.
* An export is of a plan for the walls it was planned on: once they are edited, ``e`` and
  ``v`` refuse (a warning) until the map is planned again or the edits are undone, since the
  export's ``feasible`` certifies the curve against those walls (a moved start or goal is no
  reason: the export carries its own).
* Saves and exports are prompts that stay open with the error when a write fails. Neither
  replaces a file without asking: a target that exists (other than the map's own file, for a
  save) is written only after a second enter on the same name (:class:`Overwrite`), and an
  export onto one of the open map's files (the map, a ROS map's YAML or image) is refused, as
  a batch refuses an output that is one of its inputs. So is a save, the map's own file aside,
  and that too under a name of another format (a link ``x.json`` to the open ``x.map`` would
  have turned the map into JSON). A save to ``.map`` says what the format drops (a cell size
  and origin), and one with a heading field that is not a number says so instead of writing
  the last heading that was one.
* When the unsaved-edits question's save writes the very file being opened, that file is read
  again: the copy read before the save is no longer what it holds.
"""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path as FsPath
from typing import TYPE_CHECKING, Callable

import numpy as np
from textual import work

from bgtui.core.model.grid import Grid, MapError
from bgtui.io.atomic import atomic_write_all, target_kind
from bgtui.io.bundled import maps_dir
from bgtui.io.maps import MapDocument, load_document, save_document
from bgtui.io.outputs import Checker, Output, OutputError
from bgtui.tui.editor import placeable
from bgtui.tui.planning import failure_text
from bgtui.tui.threads import in_daemon_thread
from bgtui.tui.screens.dialogs import MAX_SIDE, NewMapDialog, PromptDialog, UnsavedDialog
from bgtui.tui.screens.open_dialog import OpenDialog
from bgtui.tui.userstate import Queries

if TYPE_CHECKING:
    from textual.worker import Worker

    from bgtui.core.model.result import PlanResult

NOTE_SECONDS = 15  # warnings about the file just opened stay up this long


def as_opened(doc: MapDocument) -> tuple[MapDocument, list[str]]:
    """The document as the editor takes it from a file, and the notes the user should read:
    the reader's warnings, then any start or goal left off (see placeable)."""
    doc, left_off = placeable(doc)
    return doc, [*doc.warnings, *left_off]


def same_file(a: str | os.PathLike[str], b: str | os.PathLike[str]) -> bool:
    """Whether two paths name one file (a link, a hard link, another spelling)."""
    try:
        return os.path.samefile(a, b)
    except OSError:               # one of them does not exist (yet)
        return os.path.realpath(a) == os.path.realpath(b)


def _plain(value: float) -> str:
    """A number as the shortest text that reads back as it, never in exponent form (an
    origin of 4649776 showed as 4.64978e+06)."""
    return np.format_float_positional(value + 0.0, trim="-")   # (+ 0.0: no "-0")


def frame_dropped(grid: Grid) -> str:
    """What a ``.map`` of ``grid`` loses ('' if nothing): it has no cell size or origin, so it
    reopens with the default cell size from (0, 0)."""
    plain = Grid.empty(1, 1)
    if (grid.cell_size, tuple(grid.origin)) == (plain.cell_size, tuple(plain.origin)):
        return ""
    ox, oy = grid.origin
    return (f"a .map keeps no cell size or origin: reopened, its cells are "
            f"{_plain(plain.cell_size)} wide from (0, 0), not {_plain(grid.cell_size)} from "
            f"({_plain(ox)}, {_plain(oy)}); "
            f".json keeps them")


def is_bundled(path: str | os.PathLike[str]) -> bool:
    """Whether ``path`` is one of the maps that come with bgtui."""
    try:
        return FsPath(path).resolve().parent == maps_dir().resolve()
    except (OSError, RuntimeError):
        return False


class Overwrite:
    """One prompt's guard against replacing files: :meth:`check` returns None when the targets
    may be written, else the line the prompt shows. ``protected`` files are refused outright;
    existing files (a device such as /dev/null aside) need the same names entered twice."""

    def __init__(self, protected: list[tuple[str, str]]) -> None:
        self._protected = protected
        self._confirmed: tuple[str, ...] | None = None

    def check(self, targets: list[str], role: str) -> str | None:
        checker = Checker(self._protected)
        for target in targets:   # (a folder or a FIFO is refused now, not after "replace it?")
            try:
                checker.file(Output(FsPath(target), role))
            except OutputError as exc:
                return str(exc)
        existing = [t for t in targets if target_kind(t) not in ("new", "device")]
        key = tuple(os.path.realpath(t) for t in targets)
        if not existing or self._confirmed == key:
            return None
        self._confirmed = key
        more = f" (and {len(existing) - 1} more)" if len(existing) > 1 else ""
        return f"{existing[0]}{more} exists: enter again to replace it, or change the name"


class FileActions:
    """Actions o, w, n, q, e and v (see the module docstring)."""

    _open_worker: "Worker | None" = None
    _opening = ""  # the path being opened, while _open_worker runs
    _open_dialog: OpenDialog | None = None
    _saved_to: str | None = None  # the last save's path, while the unsaved question is open
    _status_before_open = ""  # the status line when the Open dialog began reading a map
    queries: Queries

    def _guard_unsaved(self, action: str, proceed: Callable[[], None],
                       otherwise: Callable[[], None] | None = None) -> None:
        """Run ``proceed`` now, or after asking when there are unsaved edits; ``otherwise``
        if the question (or the save it led to) was cancelled."""
        if not self.editor.dirty:
            proceed()
            return
        name = FsPath(self.editor.path).name if self.editor.path else "This map"

        def chosen(choice: str | None) -> None:
            if choice == "discard":
                proceed()
            elif choice == "save":
                self._ask_save(then=proceed, otherwise=otherwise)
            elif otherwise is not None:
                otherwise()

        self.app.push_screen(UnsavedDialog(name, action), chosen)

    # -- the query of a file that cannot hold one ------------------------------------------------
    def with_query(self, doc: MapDocument, path: str | None) -> tuple[MapDocument, str]:
        """``doc`` with the start and goal it opens with, and a line saying where they came
        from ('' if from the file itself or nowhere): remembered for this file, or a bundled
        map's corners."""
        if path is None or doc.start is not None or doc.goal is not None \
                or FsPath(path).suffix.lower() == ".json":
            return doc, ""
        g = doc.grid
        recalled = self.queries.recall(path, (g.width, g.height))
        if recalled is not None:
            placed, _ = placeable(dataclasses.replace(
                doc, start=recalled.start, goal=recalled.goal,
                start_heading=recalled.start_heading, goal_heading=recalled.goal_heading))
            if placed.start is not None or placed.goal is not None:
                return placed, "start and goal as you last set them on this map"
        if is_bundled(path):
            corners = dataclasses.replace(doc, start=(0, 0), goal=(g.width - 1, g.height - 1))
            placed, notes = placeable(corners)
            if not notes:
                what = " (Fig. 3(a))" if FsPath(path).name == "paper_fig2.map" else ""
                return placed, f"0 -> {g.number(g.width - 1, g.height - 1)}{what}"
        return doc, ""

    def remember_query(self) -> None:
        """Keep the start and goal (and headings) for the map's file, when the file cannot
        hold them."""
        editor = self.editor
        if editor.path is None or editor.keeps_query:
            return
        doc = editor.doc
        note = self.queries.remember(editor.path, (doc.grid.width, doc.grid.height),
                                     doc.start, doc.goal, doc.start_heading, doc.goal_heading)
        if note:
            self.app.say(note, severity="warning", title="bgtui settings")

    # -- defaults ---------------------------------------------------------------------------------
    def _own_file(self) -> FsPath | None:
        """The map's file, if saves and exports may default to it or beside it: None for a new
        map and for a bundled one (their defaults are in the current folder)."""
        path = self.editor.path
        return None if path is None or is_bundled(path) else FsPath(path)

    def _map_files(self) -> list[tuple[str, str]]:
        """The open map's files (its path, a ROS map's YAML and image), as (path, role)."""
        files = [self.editor.path] if self.editor.path else []
        files += [p for p in self.editor.doc.sources if p not in files]
        return [(p, "the open map's file") for p in files]

    def _default_save_path(self) -> str:
        own = self._own_file()
        if own is not None and own.suffix.lower() in (".json", ".map"):
            return str(own)
        return str(self._beside_map(".json"))

    def _beside_map(self, suffix: str) -> FsPath:
        """``<mapstem><suffix>`` in the map's folder (the current folder for a new or a bundled
        map)."""
        path, own = self.editor.path, self._own_file()
        folder = own.parent if own is not None else FsPath(".")
        stem = FsPath(path).stem if path else (self.editor.grid.name or "map")
        return folder / f"{stem}{suffix}"

    def _prompt(self, title: str, value: str, act: Callable[[str], str | None],
                then: Callable[[], None] | None = None, hint: str = "",
                otherwise: Callable[[], None] | None = None) -> None:
        """Ask for a path; ``act`` returns None when done, or an error shown in the prompt;
        then ``then``, or ``otherwise`` if it was cancelled."""
        def closed(text: str | None) -> None:
            if text and then is not None:
                then()
            elif not text and otherwise is not None:
                otherwise()

        self.app.push_screen(PromptDialog(title, value, hint, cursor_blink=self._cursor_blink,
                                          act=act), closed)

    # -- save -------------------------------------------------------------------------------------
    def action_save(self) -> None:
        self._ask_save()

    def _ask_save(self, then: Callable[[], None] | None = None,
                  otherwise: Callable[[], None] | None = None) -> None:
        # the open map's files are refused (a link to its ROS image, say), its own file aside;
        # any other existing file is replaced only after a second enter
        guard = Overwrite(self._map_files())
        own = self.editor.path

        def save(path: str) -> str | None:
            if is_bundled(path):
                return (f"{FsPath(path).name} is one of bgtui's bundled maps: save yours "
                        f"under another name or folder")
            # the map's own file by name or through a symbolic link (a hard link under
            # another name is another file to the user: the guard below refuses it)
            if own is not None and os.path.realpath(path) == os.path.realpath(own):
                if FsPath(path).suffix.lower() != FsPath(own).suffix.lower():
                    # a link named .json to the open .map: the save would change its format
                    return (f"{path} is the open map's file {own} under another name: saving "
                            f"it as {FsPath(path).suffix or 'no extension'} would replace the "
                            f"map with another format; save as {FsPath(own).name}, or under a "
                            f"new name")
            else:
                refused = guard.check([path], "the save")      # another file: ask first
                if refused:
                    return refused
            unread = self.params.unreadable_headings()
            if unread:
                return f"{unread}: fix it or clear it before saving"
            doc = self.editor.doc
            try:      # (in the units it is shown in: a ROS map's JSON reopens in metres)
                save_document(dataclasses.replace(doc, units=self.units.saved), path)
            except MapError as exc:
                return str(exc)
            self._saved_to = path
            self.editor.mark_saved(path)
            self._update_title()
            kept = ""
            if not self.editor.keeps_query and (doc.start or doc.goal):
                self.remember_query()
                kept = (" (the walls: a .map holds no start or goal, so bgtui keeps them for "
                        "this file; .json keeps them in the file)")
            dropped = frame_dropped(doc.grid) if FsPath(path).suffix.lower() == ".map" else ""
            if dropped:
                self.app.say(f"{path}: {dropped}", severity="warning", timeout=NOTE_SECONDS)
            self.app.say(f"saved {path}{kept}")
            return None

        self._prompt("Save the map as (.json keeps start and goal, .map the walls)",
                     self._default_save_path(), save, then, otherwise=otherwise)

    # -- open -------------------------------------------------------------------------------------
    def action_open(self) -> None:
        own = self._own_file()
        folder = own.parent if own is not None else FsPath.cwd()
        start = str(folder) + os.sep if own is not None else ""
        self._open_dialog = OpenDialog(start, folder, self.open_map, self.cancel_open,
                                       cursor_blink=self._cursor_blink)
        self.app.push_screen(self._open_dialog)

    def _dialog(self) -> OpenDialog | None:
        """The Open dialog, if it is the screen on top."""
        dialog = self._open_dialog
        return dialog if dialog is not None and self.app.screen is dialog else None

    def open_map(self, path: str) -> None:
        """Read ``path`` off the event loop; the map is replaced once it has loaded (after the
        unsaved-edits question, if there are any)."""
        if not self.status.run_text.startswith(("opening ", "not opened: ")):
            self._status_before_open = self.status.run_text
        self._opening = path
        self.status.set_run(f"opening {path} ... (escape stops waiting)")
        self._open_worker = self._load(path)

    @work(exclusive=True, group="open", exit_on_error=False)
    async def _load(self, path: str) -> None:
        try:
            doc = await in_daemon_thread(load_document, path)
        except MapError as exc:
            self.open_failed(str(exc))
            return
        except Exception as exc:  # MemoryError, or anything else a reader did not foresee
            self.open_failed(failure_text(exc, f"{path}: cannot read it"))
            return
        self._open_worker = None
        dialog = self._dialog()
        if dialog is not None:
            dialog.dismiss(None)
        self._open_dialog = None
        name = FsPath(path).name
        self.status.set_run(f"{name} read")
        self._saved_to = None

        def kept() -> None:       # the question cancelled: the edited map stays, and says so
            self.status.set_run(f"{name} not opened: the unsaved edits are kept")

        self._guard_unsaved(f"open {name}", lambda: self._open_read(doc, path), kept)

    def _open_read(self, doc: MapDocument, path: str) -> None:
        """Open the map as read, unless the unsaved-edits question's save wrote that very file
        meanwhile: then it is read again, since what was read is no longer what it holds."""
        saved, self._saved_to = self._saved_to, None
        if saved is not None and same_file(saved, path):
            self.open_map(path)
            return
        self._opened(doc, path)

    def _opened(self, doc: MapDocument, path: str) -> None:
        doc, notes = as_opened(doc)
        doc, source = self.with_query(doc, path)
        self._replace_document(doc, path, source)
        self.app.say(f"opened {path}", timeout=4)
        self.say_notes(notes, path)

    def say_notes(self, notes: list[str], path: str | None) -> None:
        """Warn about what opening the map's file noted (see as_opened)."""
        if notes:
            name = FsPath(path).name if path else "the map"
            self.app.say("\n".join(notes), severity="warning", title=f"{name}: check the map",
                        timeout=NOTE_SECONDS)

    def open_failed(self, message: str) -> None:
        self._open_worker = None
        self.status.set_run(f"not opened: {message}")
        dialog = self._dialog()
        if dialog is not None:
            dialog.show_error(message)
        else:
            self.app.say(message, severity="error", title="cannot open the map")

    def cancel_open(self) -> bool:
        """Stop waiting for a map being opened; False if none is."""
        worker, self._open_worker = self._open_worker, None
        if worker is None or worker.is_finished:
            if self.status.run_text.startswith("not opened: "):
                # the Open dialog closed on its error: the status says what it said before
                self.status.set_run(self._status_before_open)
            return False
        worker.cancel()
        self.status.set_run(f"stopped waiting for {self._opening}; the map is unchanged")
        return True

    # -- new, quit --------------------------------------------------------------------------------
    def action_new(self) -> None:
        self._guard_unsaved("start a new map", self._ask_new)

    def _ask_new(self) -> None:
        g = self.editor.grid

        def create(size: tuple[int, int] | None) -> None:
            if size is None:
                return
            self.cancel_open()  # the new map is the user's latest word
            self._replace_document(MapDocument(Grid.empty(*size, cell_size=g.cell_size)), None)
            self.app.say(f"new {size[0]}x{size[1]} map", timeout=3)

        # (a map opened wider than a new one may be offers the largest: its own size was
        # refused at enter, a review)
        self.app.push_screen(NewMapDialog(min(g.width, MAX_SIDE), min(g.height, MAX_SIDE),
                                          cursor_blink=self._cursor_blink), create)

    def action_quit(self) -> None:
        self._guard_unsaved("quit", self._quit)

    def _quit(self) -> None:
        # a run is dropped first: left to finish, its thread went on to certify its best, and
        # the process waited for it with the terminal blank (8-35 s on a 5000 x 5000 map)
        self._supersede_run(restore=False)
        self.app.exit()

    # -- export -----------------------------------------------------------------------------------
    def _export_refused(self) -> bool:
        """Whether an export may not begin -- no plan yet, or walls edited since -- said in a
        warning (:meth:`_to_export`'s reasons; the prompt asks them again at enter)."""
        result, why = self._to_export()
        if result is None:
            self.app.say(why, severity="warning",
                         title="cannot export" if self.result is not None else "")
        return result is None

    def _which(self, result: "PlanResult") -> str:
        """The run an export wrote, in a few words: cells, planner, seed and length."""
        grid, problem = result.problem.grid, result.problem
        return (f"the plan {grid.number(*problem.start)} -> {grid.number(*problem.goal)} "
                f"({result.config.algorithm}, seed {result.config.seed}), "
                f"length {self.units.of_length(result.length)}")

    def _to_export(self) -> "tuple[PlanResult | None, str]":
        """The result an export prompt writes when enter is pressed -- the last finished run's
        then, which is the one on screen: a run that finished while the prompt was open is
        that one (a review found the run before it written, the screen showing the new one)
        -- or why there is none to write."""
        if self.result is None:
            return None, "nothing to export yet: plan first (r)"
        changed = self._walls_changed()
        return (None, changed) if changed else (self.result, "")

    def _export_title(self, what: str) -> str:
        """The export prompt's title; during a run it says which result goes (the map shows
        the running one's best, and nothing said it was not the one exported)."""
        if self._ticket is None:
            if self.result is not None and self._stale_reason():
                # the plan of another query than the map's now: say which (a review found it
                # exported without a word, where an edit of the walls is refused)
                return f"Export {what}: {self._which(self.result)} ({self._stale_reason()})"
            return f"Export {what}"
        # (enter writes the last run finished then: one that finishes while this is open)
        return f"Export the last finished run's {what} when enter is pressed, not a running one's"

    def _walls_changed(self) -> str:
        """'' when the result was planned on the map as it is now (walls, cell size, origin;
        the start and goal are the export's own), else why it may not be exported: an
        export's ``feasible`` is a certificate for the walls it was planned on."""
        planned, now = self.result.problem.grid, self.editor.grid
        if dataclasses.replace(planned, name=now.name) == now:
            return ""
        return ("the map was edited since this plan, and its certificate is for the map "
                "before: plan again (r), or undo (u) or redo (U) the edits back to the walls "
                "it was planned on, to export it")

    def action_export(self) -> None:
        if self._export_refused():
            return

        guard = Overwrite(self._map_files())

        def write(path: str) -> str | None:
            from bgtui.io import export

            result, why = self._to_export()
            if result is None:
                return why
            refused = guard.check([path], "the export")
            if refused:
                return refused
            try:
                export.write(result, path, self.units.saved)
            except OSError as exc:
                return f"{path}: cannot write: {exc.strerror or exc}"
            self.app.say(f"exported {path}: {self._which(result)}")
            return None

        self._prompt(self._export_title("path as JSON"), str(self._beside_map(".path.json")),
                     write)

    def action_export_svg(self) -> None:
        if self._export_refused():
            return

        guard = Overwrite(self._map_files())

        def write(path: str) -> str | None:
            from bgtui.io import svg

            result, why = self._to_export()
            if result is None:
                return why
            base = path[:-4] if path.lower().endswith(".svg") else path
            files = [(path, svg.plan_svg), (f"{base}.convergence.svg", svg.convergence_svg),
                     (f"{base}.curvature.svg", svg.curvature_svg)]
            refused = guard.check([t for t, _ in files], "the SVG export")
            if refused:
                return refused
            try:           # all three or none (one failing left the others written)
                atomic_write_all([(t, make(result).encode("utf-8")) for t, make in files])
            except OSError as exc:
                where = f"{exc.filename}: " if exc.filename else ""
                return (f"cannot write the SVG export: {where}{exc.strerror or exc}; nothing "
                        f"was written")
            self.app.say("exported " + ", ".join(t for t, _ in files) + f": {self._which(result)}")
            return None

        self._prompt(self._export_title("SVG pictures (map + path; convergence and curvature "
                                        "beside it)"), str(self._beside_map(".path.svg")), write)
