"""Every terminal size and every map size (issue 8): what fits where, zoom to fit, the
overview, whole-cell scrolling, the footer's priorities."""

from __future__ import annotations

import pytest
from textual.widgets._footer import FooterKey

from bgtui.core.model.grid import Grid
from bgtui.io.maps import MapDocument
from tui_helpers import PAPER_MAP, app_for, cell_offset, large_doc, paper_doc, settle

SIZES = [(60, 20), (80, 24), (120, 34), (200, 60)]


def footer_keys(app) -> list[str]:
    return [k.key for k in app.screen.query(FooterKey)]


class TestTerminalSizes:
    @pytest.mark.parametrize("size", SIZES)
    async def test_the_paper_map_is_whole_at_every_size(self, size):
        """The 16x16 map is never scrolled or cut: S and G are both on screen, the view is
        inside the terminal, and the side panel keeps its minimum width."""
        app = app_for(paper_doc(), PAPER_MAP, size=size)
        async with app.run_test() as pilot:
            await pilot.pause()
            view = app.main.grid_view
            assert view.max_scroll_x == 0 and view.max_scroll_y == 0
            z = view.zoom.n
            assert view.scrollable_content_region.width == 32 * z
            assert view.scrollable_content_region.height == 16 * z
            side = app.main.query_one("#side")
            assert view.region.right <= side.region.x
            assert side.region.width >= (26 if size[0] < 80 else 40)

    @pytest.mark.parametrize("size,zoom", [((60, 20), 1), ((80, 24), 1), ((120, 34), 1),
                                           ((200, 60), 3)])
    async def test_the_map_zooms_to_fit(self, size, zoom):
        """More characters a cell when there is room: zoom 3 at 200x60."""
        app = app_for(paper_doc(), PAPER_MAP, size=size)
        async with app.run_test() as pilot:
            await pilot.pause()
            assert app.main.grid_view.zoom.n == zoom

    async def test_a_click_at_zoom_3_toggles_the_cell_under_it(self):
        """At 200x60 a cell is 6 x 3 characters: a click on any of them is that cell."""
        app = app_for(paper_doc(), PAPER_MAP, size=(200, 60))
        async with app.run_test() as pilot:
            await pilot.pause()
            assert app.main.grid_view.zoom.n == 3
            x, y = cell_offset(app, 5, 7)
            assert not app.main.editor.is_occupied((5, 7))
            await pilot.click("#grid", offset=(x + 4, y + 2))  # the cell's last line
            assert app.main.editor.is_occupied((5, 7))
            assert app.main.grid_view.cursor == (5, 7)

    async def test_the_plots_get_room_at_120x34(self):
        """Settings 38 columns, plots the rest (at least 40), side by side."""
        app = app_for(paper_doc(), PAPER_MAP, size=(120, 34))
        async with app.run_test() as pilot:
            await pilot.pause()
            assert app.main.query_one("#params").region.width == 38
            assert app.main.query_one("#plot-convergence").region.width >= 40

    @pytest.mark.parametrize("size", SIZES)
    async def test_help_and_quit_stay_in_the_footer(self, size):
        """However narrow, the footer keeps ? Help and q Quit (and the palette's ctrl+p)."""
        app = app_for(paper_doc(), PAPER_MAP, size=size)
        async with app.run_test() as pilot:
            await settle(pilot, lambda: {"question_mark", "q", "r", "ctrl+p"}
                         <= set(footer_keys(app)))   # (a frame or more after the start)
            right = max(k.region.right for k in app.screen.query(FooterKey))
            assert right <= size[0]

    async def test_the_status_keeps_the_clock_at_80x24(self):
        """The run text is cut before the elapsed time is; the cursor part stays too."""
        app = app_for(paper_doc(), PAPER_MAP, size=(80, 24))
        async with app.run_test() as pilot:
            status = app.main.status
            status.set_run("gen 8/8  best 219.09 u, 12 samples over a limit, and more words",
                           "12.3 s")
            await pilot.pause()
            clock = status.query_one("#run-clock")
            cursor = status.query_one("#cursor-status")
            assert str(clock.render()).strip() == "12.3 s"
            assert clock.region.right <= cursor.region.x and cursor.region.right <= 80
            assert cursor.region.width >= len("cell 0 (0,0) x 5 y 5 u")


