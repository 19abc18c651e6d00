"""Braille rasterisation of the curve, at any scale (raster.py)."""

from __future__ import annotations

import numpy as np

from bgtui.core.curves.bezier import Path
from bgtui.core.model.grid import Grid
from bgtui.tui import raster


def lit(sparse: raster.Sparse) -> dict[tuple[int, int], int]:
    """{(line, col): mask} of a sparse layer."""
    out = {}
    for i, line in enumerate(sparse.lines):
        a, b = sparse.starts[i], sparse.starts[i + 1]
        for col, bits in zip(sparse.cols[a:b], sparse.bits[a:b]):
            out[(int(line), int(col))] = int(bits)
    return out


class TestBraille:
    def test_straight_row_fills_the_cells_it_crosses(self):
        """A horizontal line through row 0 lights dots in every character of that screen line
        (at zoom 1: screen line 1 of a 2-row map), and nothing on the other line."""
        g = Grid.empty(4, 2)
        path = Path.polyline(np.array([[0.1, 5.0], [39.9, 5.0]]))
        layers = raster.overlay(path, path.control_points(), g).layers(4.0)
        cells = lit(layers.path)
        assert {col for line, col in cells if line == 1} == set(range(8))
        assert not any(line == 0 for line, _ in cells)

    def test_a_single_point_sets_exactly_one_dot(self):
        """The top-left dot of the top-left cell is bit 0x01 of character (0, 0)."""
        dots = raster.Sparse.of_dots(np.array([0]), np.array([0]))
        assert lit(dots) == {(0, 0): 0x01}

    def test_dots_of_one_character_are_or_ed(self):
        """Two dots in one character make one entry with both bits."""
        dots = raster.Sparse.of_dots(np.array([0, 1, 1]), np.array([0, 3, 3]))
        assert lit(dots) == {(0, 0): 0x01 | 0x80}

    def test_points_outside_the_map_are_dropped(self):
        """Control points in the padding square do not crash the overlay."""
        g = Grid.empty(3, 3)
        ctrl = np.array([[15.0, 15.0], [-5.0, 5.0], [100.0, 100.0], [25.0, 25.0]])
        layers = raster.overlay(Path.polyline(ctrl[[0, 3]]), ctrl, g).layers(4.0)
        assert not lit(layers.marks)

    def test_curve_has_no_gaps(self):
        """Consecutive points of a drawn curve are closer than the step asked for."""
        ctrl = np.array([[5.0, 5.0], [150.0, 10.0], [10.0, 150.0], [155.0, 155.0]])
        pts = raster.curve_points(Path.single(ctrl), 10.0 / 8)
        steps = np.linalg.norm(np.diff(pts, axis=0), axis=1)
        assert steps.max() <= 10.0 / 8 + 1e-9

    def test_every_scale_draws_a_connected_line(self):
        """At zoom 1, zoom 3 and in a 1:4 overview, a diagonal lights a chain of characters
        with no gap: each lit line's characters touch the next line's."""
        g = Grid.empty(32, 32)
        path = Path.polyline(np.array([[5.0, 5.0], [315.0, 315.0]]))
        ov = raster.overlay(path, path.control_points(), g)
        for dots in (4.0, 12.0, 0.25):
            cells = lit(ov.layers(dots).path)
            lines = sorted({line for line, _ in cells})
            assert lines == list(range(lines[0], lines[-1] + 1)), dots
            for a, b in zip(lines, lines[1:]):
                cols_a = {c for line, c in cells if line == a}
                cols_b = {c for line, c in cells if line == b}
                assert min(abs(x - y) for x in cols_a for y in cols_b) <= 1, dots

    def test_layers_are_cached_per_scale(self):
        """The UI asks the same overlay again and again: the second time is a lookup."""
        g = Grid.empty(4, 4)
        path = Path.polyline(np.array([[5.0, 5.0], [35.0, 35.0]]))
        ov = raster.overlay(path, path.control_points(), g)
        assert ov.layers(4.0) is ov.layers(4.0) and ov.layers(8.0) is not ov.layers(4.0)

    def test_an_overlay_holds_nothing_the_size_of_the_map(self):
        """A curve across a 5000 x 5000 map costs what the curve costs, not what the map does."""
        g = Grid.empty(5000, 5000, cell_size=1.0)
        path = Path.polyline(np.array([[0.5, 0.5], [4999.5, 0.5]]))
        ov = raster.overlay(path, path.control_points(), g)
        layers = ov.layers(4.0)
        held = ov.curve.nbytes + sum(a.nbytes for a in (layers.path.cols, layers.path.bits))
        assert held < 2_000_000  # the map itself would be 25 MB of bools


class TestHull:
    def test_marks_skip_start_and_goal(self):
        """Interior control points are marked; start and goal have their own glyphs."""
        g = Grid.empty(4, 4)
        ctrl = np.array([[5.0, 5.0], [25.0, 25.0], [35.0, 35.0]])
        marks = lit(raster.overlay(Path.single(ctrl), ctrl, g).layers(4.0).marks)
        assert list(marks) == [(4 - 1 - 2, 2 * 2 + 1)]


class TestCurvatureProfile:
    def test_straight_path_has_zero_curvature(self):
        """A polyline's pieces are straight."""
        s, k = raster.curvature_profile(Path.polyline(np.array([[0, 0], [10, 0], [10, 10.0]])))
        assert np.allclose(k, 0) and s[-1] == np.float64(20.0)

    def test_arc_length_increases(self):
        """s is monotone along a Bezier curve."""
        ctrl = np.array([[0, 0], [10, 20], [30, -5], [40, 10.0]])
        s, k = raster.curvature_profile(Path.single(ctrl))
        assert np.all(np.diff(s) > 0) and np.isfinite(k).all()

    def test_a_long_path_gets_fewer_samples_per_piece(self):
        """Thousands of pieces (a path across a big map) stay around 20000 samples."""
        pts = np.column_stack([np.arange(5001.0), np.zeros(5001)])
        s, _ = raster.curvature_profile(Path.polyline(pts))
        assert len(s) < 50_000 and s[-1] == np.float64(5000.0)
