"""Map file formats (bgtui.io.maps, bgtui.io.atomic) and the bundled maps."""

from __future__ import annotations

import json
import os
import tempfile
from collections import deque
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bgtui.core.model.grid import MAX_CELL, MIN_CELL, ORIGIN_CELLS, Grid, MapError
from bgtui.io import atomic, maps
from bgtui.io.atomic import atomic_write_all, atomic_write_bytes, atomic_write_text
from bgtui.io.ros import read_ros_yaml
from bgtui.io.maps import (
    MapDocument,
    ScenQuery,
    load_document,
    load_map,
    load_ros,
    load_scen,
    read_json_document,
    read_json_map,
    read_movingai,
    read_pgm,
    read_scen,
    save_document,
    write_json_map,
    write_movingai,
    write_ros,
)

MAPS_DIR = Path(__file__).resolve().parents[2] / "maps"
SHARED_MOVINGAI = Path(__file__).resolve().parents[3] / "shared" / "maps" / "movingai"
BUNDLED = ["paper_fig2", "empty16", "corridor", "maze", "cluttered64", "rect_24x40"]


def movingai(rows: list[str], tail: str = "") -> str:
    return f"type octile\nheight {len(rows)}\nwidth {len(rows[0])}\nmap\n" + "\n".join(rows) \
        + "\n" + tail


# -- MovingAI .map ----------------------------------------------------------------------------
def test_movingai_hand_checked_orientation_and_characters():
    text = movingai(["@...", ".GSO", "T..W"], tail="Map from Sturtevant, Benchmarks for Grid-"
                                                   "Based Pathfinding.\n@@@ not a row\n")
    g = read_movingai(text, name="tiny")
    assert (g.width, g.height, g.name) == (4, 3, "tiny")
    # the LAST text line is row 0 (bottom): "T..W"
    assert g.occupied[0].tolist() == [True, False, False, True]
    assert g.occupied[1].tolist() == [False, False, False, True]   # ".GSO"
    assert g.occupied[2].tolist() == [True, False, False, False]   # "@..." is the top row
    assert not g.is_free(0, 2) and g.is_free(1, 2) and not g.is_free(0, 0)
    assert g.cell_size == 10.0 and g.origin == (0.0, 0.0)


terrain_rows = st.integers(1, 6).flatmap(lambda w: st.lists(
    st.text(alphabet=".GS@OTW", min_size=w, max_size=w), min_size=1, max_size=6))


@settings(max_examples=200)
@given(terrain_rows, st.data())
def test_a_saved_movingai_map_keeps_its_letters_where_its_cells_are_unchanged(rows, data):
    """A save wrote '.' and '@' only: a game map's trees, water, swamp and out-of-bounds cells
    (T, W, S, O; G) were lost at the first save (a review). Read and written back it is the
    same text; a toggled cell is '.' or '@', every other keeps its letter."""
    grid, terrain = maps.read_movingai_terrain(movingai(rows))
    assert write_movingai(grid, terrain) == movingai(rows)
    assert write_movingai(grid) == movingai(grid.to_rows())      # without letters: '.' '@'
    col = data.draw(st.integers(0, grid.width - 1))
    row = data.draw(st.integers(0, grid.height - 1))
    edited = grid.with_cells({(col, row): not grid.occupied[row, col]})
    out = write_movingai(edited, terrain).split("\n")[4:4 + grid.height]
    for y, line in enumerate(out):
        for x, ch in enumerate(line):
            if (x, grid.height - 1 - y) == (col, row):
                assert ch == ("@" if edited.occupied[row, col] else ".")
            else:
                assert ch == rows[y][x]


def test_a_movingai_maps_letters_survive_the_app_s_save(tmp_path):
    """Through the document the app edits and saves: loaded, one cell toggled as the editor
    does it (dataclasses.replace of the grid), saved."""
    import dataclasses

    path = tmp_path / "game.map"
    path.write_text(movingai(["TT..W", "T.GSO", "@@..."]))
    doc = load_document(path)
    grid = doc.grid.with_cells({(1, 1): True})
    save_document(dataclasses.replace(doc, grid=grid), path)
    assert path.read_text() == movingai(["TT..W", "T@GSO", "@@..."])
    save_document(MapDocument(grid), tmp_path / "plain.map")       # no letters: as before
    assert (tmp_path / "plain.map").read_text() == movingai(["@@..@", "@@..@", "@@..."])


