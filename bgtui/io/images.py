"""Map images for ROS maps: PGM (read here, no dependency) and PNG (read with Pillow).

Both become a :class:`Raster`: per pixel the sum of its colour channels and, when the image
has one, its alpha, on a scale of ``0..maxval``; the first row is the TOP of the image. That is
what map_server needs to grade a pixel (it averages the colour channels, and in trinary mode
the alpha with them), so :mod:`bgtui.io.ros` decides occupancy from a Raster alone.

PGM: binary (P5, 8-bit, or 16-bit big-endian when maxval > 255) or ASCII (P2), with ``#``
comments allowed between header fields. PNG: any colour type and bit depth Pillow reads (grey,
grey + alpha, palette, RGB, RGBA, 1 to 16 bits); Pillow is the optional extra ``bgtui[png]``,
and without it a PNG image is a one-line error saying how to install it. An image of more than
:data:`MAX_PIXELS` pixels is refused before it is decoded.
"""

from __future__ import annotations

import dataclasses
import io
import re
import zlib
from collections.abc import Iterator

import numpy as np

from bgtui.core.model.grid import MapError

__all__ = ["MAX_PIXELS", "PNG_MAGIC", "Raster", "read_image", "read_pgm", "read_png"]

MAX_PIXELS = 64 * 1024 * 1024
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
PNG_HINT = "pip install 'bgtui[png]'"


@dataclasses.dataclass(frozen=True, eq=False)
class Raster:
    """Pixels of a map image (first row = top), channels summed; see the module docstring."""

    colour: np.ndarray  # (H, W) unsigned integer sum of the colour channels
    channels: int  # how many colour channels were summed: 1 for grey, 3 for RGB
    alpha: np.ndarray | None  # (H, W) unsigned integer alpha (maxval = opaque), or None
    maxval: int  # the value of a full channel: 255, 65535, or a PGM's own maxval


def read_image(data: bytes) -> Raster:
    """A PGM or PNG image, told apart by its first bytes."""
    if data[:2] in (b"P5", b"P2"):
        pixels, maxval = read_pgm(data)
        return Raster(pixels, 1, None, maxval)
    if data[:8] == PNG_MAGIC:
        return read_png(data)
    raise MapError("not a PGM or PNG image (expected 'P5', 'P2' or the PNG signature; "
                   "bgtui reads PGM and PNG map images)")


_PGM_SPACE = b" \t\r\n\v\f"


def read_pgm(data: bytes) -> tuple[np.ndarray, int]:
    """Pixels ``(height, width)`` (first row = top of the image) and maxval of a P5 or P2 PGM."""
    magic = data[:2]
    if magic not in (b"P5", b"P2"):
        raise MapError("not a PGM image (expected 'P5' or 'P2')")
    pos = 2
    fields = []
    for what in ("width", "height", "maxval"):
        if pos < len(data) and data[pos] not in _PGM_SPACE + b"#":
            raise MapError(f"bad PGM header before {what}")
        while True:  # whitespace and comment lines between header fields
            while pos < len(data) and data[pos] in _PGM_SPACE:
                pos += 1
            if data[pos: pos + 1] != b"#":
                break
            while pos < len(data) and data[pos] not in b"\r\n":
                pos += 1
        start = pos
        while pos < len(data) and 0x30 <= data[pos] <= 0x39:
            pos += 1
        if pos == start:
            raise MapError(f"bad PGM header: {what} is not a number")
        if pos - start > 9:
            raise MapError(f"bad PGM header: {what} {data[start:pos].decode()} is too large "
                           f"(more than 9 digits)")
        fields.append(int(data[start:pos]))
    width, height, maxval = fields
    if width < 1 or height < 1:
        raise MapError(f"bad PGM header: image size {width}x{height}")
    if not 1 <= maxval <= 65535:
        raise MapError(f"bad PGM header: maxval {maxval} is not in 1..65535")
    if pos >= len(data) or data[pos] not in _PGM_SPACE:
        raise MapError("bad PGM header: expected whitespace after maxval")
    count = width * height
    if magic == b"P5":
        dtype = np.dtype(">u2") if maxval > 255 else np.dtype(np.uint8)
        body = data[pos + 1:]
        if len(body) < count * dtype.itemsize:
            raise MapError(f"truncated PGM: {len(body)} bytes of pixel data, "
                           f"expected {count * dtype.itemsize}")
        pixels = np.frombuffer(body, dtype=dtype, count=count)
    else:
        body = re.sub(rb"#[^\r\n]*", b" ", data[pos:])
        if re.search(rb"[^0-9 \t\r\n\v\f]|[0-9]{10,}", body):
            raise MapError("bad PGM: pixel values must be whole numbers")
        values = np.fromstring(body.decode("ascii"), dtype=np.int64, sep=" ")
        if len(values) < count:
            raise MapError(f"truncated PGM: {len(values)} pixel values, expected {count}")
        pixels = values[:count]
    if int(pixels.max()) > maxval:
        raise MapError(f"bad PGM: pixel value {int(pixels.max())} exceeds maxval {maxval}")
    return pixels.astype(np.uint16 if maxval > 255 else np.uint8).reshape(height, width), maxval


