"""Braille rasterisation of the curve over the character grid."""

from __future__ import annotations

import numpy as np

from bgtui.core.curves.bezier import Path
from bgtui.core.model.grid import Grid
from bgtui.tui import raster


class TestBraille:
    def test_straight_row_fills_the_cells_it_crosses(self):
        """A horizontal line through row 0 lights dots in every character of that screen line."""
        g = Grid.empty(4, 2)
        path = Path.polyline(np.array([[0.1, 5.0], [39.9, 5.0]]))
        ov = raster.overlay(path, path.control_points(), g)
        bottom_line = ov.path[1]  # screen line 1 is map row 0
        assert (bottom_line > 0).all()
        assert not ov.path[0].any()

    def test_dot_bits_are_braille(self):
        """Each character holds a braille mask; a single point sets exactly one dot."""
        g = Grid.empty(1, 1, cell_size=4.0)
        layer = raster.braille(np.array([[0.5, 3.5]]), g)  # top-left dot of the cell
        assert layer[0, 0] == 0x01 and layer[0, 1] == 0

    def test_points_outside_the_map_are_dropped(self):
        """Control points in the padding square do not crash the overlay."""
        g = Grid.empty(3, 3)
        layer = raster.braille(np.array([[-5.0, 5.0], [100.0, 100.0]]), g)
        assert not layer.any()

    def test_curve_has_no_gaps(self):
        """Consecutive dots of a drawn curve are neighbours (sampling finer than a dot)."""
        ctrl = np.array([[5.0, 5.0], [150.0, 10.0], [10.0, 150.0], [155.0, 155.0]])
        pts = raster.curve_points(Path.single(ctrl), 10.0 / 8)
        steps = np.linalg.norm(np.diff(pts, axis=0), axis=1)
        assert steps.max() <= 10.0 / 8 + 1e-9


class TestHull:
    def test_marks_skip_start_and_goal(self):
        """Interior control points are marked; start and goal have their own glyphs."""
        g = Grid.empty(4, 4)
        ctrl = np.array([[5.0, 5.0], [25.0, 25.0], [35.0, 35.0]])
        ov = raster.overlay(Path.single(ctrl), ctrl, g)
        assert ov.marks.sum() == 1
        assert ov.marks[4 - 1 - 2, 2 * 2 + 1]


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