def test_movingai_citation_footer_is_accepted_without_a_warning():
    notes: list[str] = []
    text = movingai(["@...", "...."], tail="Map from Sturtevant, Benchmarks for Grid-Based "
                                           "Pathfinding.\n@@@ not a row\n")
    assert read_movingai(text, warnings=notes).to_rows() == ["@...", "...."]
    assert notes == []


def test_movingai_rows_beyond_the_header_height_are_a_warning(tmp_path):
    notes: list[str] = []
    text = "type octile\nheight 2\nwidth 3\nmap\n...\n.@.\n@@@\n\nfooter\n"
    g = read_movingai(text, warnings=notes)
    assert g.to_rows() == ["...", ".@."]  # the header decides, as before
    assert notes == ["line 7: the header says height 2, but a map row follows; only the first "
                     "2 rows are used"]
    path = tmp_path / "short.map"
    path.write_text("type octile\nheight 1\nwidth 2\nmap\n..\n.@\n@@\n")
    doc = load_document(path)
    assert doc.warnings == (f"{path}: line 6: the header says height 1, but 2 more map rows "
                            f"follow; only the first row is used",)
    assert doc == MapDocument(Grid.from_rows([".."], name="short"))  # warnings not compared


def test_the_real_movingai_maps_are_there():
    assert len(list(SHARED_MOVINGAI.glob("*.map"))) >= 5


@pytest.mark.parametrize("path", sorted(SHARED_MOVINGAI.glob("*.map")), ids=lambda p: p.name)
def test_real_movingai_maps_load_without_warnings(path):
    doc = load_document(path)
    assert doc.warnings == ()
    height = int(path.read_text().split("\n")[1].split()[1])
    assert doc.grid.height == height and doc.grid.occupied.any() and not doc.grid.occupied.all()


def test_movingai_crlf_and_no_trailing_newline():
    g = read_movingai("type octile\r\nheight 2\r\nwidth 2\r\nmap\r\n.@\r\n..")
    assert g.to_rows() == [".@", ".."]


def test_movingai_rows_may_end_in_blanks_as_the_header_lines_may():
    """Spaces or tabs after a row are no cells (a review: '.@. ' was refused as 4 cells,
    while the header lines took the same blanks); blanks before one still are an error."""
    warnings: list[str] = []
    g = read_movingai("type octile \nheight 2\nwidth 3\t\nmap \n.@. \n...\t \n...  \n",
                      warnings=warnings)
    assert g.to_rows() == [".@.", "..."]
    assert warnings == ["line 7: the header says height 2, but a map row follows; only the "
                        "first 2 rows are used"]
    with pytest.raises(MapError, match="line 5, column 1: unknown map character ' '"):
        read_movingai("type octile\nheight 1\nwidth 3\nmap\n .@\n")


def test_movingai_and_scen_lines_may_end_in_a_lone_cr():
    """Old Mac line ends: the whole file was one line ("line 1: expected 'type octile'")."""
    g = read_movingai("type octile\rheight 2\rwidth 2\rmap\r.@\r..\r")
    assert g.to_rows() == [".@", ".."]
    # CRCRLF is one line end, as when every CR was stripped from the lines' ends
    g = read_movingai("type octile\r\r\nheight 2\r\r\nwidth 2\r\r\nmap\r\r\n.@\r\r\n..\r\r\n")
    assert g.to_rows() == [".@", ".."]
    assert read_scen("version 1\r0\tm\t4\t3\t0\t0\t3\t2\t1\r") == read_scen(
        "version 1\n0\tm\t4\t3\t0\t0\t3\t2\t1\n")


def test_write_movingai_text():
    g = Grid.from_rows(["..@", "@.."])
    assert write_movingai(g) == "type octile\nheight 2\nwidth 3\nmap\n..@\n@..\n"


