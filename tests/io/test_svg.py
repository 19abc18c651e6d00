"""bgtui.io.svg: the map picture (Fig. 3), the convergence (Fig. 4) and curvature (Fig. 5) charts.

Inputs are raw parts or ``SimpleNamespace`` stand-ins for a PlanResult, so nothing here runs
the GA.
"""

from __future__ import annotations

import math
import re
import subprocess
import sys
import xml.etree.ElementTree as ET
from types import SimpleNamespace

import numpy as np
import pytest

from bgtui.core.curves.bezier import Path, composite_c2
from bgtui.core.records import HistoryRow
from bgtui.core.model.grid import Grid
from bgtui.io import svg

NS = {"s": svg.SVG_NS}


def parse(text: str) -> ET.Element:
    root = ET.fromstring(text)
    assert root.tag == f"{{{svg.SVG_NS}}}svg"
    box = [float(v) for v in root.attrib["viewBox"].split()]
    assert len(box) == 4 and box[2] > 0 and box[3] > 0
    return root


def occupied_rects(root: ET.Element) -> list[ET.Element]:
    (group,) = root.findall(".//s:g[@class='occupied']", NS)
    return group.findall("s:rect", NS)


def path_d(root: ET.Element) -> str:
    (el,) = root.findall(".//s:path[@class='path']", NS)
    return el.attrib["d"]


def numbers(text: str) -> list[float]:
    return [float(v) for v in re.findall(r"-?\d+(?:\.\d+)?", text)]


def fake_result(path: Path, grid: Grid | None = None, *, history=None, limit=None,
                samples=None, gap=0.05) -> SimpleNamespace:
    grid = grid or Grid.empty(16, 16)
    if history is None:
        history = tuple(HistoryRow(i, 300.0 - i, 310.0 - i, 400.0 - 2 * i, 0.5)
                        for i in range(21))
    return SimpleNamespace(
        problem=SimpleNamespace(grid=grid, start=(0, 0), goal=(grid.width - 1, grid.height - 1)),
        path=path, control_points=path.control_points(), length=path.length(),
        max_curvature=path.max_abs_curvature(), feasible=True, gap=gap, history=history,
        generation_found=10, config=SimpleNamespace(max_curvature=limit),
        samples=samples or (lambda: path.sample(grid.cell_size / 4.0)))


CUBIC = np.array([[5.0, 5.0], [50.0, 5.0], [60.0, 80.0], [155.0, 155.0]])


# -- the map picture --------------------------------------------------------------------------
def test_output_is_an_svg_document_with_a_view_box():
    grid = Grid.from_rows(["..@", "@..", "..."])
    parse(svg.plan_svg_from(grid, (0, 0), (2, 2), Path.single(CUBIC / 16), CUBIC / 16))
    parse(svg.plan_svg_from(grid))  # a bare map, no start, goal or path


def test_one_rect_per_occupied_cell_and_no_padding_drawn():
    # 5 x 3: the GA pads it to 8 x 8 with occupied cells, which must never be drawn
    grid = Grid.from_rows(["@...@", ".@@..", "@...."], cell_size=10.0)
    assert grid.side == 8 and grid.padded().sum() > grid.occupied.sum()
    root = parse(svg.plan_svg_from(grid, (1, 0), (3, 2)))
    rects = occupied_rects(root)
    assert len(rects) == int(grid.occupied.sum()) == 5
    for r in rects:
        x, y, w, h = (float(r.attrib[k]) for k in ("x", "y", "width", "height"))
        assert 0 <= x and x + w <= 50 and 0 <= y and y + h <= 30
    (free,) = root.findall(".//s:rect[@class='map']", NS)
    assert (float(free.attrib["width"]), float(free.attrib["height"])) == (50.0, 30.0)


def test_y_is_flipped_so_row_zero_is_drawn_at_the_bottom():
    grid = Grid.empty(3, 4, cell_size=10.0).with_cells({(1, 0): True})
    (rect,) = occupied_rects(parse(svg.plan_svg_from(grid)))
    assert (rect.attrib["x"], rect.attrib["y"]) == ("10", "30")  # y_svg = 40 - (0 + 1) * 10
    top = Grid.empty(3, 4, cell_size=10.0).with_cells({(2, 3): True})
    (rect,) = occupied_rects(parse(svg.plan_svg_from(top)))
    assert (rect.attrib["x"], rect.attrib["y"]) == ("20", "0")


