"""Atomic file writes: a reader sees either the old file or the complete new one, never a part.

The data goes to a temporary file in the target's own directory (so the final rename stays on one
file system), is flushed and fsync'ed, and then :func:`os.replace` moves it over the target in one
step. If anything fails (or the process is interrupted: the clean-up runs for any exception,
KeyboardInterrupt and the CLI's SIGTERM/SIGHUP exception included) the temporary file is
removed, any existing target is left untouched and the original exception (usually an
:class:`OSError`) propagates; callers turn it into a message.

The rename must never replace something that is not a regular file:

* a symbolic link is followed: the file it points to is replaced and the link stays;
* a character device (``/dev/null``, a terminal) is written into directly, as ``>`` would;
* any other existing non-regular target (a FIFO, a socket, a block device, a directory) is
  refused with :class:`NotRegularFileError` before anything is written, and so is the regular
  file one of the process's standard streams is open on (``/dev/stdout`` redirected to a
  file: replacing it would lose what was written there).

The rename must not replace a file that may not be written either: one whose permission bits
let nobody write it (``chmod a-w``: read-only, even for root), or that this process could not
write in place (another user's). A rename needs only the folder's permission, so it would
replace them silently; such a target is refused with :class:`ReadOnlyFileError`, before
anything is written.

The new file keeps the permission bits of the file it replaces, or gets ``0o644`` when there was
none (a temporary file is created ``0o600``, which would be surprising for a saved map).
"""

from __future__ import annotations

import contextlib
import errno
import os
import re
import stat
import zlib
from collections.abc import Callable
from pathlib import Path

from bgtui.io.reading import file_kind

__all__ = ["NotRegularFileError", "ReadOnlyFileError", "atomic_write_all", "atomic_write_bytes",
           "atomic_write_text", "creatable", "name_too_long", "read_only", "target_kind",
           "temp_stem", "temp_stem_of", "write_target"]

_NEW_FILE_MODE = 0o644


class NotRegularFileError(OSError):
    """The target exists and is neither a regular file nor a character device."""


class ReadOnlyFileError(OSError):
    """The target is a regular file that may not be written (see the module docstring)."""


def read_only(path: str | os.PathLike[str]) -> str | None:
    """Why the existing regular file at ``path`` (a link's target) may not be replaced --
    'it is read-only (mode 0444)', 'this user may not write it' -- or None."""
    try:
        info = os.stat(path)
    except OSError:
        return None
    if not stat.S_ISREG(info.st_mode):
        return None
    if not info.st_mode & 0o222:
        return f"it is read-only (mode {stat.S_IMODE(info.st_mode):04o})"
    if not os.access(path, os.W_OK):
        with contextlib.suppress(OSError):
            if os.statvfs(path).f_flag & os.ST_RDONLY:
                return "it is on a read-only file system"
        return "this user may not write it"
    return None


def target_kind(path: str | os.PathLike[str]) -> str:
    """How a write to ``path`` would go: 'new', 'file', 'device' (written directly), or what
    the existing non-regular target is ('a FIFO (named pipe)', 'a directory', ...)."""
    try:
        mode = os.stat(path).st_mode
    except FileNotFoundError:
        return "new"
    except OSError as exc:
        if exc.errno == errno.ELOOP:       # (a write would fail the same way, after the plan)
            return "a loop of symbolic links"
        return "new"  # an unreachable parent: the write itself reports it
    if stat.S_ISREG(mode):
        return _standard_stream(path) or "file"
    if stat.S_ISCHR(mode):
        return "device"
    return file_kind(mode)


#: the streams whose file an output may not replace (stdin's may be: what it reads is open)
_STREAMS = ((1, "standard output"), (2, "standard error"))


def _standard_stream(path: str | os.PathLike[str]) -> str | None:
    """'this process's standard output' (or error) when ``path`` is the regular file that
    stream is open on (``--out /dev/stdout >log.txt``): the rename would replace the file the
    stream writes to, and everything the process wrote there would be lost with it."""
    try:
        info = os.stat(path)
    except OSError:
        return None
    for fd, name in _STREAMS:
        try:
            stream = os.fstat(fd)
        except OSError:
            continue
        if (stream.st_dev, stream.st_ino) == (info.st_dev, info.st_ino):
            return f"this process's {name}"
    return None


def write_target(path: str | os.PathLike[str]) -> Path:
    """The file a write to ``path`` replaces: a symbolic link's target (the link stays)."""
    return Path(os.path.realpath(path)) if os.path.islink(path) else Path(path)


def creatable(folder: str | os.PathLike[str]) -> OSError | None:
    """Whether a write could create its temporary file in ``folder``: tried, as the write
    will (then closed and removed), since permission bits do not tell -- root may create
    nothing in /proc or /sys although access() says it may. None, or the OSError it got."""
    try:
        fd, name = _create_beside(Path(folder) / "probe")
    except OSError as exc:
        return exc
    os.close(fd)
    with contextlib.suppress(OSError):
        os.unlink(name)
    return None


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> None:
    """Replace ``path`` with ``data`` atomically (see the module docstring)."""
    atomic_write_all([(path, data)])


_CREATE = (os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_CLOEXEC", 0)
           | getattr(os, "O_BINARY", 0))


#: what ``.NAME.XXXXXXXX.tmp`` adds to NAME, and what a shortened NAME ends with (``~`` and 8
#: hex digits)
_TEMP_EXTRA = len("..12345678.tmp")
_SHORT_TAIL = len("~12345678")
_TEMP = re.compile(r"^\.(?P<stem>.+)\.[0-9a-f]{8}\.tmp$", re.DOTALL)


