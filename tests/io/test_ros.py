"""ROS map_server maps (bgtui.io.ros): the YAML through PyYAML, images, map_server's pixel rule."""

from __future__ import annotations

import io
import os
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from bgtui.core.model.grid import Grid, MapError
from bgtui.io.maps import load_document
from bgtui.io.ros import load_ros, load_ros_document, read_ros_yaml, write_ros

SHARED_ROS = Path(__file__).resolve().parents[3] / "shared" / "maps" / "ros"

ROS_YAML = """\
# saved by hand
image: "{image}"   # a quoted path
resolution: 0.05
origin: [-10.0, -7.5, 0.0]
negate: {negate}
occupied_thresh: 0.65
free_thresh: 0.196
{extra}"""


def write_yaml(path: Path, image: str, negate: int = 0, extra: str = "") -> Path:
    path.write_text(ROS_YAML.format(image=image, negate=negate, extra=extra))
    return path


def test_ros_p2_occupied_free_unknown(tmp_path):
    # maxval 100: p = (100 - v) / 100 -> v=0: 1.0 occupied, v=100: 0.0 free,
    # v=50: 0.5 unknown, v=81: 0.19 free, v=80: 0.2 unknown, v=35: 0.65 unknown, v=34: 0.66 occ
    (tmp_path / "tiny.pgm").write_text(
        "P2\n# CREATOR: hand\n3 # width\n2\n# maxval next\n100\n"
        "0 100 50\n# a comment among the pixels\n81 80 35\n")
    g = load_ros(write_yaml(tmp_path / "tiny.yaml", "tiny.pgm"))
    assert (g.width, g.height, g.name) == (3, 2, "tiny")
    assert g.cell_size == 0.05 and g.origin == (-10.0, -7.5)
    # the first image row is the TOP of the map
    assert g.occupied[1].tolist() == [True, False, True]
    assert g.occupied[0].tolist() == [False, True, True]


def test_an_origin_yaw_is_ignored_and_said_to_be(tmp_path):
    """A yaw in the origin is ignored (as map_server's users mostly do): it used to be
    silently, so a rotated map's coordinates were off with nothing to say why."""
    (tmp_path / "tiny.pgm").write_text("P2\n2 1\n100\n0 100\n")
    plain = write_yaml(tmp_path / "plain.yaml", "tiny.pgm")
    assert load_document(plain).warnings == ()
    turned = tmp_path / "turned.yaml"
    turned.write_text(plain.read_text().replace("[-10.0, -7.5, 0.0]", "[-10.0, -7.5, 1.5708]"))
    doc = load_document(turned)
    assert doc.grid.origin == (-10.0, -7.5) and doc.grid == load_document(plain).grid.with_name(
        "turned")
    assert doc.warnings == (f"{turned}: origin yaw 1.5708 rad is ignored, as map_server's "
                            f"users mostly do: the map is not rotated, and its coordinates "
                            f"(@x,y, exports) are in the unrotated frame",)


def test_ros_p5_negate_and_mode(tmp_path):
    data = b"P5\n# made by hand\n2 2\n255\n" + bytes([0, 255, 200, 10])
    (tmp_path / "neg.pgm").write_bytes(data)
    yaml = write_yaml(tmp_path / "neg.yml", "neg.pgm", negate=1, extra="mode: scale\n")
    g = load_ros(yaml)
    # negate: p = v / 255 -> 0 free, 255 occupied, 200 (0.78) occupied, 10 (0.04) free
    assert g.occupied[1].tolist() == [False, True]
    assert g.occupied[0].tolist() == [True, False]


def test_ros_p5_sixteen_bit(tmp_path):
    pixels = np.array([[0, 65535], [30000, 65000]], dtype=">u2")
    (tmp_path / "deep.pgm").write_bytes(b"P5 2 2 65535\n" + pixels.tobytes())
    g = load_ros(write_yaml(tmp_path / "deep.yaml", "deep.pgm"))
    assert g.occupied[1].tolist() == [True, False]
    assert g.occupied[0].tolist() == [True, False]


