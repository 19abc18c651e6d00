"""The map editor's rules: undo/redo, strokes, dirty state, start and goal on free cells."""

from __future__ import annotations

import tracemalloc

import numpy as np
import pytest

from bgtui.core.model.grid import Grid
from bgtui.io.maps import MapDocument
from bgtui.tui import editor as editor_module
from bgtui.tui.editor import EditRefused, MapEditor, placeable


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


    def test_edits_keep_what_the_file_said_about_itself(self):
        """An edited document still names the files it came from (a save must not overwrite
        them unknowingly) and what the reader noted."""
        doc = MapDocument(Grid.empty(4, 3), warnings=("x.map: a note",), sources=("x.map",))
        ed = MapEditor(doc, "x.map")
        ed.toggle((1, 1))
        ed.set_start((0, 0))
        assert ed.doc.sources == ("x.map",) and ed.doc.warnings == ("x.map: a note",)
        ed.undo()
        assert ed.doc.sources == ("x.map",)

    def test_undo_inside_a_stroke_ends_it_first(self):
        """u while the mouse is still down undoes the stroke so far, and later moves of that
        stroke paint nothing."""
        ed = editor()
        ed.begin_stroke()
        ed.paint([(0, 0), (1, 0)], True)
        assert ed.undo()
        assert not ed.grid.occupied.any() and not ed.in_stroke
        assert ed.redo() and ed.grid.occupied[0, :2].all()


class TestHistoryMemory:
    """Undo keeps what each edit changed, not a copy of the grid (issue 7)."""

    def test_one_cell_edits_cost_bytes_not_grids(self):
        """Forty undoable one-cell edits of a 1000x1000 map (1 MB a grid) together hold less
        than 40 KB more than the first one did; a copy per edit would be 40 MB."""
        ed = MapEditor(MapDocument(Grid.empty(1000, 1000)))
        tracemalloc.start()
        try:
            ed.toggle((0, 0))
            before = tracemalloc.get_traced_memory()[0]
            for i in range(1, 41):
                ed.toggle((i, i))
            grown = tracemalloc.get_traced_memory()[0] - before
        finally:
            tracemalloc.stop()
        assert len(ed._undo) == 41
        assert grown < 40_000
        assert ed.history_bytes == 41 * 4  # one int32 cell index a step

    def test_a_large_edit_is_stored_packed_and_undone_exactly(self):
        """Clearing a dense random map keeps one bit per cell (the packed mask, smaller than
        the indices), and undo and redo give back exactly the maps before and after."""
        rng = np.random.default_rng(3)
        occupied = rng.random((300, 200)) < 0.5
        occupied[0, 0] = False
        ed = MapEditor(MapDocument(Grid(occupied), start=(0, 0)))
        assert ed.clear()
        assert ed.history_bytes == 300 * 200 // 8
        assert ed.undo()
        assert np.array_equal(ed.grid.occupied, occupied) and ed.doc.start == (0, 0)
        assert not ed.dirty
        assert ed.redo() and not ed.grid.occupied.any()

    def test_history_beyond_its_byte_budget_forgets_the_oldest(self, monkeypatch):
        """With a 100-byte budget, 40 one-cell edits (4 bytes each) keep the last 25."""
        monkeypatch.setattr(editor_module, "UNDO_BYTES", 100)
        ed = editor(10, 10)
        for i in range(40):
            ed.toggle((i % 10, i // 10))
        assert len(ed._undo) == 25
        while ed.undo():
            pass
        assert ed.grid.occupied.sum() == 15  # the first 15 edits could not be undone


class TestDirty:
    def test_dirty_after_edit_clean_after_undo(self):
        """Undoing back to the saved map makes it clean again."""
        ed = editor()
        ed.toggle((1, 1))
        assert ed.dirty
        ed.undo()
        assert not ed.dirty

    def test_dirty_is_exactly_differs_from_the_saved_map(self):
        """Whatever the edits (cells, strokes, clears, undo, redo, saves), dirty is whether
        the walls differ from the saved ones: the incremental count agrees with a comparison."""
        rng = np.random.default_rng(5)
        ed = MapEditor(MapDocument(Grid(rng.random((9, 11)) < 0.3)), "x.map")
        saved = ed.doc.grid
        for step in range(300):
            op = rng.integers(7)
            cell = (int(rng.integers(11)), int(rng.integers(9)))
            if op == 0:
                ed.toggle(cell)
            elif op == 1:
                ed.begin_stroke()
                ed.paint([cell, (cell[0], (cell[1] + 1) % 9)], bool(rng.integers(2)))
                ed.end_stroke()
            elif op == 2:
                ed.clear()
            elif op in (3, 4):
                ed.undo()
            elif op == 5:
                ed.redo()
            elif step % 20 == 0:
                ed.mark_saved("x.map")
                saved = ed.doc.grid
            assert ed.dirty == (ed.doc.grid != saved), step

    def test_a_query_on_a_map_file_is_not_an_edit(self):
        """On a .map the start and goal are a query: setting them leaves the map clean; on a
        JSON map (or a new one, saved as JSON) they are part of the file."""
        for path, dirty in (("x.map", False), ("x.yaml", False), ("x.json", True),
                            (None, True)):
            ed = MapEditor(MapDocument(Grid.empty(4, 3)), path)
            ed.set_start((0, 0))
            assert ed.dirty == dirty, path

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


class TestPlaceable:
    """A document from a file whose query breaks the rules: the query gives way, the walls stay."""

    def test_a_valid_document_is_kept_as_it_is(self):
        doc = MapDocument(Grid.from_rows(["..@.", "...."]), start=(0, 0), goal=(3, 1))
        assert placeable(doc) == (doc, [])

    def test_start_and_goal_on_walls_are_left_off_with_a_note_each(self):
        doc = MapDocument(Grid.from_rows(["@...", "...@"]), start=(0, 1), goal=(3, 0))
        fixed, notes = placeable(doc)
        assert fixed.start is None and fixed.goal is None and fixed.grid == doc.grid
        assert notes == [
            "the start (cell 4, at 0,1) is on an occupied cell, so it was left off: "
            "s puts one on a free cell",
            "the goal (cell 3, at 3,0) is on an occupied cell, so it was left off: "
            "g puts one on a free cell"]

    def test_a_goal_on_the_start_is_left_off(self):
        doc = MapDocument(Grid.empty(3, 3), start=(1, 1), goal=(1, 1))
        fixed, notes = placeable(doc)
        assert fixed.start == (1, 1) and fixed.goal is None
        assert notes == ["the goal (cell 4, at 1,1) is the start's cell, so it was left off: "
                         "g puts one on another cell"]
