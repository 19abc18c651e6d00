"""Reading input files safely: regular files only, and no more than :data:`MAX_FILE_BYTES`.

Every map, scenario and map image goes through :func:`read_bytes` or :func:`read_text`, so a
careless or hostile path cannot hang or exhaust the process:

* a FIFO is opened without blocking (``O_NONBLOCK``) and refused, as are sockets, character
  devices (``/dev/zero`` would never end) and block devices, before a byte is read;
* a directory is refused with "it is a directory";
* a regular file larger than :data:`MAX_FILE_BYTES` (64 MiB, far above the 1024x1024 benchmark
  maps or a 1674-row warehouse image) is refused by its size, and at most that many bytes are
  ever read, even from a file that grows while it is read.

Every refusal is a one-line :class:`~bgtui.core.model.grid.MapError` naming the path.
"""

from __future__ import annotations

import os
import stat

from bgtui.core.model.grid import MapError

__all__ = ["MAX_FILE_BYTES", "file_kind", "os_reason", "read_bytes", "read_text",
           "refuse_non_regular"]

MAX_FILE_BYTES = 64 * 1024 * 1024

_KINDS = ((stat.S_ISDIR, "a directory"), (stat.S_ISFIFO, "a FIFO (named pipe)"),
          (stat.S_ISSOCK, "a socket"), (stat.S_ISCHR, "a character device"),
          (stat.S_ISBLK, "a block device"))


def file_kind(mode: int) -> str:
    """'a regular file', 'a directory', 'a FIFO (named pipe)', ... for an ``st_mode``."""
    if stat.S_ISREG(mode):
        return "a regular file"
    return next((name for test, name in _KINDS if test(mode)), "not a regular file")


def os_reason(exc: OSError) -> str:
    """A short reason for an OSError, without the path (callers put the path in front)."""
    if isinstance(exc, FileNotFoundError):
        return "no such file"
    if isinstance(exc, IsADirectoryError):
        return "it is a directory"
    if isinstance(exc, PermissionError):
        return "permission denied"
    return exc.strerror or str(exc)


def read_bytes(path: str | os.PathLike[str], limit: int = MAX_FILE_BYTES) -> bytes:
    """The bytes of the regular file at ``path``; MapError for anything else (see above)."""
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_BINARY", 0)
    try:
        fd = os.open(path, flags)
    except OSError as exc:
        kind = _kind(path)  # a socket cannot be opened at all: say what it is
        if kind not in (None, "a regular file", "a directory"):
            raise MapError(f"{path}: cannot read: it is {kind}, not a regular file") from None
        raise MapError(f"{path}: cannot read: {os_reason(exc)}") from None
    try:
        info = os.fstat(fd)
        if stat.S_ISDIR(info.st_mode):
            raise MapError(f"{path}: cannot read: it is a directory")
        if not stat.S_ISREG(info.st_mode):
            raise MapError(f"{path}: cannot read: it is {file_kind(info.st_mode)}, "
                           f"not a regular file")
        if info.st_size > limit:
            raise MapError(f"{path}: cannot read: the file has {info.st_size:,} bytes, over "
                           f"the {_size(limit)} limit for input files")
        chunks = []
        total = 0
        while total <= limit:
            chunk = os.read(fd, min(1 << 20, limit + 1 - total))
            if not chunk:
                break
            chunks.append(chunk)
            total += len(chunk)
        if total > limit:
            raise MapError(f"{path}: cannot read: the file grew past the {_size(limit)} "
                           f"limit for input files while it was read")
        return b"".join(chunks)
    except OSError as exc:
        raise MapError(f"{path}: cannot read: {os_reason(exc)}") from None
    finally:
        os.close(fd)


def refuse_non_regular(path: str | os.PathLike[str]) -> None:
    """The MapError :func:`read_bytes` would give for an existing non-regular ``path``, if any
    (so that a device with a name bgtui does not know is reported as a device)."""
    kind = _kind(path)
    if kind == "a directory":
        raise MapError(f"{path}: cannot read: it is a directory")
    if kind not in (None, "a regular file"):
        raise MapError(f"{path}: cannot read: it is {kind}, not a regular file")


def read_text(path: str | os.PathLike[str], limit: int = MAX_FILE_BYTES) -> str:
    """:func:`read_bytes` decoded as UTF-8 (a leading byte-order mark is dropped)."""
    data = read_bytes(path, limit)
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise MapError(f"{path}: not a text file (byte {exc.start} is not UTF-8)") from None


def _kind(path: str | os.PathLike[str]) -> str | None:
    try:
        return file_kind(os.stat(path).st_mode)
    except OSError:
        return None


def _size(n: int) -> str:
    mib = 1024 * 1024
    return f"{n // mib} MiB" if n >= mib and n % mib == 0 else f"{n:,}-byte"