def test_raw_mode_reads_the_pixel_value_itself(tmp_path):
    # raw: map_server publishes the value (0 free, 1..100 occupancy %, else unknown), with no
    # thresholds and no negate; only 0 is free. Trinary reads the same pixels the other way.
    (tmp_path / "raw.pgm").write_bytes(b"P5 5 1 255\n" + bytes([0, 1, 100, 254, 255]))
    raw = load_ros(write_yaml(tmp_path / "raw.yaml", "raw.pgm", extra="mode: raw\n"))
    assert raw.occupied[0].tolist() == [False, True, True, True, True]
    raw_neg = load_ros(write_yaml(tmp_path / "rawn.yaml", "raw.pgm", negate=1,
                                  extra="mode: raw\n"))
    assert raw_neg.occupied[0].tolist() == [False, True, True, True, True]
    trinary = load_ros(write_yaml(tmp_path / "tri.yaml", "raw.pgm"))
    assert trinary.occupied[0].tolist() == [True, True, True, False, False]


def test_raw_mode_scales_other_maxvals_to_eight_bits(tmp_path):
    # maxval 1000: round(v * 255 / 1000) is 0 for v = 0 and 1 (0.255), 1 for v = 2 (0.51)
    (tmp_path / "r.pgm").write_text("P2 4 1 1000\n0 1 2 1000\n")
    g = load_ros(write_yaml(tmp_path / "r.yaml", "r.pgm", extra="mode: raw\n"))
    assert g.occupied[0].tolist() == [False, False, True, True]


def png(path: Path, array: np.ndarray, mode: str) -> None:
    buf = io.BytesIO()
    Image.fromarray(array, mode=mode).save(buf, format="PNG")
    path.write_bytes(buf.getvalue())


def test_png_image_reads_like_the_same_pgm(tmp_path):
    pixels = np.array([[0, 254, 128], [255, 200, 10]], dtype=np.uint8)
    png(tmp_path / "m.png", pixels, "L")
    (tmp_path / "m.pgm").write_bytes(b"P5 3 2 255\n" + pixels.tobytes())
    from_png = load_ros(write_yaml(tmp_path / "a.yaml", "m.png"))
    from_pgm = load_ros(write_yaml(tmp_path / "b.yaml", "m.pgm"))
    assert np.array_equal(from_png.occupied, from_pgm.occupied)
    assert from_png.to_rows() == ["@.@", ".@@"]  # 128 and 200 are unknown


def test_png_colour_is_averaged_and_alpha_follows_map_server(tmp_path):
    # opaque white, transparent white, opaque yellow (mean 170: p = 0.33, unknown)
    rgba = np.array([[[255, 255, 255, 255], [255, 255, 255, 0], [255, 255, 0, 255]]],
                    dtype=np.uint8)
    png(tmp_path / "c.png", rgba, "RGBA")
    # trinary averages alpha in: transparent white has mean 191.25, p = 0.25: unknown
    tri = load_ros(write_yaml(tmp_path / "t.yaml", "c.png"))
    assert tri.occupied[0].tolist() == [False, True, True]
    # scale: any transparency is unknown
    scale = load_ros(write_yaml(tmp_path / "s.yaml", "c.png", extra="mode: scale\n"))
    assert scale.occupied[0].tolist() == [False, True, True]
    # raw: mean colour only (alpha ignored); none of these is 0
    black = np.array([[[0, 0, 0, 0], [0, 0, 3, 255]]], dtype=np.uint8)
    png(tmp_path / "k.png", black, "RGBA")
    raw = load_ros(write_yaml(tmp_path / "r.yaml", "k.png", extra="mode: raw\n"))
    assert raw.occupied[0].tolist() == [False, True]


