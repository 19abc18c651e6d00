"""Drawing a screen line (cells.py), the overview's block counts (pyramid.py) and the zoom
arithmetic (zoom.py), without Textual."""

from __future__ import annotations

import numpy as np
import pytest

from bgtui.core.curves.bezier import Path
from bgtui.core.model.grid import Grid
from bgtui.tui import cells, raster, zoom
from bgtui.tui.pyramid import Pyramid
from bgtui.tui.zoom import Zoom


def text(codes: np.ndarray) -> str:
    return codes.astype("<u4").tobytes().decode("utf-32-le")


def scene(**kw) -> cells.Scene:
    base = dict(layers=raster.Overlay.empty().layers(4.0), start=None, goal=None,
                cursor=(-1, -1), hull=False, marks=True)
    base.update(kw)
    return cells.Scene(**base)


class TestDetail:
    def test_zoom_one_is_two_characters_a_cell(self):
        """Free ``· ``, occupied ``██``; map row 0 is the bottom screen line."""
        occ = np.array([[False, True], [False, False]])  # row 0: free, occupied
        codes, styles = cells.detail_line(occ, 1, 1, 0, 2, scene())
        assert text(codes) == "· ██"
        assert list(styles) == [cells.FREE_S] * 2 + [cells.OCCUPIED_S] * 2

    def test_zoom_two_cells_are_four_by_two(self):
        """At zoom 2 a cell is 4 characters on 2 lines; the free dot only on its first line."""
        occ = np.array([[False, True]])
        first, _ = cells.detail_line(occ, 2, 0, 0, 2, scene())
        second, _ = cells.detail_line(occ, 2, 1, 0, 2, scene())
        assert text(first) == "·   ████" and text(second) == "    ████"

    def test_start_goal_and_cursor(self):
        """S and G in their cells' styles; the cursor is ``[`` before the key glyph."""
        occ = np.zeros((1, 3), bool)
        codes, styles = cells.detail_line(occ, 1, 0, 0, 3,
                                          scene(start=(0, 0), goal=(2, 0), cursor=(0, 0)))
        assert text(codes) == "[S· G "
        assert styles[0] == cells.CURSOR_S and styles[4] == cells.GOAL_S

    def test_headings_are_arrows_after_the_letters(self):
        """A heading is the arrow of its nearest eighth in the character after S or G (in the
        cell's style); at zoom 2 only on the cell's first line. The cursor on S or G keeps it
        (``[S`` hid it, so the arrow never showed right after s or g: a review): at two
        characters a cell the bracket gives way, the reverse video marking the cursor."""
        import math

        occ = np.zeros((1, 3), bool)
        ends = dict(start=(0, 0), goal=(2, 0))
        codes, styles = cells.detail_line(occ, 1, 0, 0, 3, scene(
            **ends, start_heading=math.radians(100), goal_heading=math.radians(-140)))
        assert text(codes) == "S↑· G↙" and styles[1] == cells.START_S
        assert styles[5] == cells.GOAL_S
        first, _ = cells.detail_line(occ, 2, 0, 0, 3, scene(**ends, start_heading=0.0))
        second, _ = cells.detail_line(occ, 2, 1, 0, 3, scene(**ends, start_heading=0.0))
        assert text(first) == "S→  ·   G   " and text(second) == " " * 12
        codes, styles = cells.detail_line(occ, 1, 0, 0, 3, scene(**ends, cursor=(0, 0),
                                                                 start_heading=0.0))
        assert text(codes) == "S→· G " and list(styles[:2]) == [cells.CURSOR_S] * 2
        codes, _ = cells.detail_line(occ, 2, 0, 0, 3, scene(**ends, cursor=(2, 0),
                                                            goal_heading=math.radians(90)))
        assert text(codes) == "S   ·   [G↑ "
        codes, _ = cells.detail_line(occ, 1, 0, 0, 3, scene(**ends, cursor=(0, 0)))
        assert text(codes) == "[S· G "                 # no heading: the bracket as ever

    @pytest.mark.parametrize("deg, want", [(0, "→"), (22, "→"), (23, "↗"), (90, "↑"),
                                           (135, "↖"), (180, "←"), (-180, "←"), (-90, "↓"),
                                           (-46, "↘"), (359, "→"), (720 + 45, "↗")])
    def test_the_arrow_of_a_heading(self, deg, want):
        import math

        assert cells.arrow(math.radians(deg)) == want

    def test_curve_over_a_wall_is_marked_blocked(self):
        """Where the curve crosses an occupied cell its style is the blocked one."""
        g = Grid.from_rows([".@."])
        path = Path.polyline(np.array([[1.0, 5.0], [29.0, 5.0]]))
        layers = raster.overlay(path, path.control_points(), g).layers(4.0)
        codes, styles = cells.detail_line(g.occupied, 1, 0, 0, 3, scene(layers=layers))
        assert set(styles[2:4]) == {cells.PATH_BLOCKED_S}
        assert all(0x2800 < c < 0x2900 for c in codes)

    def test_hidden_control_points_are_not_drawn(self):
        """marks=False: no ``o`` anywhere on the line."""
        g = Grid.empty(4, 1)
        ctrl = np.array([[5.0, 5.0], [15.0, 5.0], [25.0, 5.0], [35.0, 5.0]])
        layers = raster.overlay(Path.polyline(ctrl), ctrl, g).layers(4.0)
        shown, _ = cells.detail_line(g.occupied, 1, 0, 0, 4, scene(layers=layers))
        hidden, _ = cells.detail_line(g.occupied, 1, 0, 0, 4,
                                      scene(layers=layers, marks=False))
        assert "o" in text(shown) and "o" not in text(hidden)