def read_png(data: bytes) -> Raster:
    """A PNG image read with Pillow (see the module docstring)."""
    try:
        from PIL import Image
    except ImportError:
        raise MapError(f"reading a PNG map image needs Pillow: {PNG_HINT}") from None
    try:
        with Image.open(io.BytesIO(data), formats=["PNG"]) as img:
            width, height = img.size
            if width * height > MAX_PIXELS:
                raise MapError(f"PNG image of {width}x{height} pixels is over the limit of "
                               f"{MAX_PIXELS} pixels")
            if _scale_transparency(img, data):     # a tRNS that matches no pixel
                grey = _raster(img)
                return Raster(3 * grey.colour.astype(np.uint16), 3,
                              np.full(grey.colour.shape, 255, dtype=np.uint8), 255)
            return _raster(img)
    except MapError:
        raise
    except Exception as exc:  # any failure of the decoder on untrusted bytes  # noqa: BLE001
        reason = _damage(data) or _OBJECT.sub("", " ".join(str(exc).split())).strip()
        raise MapError(f"not a readable PNG image: {reason or type(exc).__name__}") from None


#: an object's repr in a decoder's message ("cannot identify image file <_io.BytesIO object
#: at 0x7f...>"): an address that changes from run to run says nothing to the user
_OBJECT = re.compile(r"<[^<>]* at 0x[0-9a-fA-F]+>")


def _chunks(data: bytes) -> Iterator[tuple[int, int, bytes]]:
    """(offset, body length, type) of each chunk of a PNG, in order, as far as their length
    fields lead (the last may run past the end of ``data``)."""
    at = 8
    while at + 8 <= len(data):
        length = int.from_bytes(data[at : at + 4], "big")
        yield at, length, data[at + 4 : at + 8]
        at += 12 + length


def _damage(data: bytes) -> str | None:
    """What is wrong with a PNG's chunks up to its first image data, if anything: a chunk cut
    short, one whose checksum does not match, or no image data at all (Pillow's message for a
    damaged IHDR is only that it cannot identify the file)."""
    for at, length, kind in _chunks(data):
        name = kind.decode("ascii", "replace")
        if at + 12 + length > len(data):
            return f"the file ends inside its {name!r} chunk"
        if zlib.crc32(data[at + 4 : at + 8 + length]) != int.from_bytes(
                data[at + 8 + length : at + 12 + length], "big"):
            return f"the checksum of its {name!r} chunk is wrong (a damaged file)"
        if kind in (b"IDAT", b"IEND"):
            return None
    return "the file ends before its image data"