@pytest.mark.parametrize("mode", ["trinary", "scale", "raw"])
def test_grey_with_alpha_is_graded_as_the_same_rgba(tmp_path, mode):
    """map_server averages R, G, B and alpha, so a grey + alpha pixel is graded as the RGBA
    pixel with that grey in all three channels: every grey, at several alphas (a review: an
    opaque grey of 160-188 read as free in trinary, though map_server calls it unknown)."""
    grey = np.arange(256, dtype=np.uint8)
    for a in (0, 1, 128, 254, 255):
        la = np.stack([grey, np.full(256, a, dtype=np.uint8)], axis=1)[None]
        rgba = np.concatenate([np.repeat(la[:, :, :1], 3, axis=2), la[:, :, 1:]], axis=2)
        png(tmp_path / "la.png", la, "LA")
        png(tmp_path / "rgba.png", rgba, "RGBA")
        extra = f"mode: {mode}\n"
        from_la = load_ros(write_yaml(tmp_path / "la.yaml", "la.png", extra=extra))
        from_rgba = load_ros(write_yaml(tmp_path / "rgba.yaml", "rgba.png", extra=extra))
        assert np.array_equal(from_la.occupied, from_rgba.occupied), a
    # opaque 160: (3 * 160 + 255) / 4 = 183.75, p = 0.279: unknown, so not free
    png(tmp_path / "one.png", np.array([[[160, 255], [254, 255]]], dtype=np.uint8), "LA")
    assert load_ros(write_yaml(tmp_path / "one.yaml", "one.png")).to_rows() == ["@."]


def test_a_sixteen_bit_grey_png_keeps_its_transparent_value(tmp_path):
    """A 16-bit grey PNG's tRNS grey value is transparent, as in the 8-bit one: the two
    pictures grade alike (a review: the 16-bit one dropped it, so transparent white was
    free)."""
    from PIL import PngImagePlugin  # noqa: F401 - Pillow writes tRNS from "transparency"

    grey8 = np.array([[255, 255, 0, 254]], dtype=np.uint8)
    buf = io.BytesIO()
    Image.fromarray(grey8, mode="L").save(buf, format="PNG", transparency=255)
    (tmp_path / "g8.png").write_bytes(buf.getvalue())
    grey16 = grey8.astype(np.uint16) * 257
    buf = io.BytesIO()
    Image.fromarray(grey16).save(buf, format="PNG", transparency=65535)
    (tmp_path / "g16.png").write_bytes(buf.getvalue())
    eight = load_ros(write_yaml(tmp_path / "a.yaml", "g8.png"))
    sixteen = load_ros(write_yaml(tmp_path / "b.yaml", "g16.png"))
    # transparent white: (3 * 255 + 0) / 4 = 191.25, p = 0.25: unknown
    assert eight.to_rows() == sixteen.to_rows() == ["@@@."]


def test_ros_image_falls_back_to_basename(tmp_path):
    """An image not where the YAML says is taken from beside the YAML, and a warning names
    both (map_server would fail; a review found another file used silently). An image where
    the YAML says warns of nothing."""
    (tmp_path / "moved.pgm").write_bytes(b"P5 1 1 255\n\xfe")
    doc = load_ros_document(write_yaml(tmp_path / "moved.yaml", "/home/robot/maps/moved.pgm"))
    assert doc.grid.to_rows() == ["."]
    assert doc.warnings == (f"{tmp_path / 'moved.yaml'}: image '/home/robot/maps/moved.pgm' "
                            f"is not at /home/robot/maps/moved.pgm; using "
                            f"{tmp_path / 'moved.pgm'}, the file of that name beside the YAML",)
    assert load_ros_document(write_yaml(tmp_path / "here.yaml", "moved.pgm")).warnings == ()
    with pytest.raises(MapError, match=r"lost\.yaml: image 'lost\.pgm' not found"):
        load_ros(write_yaml(tmp_path / "lost.yaml", "lost.pgm"))


