"""Map images (bgtui.io.images): PGM read by hand, PNG through Pillow, one Raster for both."""

from __future__ import annotations

import io
import struct
import sys
import zlib

import numpy as np
import pytest
from PIL import Image

from bgtui.core.model.grid import MapError
from bgtui.io.images import MAX_PIXELS, read_image, read_pgm, read_png


def png_bytes(img: Image.Image) -> bytes:
    buf = io.BytesIO()
    img.save(buf, format="PNG")
    return buf.getvalue()


def png_header_only(width: int, height: int) -> bytes:
    """A PNG (8-bit grey) of the given size whose pixel data is one empty chunk."""
    def chunk(kind: bytes, data: bytes) -> bytes:
        body = kind + data
        return struct.pack(">I", len(data)) + body + struct.pack(">I", zlib.crc32(body))

    ihdr = struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(b""))
            + chunk(b"IEND", b""))


@pytest.mark.parametrize("data, message", [
    (b"P6\n1 1\n255\n\x00\x00\x00", "not a PGM image"),
    (b"\x89PNG\r\n", "not a PGM image"),
    (b"P5\n2 2\n255\n\x00\x00\x00", "truncated PGM: 3 bytes of pixel data, expected 4"),
    (b"P5\n2 2\n65535\n\x00\x00\x00\x00\x00\x00\x00", "truncated PGM: 7 bytes"),
    (b"P2\n2 2\n255\n1 2 3", "truncated PGM: 3 pixel values, expected 4"),
    (b"P5\n2 x\n255\n", "bad PGM header: height is not a number"),
    (b"P5\n1000000000 1000000000\n255\n", "bad PGM header: width 1000000000 is too large"),
    (b"P5\n2 2\n0\n\x00", "bad PGM header: maxval 0"),
    (b"P5\n0 2\n255\n", "bad PGM header: image size 0x2"),
    (b"P5\n2 2\n255", "bad PGM header: expected whitespace after maxval"),
    (b"P2\n2 1\n9\n1 10\n", "bad PGM: pixel value 10 exceeds maxval 9"),
    (b"P2\n2 1\n9\n1 -1\n", "bad PGM: pixel values must be whole numbers"),
    (b"P2\n2 1\n9\n1 1234567890\n", "bad PGM: pixel values must be whole numbers"),
])
def test_pgm_errors(data, message):
    with pytest.raises(MapError) as err:
        read_pgm(data)
    assert str(err.value).startswith(message)


def test_p2_comments_among_pixels_and_values():
    pixels, maxval = read_pgm(b"P2\n3 1 # w h\n100\n0 # first\n100\t50\n")
    assert maxval == 100 and pixels.tolist() == [[0, 100, 50]]


def test_an_image_that_is_neither_pgm_nor_png_is_named_as_such():
    with pytest.raises(MapError, match="not a PGM or PNG image"):
        read_image(b"GIF89a....")


def test_png_grey_is_one_channel():
    img = Image.fromarray(np.array([[0, 254], [128, 255]], dtype=np.uint8), mode="L")
    r = read_image(png_bytes(img))
    assert (r.channels, r.maxval, r.alpha) == (1, 255, None)
    assert r.colour.tolist() == [[0, 254], [128, 255]]


def test_png_rgb_sums_its_channels_and_rgba_keeps_alpha():
    rgb = np.array([[[255, 255, 0], [10, 20, 30]]], dtype=np.uint8)
    r = read_image(png_bytes(Image.fromarray(rgb, mode="RGB")))
    assert r.channels == 3 and r.alpha is None and r.colour.tolist() == [[510, 60]]
    rgba = np.array([[[255, 255, 255, 0], [1, 2, 3, 255]]], dtype=np.uint8)
    r = read_image(png_bytes(Image.fromarray(rgba, mode="RGBA")))
    assert r.colour.tolist() == [[765, 6]] and r.alpha.tolist() == [[0, 255]]


def test_png_palette_and_bilevel_and_sixteen_bit():
    pal = Image.new("P", (2, 1))
    pal.putpalette([0, 0, 0, 200, 100, 0] + [0] * 762)
    pal.putpixel((1, 0), 1)
    r = read_image(png_bytes(pal))
    assert r.channels == 3 and r.colour.tolist() == [[0, 300]]
    bits = Image.new("1", (2, 1))
    bits.putpixel((1, 0), 1)
    assert read_image(png_bytes(bits)).colour.tolist() == [[0, 255]]
    deep = Image.fromarray(np.array([[0, 65535, 30000]], dtype=np.uint16))
    r = read_image(png_bytes(deep))
    assert (r.channels, r.maxval) == (1, 65535) and r.colour.tolist() == [[0, 65535, 30000]]


def test_png_errors_are_one_line():
    with pytest.raises(MapError) as err:
        read_png(b"\x89PNG\r\n\x1a\n" + b"garbage" * 10)
    assert str(err.value).startswith("not a readable PNG image") and "\n" not in str(err.value)
    truncated = png_bytes(Image.new("L", (64, 64), 255))[:60]
    with pytest.raises(MapError, match="not a readable PNG image"):
        read_png(truncated)