def test_a_cubic_piece_is_one_exact_c_command_with_flipped_control_points():
    grid = Grid.empty(16, 16, cell_size=10.0)  # 160 units high
    root = parse(svg.plan_svg_from(grid, path=Path.single(CUBIC)))
    assert path_d(root) == "M5,155C50,155 60,80 155,5"


def test_lines_and_quadratics_are_exact_l_and_q_commands():
    grid = Grid.empty(4, 4, cell_size=1.0)
    pieces = (np.array([[0.5, 0.5], [1.25, 0.5]]),
              np.array([[1.25, 0.5], [3.5, 0.5], [3.5, 3.125]]))
    d = path_d(parse(svg.plan_svg_from(grid, path=Path(pieces))))
    assert d == "M0.5,3.5L1.25,3.5Q3.5,3.5 3.5,0.875"


def test_a_higher_degree_piece_is_a_dense_polyline_of_points_on_the_curve():
    path = composite_c2(np.array([[5.0, 5.0], [80.0, 40.0], [155.0, 155.0]]), degree=5)
    d = path_d(parse(svg.plan_svg_from(Grid.empty(16, 16), path=path)))
    assert set(re.findall(r"[A-Za-z]", d)) == {"M", "L"} and "C" not in d
    xy = np.array(numbers(d)).reshape(-1, 2)
    assert len(xy) > 50
    assert np.allclose(xy[0], [5, 155]) and np.allclose(xy[-1], [5 + 150, 5])
    # every point lies on the (flipped) curve: within rounding of a dense evaluation
    dense = path.sample(0.05)
    curve = np.column_stack([dense["x"], 160.0 - dense["y"]])
    dist = np.min(np.linalg.norm(xy[:, None, :] - curve[None, :, :], axis=2), axis=1)
    assert dist.max() < 0.05


def test_hull_of_a_square_with_an_interior_point_is_the_square():
    pts = np.array([[10, 10], [50, 10], [30, 30], [50, 50], [10, 50], [30, 10]], dtype=float)
    hull = svg.convex_hull(pts)
    assert {tuple(p) for p in hull} == {(10, 10), (50, 10), (50, 50), (10, 50)}
    grid = Grid.empty(8, 8, cell_size=10.0)  # 80 high: y_svg = 80 - y
    root = parse(svg.plan_svg_from(grid, control_points=pts))
    (poly,) = root.findall(".//s:polygon[@class='hull']", NS)
    corners = np.array(numbers(poly.attrib["points"])).reshape(-1, 2)
    assert {tuple(p) for p in corners} == {(10, 70), (50, 70), (50, 30), (10, 30)}
    circles = root.findall(".//s:g[@class='control-points']/s:circle", NS)
    assert len(circles) == len(pts)  # the interior point is still drawn, just not on the hull
    assert not root.findall(".//s:polygon", NS)[1:]
    assert not parse(svg.plan_svg_from(grid, control_points=pts, hull=False)).findall(
        ".//s:polygon", NS)


def test_convex_hull_is_counter_clockwise_and_handles_degenerate_sets():
    hull = svg.convex_hull([[0, 0], [2, 0], [2, 2], [0, 2], [1, 1]])
    x, y = hull[:, 0], hull[:, 1]
    assert 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) == pytest.approx(4.0)
    assert svg.convex_hull([[0, 0], [1, 1], [2, 2], [1, 1]]).tolist() == [[0, 0], [2, 2]]
    assert svg.convex_hull([[3, 4]]).tolist() == [[3, 4]]
    assert svg.convex_hull([[math.nan, 0], [1, 1]]).tolist() == [[1, 1]]