def test_ros_image_relative_to_the_yaml_directory(tmp_path):
    (tmp_path / "img").mkdir()
    (tmp_path / "img" / "a.pgm").write_bytes(b"P5 1 1 255\n\x00")
    (tmp_path / "a.pgm").write_bytes(b"P5 1 1 255\n\xfe")  # not used: img/a.pgm exists
    assert load_ros(write_yaml(tmp_path / "a.yaml", "img/a.pgm")).to_rows() == ["@"]


def test_a_ros_map_is_in_metres_and_its_json_says_so(tmp_path):
    """A ROS map saved as a bgtui JSON map reopened in map units (a review): the document
    says it is in metres, and its JSON keeps that."""
    from bgtui.io.maps import load_document, save_document

    (tmp_path / "a.pgm").write_bytes(b"P5 2 1 255\n\x00\xfe")
    doc = load_ros_document(write_yaml(tmp_path / "a.yaml", "a.pgm"))
    assert doc.units == "m"
    save_document(doc, tmp_path / "a.json")
    again = load_document(str(tmp_path / "a.json"))
    assert again.units == "m" and again == doc
    assert '"units": "m"' in (tmp_path / "a.json").read_text()


def test_a_folder_or_device_as_the_image_is_named_for_what_it_is(tmp_path):
    (tmp_path / "img.pgm").mkdir()
    with pytest.raises(MapError) as err:
        load_ros(write_yaml(tmp_path / "d.yaml", "img.pgm"))
    assert str(err.value) == (f"{tmp_path / 'd.yaml'}: its image {tmp_path / 'img.pgm'}: "
                              f"cannot read: it is a directory")   # (whose image it is, too)
    with pytest.raises(MapError, match=r"/dev/null: cannot read: it is a character device"):
        load_ros(write_yaml(tmp_path / "n.yaml", "/dev/null"))
    os.mkfifo(tmp_path / "pipe.pgm")
    with pytest.raises(MapError, match=r"pipe\.pgm: cannot read: it is a FIFO"):
        load_ros(write_yaml(tmp_path / "p.yaml", "pipe.pgm"))


def test_ros_bad_image_names_the_image(tmp_path):
    (tmp_path / "cut.pgm").write_bytes(b"P5\n# truncated\n4 4\n255\n\xfe\xfe")
    with pytest.raises(MapError, match=r"cut\.yaml: its image .*cut\.pgm: truncated PGM"):
        load_ros(write_yaml(tmp_path / "cut.yaml", "cut.pgm"))
    (tmp_path / "bad.png").write_bytes(b"\x89PNG\r\n\x1a\nnot really")
    with pytest.raises(MapError, match=r"bad\.png: not a readable PNG image"):
        load_ros(write_yaml(tmp_path / "bad.yaml", "bad.png"))