def test_a_damaged_png_says_which_chunk_and_never_an_object_address():
    """Pillow's message for a damaged IHDR was 'cannot identify image file <_io.BytesIO
    object at 0x7f...>': an address that changes every run and says nothing."""
    good = png_bytes(Image.new("L", (8, 8), 255))
    ihdr = bytearray(good)
    ihdr[29] ^= 0xFF                                   # the IHDR's checksum
    idat = bytearray(good)
    at = idat.find(b"IDAT")
    idat[at + 6] ^= 0x55                               # a byte of the image data
    cases = {bytes(ihdr): "the checksum of its 'IHDR' chunk is wrong (a damaged file)",
             bytes(idat): "the checksum of its 'IDAT' chunk is wrong (a damaged file)",
             good[:20]: "the file ends inside its 'IHDR' chunk",
             good[:33]: "the file ends before its image data"}
    for data, reason in cases.items():
        with pytest.raises(MapError) as err:
            read_png(data)
        assert str(err.value) == f"not a readable PNG image: {reason}"
        assert " at 0x" not in str(err.value)


def test_a_huge_png_is_refused_by_its_header_before_decoding():
    side = int(MAX_PIXELS ** 0.5) + 1
    with pytest.raises(MapError, match=f"{side}x{side} pixels is over the limit"):
        read_png(png_header_only(side, side))


def test_without_pillow_a_png_says_how_to_install_it(monkeypatch):
    data = png_bytes(Image.new("L", (1, 1)))
    monkeypatch.setitem(sys.modules, "PIL", None)
    with pytest.raises(MapError) as err:
        read_image(data)
    assert str(err.value) == ("reading a PNG map image needs Pillow: "
                              "pip install 'bgtui[png]'")


def raw_png(rows: list[list[int]], colour_type: int, depth: int, trns: bytes) -> bytes:
    """A PNG written by hand (Pillow writes no 2-bit grey or 16-bit RGB with tRNS): ``rows``
    of samples (a pixel's channels in a row), packed big-endian at ``depth`` bits."""
    def chunk(kind: bytes, body: bytes) -> bytes:
        return (struct.pack(">I", len(body)) + kind + body
                + struct.pack(">I", zlib.crc32(kind + body) & 0xFFFFFFFF))

    channels = 3 if colour_type == 2 else 1
    width = len(rows[0]) // channels
    lines = []
    for row in rows:
        bits = "".join(format(v, f"0{depth}b") for v in row)
        bits += "0" * (-len(bits) % 8)
        lines.append(b"\x00" + int(bits, 2).to_bytes(len(bits) // 8, "big"))
    ihdr = struct.pack(">IIBBBBB", width, len(rows), depth, colour_type, 0, 0, 0)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"tRNS", trns)
            + chunk(b"IDAT", zlib.compress(b"".join(lines))) + chunk(b"IEND", b""))


@pytest.mark.parametrize("depth", [1, 2, 4])
def test_a_low_bit_grey_png_keeps_its_transparent_value(depth):
    """Pillow widens the pixels of 1- to 4-bit grey to 8 bits but not the tRNS value: white,
    marked transparent, came out opaque (a review: free in a 2-bit map)."""
    top = (1 << depth) - 1
    r = read_png(raw_png([[0, top]], 0, depth, struct.pack(">H", top)))
    assert r.alpha.tolist() == [[255, 0]]                  # only the white pixel is clear
    assert r.colour.tolist() == [[0, 3 * 255]] and r.channels == 3


def test_a_sixteen_bit_rgb_png_with_a_transparent_colour_is_refused():
    """Pillow narrows 16-bit RGB to each channel's high byte but not the tRNS colour: it
    matched no pixel, and narrowed too it would match colours that differ in their low bytes
    (free with negate, a review). Such a file cannot be graded as map_server does."""
    clear = (0x1234, 0x5678, 0x9ABC)
    with pytest.raises(MapError, match="16-bit RGB PNG with a transparent colour"):
        read_png(raw_png([[*clear, 0xFFFF, 0xFFFF, 0xFFFF]], 2, 16, struct.pack(">HHH", *clear)))


def test_a_low_bit_grey_beyond_its_range_makes_nothing_transparent():
    """A 4-bit tRNS of 17 is no 4-bit grey: libpng makes no pixel transparent, where Pillow
    matched the widened grey 17 (pixel 1)."""
    r = read_png(raw_png([[0, 1, 15]], 0, 4, struct.pack(">H", 17)))
    # still an alpha, all opaque, which nav2 averages in (trinary)
    assert r.alpha.tolist() == [[255, 255, 255]] and r.colour.tolist() == [[0, 51, 765]]


def test_a_png_whose_ihdr_is_not_first_or_not_alone_is_refused():
    """libpng (map_server) refuses both; Pillow read them, and the tRNS went unscaled."""
    good = raw_png([[3, 3]], 0, 2, struct.pack(">H", 3))
    text = struct.pack(">I", 2) + b"tEXt" + b"a\x00" + struct.pack(
        ">I", zlib.crc32(b"tEXta\x00") & 0xFFFFFFFF)
    ihdr = good[8:33]
    for bad in (good[:8] + text + good[8:], good[:33] + ihdr + good[33:]):
        with pytest.raises(MapError, match="IHDR is not its first"):
            read_png(bad)
    assert read_png(good).alpha.tolist() == [[0, 0]]