@pytest.mark.parametrize("text, message", [
    ("", "line 1: expected 'type octile'"),
    ("type octagon\nheight 1\nwidth 1\nmap\n.\n", "line 1: expected 'type octile'"),
    ("type octile\nwidth 1\nheight 1\nmap\n.\n", "line 2: expected 'height N'"),
    ("type octile\nheight x\nwidth 1\nmap\n.\n", "line 2: height must be a positive"),
    ("type octile\nheight 1\nwidth 0\nmap\n.\n", "line 3: width must be a positive"),
    ("type octile\nheight 1\nwidth 1\nmaps\n.\n", "line 4: expected 'map'"),
    ("type octile\nheight 2\nwidth 3\nmap\n...\n..\n", "line 6: row has 2 cells, expected 3"),
    ("type octile\nheight 2\nwidth 3\nmap\n...\n....\n", "line 6: row has 4 cells, expected 3"),
    ("type octile\nheight 2\nwidth 3\nmap\n...\n.x.\n",
     "line 6, column 2: unknown map character 'x'"),
    ("type octile\nheight 3\nwidth 3\nmap\n...\n...\n", "line 7: expected map row 3 of 3"),
    ("type octile\nheight 2\nwidth 1\nmap\n", "line 5: expected map row 1 of 2"),
])
def test_movingai_errors_name_the_line(text, message):
    with pytest.raises(MapError) as err:
        read_movingai(text)
    assert str(err.value).startswith(message)
    assert "\n" not in str(err.value)


def test_load_map_prefixes_the_path_and_uses_the_stem(tmp_path):
    good = tmp_path / "room.map"
    good.write_text(movingai(["..", "@."]))
    assert load_map(good) == Grid.from_rows(["..", "@."], name="room")
    bad = tmp_path / "bad.map"
    bad.write_text("type octile\nheight 1\nwidth 2\nmap\n.\n")
    with pytest.raises(MapError, match=r"^.*bad\.map: line 5: row has 1 cells, expected 2$"):
        load_map(bad)


def test_file_errors(tmp_path):
    with pytest.raises(MapError, match=r"nope\.map: cannot read: no such file$"):
        load_map(tmp_path / "nope.map")
    folder = tmp_path / "folder.map"
    folder.mkdir()
    with pytest.raises(MapError, match=r"folder\.map: cannot read: it is a directory$"):
        load_map(folder)
    binary = tmp_path / "binary.map"
    binary.write_bytes(b"type octile\nheight 1\nwidth 1\nmap\n\xff\xfe\n")
    with pytest.raises(MapError, match=r"binary\.map: not a text file \(byte 33 is not UTF-8\)"):
        load_map(binary)
    other = tmp_path / "map.png"
    other.write_bytes(b"")
    with pytest.raises(MapError, match=r"map\.png: unknown map format '\.png'"):
        load_map(other)
    with pytest.raises(MapError, match=r"unknown map format '\(no extension\)'"):
        load_document(tmp_path / "README")


# -- MovingAI .scen ---------------------------------------------------------------------------
def test_scen_hand_checked_y_flip(tmp_path):
    text = ("version 1\n"
            "0\tmaps/room.map\t4\t3\t0\t0\t3\t2\t3.41421356\n"
            "\n"
            "7\tmaps/room.map\t4\t3\t1\t1\t2\t0\t1.5\n")
    queries = read_scen(text)
    # y = 0 is the top row: row = height - 1 - y
    assert queries == [
        ScenQuery(0, "maps/room.map", 4, 3, (0, 2), (3, 0), 3.41421356),
        ScenQuery(7, "maps/room.map", 4, 3, (1, 1), (2, 2), 1.5),
    ]
    path = tmp_path / "room.map.scen"
    path.write_text(text)
    assert load_scen(path) == queries