@pytest.mark.parametrize("yaml, message", [
    ("image: a.pgm\norigin: [0, 0, 0]\n", "missing 'resolution'"),
    ("image: a.pgm\nresolution: -1\norigin: [0, 0, 0]\n", "resolution must be positive"),
    ("image: a.pgm\nresolution: x\norigin: [0, 0, 0]\n", "resolution must be a number, got 'x'"),
    ("image: a.pgm\nresolution: 1e-300\norigin: [0, 0, 0]\n",
     "cell size must be between 1e-09 and 1e+09 map units, got 1e-300"),
    ("image: a.pgm\nresolution: 0.05\norigin: [1e300, 0, 0]\n",
     "map origin (1e+300, 0.0) is more than 1e+09 cells of 0.05 from 0"),
    ("image: a.pgm\nresolution: 1\norigin: 0\n", "origin must be a list"),
    ("image: a.pgm\nresolution: 1\norigin: [0, .nan, 0]\n", "origin must be a list"),
    ("image: a.pgm\nresolution: 1\norigin: [0, 0, 0]\nnegate: 2\n", "negate must be 0 or 1"),
    ("image: a.pgm\nresolution: 1\norigin: [0, 0, 0]\nmode: fancy\n", "mode must be one of"),
    ("image: a.pgm\nresolution: 1\norigin: [0, 0, 0]\nfree_thresh: 1.5\n",
     "free_thresh must be between 0 and 1"),
    ("resolution: 1\norigin: [0, 0, 0]\n", "'image' must name the map's image file"),
    ("image: [a.pgm]\nresolution: 1\norigin: [0, 0, 0]\n",
     "'image' must name the map's image file"),
    ("image: a.pgm\nimage: b.pgm\n", "line 2: duplicate key 'image'"),
    ("image: a.pgm\norigin: [0, 0\n", "line 3, column 1: not valid YAML: expected ',' or ']', "
     "but got the end of the file (while parsing a flow sequence that starts at line 2, "
     "column 9)"),
    ("image: 'a.pgm\n", "line 2, column 1: not valid YAML: found unexpected end of the file "
     "(while scanning a quoted scalar that starts at line 1, column 8)"),
    ("image: a.pgm\n  nested: 1\n", "line 2, column 9: not valid YAML: mapping values are not "
     "allowed here"),
    ("just text\n", "expected 'key: value' lines (a YAML mapping), found plain text"),
    ("- a\n- b\n", "expected 'key: value' lines (a YAML mapping), found a list"),
    ("", "empty YAML"),
    ("image: !!python/object:os.system a\n", "line 1, column 8: not valid YAML: could not "
     "determine a constructor"),
    ("[" * 3000, "not valid YAML: nested too deeply"),
])
def test_ros_yaml_errors(tmp_path, yaml, message):
    (tmp_path / "a.pgm").write_bytes(b"P5 1 1 255\n\xfe")
    path = tmp_path / "m.yaml"
    path.write_text(yaml)
    with pytest.raises(MapError) as err:
        load_ros(path)
    assert str(err.value).startswith(f"{path}: {message}")
    assert "\n" not in str(err.value)


def test_yaml_as_real_files_write_it(tmp_path):
    """Block lists, YAML 1.1 booleans, exponents without a dot, nested keys bgtui ignores."""
    (tmp_path / "m.pgm").write_bytes(b"P5 2 1 255\n\x00\xfe")
    (tmp_path / "m.yaml").write_text(
        "image: m.pgm\n"
        "resolution: 5e-2\n"
        "origin:\n  - -10\n  - 2.5\n  - 0.0\n"
        "negate: no\n"
        "occupied_thresh: 0.65\n"
        "free_thresh: 0.196\n"
        "extras: {robot: {radius: 0.1}}\n")
    g = load_ros(tmp_path / "m.yaml")
    assert g.cell_size == 0.05 and g.origin == (-10.0, 2.5) and g.to_rows() == ["@."]
    (tmp_path / "n.yaml").write_text("image: m.pgm\nresolution: 1\norigin: [0, 0, 0]\n"
                                     "negate: true\n")
    assert load_ros(tmp_path / "n.yaml").to_rows() == [".@"]


def test_read_ros_yaml_values():
    parsed = read_ros_yaml("a: 'it''s # not a comment'  # comment\n"
                           "b: \"x\\ty\"\n"
                           "c: [1, -2.5e+3, .5, 'q', plain text]\n"
                           "d:\n"
                           "e: yes\n"
                           "f: ~\n")
    assert parsed == {"a": "it's # not a comment", "b": "x\ty", "c": [1, -2500.0, 0.5, "q",
                      "plain text"], "d": None, "e": True, "f": None}


def test_write_ros_files(tmp_path):
    g = Grid.from_rows([".@", ".."], cell_size=0.25)
    write_ros(g, tmp_path / "pair.yaml")
    assert (tmp_path / "pair.pgm").read_bytes() == b"P5\n2 2\n255\n" + bytes([254, 0, 254, 254])
    assert load_ros(tmp_path / "pair.yaml") == g.with_name("pair")


