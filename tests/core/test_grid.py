"""The workspace model: eq. (7), (8), numbering from the bottom-left, power-of-two padding."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from bgtui.core.model.grid import MAX_CELL, MIN_CELL, ORIGIN_CELLS, Grid, MapError, coordinate_text


def test_paper_numbers_cell_0_and_255_centres():
    g = Grid.empty(16, 16)
    assert g.center(*g.cell(0)) == (5.0, 5.0)
    assert g.center(*g.cell(255)) == (155.0, 155.0)
    assert g.cell(17) == (1, 1)
    assert g.bits == 8 and g.side == 16


def test_eq8_floor_puts_boundary_points_in_the_upper_right_cell():
    g = Grid.empty(16, 16)
    assert g.number(*g.cell_at(10.0, 0.0)) == 1
    assert g.number(*g.cell_at(9.999, 19.999)) == 16
    assert g.number(*g.cell_at(155.0, 155.0)) == 255


def test_rows_text_top_line_is_the_highest_row():
    g = Grid.from_rows(["@..", "...", "..@"])
    assert g.occupied[2, 0] and g.occupied[0, 2]
    assert g.occupied.sum() == 2
    assert g.to_rows() == ["@..", "...", "..@"]


def test_non_square_map_is_padded_with_occupied_cells():
    g = Grid.empty(24, 40)
    assert g.side == 64 and g.bits == 12
    pad = g.padded()
    assert pad.shape == (64, 64)
    assert not pad[:40, :24].any()
    assert pad[40:, :].all() and pad[:, 24:].all()
    # a gene counts on the padded square, a map cell number on the map's own width
    assert g.gene_of(3, 2) == 3 + 2 * 64
    assert g.number(3, 2) == 3 + 2 * 24
    assert np.array_equal(g.gene_centers(np.array([3 + 2 * 64])), [[35.0, 25.0]])


def test_grid_is_immutable_and_edits_make_copies():
    g = Grid.empty(4, 4)
    with pytest.raises(ValueError):
        g.occupied[0, 0] = True
    h = g.with_cells({(1, 2): True})
    assert h.occupied[2, 1] and not g.occupied[2, 1]
    assert h != g and h == g.with_cells({(1, 2): True})


@pytest.mark.parametrize("text, message", [
    ("300", "outside"), ("-1", "outside"), ("a", "not a cell number"),
    ("16,0", "outside"), ("1,x", "not a cell number"), ("1_0", "not a cell number"),
    ("\u0663", "not a cell number"), ("1,\u0663", "not a cell number"), ("1,", "not a cell"),
    ("a,b", "not a cell number"), ("", "not a cell number"), ("1,2,3", "not a cell number"),
    ("9" * 19, "not a cell number"), ("9" * 18, "outside")])
def test_parse_cell_rejects_bad_input_with_a_clear_message(text, message):
    with pytest.raises(MapError, match=message):
        Grid.empty(16, 16).parse_cell(text, "--start")


def test_parse_cell_accepts_numbers_and_col_row():
    g = Grid.empty(16, 16)
    assert g.parse_cell("17") == (1, 1) == g.parse_cell(" 1,1 ")


def test_bad_cell_size_is_refused():
    with pytest.raises(MapError, match="cell size"):
        Grid(np.zeros((2, 2), bool), cell_size=0)


@pytest.mark.parametrize("cs", [1e-200, MIN_CELL / 2, MAX_CELL * 2, 1e308])
def test_a_cell_size_whose_figures_would_overflow_is_refused(cs):
    with pytest.raises(MapError, match=r"cell size must be between 1e-09 and 1e\+09 map units"):
        Grid(np.zeros((2, 2), bool), cell_size=cs)


@pytest.mark.parametrize("cs", [MIN_CELL, 0.05, MAX_CELL])
def test_an_origin_is_allowed_up_to_a_billion_cells_out(cs):
    far = ORIGIN_CELLS * cs
    assert Grid(np.zeros((2, 2), bool), cell_size=cs, origin=(-far, far)).origin == (-far, far)
    with pytest.raises(MapError, match="cannot be told apart"):
        Grid(np.zeros((2, 2), bool), cell_size=cs, origin=(0.0, far * 1.001))
    with pytest.raises(MapError, match="cannot be told apart"):
        Grid(np.zeros((2, 2), bool), cell_size=cs, origin=(-1e308, 0.0))


@given(st.integers(1, 70), st.integers(1, 70), st.data())
def test_cell_number_round_trip(w, h, data):
    g = Grid.empty(w, h)
    n = data.draw(st.integers(0, w * h - 1))
    col, row = g.cell(n)
    assert g.number(col, row) == n
    x, y = g.center(col, row)
    assert g.cell_at(x, y) == (col, row)
    gene = g.gene_of(col, row)
    assert g.gene_to_cell(gene) == (col, row)
    assert tuple(g.gene_centers(np.array([gene]))[0]) == (x, y)


def test_a_grid_never_shares_memory_anyone_can_write():
    """Writeable arrays and read-only views of writeable memory are copied; a read-only array
    that owns its memory (an edit's fresh copy) is taken as it is, and stays read-only."""
    base = np.zeros((4, 5), dtype=bool)
    view = base[:, :]
    view.flags.writeable = False
    for array in (base, view, base.astype(np.uint8)):
        g = Grid(array)
        base[1, 1] = True
        assert not g.occupied[1, 1] and not g.occupied.flags.writeable
        base[1, 1] = False
    edited = Grid(base).with_cells({(2, 3): True})
    assert edited.occupied[3, 2] and not edited.occupied.flags.writeable
    assert Grid(edited.occupied).occupied is edited.occupied       # no second copy
    with pytest.raises(ValueError):
        edited.occupied[0, 0] = True


@given(cells=st.floats(-1e6, 1e6), cell=st.sampled_from([1e-9, 2e-9, 0.01, 0.025, 0.03, 0.05,
                                                         0.1, 1 / 3, 1.0, 10.0, 1e9]),
       col=st.integers(0, 20000), shift=st.sampled_from([0.0, 0.25, 0.04, 1 / 3, 1e-4]))
def test_a_coordinate_text_tells_neighbouring_cell_centres_apart(cells, cell, col, shift):
    """Map-frame coordinates are shown in fixed point with the decimals of half a cell and of
    the origin (here up to a million cells out, and a fraction of a cell off the cells' grid):
    two neighbouring centres never read the same (``:g`` showed 500000 for every cell of a map
    at x 500000 on 5 cm cells), and the text is within a hundredth of a cell of the value
    (the half cell's decimals alone showed the centre 7.5 of a map at x 2.5 on 10-unit cells
    as 8)."""
    ox = (float(round(cells)) + shift) * cell
    a = ox + (col + 0.5) * cell
    ta = coordinate_text(a, cell, (ox, 0.0))
    tb = coordinate_text(ox + (col + 1.5) * cell, cell, (ox, 0.0))
    assert ta != tb and "e" not in ta and "e" not in tb
    assert abs(float(ta) - a) <= cell / 100


def test_coordinate_text_on_hand_checked_values():
    assert coordinate_text(500000.025, 0.05) == "500000.025"
    assert coordinate_text(4649776.075, 0.05, (500000.0, 4649776.0)) == "4649776.075"
    assert coordinate_text(25.0, 10.0) == "25" and coordinate_text(12.5, 1.0) == "12.5"
    assert coordinate_text(-0.001, 10.0) == "0" and coordinate_text(-15.085, 0.03) == "-15.085"
    assert coordinate_text(7.5, 10.0, (2.5, 0.4)) == "7.5"        # the origin's decimals
    assert coordinate_text(5.4, 10.0, (2.5, 0.4)) == "5.4"
    assert coordinate_text(1.0, 0.4, (0.8, 0.0)) == "1.0"         # fixed: beside 1.4
    assert coordinate_text(2.5e-9, 1e-9) == "0.0000000025"
    # a float holds 15 digits: no more are shown, and none past them
    assert coordinate_text(333333333.8333333, 1 / 3, (333333333.0, 0.0)) == "333333333.833333"
    assert coordinate_text(1.00000000166666672e17, 1e9) == "100000000166667000"
    # a cell a hair off a round size: its centres far out do not drift (they showed
    # 500001 for 500001.25 at a tolerance of a millionth of a cell)
    assert float(coordinate_text(500001.25000050006, 2.000001)) == pytest.approx(
        500001.2500005, abs=1e-9)