def test_cell_numbers_on_small_maps_only_and_counted_from_the_bottom_left():
    root = parse(svg.plan_svg_from(Grid.empty(4, 3, cell_size=10.0)))
    texts = root.findall(".//s:g[@class='cell-numbers']/s:text", NS)
    assert len(texts) == 12
    zero = next(t for t in texts if t.text == "0")
    assert (zero.attrib["x"], zero.attrib["y"]) == ("5", "25")  # bottom-left cell
    eleven = next(t for t in texts if t.text == "11")
    assert (eleven.attrib["x"], eleven.attrib["y"]) == ("35", "5")  # top-right cell
    assert not parse(svg.plan_svg_from(Grid.empty(17, 16))).findall(
        ".//s:g[@class='cell-numbers']", NS)


def test_start_and_goal_are_marked_on_their_cells():
    grid = Grid.empty(4, 4, cell_size=10.0)
    root = parse(svg.plan_svg_from(grid, (0, 0), (3, 2)))
    for cls, (cx, cy) in (("start", (5, 35)), ("goal", (35, 15))):
        (rect,) = root.findall(f".//s:g[@class='{cls}']/s:rect", NS)
        x, y, w, h = (float(rect.attrib[k]) for k in ("x", "y", "width", "height"))
        assert (x + w / 2, y + h / 2) == pytest.approx((cx, cy))


def test_picture_is_about_600_px_wide_whatever_the_cell_size():
    for cs in (0.05, 1.0, 10.0):
        root = parse(svg.plan_svg_from(Grid.empty(20, 10, cell_size=cs)))
        assert float(root.attrib["width"]) == pytest.approx(600 + 2 * svg.MARGIN_PX, abs=0.5)
    tall = parse(svg.plan_svg_from(Grid.empty(10, 40)))
    assert float(tall.attrib["height"]) <= svg.MAP_MAX_HEIGHT_PX + 100


def test_big_maps_merge_occupied_cells_into_rects_covering_exactly_the_occupied_cells():
    rng = np.random.default_rng(3)
    occ = rng.random((70, 90)) < 0.3
    occ[5, 10:40] = True
    occ[20:60, 50:80] = True  # a solid block, as a ROS map's unknown space
    cs = 0.05
    grid = Grid(occ, cell_size=cs)
    rects = occupied_rects(parse(svg.plan_svg_from(grid)))
    assert len(rects) < occ.sum() / 2
    painted = np.zeros_like(occ, dtype=int)
    for r in rects:
        x, y, w, h = (float(r.attrib[k]) / cs for k in ("x", "y", "width", "height"))
        c0, top, cw, rh = (round(v) for v in (x, y, w, h))
        assert np.allclose([x, y, w, h], [c0, top, cw, rh], atol=1e-6)
        row0 = 70 - top - rh  # back from the flipped SVG y to the bottom row
        painted[row0:row0 + rh, c0:c0 + cw] += 1
    assert np.array_equal(painted, occ.astype(int))  # exact cover, no overlap


def test_non_finite_control_points_and_pieces_are_skipped():
    grid = Grid.empty(16, 16)
    pts = np.array([[5.0, 5.0], [math.nan, 3.0], [155.0, math.inf], [155.0, 155.0]])
    root = parse(svg.plan_svg_from(grid, control_points=pts))
    assert len(root.findall(".//s:g[@class='control-points']/s:circle", NS)) == 2
    bad = np.array([[155.0, 5.0], [math.nan, 5.0], [155.0, 155.0]])
    pieces = [CUBIC[[0, 3]], np.array([[155.0, 155.0], [155.0, 5.0]]), bad]
    d = path_d(parse(svg.plan_svg_from(grid, path=pieces)))
    assert d == "M5,155L155,5L155,155"


def test_plan_svg_captions_length_feasibility_curvature_and_gap():
    result = fake_result(Path.single(CUBIC))
    text = svg.plan_svg(result)
    root = parse(text)
    assert text == svg.plan_svg_from(result.problem.grid, (0, 0), (15, 15), result.path,
                                     result.control_points, title="Smooth path from cell 0 to "
                                     "cell 255", caption=svg.plan_caption(result))
    (caption,) = root.findall(".//s:text[@class='caption']", NS)
    assert "length " in caption.text and "feasible yes" in caption.text
    assert "max curvature" in caption.text and "gap 5.00%" in caption.text
    nan_gap = fake_result(Path.single(CUBIC), gap=math.nan)
    nan_gap.max_curvature = math.inf
    assert "gap n/a" in svg.plan_caption(nan_gap) and "curvature inf" in svg.plan_caption(nan_gap)