@pytest.mark.parametrize("text, message", [
    ("", "line 1: expected 'version N'"),
    ("0\tm\t4\t3\t0\t0\t3\t2\t1\n", "line 1: expected 'version N'"),
    ("version 1\n0\tm\t4\t3\t0\t0\t3\t2\n", "line 2: expected 9 tab-separated fields, got 8"),
    ("version 1\n0\tm\t4\t3\t0\t0\t3\tx\t1\n", "line 2: goal y must be a whole number"),
    ("version 1\n0\tm\t4\t3\t4\t0\t3\t2\t1\n", "line 2: start (4, 0) is outside the 4x3 map"),
    ("version 1\n\n0\tm\t4\t3\t0\t0\t3\t2\tnan\n", "line 3: optimal length must be a number"),
    ("version 1\n0\tm\t0\t3\t0\t0\t0\t2\t1\n", "line 2: map size 0x3 must be at least 1x1"),
    # (an internal error when the suite looked the map up)
    ("version 1\n0\te\x00.map\t4\t3\t0\t0\t3\t2\t1\n", "line 2: the map name has a NUL"),
    # (read as the scenario's own folder: 'cannot read: it is a directory', no line)
    ("version 1\n0\t\t4\t3\t0\t0\t3\t2\t1\n", "line 2: the map name (the second field) is"),
])
def test_scen_errors(text, message):
    with pytest.raises(MapError) as err:
        read_scen(text)
    assert str(err.value).startswith(message)


def test_load_scen_error_names_the_file(tmp_path):
    path = tmp_path / "q.scen"
    path.write_text("version 1\nnonsense\n")
    with pytest.raises(MapError, match=r"q\.scen: line 2: expected 9"):
        load_scen(path)


# -- bgtui JSON map ---------------------------------------------------------------------------
def test_json_text_is_deterministic_and_readable():
    g = Grid(np.array([[0, 1, 0], [0, 0, 0]], bool), cell_size=0.5, origin=(1.25, -3.0),
             name="demo")
    text = write_json_map(g, start=(0, 0), goal=(2, 1))
    assert text == (
        '{\n'
        '  "format": "bgtui.map/1",\n'
        '  "name": "demo",\n'
        '  "width": 3,\n'
        '  "height": 2,\n'
        '  "cell_size": 0.5,\n'
        '  "origin": [1.25, -3.0],\n'
        '  "rows": [\n'
        '    "...",\n'
        '    ".@."\n'
        '  ],\n'
        '  "start": [0, 0],\n'
        '  "goal": [2, 1]\n'
        '}\n')
    assert read_json_map(text) == g
    assert read_json_document(text) == MapDocument(g, (0, 0), (2, 1))


def test_json_defaults_and_name_fallback():
    text = '{"format": "bgtui.map/1", "width": 2, "height": 1, "rows": [".@"]}'
    doc = read_json_document(text, name="fallback")
    assert doc == MapDocument(Grid.from_rows([".@"], name="fallback"), None, None)


@pytest.mark.parametrize("change, message", [
    ({"format": "bgtui.map/2"}, "unsupported bgtui map version '2'"),
    ({"format": "geojson"}, "not a bgtui map (format is 'geojson'"),
    ({"width": 3}, "row 1 has 2 cells, expected width 3"),
    ({"width": True}, "width must be a positive whole number, got True"),
    ({"height": 0}, "height must be a positive whole number"),
    ({"height": 3}, "rows has 2 rows, expected height 3"),
    ({"rows": [".@", "x."]}, "row 2, column 1: unknown map character 'x'"),
    ({"rows": "..@."}, "rows must be a list of strings"),
    ({"cell_size": 0}, "cell_size must be a positive number"),
    ({"cell_size": 10 ** 400}, "cell_size must be a positive number"),
    ({"origin": [0, "1"]}, "origin must be [x, y]"),
    ({"name": 3}, "name must be a string"),
    ({"start": [2, 0]}, "start (2, 0) is outside the 2x2 map"),
    ({"goal": [0, 1.5]}, "goal must be [col, row] or null"),
    ({"colour": "red"}, "unknown key 'colour'"),
    ({"start_heading": 45}, "start_heading is given but start is null"),
    ({"goal": [1, 1], "goal_heading": "east"}, "goal_heading must be a number of degrees or "
                                               "null, got 'east'"),
    ({"start": [0, 0], "start_heading": True}, "start_heading must be a number of degrees"),
    ({"start": [0, 0], "start_heading": 1e400}, "start_heading must be a number of degrees"),
    ({"units": "cm"}, 'units must be "m" (metres) or absent (map units), got \'cm\''),
    ({"units": 1}, 'units must be "m" (metres) or absent (map units), got 1'),
])
def test_json_validation(change, message):
    data = {"format": "bgtui.map/1", "name": "", "width": 2, "height": 2, "cell_size": 1.0,
            "origin": [0, 0], "rows": [".@", ".."], "start": None, "goal": None}
    data.update(change)
    with pytest.raises(MapError) as err:
        read_json_map(json.dumps(data))
    assert str(err.value).startswith(message)


