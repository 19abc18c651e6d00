"""Editing the map from the main screen: keys and strokes to the editor -- a mixin of MainScreen.

Every real change supersedes a running plan, repaints only what changed and marks the last
result stale; a refused edit (painting on the start, say) is only a warning and a running plan
goes on. A change of the query on a file that cannot hold one is remembered for the file
(:meth:`FileActions.remember_query`). A notice about an edit goes away when it is undone.

It relies on the screen's ``editor``, ``grid_view``, ``result``, ``result_panel``, ``units``,
``_supersede_run``, ``_update_title`` and ``_show_cursor``.
"""

from __future__ import annotations

from contextlib import suppress

from textual.notifications import Notification, Notify

from bgtui.printable import printable
from bgtui.tui.editor import EditRefused
from bgtui.tui.widgets.grid_view import GridView


class EditActions:
    _stroke_value = True
    _stroke_refused = False
    _undoable: list[Notification]

    # -- notices ----------------------------------------------------------------------------
    def notify_undoable(self, message: str) -> None:
        """A notice about an edit; it goes away if the edit is undone."""
        note = Notification(printable(message, lines=True), "", "information", 4.0,
                            markup=False)
        self._undoable.append(note)
        self.app.post_message(Notify(note))

    def _withdraw_undoable(self) -> None:
        for note in self._undoable:
            with suppress(KeyError):
                self.app._unnotify(note)  # Textual 8.2.8: the one way to take a toast back
        self._undoable.clear()

    # -- editing --------------------------------------------------------------------------------
    def _edited(self) -> None:
        """After a real change to the map: supersede a run, repaint, mark the result stale.

        A refused edit (painting on the start, say) changes nothing and never comes here: it
        is only a warning, and a running plan goes on."""
        self._supersede_run()
        doc = self.editor.doc
        query_before = (self.grid_view._start, self.grid_view._goal)
        self.grid_view.set_document(doc, self.editor.last_flipped)
        if (doc.start, doc.goal) != query_before:
            self._sync_headings()          # a heading typed before its end was placed
            self.remember_query()
            if self.status.run_text.startswith(("ready:", "not planned")):   # r needs more or less
                self.status.set_run(self._ready_text())
        self._update_title()
        self._show_cursor()
        self._restale()            # (an undo back to the planned map makes it fresh again)

    def _refused(self, reason: str) -> None:
        self.app.say(reason, severity="warning", timeout=4)

    def action_toggle(self) -> None:
        changed, refused = self.editor.toggle(self.grid_view.cursor)
        if changed:
            self._edited()
        if refused:
            self._refused(refused)

    def on_grid_view_stroke_started(self, message: GridView.StrokeStarted) -> None:
        self._stroke_value = not self.editor.is_occupied(message.cell)
        self._stroke_refused = False
        self.editor.begin_stroke()
        self._paint([message.cell])

    def on_grid_view_stroke_moved(self, message: GridView.StrokeMoved) -> None:
        if self.editor.in_stroke:
            self._paint(list(message.cells))

    def on_grid_view_stroke_ended(self, message: GridView.StrokeEnded) -> None:
        self.editor.end_stroke()
        self._update_title()

    def _paint(self, cells) -> None:
        changed, refused = self.editor.paint(cells, self._stroke_value)
        if changed:
            self._edited()
        if refused and not self._stroke_refused:
            self._stroke_refused = True  # say it once per stroke
            self._refused(refused)

    def _set_end(self, which: str) -> None:
        try:
            changed = getattr(self.editor, f"set_{which}")(self.grid_view.cursor)
        except EditRefused as exc:
            self.app.say(str(exc), severity="warning", title=f"cannot put the {which} here",
                        timeout=4)
            return
        if changed:
            self._edited()

    def action_set_start(self) -> None:
        self._set_end("start")

    def action_set_goal(self) -> None:
        self._set_end("goal")

    def action_undo(self) -> None:
        if self.editor.undo():
            self._withdraw_undoable()
            self._edited()
        else:
            self.app.say("nothing to undo", timeout=2)

    def action_redo(self) -> None:
        if self.editor.redo():
            self._edited()
        else:
            self.app.say("nothing to redo", timeout=2)

    def action_clear(self) -> None:
        if self.editor.clear():
            self._edited()
            self.notify_undoable("every obstacle cleared (u undoes it)")