def test_same_input_gives_the_same_bytes():
    path = composite_c2(np.array([[5.0, 5.0], [60.0, 100.0], [155.0, 155.0]]), degree=5)
    for make in (svg.plan_svg, svg.convergence_svg, svg.curvature_svg):
        assert make(fake_result(path, limit=0.1)) == make(fake_result(path, limit=0.1))


def test_titles_and_captions_are_escaped():
    root = parse(svg.plan_svg_from(Grid.empty(2, 2), title="a < b & \"c\"", caption="<x>"))
    assert root.find("s:title", NS).text == "a < b & \"c\""


@pytest.mark.parametrize("name", ["ctl\x01x", "a\x00b", "bad\udcff", "lone\ud800", "\ufffe"])
def test_characters_xml_cannot_hold_are_replaced(name, tmp_path):
    """A map named with a control character wrote an SVG no XML parser reads; one whose name
    had a byte that is not UTF-8 (a lone surrogate) was an internal error on writing."""
    grid = Grid.empty(2, 2, name=name)
    text = svg.plan_svg_from(grid, caption=name)
    svg.write_svg(text, tmp_path / "m.svg")
    root = parse((tmp_path / "m.svg").read_bytes().decode("utf-8"))
    shown = "".join("\ufffd" if c in "\x00\x01\udcff\ud800\ufffe" else c for c in name)
    assert root.find("s:title", NS).text == f"{shown} (2x2, cell 10)"
    assert root.find(".//s:text[@class='caption']", NS).text == shown


# -- charts -----------------------------------------------------------------------------------
def test_nice_ticks_use_1_2_5_steps_and_cover_the_range():
    for lo, hi in ((0, 1), (0.013, 0.087), (-3.2, 47), (120, 9876), (-1e-5, 2e-5), (0.1, 0.3)):
        start, end, step, ticks = svg.nice_ticks(lo, hi)
        mantissa = step / 10 ** math.floor(math.log10(step))
        assert round(mantissa, 9) in (1, 2, 5)
        assert start <= lo + 1e-9 * step and end >= hi - 1e-9 * step and ticks[0] == start
        assert ticks[-1] == pytest.approx(end) and 3 <= len(ticks) <= 12
        assert all(len(repr(t)) <= 8 for t in ticks)  # round values, no 0.30000000000000004


def test_nice_ticks_of_an_empty_range_do_not_divide_by_zero():
    for v in (0.0, 7.0, -2.5):
        start, end, step, _ = svg.nice_ticks(v, v)
        assert start < v < end and step > 0
    assert svg.nice_ticks(0, 0, integer=True)[2] >= 1


def test_convergence_chart_of_a_single_generation():
    path = Path.single(CUBIC)
    one = fake_result(path, history=(HistoryRow(0, 250.0, 250.0, 250.0, 1.0),))
    root = parse(svg.convergence_svg(one))
    assert root.findall(".//s:g[@class='series']/s:circle", NS)  # a lone point is a dot


def test_convergence_chart_of_a_constant_series_draws_every_line():
    flat = tuple(HistoryRow(i, 100.0, 100.0, 100.0, 1.0) for i in range(10))
    root = parse(svg.convergence_svg(fake_result(Path.single(CUBIC), history=flat)))
    lines = root.findall(".//s:g[@class='series']/s:path", NS)
    assert len(lines) == 3
    ys = np.array(numbers(lines[0].attrib["d"])).reshape(-1, 2)[:, 1]
    assert np.all(np.isfinite(ys)) and np.ptp(ys) == 0


def test_convergence_chart_puts_best_below_mean():
    root = parse(svg.convergence_svg(fake_result(Path.single(CUBIC))))
    best, generation, mean = root.findall(".//s:g[@class='series']/s:path", NS)
    y_best = np.array(numbers(best.attrib["d"])).reshape(-1, 2)[:, 1]
    y_mean = np.array(numbers(mean.attrib["d"])).reshape(-1, 2)[:, 1]
    assert np.all(y_best > y_mean)  # smaller objective is lower on the page: larger SVG y
    labels = [t.text for t in root.iter(f"{{{svg.SVG_NS}}}text")]
    assert "generation" in labels and "best objective" in labels and "population mean" in labels
    assert "generation best" in labels and generation.attrib["stroke"] == svg.GREEN


