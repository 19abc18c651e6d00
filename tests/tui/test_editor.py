"""The map editor's rules: undo/redo, strokes, dirty state, start and goal on free cells."""

from __future__ import annotations

import pytest

from bgtui.core.model.grid import Grid
from bgtui.io.maps import MapDocument
from bgtui.tui.editor import EditRefused, MapEditor


def editor(w: int = 4, h: int = 3) -> MapEditor:
    return MapEditor(MapDocument(Grid.empty(w, h)), "x.json")


class TestHistory:
    def test_undo_restores_and_redo_reapplies(self):
        """Undo returns the previous map, redo the undone one."""
        ed = editor()
        ed.toggle((1, 1))
        assert ed.is_occupied((1, 1))
        assert ed.undo() and not ed.is_occupied((1, 1))
        assert ed.redo() and ed.is_occupied((1, 1))

    def test_new_edit_drops_redo(self):
        """An edit after an undo forgets what could have been redone."""
        ed = editor()
        ed.toggle((0, 0))
        ed.undo()
        ed.toggle((2, 2))
        assert not ed.can_redo

    def test_stroke_is_one_undo_step(self):
        """A drag that paints many cells is undone in one step."""
        ed = editor()
        ed.begin_stroke()
        for c in range(4):
            ed.paint([(c, 0)], True)
        assert ed.end_stroke()
        assert ed.grid.occupied[0].all()
        ed.undo()
        assert not ed.grid.occupied.any() and not ed.can_undo

    def test_nothing_changed_records_nothing(self):
        """Painting a free cell free is not an edit."""
        ed = editor()
        changed, _ = ed.paint([(0, 0)], False)
        assert changed == [] and not ed.can_undo and not ed.dirty


class TestDirty:
    def test_dirty_after_edit_clean_after_undo(self):
        """Undoing back to the saved map makes it clean again."""
        ed = editor()
        ed.toggle((1, 1))
        assert ed.dirty
        ed.undo()
        assert not ed.dirty

    def test_mark_saved(self):
        """After a save the current map is the clean one."""
        ed = editor()
        ed.toggle((1, 1))
        ed.mark_saved("y.json")
        assert not ed.dirty and ed.path == "y.json"


class TestStartGoal:
    def test_start_refused_on_occupied_cell(self):
        """The start cannot be put on an occupied cell."""
        ed = editor()
        ed.toggle((1, 1))
        with pytest.raises(EditRefused, match="occupied"):
            ed.set_start((1, 1))

    def test_goal_refused_on_start(self):
        """Start and goal must be different cells."""
        ed = editor()
        ed.set_start((0, 0))
        with pytest.raises(EditRefused, match="start"):
            ed.set_goal((0, 0))

    def test_cells_under_start_and_goal_are_not_painted(self):
        """Painting over the start or goal leaves them free and says why."""
        ed = editor()
        ed.set_start((0, 0))
        ed.set_goal((3, 2))
        changed, refused = ed.paint([(0, 0), (1, 0), (3, 2)], True)
        assert changed == [(1, 0)]
        assert "move it" in refused
        assert not ed.is_occupied((0, 0)) and not ed.is_occupied((3, 2))

    def test_clear_keeps_start_and_goal(self):
        """Clear frees every cell and keeps the query."""
        ed = editor()
        ed.set_start((0, 0))
        ed.paint([(1, 1), (2, 1)], True)
        assert ed.clear()
        assert not ed.grid.occupied.any() and ed.doc.start == (0, 0)