@pytest.mark.parametrize("text, message", [
    ("{", "line 1: not valid JSON"),
    ("[1, 2]", "a bgtui map must be a JSON object"),
    ('{"format": "bgtui.map/1"}', "missing key 'width'"),
    ("[" * 100000, "not valid JSON"),
    # a key given twice: json would keep the last, silently (a review)
    ('{"format": "bgtui.map/1", "width": 3, "height": 1, "rows": ["..."], "rows": ["@@@"]}',
     "key 'rows' is given twice in bgtui map"),
    # a plan's export opened as a map said "unknown key 'certificate' in bgtui map" (a review)
    ('{"format": "bgtui.path/1", "map": {"name": "paper_fig2"}, "certificate": "clear"}',
     "this is a bgtui path export ('bgtui.path/1'), not a map (planned on the map "
     "'paper_fig2'): open the map it was planned on"),
    ('{"format": "bgtui.path/1", "map": 3}',
     "this is a bgtui path export ('bgtui.path/1'), not a map: open the map"),
])
def test_json_not_a_map(text, message):
    with pytest.raises(MapError) as err:
        read_json_map(text)
    assert str(err.value).startswith(message)


def test_write_json_rejects_a_query_outside_the_map():
    with pytest.raises(MapError, match=r"goal \(5, 0\) is outside the 2x2 map"):
        write_json_map(Grid.empty(2, 2), goal=(5, 0))
    with pytest.raises(MapError, match=r"start \(-1, 0\) is outside"):
        MapDocument(Grid.empty(2, 2), start=(-1, 0))


# -- documents --------------------------------------------------------------------------------
def test_documents_for_every_format(tmp_path):
    g = Grid.from_rows(["..", "@."], cell_size=2.0, name="d")
    doc = MapDocument(g, (0, 1), (1, 0))
    save_document(doc, tmp_path / "d.json")
    assert load_document(tmp_path / "d.json") == doc
    save_document(doc, tmp_path / "d.map")
    assert load_document(tmp_path / "d.map") == MapDocument(Grid.from_rows(["..", "@."], name="d"))
    write_ros(g, tmp_path / "d.yaml")
    assert load_document(tmp_path / "d.yaml") == MapDocument(g)
    with pytest.raises(MapError, match=r"d\.yaml: cannot save a map as '\.yaml' \(use \.json"):
        save_document(doc, tmp_path / "d.yaml")


def test_save_document_into_a_missing_directory(tmp_path):
    with pytest.raises(MapError, match=r"x\.json: cannot write: no such file$"):
        save_document(MapDocument(Grid.empty(1, 1)), tmp_path / "missing" / "x.json")