class TestOverview:
    def test_a_block_is_a_dot_when_it_holds_a_wall_across_it(self):
        """At level 1 (2 x 2 cells a dot) a block with 2 of 4 occupied is a dot, 1 of 4 not;
        at level 3 (8 x 8) a one-cell wall right across a block still is one."""
        occ = np.zeros((8, 4), bool)  # bottom-first
        top = occ[::-1]
        top[0, 0] = top[1, 0] = True   # block (0, 0): 2 of 4
        top[0, 2] = True               # block (0, 1): 1 of 4
        codes, _ = cells.overview_line(Pyramid(occ), 1, 0, 0, 1, scene())
        assert codes[0] == 0x2800 + 0x01  # top-left dot only
        wall = np.zeros((64, 64), bool)
        wall[60, :] = True  # one row, near the top
        assert Pyramid(wall).dots(3, 0, 1, 0, 8).all()
        clutter = np.zeros((64, 64), bool)
        clutter[::8, ::8] = True  # one cell in each 8 x 8 block
        assert not Pyramid(clutter).dots(3, 0, 8, 0, 8).any()

    def test_start_and_cursor_in_their_characters(self):
        """S in the character whose block holds the start; the cursor's character reversed."""
        occ = np.zeros((16, 16), bool)
        codes, styles = cells.overview_line(Pyramid(occ), 1, 1, 0, 4,
                                            scene(start=(4, 7), cursor=(15, 0)))
        # level 1: a character is 4 cells across and 8 down; row 7 is line 1, col 4 char 1
        assert text(codes)[1] == "S" and styles[1] == cells.START_S
        assert styles[3] == cells.CURSOR_S

    def test_the_curve_is_drawn_over_the_blocks(self):
        """A curve across a big map is a line of braille in the overview."""
        g = Grid.empty(64, 64)
        path = Path.polyline(np.array([[5.0, 315.0], [635.0, 315.0]]))
        layers = raster.overlay(path, path.control_points(), g).layers(0.5)
        codes, styles = cells.overview_line(Pyramid(g.occupied), 1, 4, 0, 16,
                                            scene(layers=layers))
        assert (styles == cells.ROUTE_S).all()  # in reverse video: it reads without colour


class TestPyramid:
    def test_counts_match_a_brute_force_after_edits(self):
        """After random flips, every level's counts equal the occupied cells per block."""
        rng = np.random.default_rng(3)
        occ = rng.random((37, 53)) < 0.3
        pyr = Pyramid(occ)
        for level in (1, 2, 3):
            pyr.counts(level)
        for _ in range(5):
            new = occ.copy()
            flips = rng.integers(0, [37, 53], size=(20, 2))
            flips = np.unique(flips, axis=0)
            new[flips[:, 0], flips[:, 1]] ^= True
            pyr.rebase(new, flips)
            occ = new
        top = occ[::-1]
        for level in (1, 2, 3):
            m = 1 << level
            h, w = -(-37 // m), -(-53 // m)
            brute = np.array([[top[r * m:(r + 1) * m, c * m:(c + 1) * m].sum()
                               for c in range(w)] for r in range(h)])
            assert np.array_equal(pyr.counts(level), brute), level

    def test_a_new_shape_starts_over(self):
        pyr = Pyramid(np.zeros((4, 4), bool))
        pyr.counts(1)
        pyr.rebase(np.ones((2, 2), bool), None)
        assert pyr.counts(1).tolist() == [[4]]


class TestZoom:
    @pytest.mark.parametrize("room,expected", [((32, 16), 1), ((40, 40), 1), ((96, 48), 3),
                                               ((200, 30), 1), ((10, 5), 1)])
    def test_fit_detail_is_the_largest_zoom_that_fits(self, room, expected):
        assert zoom.fit_detail(16, 16, room).n == expected

    def test_fit_overview_shows_the_whole_map(self):
        """A 5000 x 5000 map in 38 x 20 characters: every block level above is too big."""
        z = zoom.fit_overview(5000, 5000, (38, 20))
        w, h = z.virtual_size(5000, 5000)
        assert w <= 38 and h <= 20
        finer = Zoom.of_overview(z.n - 1).virtual_size(5000, 5000)
        assert finer[0] > 38 or finer[1] > 20

    def test_cell_at_inverts_region(self):
        """The cell drawn at a cell's region is that cell, at every zoom."""
        for z in (Zoom.of_detail(1), Zoom.of_detail(3), Zoom.of_overview(0)):
            for cell in ((0, 0), (5, 9), (15, 15)):
                x, y, _, _ = z.region(*cell, 16)
                got = z.cell_at(x, y, 16, 16)
                assert abs(got[0] - cell[0]) <= 2 * z.block and \
                    abs(got[1] - cell[1]) <= 4 * z.block, (z, cell)
                if z.detail:
                    assert got == cell

    def test_steps_run_from_the_overview_to_the_largest_zoom(self):
        z = Zoom.of_detail(1)
        z = zoom.step(z, -1, 64, 64)
        assert not z.detail and z.block == 1
        z = zoom.step(z, 1, 64, 64)
        assert z == Zoom.of_detail(1)
        for _ in range(10):
            z = zoom.step(z, 1, 64, 64)
        assert z == Zoom.of_detail(zoom.ZMAX)


def test_zooming_out_stops_where_the_whole_map_fits_the_room():
    """The overview's last level out is the one that fits the room, not one character."""
    room = (40, 20)
    fit = zoom.fit_overview(1006, 1674, room)
    z = Zoom.of_detail(1)
    for _ in range(30):
        z = zoom.step(z, -1, 1006, 1674, room)
    assert z == fit
    w, h = z.virtual_size(1006, 1674)
    assert w <= room[0] and h <= room[1]
    assert zoom.step(zoom.Zoom.of_overview(fit.n + 3), -1, 1006, 1674, room).n == fit.n + 3