def _name_max(folder: Path) -> int:
    try:
        return int(os.pathconf(folder, "PC_NAME_MAX"))
    except (OSError, ValueError):
        return 255


def name_too_long(target: Path) -> bool:
    """Whether ``target``'s name is longer than its folder allows (checked before a plan: the
    rename onto it would fail only after the plan)."""
    return len(os.fsencode(target.name)) > _name_max(target.parent)


def temp_stem(target: Path) -> str:
    """The NAME of ``target``'s temporary files, ``.NAME.XXXXXXXX.tmp``: its own name, or, where
    that would make the temporary name longer than the folder allows (a name of 242-255
    bytes, which is a valid name: its write failed after the plan), the longest start of it
    that fits followed by ``~`` and 8 hex digits of the whole name's CRC-32."""
    raw = os.fsencode(target.name)
    room = _name_max(target.parent) - _TEMP_EXTRA
    if len(raw) <= room:
        return target.name
    tail = f"~{zlib.crc32(raw):08x}"
    cut = max(0, room - _SHORT_TAIL)
    while 0 < cut < len(raw) and raw[cut] & 0xC0 == 0x80:    # not inside a UTF-8 character
        cut -= 1
    return os.fsdecode(raw[:cut]) + tail


def temp_stem_of(name: str) -> str | None:
    """The NAME of a temporary file name ``.NAME.XXXXXXXX.tmp`` (None for any other name)."""
    m = _TEMP.match(name)
    return m["stem"] if m else None


def _create_beside(target: Path) -> tuple[int, str]:
    """A new file beside ``target``, ``.NAME.XXXXXXXX.tmp`` (NAME: :func:`temp_stem`), open for
    writing: created exclusively (never someone else's file) with mode 0o600, as
    :mod:`tempfile` would; a single plan's batch no longer imports tempfile for it."""
    stem = temp_stem(target)
    for _ in range(100):
        name = os.path.join(target.parent, f".{stem}.{os.urandom(4).hex()}.tmp")
        try:
            return os.open(name, _CREATE, 0o600), name
        except FileExistsError:
            continue
    raise FileExistsError(errno.EEXIST, "no free temporary name", str(target.parent))


def atomic_write_all(files: list[tuple[str | os.PathLike[str], bytes]],
                     replaced: Callable[[str], object] | None = None) -> None:
    """Replace several files so that a failure leaves all of them as they were: every file's
    data goes to its temporary file first (flushed and fsync'ed), and only when all are written
    are they renamed over their targets, in the order given. (Written one after another, a
    full disk or a bad name for the third left the first two replaced.) Character devices are
    written directly, after the files are staged and before they are renamed; any other
    non-regular target is refused before anything is written. An error's ``filename`` is the
    path given for the file it concerns; ``replaced(path)`` is called as each is in place (an
    interruption between two renames leaves the ones before in place)."""
    kinds = [target_kind(path) for path, _ in files]
    for (path, _), kind in zip(files, kinds):
        if kind not in ("new", "file", "device"):
            reason = (f"it is the file {kind} goes to" if kind.startswith("this process's")
                      else f"it is {kind}, not a regular file")
            raise NotRegularFileError(errno.EINVAL, f"{reason}; refusing to replace it",
                                      str(path))
        locked = read_only(path) if kind == "file" else None
        if locked:
            raise ReadOnlyFileError(errno.EACCES, f"{locked}; refusing to replace it", str(path))
    staged: list[tuple[str, Path, str]] = []
    try:
        for (path, data), kind in zip(files, kinds):
            if kind == "device":
                continue
            target = write_target(path)
            try:
                try:
                    mode = stat.S_IMODE(target.stat().st_mode)
                except FileNotFoundError:
                    mode = _NEW_FILE_MODE
                fd, tmp_name = _create_beside(target)
                staged.append((tmp_name, target, str(path)))
                with open(fd, "wb") as tmp:
                    tmp.write(data)
                    tmp.flush()
                    os.fsync(tmp.fileno())
                os.chmod(tmp_name, mode)
            except OSError as exc:
                raise OSError(exc.errno, exc.strerror, str(path)) from None
        # a device is written before anything is renamed: one that fails (/dev/full) then
        # leaves every file as it was (written after, it left them all replaced)
        for (path, data), kind in zip(files, kinds):
            if kind == "device":
                try:
                    with open(path, "wb") as device:
                        device.write(data)
                except OSError as exc:
                    raise OSError(exc.errno, exc.strerror, str(path)) from None
        while staged:
            tmp_name, target, given = staged[0]
            try:
                os.replace(tmp_name, target)
            except OSError as exc:
                raise OSError(exc.errno, exc.strerror, given) from None
            staged.pop(0)
            if replaced is not None:          # (before anything an interrupt could cut short)
                replaced(given)
            _fsync_directory(target.parent)
    except BaseException:
        for tmp_name, _, _ in staged:
            with contextlib.suppress(OSError):
                os.unlink(tmp_name)
        raise


def atomic_write_text(path: str | os.PathLike[str], text: str) -> None:
    """Replace ``path`` with ``text`` as UTF-8, atomically; newlines are written as given."""
    atomic_write_bytes(path, text.encode("utf-8"))


def _fsync_directory(directory: Path) -> None:
    """Make the rename itself durable where the platform allows it (best effort)."""
    with contextlib.suppress(OSError):
        fd = os.open(directory, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