def test_write_ros_writes_both_files_or_neither(tmp_path):
    """A read-only YAML was refused after the image had been replaced beside it (a review): a
    ROS map's two files are written together, or neither is."""
    write_ros(Grid.from_rows([".@", ".."]), tmp_path / "pair.yaml")
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    (tmp_path / "pair.yaml").chmod(0o444)
    with pytest.raises(MapError, match=r"pair.yaml: cannot write: it is read-only"):
        write_ros(Grid.from_rows(["@@", ".."]), tmp_path / "pair.yaml")
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == before


def test_a_ros_document_lists_both_of_its_files(tmp_path):
    write_ros(Grid.from_rows([".@"]), tmp_path / "two.yaml")
    doc = load_document(tmp_path / "two.yaml")
    assert doc.sources == (str(tmp_path / "two.yaml"), str(tmp_path / "two.pgm"))


@pytest.mark.parametrize("yaml, size, resolution", [
    ("turtlebot3/map.yaml", (384, 384), 0.05),
    ("nav2/tb3_sandbox.yaml", (384, 384), 0.05),
    ("nav2/warehouse.yaml", (1006, 1674), 0.03),
])
def test_real_map_server_maps(yaml, size, resolution):
    g = load_ros(SHARED_ROS / yaml)
    assert (g.width, g.height) == size and g.cell_size == resolution
    share = g.occupied.mean()
    assert 0.05 < share < 0.95  # walls and unknown space, and free space between them


def test_a_georeferenced_map_shows_coordinates_that_tell_cells_apart(tmp_path):
    """A map placed at UTM-sized coordinates (x 500000, y 4649776 on 5 cm cells): the app's
    status line and the refusal of an @x,y outside the map give the digits of its cells
    (``:g`` showed x 500000 y 4.64978e+06 for every cell, and the map as spanning
    500000..500000)."""
    from bgtui.core.model.problem import PlanError, parse_point
    from bgtui.tui.widgets.status import cursor_text

    (tmp_path / "utm.pgm").write_bytes(b"P5 4 2 255\n" + bytes([254] * 8))
    (tmp_path / "utm.yaml").write_text("image: utm.pgm\nresolution: 0.05\n"
                                       "origin: [500000.0, 4649776.0, 0.0]\n")
    grid = load_ros(tmp_path / "utm.yaml")
    first, second = cursor_text(grid, (0, 0), short=True), cursor_text(grid, (1, 1), short=True)
    assert first.split() == ["(0,0)", "x", "500000.025", "y", "4649776.025", "u"]
    assert second.split() == ["(1,1)", "x", "500000.075", "y", "4649776.075", "u"]
    with pytest.raises(PlanError) as err:
        parse_point(grid, "@500001,4649776.05")
    assert str(err.value).endswith("spans x 500000.000..500000.200 and y 4649776.000..4649776.100")


ROS_SHARED = Path(__file__).resolve().parents[3] / "shared" / "maps" / "ros"


@pytest.mark.parametrize("name", ["turtlebot3/map.yaml", "nav2/tb3_sandbox.yaml"])
def test_the_cursor_text_has_one_width_over_the_whole_map(name):
    """The status line pads the cursor text to the longest on the map, so moving the cursor
    never moves the layout: a middle cell's text (two minus signs, ``x -4.975 y -4.975``)
    was longer than every corner's, which the padding was taken from (a review)."""
    from bgtui.tui.units import Units
    from bgtui.tui.widgets.status import cursor_text

    grid = load_ros(ROS_SHARED / name)
    metres = Units("m")
    for short in (False, True):
        widths = {len(cursor_text(grid, (c, r), metres, short))
                  for c in range(0, grid.width, 7) for r in range(0, grid.height, 5)}
        widths |= {len(cursor_text(grid, (c, r), metres, short))
                   for c in (0, grid.width - 1) for r in (0, grid.height - 1)}
        assert len(widths) == 1, sorted(widths)