def test_convergence_chart_draws_each_generations_best_where_it_rises_again():
    """The paper's Fig. 4 is "the optimum chromosome in each generation": the paper's GA keeps
    no elite, so a generation's best can be worse than an earlier one. The chart drew only the
    best so far (a review); the generation's own best is a line of its own."""
    rows = [HistoryRow(0, 300.0, 300.0, 900.0, 0.0), HistoryRow(1, 250.0, 250.0, 800.0, 0.0),
            HistoryRow(2, 250.0, 280.0, 700.0, 0.0), HistoryRow(3, 240.0, 240.0, 600.0, 0.0)]
    root = parse(svg.convergence_svg(fake_result(Path.single(CUBIC), history=tuple(rows))))
    best, generation, _ = root.findall(".//s:g[@class='series']/s:path", NS)
    y_best = np.array(numbers(best.attrib["d"])).reshape(-1, 2)[:, 1]
    y_gen = np.array(numbers(generation.attrib["d"])).reshape(-1, 2)[:, 1]
    assert y_gen[2] < y_best[2] and y_gen[2] < y_gen[1]       # 280 is drawn above 250
    assert y_gen[[0, 1, 3]].tolist() == y_best[[0, 1, 3]].tolist()


def test_a_far_mean_is_cut_off_and_does_not_flatten_the_best():
    """maze-128's first generation: a mean 10^4 times the best. The best keeps the plot's
    height; the mean is drawn clipped to the plot area."""
    rows = [HistoryRow(0, 2.1e7, 2.1e7, 3.1e11, 0.0)] + [
        HistoryRow(g, 2.1e7 * 0.9 ** g, 2.1e7 * 0.9 ** g, 2.2e7 * 0.9 ** g, 0.0)
        for g in range(1, 9)]
    root = parse(svg.convergence_svg(fake_result(Path.single(CUBIC), history=tuple(rows))))
    groups = root.findall(".//s:g[@class='series']", NS)
    assert "clip-path" not in groups[0].attrib and "clip-path" not in groups[1].attrib
    assert groups[2].attrib["clip-path"] == f"url(#{svg.CLIP_ID})"
    clip = root.find(f".//s:clipPath[@id='{svg.CLIP_ID}']/s:rect", NS)
    axes = root.find(".//s:rect[@class='axes']", NS)
    assert all(clip.attrib[k] == axes.attrib[k] for k in ("x", "y", "width", "height"))
    best = np.array(numbers(groups[0].find("s:path", NS).attrib["d"])).reshape(-1, 2)[:, 1]
    assert np.ptp(best) >= float(axes.attrib["height"]) / 5   # was under 0.1 px: flat


def test_empty_history_draws_empty_axes():
    root = parse(svg.convergence_svg(fake_result(Path.single(CUBIC), history=())))
    assert "no data" in [t.text for t in root.iter(f"{{{svg.SVG_NS}}}text")]


def test_curvature_chart_marks_the_maximum_and_the_limit():
    path = composite_c2(np.array([[5.0, 5.0], [60.0, 100.0], [155.0, 155.0]]), degree=5)
    root = parse(svg.curvature_svg(fake_result(path, limit=0.1)))
    labels = [t.text or "" for t in root.iter(f"{{{svg.SVG_NS}}}text")]
    assert any(t.startswith("max |curvature| = ") for t in labels)
    assert any(t.startswith("limit") for t in labels)
    guides = root.findall(".//s:path[@class='guide']", NS)
    assert len(guides) == 2 and all("stroke-dasharray" in g.attrib for g in guides)
    # no limit set: no guide lines
    assert not parse(svg.curvature_svg(fake_result(path))).findall(
        ".//s:path[@class='guide']", NS)


def test_a_limit_beyond_any_plot_is_not_drawn():
    """--max-curvature 1e308 (now exported as given, not as null): the +-limit guides took the
    chart's range past floating point, an OverflowError drawing its ticks."""
    path = composite_c2(np.array([[5.0, 5.0], [60.0, 100.0], [155.0, 155.0]]), degree=5)
    root = parse(svg.curvature_svg(fake_result(path, limit=1e308)))
    assert not root.findall(".//s:path[@class='guide']", NS)
    assert svg.plottable_limit(1e308) is None and svg.plottable_limit(0.1) == 0.1