def _png_header(data: bytes) -> tuple[int, int, bytes | None]:
    """(bit depth, colour type, the first tRNS chunk's body or None) of a PNG whose IHDR is
    its first chunk and its only one (libpng, and so map_server, refuses any other file;
    Pillow read one with a chunk before IHDR, or two IHDRs, and a review's tRNS then went
    unscaled). libpng keeps the first tRNS of several, Pillow the last."""
    seen, trns = 0, None
    for at, length, kind in _chunks(data):
        if kind == b"IHDR":
            if at != 8 or seen:
                raise MapError("not a readable PNG image: IHDR is not its first and only "
                               "chunk")
            seen += 1
        elif at == 8:
            raise MapError("not a readable PNG image: IHDR is not its first chunk")
        elif kind == b"tRNS" and trns is None:
            trns = data[at + 8 : at + 8 + length]
        elif kind == b"IEND":
            break
    if len(data) < 26 or not seen:
        raise MapError("not a readable PNG image: no IHDR")
    return data[24], data[25], trns


def _scale_transparency(img, data: bytes) -> bool:  # noqa: ANN001 - a PIL.Image.Image
    """Make a grey PNG's transparency what libpng makes of its tRNS chunk (a review:
    transparent white was free in a 2-bit map). Pillow widens 1- to 4-bit grey to 8 bits but
    not always the tRNS value, so it matched no pixel; the value is taken from the file and
    widened here. A tRNS grey beyond the bit depth's range makes no pixel transparent, though
    the image still has an alpha, all opaque, which trinary mode averages in (as nav2 does):
    True then, for the caller to add it; a tRNS of the wrong length is ignored, as libpng
    does. Pillow narrows 16-bit RGB to 8 bits (each channel's high byte), so its tRNS colour
    cannot be matched exactly, and such a file is refused rather than graded wrong."""
    depth, colour_type, trns = _png_header(data)
    if colour_type == 2 and depth == 16 and trns is not None:
        raise MapError("a 16-bit RGB PNG with a transparent colour (tRNS) cannot be graded "
                       "exactly (Pillow reads it as 8-bit): save it as 8-bit RGB or as grey")
    if colour_type != 0 or depth == 16:
        return False
    img.info.pop("transparency", None)
    if trns is None or len(trns) != 2:
        return False
    top = (1 << depth) - 1
    raw = int.from_bytes(trns, "big")
    if raw > top:
        return True
    img.info["transparency"] = raw * 255 // top
    return False


def _raster(img) -> Raster:  # noqa: ANN001 - a PIL.Image.Image
    """The Raster of a decoded PNG. A grey image with alpha counts its grey as three equal
    colour channels: map_server averages R, G, B and alpha (nav2's ``map_io`` and ROS 1's
    SDL both see grey + alpha as RGBA), so trinary mode grades it by ``(3 grey + alpha) / 4``,
    not ``(grey + alpha) / 2`` (a review: opaque greys 156-188, unknown to map_server, were
    free)."""
    mode = img.mode
    if mode.startswith("I"):  # 16-bit grey ("I;16", "I;16B", "I")
        grey = np.asarray(img).astype(np.int64).reshape(img.size[1], img.size[0])
        if grey.size and (grey.min() < 0 or grey.max() > 65535):
            raise MapError("not a readable PNG image: grey values outside 0..65535")
        clear = img.info.get("transparency")
        if not isinstance(clear, int):
            return Raster(grey.astype(np.uint16), 1, None, 65535)
        # a tRNS grey value: those pixels are transparent, the rest opaque (as 8-bit grey)
        alpha = np.where(grey == clear, 0, 65535).astype(np.uint16)
        return Raster((3 * grey).astype(np.uint32), 3, alpha, 65535)
    has_alpha = "A" in mode or "transparency" in img.info
    grey = mode in ("1", "L", "LA")
    target = ("LA" if has_alpha else "L") if grey else ("RGBA" if has_alpha else "RGB")
    pixels = np.asarray(img.convert(target))
    if pixels.ndim == 2:
        pixels = pixels[:, :, None]
    if grey and has_alpha:
        return Raster(3 * pixels[:, :, 0].astype(np.uint16), 3, pixels[:, :, 1].copy(), 255)
    channels = 1 if grey else 3
    colour = pixels[:, :, :channels].sum(axis=2, dtype=np.uint16)
    alpha = pixels[:, :, channels].copy() if has_alpha else None
    return Raster(colour, channels, alpha, 255)