class TestBigMaps:
    async def test_horizontal_scrolling_moves_by_whole_cells(self):
        """Whatever the scroll asks, the view's left edge is a cell boundary, so no cell is
        ever drawn by half (the first column used to be cut)."""
        app = app_for(large_doc(), size=(80, 24))
        async with app.run_test() as pilot:
            view = app.main.grid_view
            for x in (1, 3, 7, 30):
                view.scroll_to(x=x, animate=False, immediate=True)
                await pilot.pause()
                assert view.scroll_offset.x % 2 == 0
            view.scroll_to(x=0, animate=False, immediate=True)
            await pilot.pause()
            view.scroll_relative(x=1, animate=False, immediate=True)  # a wheel step
            await pilot.pause()
            assert view.scroll_offset.x == 2  # moved, by one cell
            assert view.scrollable_content_region.width % 2 == 0

    async def test_z_shows_the_whole_map_and_back(self):
        """z: the overview, the whole 256x256 map in view with the curve over it; z again:
        the detail view at the cursor."""
        app = app_for(large_doc(), size=(80, 24))
        async with app.run_test() as pilot:
            view = app.main.grid_view
            await pilot.press("z")
            await pilot.pause()
            assert not view.zoom.detail
            assert view.max_scroll_x == 0 and view.max_scroll_y == 0
            assert "overview" in view.border_subtitle
            lines = [view.render_line(y).text for y in range(view.size.height)]
            assert "S" in "".join(lines) and "G" in "".join(lines)
            assert any(0x2800 < ord(ch) < 0x2900 for ch in "".join(lines))  # blocks as dots
            await pilot.press("z")
            assert view.zoom.detail and view.cursor_visible

    async def test_no_zoom_makes_the_map_wider_than_its_column(self):
        """At a zoom that scrolls both ways the map took one column more than its column
        holds, and its right border slid under the side panel."""
        app = app_for(large_doc(1024), size=(120, 34))
        async with app.run_test() as pilot:
            await pilot.pause()
            column = app.main.query_one("#map-column").region
            for key in ("minus", "minus", "plus", "plus", "plus", "plus"):
                await pilot.press(key)
                await pilot.pause()
                view = app.main.grid_view.region
                assert view.right <= column.right, (key, app.main.grid_view.zoom)

    async def test_zooming_never_resizes_the_side_panel(self):
        """z and +/- change the map's size inside its column, not the column: the side panel
        and its plots keep their size (a plot redraw costs some 15 ms a key)."""
        app = app_for(large_doc(), size=(120, 34))
        async with app.run_test() as pilot:
            await pilot.pause()
            side = app.main.query_one("#side").region
            plot = app.main.query_one("#plot-convergence").region
            for key in ("z", "z", "plus", "minus", "minus"):
                await pilot.press(key)
                await pilot.pause()
                assert app.main.query_one("#side").region == side, key
                assert app.main.query_one("#plot-convergence").region == plot, key

    async def test_arrows_in_the_overview_move_by_a_character(self):
        app = app_for(large_doc(), size=(80, 24))
        async with app.run_test() as pilot:
            view = app.main.grid_view
            await pilot.press("z", "right", "up")
            mx, my = view.zoom.move
            assert view.cursor == (mx, my) and mx > 1

    async def test_a_click_in_the_overview_moves_the_cursor_and_paints_nothing(self):
        app = app_for(large_doc(), size=(80, 24))
        async with app.run_test() as pilot:
            doc = app.main.editor.doc
            await pilot.press("z")
            await pilot.click("#grid", offset=(10, 5))
            assert app.main.editor.doc is doc
            assert app.main.grid_view.cursor != (0, 0)

    async def test_plus_and_minus_zoom(self):
        app = app_for(paper_doc(), PAPER_MAP, size=(80, 24))
        async with app.run_test() as pilot:
            view = app.main.grid_view
            await pilot.press("plus")
            assert view.zoom.n == 2 and view.max_scroll_y > 0  # no longer fits: scrolls
            assert "zoom 2" in view.border_subtitle
            await pilot.press("minus", "minus")
            assert not view.zoom.detail

    async def test_p_hides_the_control_points(self):
        """Control points crowd a small map: p hides them (and says so in the title)."""
        from bgtui.core.curves.bezier import Path
        from bgtui.tui import raster

        import numpy as np

        doc = paper_doc()
        app = app_for(doc, PAPER_MAP)
        async with app.run_test() as pilot:
            ctrl = np.array([[5.0, 5.0], [45.0, 15.0], [85.0, 25.0], [155.0, 155.0]])
            app.main.grid_view.set_overlay(raster.overlay(Path.single(ctrl), ctrl, doc.grid))
            view = app.main.grid_view

            def text() -> str:
                return "".join(view.render_line(y).text for y in range(view.size.height))

            assert "o" in text()
            await pilot.press("p")
            assert "o" not in text() and "no points" in view.border_subtitle
            await pilot.press("p")
            assert "o" in text()

    async def test_a_new_map_size_gets_a_fitting_zoom(self):
        """A map replaced by one of another size is zoomed to fit again."""
        app = app_for(paper_doc(), PAPER_MAP, size=(200, 60))
        async with app.run_test() as pilot:
            assert app.main.grid_view.zoom.n == 3
            app.main._replace_document(MapDocument(Grid.empty(100, 100)), None)
            await pilot.pause()
            assert app.main.grid_view.zoom.n == 1 and app.main.grid_view.max_scroll_y > 0