def test_the_maximum_marker_sits_at_the_value_its_label_gives(monkeypatch):
    """The label gives the refined maximum (above every sample's value); the marker is drawn
    at that value, with the sign of the curvature at the sample nearest it."""
    path = composite_c2(np.array([[5.0, 5.0], [60.0, 100.0], [155.0, 155.0]]), degree=5)
    result = fake_result(path, limit=0.1)
    smp = result.samples()
    sampled = float(np.abs(smp["curvature"]).max())
    result.max_curvature = 1.5 * sampled
    seen = {}
    real = svg.line_chart
    monkeypatch.setattr(svg, "line_chart",
                        lambda *a, **k: seen.setdefault("markers", k["markers"]) and real(*a, **k))
    svg.curvature_svg(result)
    (marker,) = seen["markers"]
    i = int(np.argmax(np.abs(smp["curvature"])))
    assert marker.y == pytest.approx(np.copysign(1.5 * sampled, smp["curvature"][i]))
    assert marker.label.startswith(f"max |curvature| = {svg._figure(1.5 * sampled)}")


def test_non_finite_curvature_does_not_crash():
    # a cusp: the first two control points coincide, so the speed is zero at t = 0
    cusp = Path.single(np.array([[10.0, 10.0], [10.0, 10.0], [80.0, 120.0], [150.0, 10.0]]))
    text = svg.curvature_svg(fake_result(cusp, limit=0.1))
    labels = [t.text or "" for t in parse(text).iter(f"{{{svg.SVG_NS}}}text")]
    assert "cusp: max |curvature| = inf" in labels
    assert any(t.startswith("max finite |curvature| = ") for t in labels)
    root = parse(text)
    (cusp_line,) = root.findall(f".//s:path[@class='guide'][@stroke='{svg.RED}']", NS)
    (axes,) = root.findall(".//s:rect[@class='axes']", NS)
    assert numbers(cusp_line.attrib["d"])[0] == float(axes.attrib["x"])  # s = 0: the left edge
    assert "nan" not in text and "inf," not in text

    def samples():
        return {"s": np.array([0.0, 1.0, 2.0, 3.0, 4.0]),
                "curvature": np.array([0.1, math.nan, -math.inf, 0.2, 0.05]),
                "x": np.zeros(5), "y": np.zeros(5), "heading": np.zeros(5)}

    parse(svg.curvature_svg(fake_result(Path.single(CUBIC), samples=samples)))

    def nothing_finite():
        return {"s": np.array([0.0, 1.0]), "curvature": np.array([math.inf, math.nan])}

    parse(svg.curvature_svg(fake_result(Path.single(CUBIC), samples=nothing_finite)))


# -- writing and hygiene ----------------------------------------------------------------------
def test_write_svg_writes_the_exact_text(tmp_path):
    text = svg.plan_svg_from(Grid.empty(3, 3), (0, 0), (2, 2), title="ünïcode κ")
    target = tmp_path / "plan.svg"
    svg.write_svg(text, target)
    assert target.read_bytes() == text.encode("utf-8")
    assert [p.name for p in tmp_path.iterdir()] == ["plan.svg"]  # no temporary file left


def test_svg_module_imports_no_ui_or_plotting_library():
    code = ("import sys, bgtui.io.svg; "
            "print(sorted(m for m in ('textual', 'rich', 'plotext', 'matplotlib') "
            "if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, timeout=60).stdout
    assert out.strip() == "[]"


def test_nice_ticks_of_a_range_narrower_than_float_rounding_do_not_divide_by_zero():
    # a straight path's objective: constant up to the last bit (found by the CLI fuzz test)
    start, end, step, ticks = svg.nice_ticks(29.999999999999996, 30.0, count=5)
    assert start < 29.999999999999996 and end > 30.0 and len(ticks) >= 2 and step > 0
    chart = svg.line_chart([svg.Series([0, 1, 2], [29.999999999999996, 30.0, 30.0])])
    assert chart.startswith("<svg")