@pytest.mark.parametrize("target", ["os.replace", "os.fsync"])
def test_save_document_is_atomic(tmp_path, monkeypatch, target):
    path = tmp_path / "keep.json"
    old = MapDocument(Grid.empty(2, 2, name="old"))
    save_document(old, path)
    before = path.read_bytes()

    def boom(*args, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(atomic.os, target.split(".")[1], boom)
    with pytest.raises(MapError, match=r"keep\.json: cannot write: No space left on device"):
        save_document(MapDocument(Grid.empty(3, 3, name="new")), path)
    monkeypatch.undo()
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["keep.json"]


def test_save_document_serialisation_failure_leaves_file(tmp_path, monkeypatch):
    path = tmp_path / "keep.json"
    path.write_text("original")

    def broken(*args, **kwargs):
        raise RuntimeError("serialiser crashed")

    monkeypatch.setattr(maps, "write_json_map", broken)
    with pytest.raises(RuntimeError):
        save_document(MapDocument(Grid.empty(1, 1)), path)
    assert path.read_text() == "original"
    assert [p.name for p in tmp_path.iterdir()] == ["keep.json"]


def test_a_save_keeps_the_line_ends_of_the_map_it_replaces(tmp_path):
    """MovingAI's maps end their lines with CRLF: a save of two edited cells rewrote every line
    with LF (a review). A save over such a file keeps CRLF; a new file, or one with LF, gets
    LF; either reads back the same map."""
    from bgtui.io.bundled import path_of
    from bgtui.io.maps import load_document, save_document

    doc = load_document(str(path_of("paper_fig2.map")))
    crlf, lf, new = tmp_path / "crlf.map", tmp_path / "lf.map", tmp_path / "new.map"
    text = path_of("paper_fig2.map").read_text()
    crlf.write_bytes(text.replace("\n", "\r\n").encode())
    lf.write_text(text)
    for target in (crlf, lf, new):
        save_document(doc, target)
        assert np.array_equal(load_document(str(target)).grid.occupied, doc.grid.occupied)
    assert crlf.read_bytes().count(b"\r\n") == crlf.read_bytes().count(b"\n") == 20
    assert b"\r" not in lf.read_bytes() and b"\r" not in new.read_bytes()


def test_atomic_write_refuses_a_file_that_may_not_be_written(tmp_path):
    """A rename needs only the folder's permission: a read-only file (chmod a-w) was replaced
    without a word, even by a save of the open map (a review). It is refused before anything is
    written, through a link too; a file that may be written is replaced as before."""
    path = tmp_path / "f.txt"
    path.write_text("mine")
    path.chmod(0o444)
    link = tmp_path / "link.txt"
    link.symlink_to(path)
    for target in (path, link):
        with pytest.raises(atomic.ReadOnlyFileError) as caught:
            atomic_write_all([(tmp_path / "other.txt", b"x"), (target, b"new")])
        assert caught.value.strerror == "it is read-only (mode 0444); refusing to replace it"
        assert caught.value.filename == str(target)
    assert path.read_text() == "mine" and sorted(p.name for p in tmp_path.iterdir()) == [
        "f.txt", "link.txt"]                       # the other file was not written either
    path.chmod(0o644)
    atomic_write_bytes(link, b"new")
    assert path.read_bytes() == b"new" and link.is_symlink()


def test_atomic_write_keeps_mode_and_cleans_up_on_interrupt(tmp_path, monkeypatch):
    path = tmp_path / "f.txt"
    atomic_write_text(path, "one\n")
    assert path.read_text() == "one\n" and (path.stat().st_mode & 0o777) == 0o644
    path.chmod(0o600)
    atomic_write_bytes(path, b"two")
    assert path.read_bytes() == b"two" and (path.stat().st_mode & 0o777) == 0o600

    def interrupt(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(atomic.os, "replace", interrupt)
    with pytest.raises(KeyboardInterrupt):
        atomic_write_text(path, "three")
    monkeypatch.undo()
    assert path.read_bytes() == b"two"
    assert [p.name for p in tmp_path.iterdir()] == ["f.txt"]


# -- property tests ---------------------------------------------------------------------------
positive = st.floats(min_value=MIN_CELL, max_value=MAX_CELL, allow_nan=False)


@st.composite
def grids(draw, with_geometry: bool = True, with_name: bool = True):
    h = draw(st.integers(1, 12))
    w = draw(st.integers(1, 12))
    cells = draw(st.lists(st.booleans(), min_size=h * w, max_size=h * w))
    occ = np.array(cells, dtype=bool).reshape(h, w)
    if not with_geometry:
        return Grid(occ, name=draw(st.text(max_size=10)) if with_name else "")
    cs = draw(positive)
    far = st.floats(-ORIGIN_CELLS * cs, ORIGIN_CELLS * cs)      # the furthest a Grid allows
    return Grid(occ, cell_size=cs, origin=(draw(far), draw(far)),
                name=draw(st.text(max_size=10)) if with_name else "")


@given(grids(with_geometry=False))
def test_movingai_round_trip(g):
    assert read_movingai(write_movingai(g), name=g.name) == g


@given(grids(), st.data())
def test_json_round_trip(g, data):
    cell = st.tuples(st.integers(0, g.width - 1), st.integers(0, g.height - 1))
    start, goal = data.draw(st.none() | cell), data.draw(st.none() | cell)
    degrees = st.none() | st.floats(allow_nan=False, allow_infinity=False)
    heads = [data.draw(degrees) if end is not None else None for end in (start, goal)]
    units = data.draw(st.sampled_from(["m", None]))
    text = write_json_map(g, start, goal, *heads, units=units)
    assert read_json_map(text) == g
    doc = read_json_document(text)
    assert doc == MapDocument(g, start, goal, start_heading=heads[0], goal_heading=heads[1])
    assert doc.units == units
    assert write_json_map(read_json_map(text), start, goal, *heads, units=units) == text
    # a map without headings or units is written as it always was: no such keys at all
    assert ("_heading" in text) == any(h is not None for h in heads)
    assert ('"units"' in text) == (units is not None)


def test_a_heading_is_written_only_with_its_end():
    g = Grid.from_rows(["..", ".."])
    with pytest.raises(MapError, match="start_heading 45.0 needs a finite value and its start"):
        write_json_map(g, None, (1, 1), 45.0)
    text = write_json_map(g, (0, 0), (1, 1), 45.0, -0.5)
    assert '"start_heading": 45.0,\n  "goal_heading": -0.5\n}' in text


@settings(max_examples=50, deadline=None)
@given(grids(with_name=False))
def test_ros_round_trip(g):
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "ros map.yaml"
        write_ros(g, path)
        assert load_ros(path) == g.with_name("ros map")


@settings(max_examples=50, deadline=None)
@given(grids(), st.sampled_from([".json", ".map"]))
def test_save_load_round_trip(g, ext):
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / f"saved{ext}"
        save_document(MapDocument(g), path)
        loaded = load_document(path).grid
        assert np.array_equal(loaded.occupied, g.occupied)
        assert os.listdir(folder) == [path.name]


def accepts_or_maperror(reader, data):
    try:
        reader(data)
    except MapError as exc:
        assert "\n" not in str(exc)


@given(st.text())
def test_random_text_readers(text):
    for reader in (read_movingai, read_scen, read_json_map, read_ros_yaml):
        accepts_or_maperror(reader, text)


@given(st.text(alphabet=".@GSOTW\n \t0123456789", max_size=60).map(
    lambda body: "type octile\nheight 2\nwidth 3\nmap\n" + body))
def test_random_movingai_bodies(text):
    accepts_or_maperror(read_movingai, text)


@given(st.text(alphabet="version 1\t\n-.e0123456789m", max_size=80))
def test_random_scen_text(text):
    accepts_or_maperror(read_scen, text)


@given(st.binary(max_size=64))
def test_random_bytes_pgm(data):
    accepts_or_maperror(read_pgm, data)
    accepts_or_maperror(read_pgm, b"P5" + data)
    accepts_or_maperror(read_pgm, b"P2" + data)


@given(st.lists(st.integers(0, 70000), max_size=6), st.sampled_from([b"P2", b"P5"]),
       st.binary(max_size=20))
def test_random_pgm_headers(numbers, magic, tail):
    accepts_or_maperror(read_pgm, magic + b" " + b" ".join(b"%d" % n for n in numbers) + b"\n"
                        + tail)


@settings(max_examples=50, deadline=None)
@given(st.binary(max_size=80), st.sampled_from([".map", ".json", ".yaml", ".scen"]))
def test_random_files(data, ext):
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / f"junk{ext}"
        path.write_bytes(data)
        (Path(folder) / "junk.pgm").write_bytes(data)
        accepts_or_maperror(load_scen if ext == ".scen" else load_map, path)


# -- bundled maps -----------------------------------------------------------------------------
# The Fig. 2 table of the paper lists the numbers of the free cells; these are the numbers 0..255
# it does not list (derived by hand from /work/shared/seed-paper.md): the occupied cells.
PAPER_FIG2_OCCUPIED = [
    7, 8, 23, 24, 36, 37, 38, 39, 40, 55, 56, 71, 72, 76, 77, 78, 79, 87, 88, 92, 93, 94, 95,
    98, 99, 114, 115, 124, 130, 131, 140, 144, 145, 146, 147, 148, 149, 150, 151, 156, 160, 161,
    162, 163, 164, 165, 166, 167, 172, 188, 196, 197, 202, 203, 204, 205, 206, 207, 212, 213,
    228, 229, 244, 245,
]


def test_paper_fig2_transcription():
    g = load_map(MAPS_DIR / "paper_fig2.map")
    assert (g.width, g.height, g.name) == (16, 16, "paper_fig2")
    occupied = [g.number(c, r) for r in range(16) for c in range(16) if g.occupied[r, c]]
    assert occupied == PAPER_FIG2_OCCUPIED
    assert len(occupied) == 64
    # start/goal cells used in the paper's experiments are free
    for n in (0, 15, 240, 255):
        assert g.is_free(*g.cell(n))
    # a few hand-checked obstacles: the wall beside the start, the bar across rows 9-10
    assert not g.is_free(*g.cell(7)) and not g.is_free(*g.cell(8))
    assert all(not g.is_free(c, 9) and not g.is_free(c, 10) for c in range(8))
    assert g.is_free(*g.cell(157)) and not g.is_free(*g.cell(188))


def four_connected(g: Grid, a: tuple[int, int], b: tuple[int, int]) -> bool:
    if not (g.is_free(*a) and g.is_free(*b)):
        return False
    seen = {a}
    queue = deque([a])
    while queue:
        c, r = queue.popleft()
        for nxt in ((c + 1, r), (c - 1, r), (c, r + 1), (c, r - 1)):
            if nxt not in seen and g.is_free(*nxt):
                seen.add(nxt)
                queue.append(nxt)
    return b in seen


@pytest.mark.parametrize("name", BUNDLED)
def test_bundled_maps_connect_opposite_corners(name):
    g = load_map(MAPS_DIR / f"{name}.map")
    assert g.name == name
    assert four_connected(g, (0, 0), (g.width - 1, g.height - 1))
    assert load_document(MAPS_DIR / f"{name}.map") == MapDocument(g)


def test_bundled_map_sizes():
    sizes = {name: (load_map(MAPS_DIR / f"{name}.map").width,
                    load_map(MAPS_DIR / f"{name}.map").height) for name in BUNDLED}
    assert sizes == {"paper_fig2": (16, 16), "empty16": (16, 16), "corridor": (32, 16),
                     "maze": (32, 32), "cluttered64": (64, 64), "rect_24x40": (24, 40)}
    assert not load_map(MAPS_DIR / "empty16.map").occupied.any()
    assert load_map(MAPS_DIR / "rect_24x40.map").side == 64
    listed = (MAPS_DIR / "README.md").read_text()
    assert all(f"`{name}.map`" in listed for name in BUNDLED)
    assert sorted(p.stem for p in MAPS_DIR.glob("*.map")) == sorted(BUNDLED)


def test_four_connected_helper_detects_a_cut():
    assert not four_connected(Grid.from_rows([".@", "@."]), (0, 0), (1, 1))
    assert four_connected(Grid.from_rows(["..", ".@"]), (0, 0), (1, 1))



# -- atomic writes onto what is not a plain file ---------------------------------------------
def test_atomic_write_follows_a_symlink_and_keeps_it(tmp_path):
    real = tmp_path / "real.json"
    real.write_text("old")
    link = tmp_path / "link.json"
    link.symlink_to(real)
    atomic_write_text(link, "new")
    assert link.is_symlink() and real.read_text() == "new"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["link.json", "real.json"]


def test_atomic_write_into_a_character_device_writes_into_it(tmp_path):
    atomic_write_text("/dev/null", "discarded")
    assert Path("/dev/null").is_char_device()  # not replaced by a regular file
    assert atomic.target_kind("/dev/null") == "device"


def test_atomic_write_refuses_a_fifo_and_a_directory(tmp_path):
    fifo = tmp_path / "p.json"
    os.mkfifo(fifo)
    with pytest.raises(atomic.NotRegularFileError, match=r"it is a FIFO \(named pipe\), not a "
                                                         r"regular file; refusing to replace"):
        atomic_write_text(fifo, "x")
    assert fifo.is_fifo()
    folder = tmp_path / "d.json"
    folder.mkdir()
    with pytest.raises(MapError, match=r"d\.json: cannot write: it is a directory, not a "
                                       r"regular file"):
        save_document(MapDocument(Grid.empty(1, 1)), folder)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d.json", "p.json"]
