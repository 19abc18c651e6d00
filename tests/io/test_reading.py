"""Safe input reading (bgtui.io.reading): regular files only, within a size limit, never a hang."""

from __future__ import annotations

import os
import socket

import pytest

from bgtui.core.model.grid import MapError
from bgtui.io.reading import MAX_FILE_BYTES, read_bytes, read_text


def test_a_regular_file_and_a_link_to_one_are_read(tmp_path):
    (tmp_path / "f.txt").write_bytes(b"\xef\xbb\xbfhello")
    (tmp_path / "link.txt").symlink_to(tmp_path / "f.txt")
    assert read_bytes(tmp_path / "link.txt") == b"\xef\xbb\xbfhello"
    assert read_text(tmp_path / "f.txt") == "hello"  # the byte-order mark is dropped


def test_a_fifo_is_refused_without_waiting_for_a_writer(tmp_path):
    fifo = tmp_path / "pipe.map"
    os.mkfifo(fifo)
    with pytest.raises(MapError) as err:
        read_bytes(fifo)  # would block forever if it were opened without O_NONBLOCK
    assert str(err.value) == f"{fifo}: cannot read: it is a FIFO (named pipe), not a regular file"


@pytest.mark.parametrize("device", ["/dev/zero", "/dev/null", "/dev/urandom"])
def test_a_device_is_refused_before_reading(device):
    with pytest.raises(MapError, match=f"^{device}: cannot read: it is a character device, not "
                                       f"a regular file$"):
        read_bytes(device)


def test_a_socket_and_a_directory_are_refused(tmp_path):
    with pytest.raises(MapError, match=r"cannot read: it is a directory$"):
        read_bytes(tmp_path)
    path = tmp_path / "s.sock"
    with socket.socket(socket.AF_UNIX) as s:
        s.bind(str(path))
        with pytest.raises(MapError, match=r"cannot read: it is a socket, not a regular file$"):
            read_bytes(path)


def test_missing_and_unreadable_files(tmp_path):
    with pytest.raises(MapError, match=r"nope: cannot read: no such file$"):
        read_bytes(tmp_path / "nope")
    with pytest.raises(MapError, match=r"x/y: cannot read: "):
        read_bytes(tmp_path / "nope" / ".." / "x" / "y")


def test_the_size_limit_is_reported_with_both_sizes(tmp_path):
    big = tmp_path / "big.map"
    big.write_bytes(b"." * 3000)
    assert len(read_bytes(big, limit=3000)) == 3000
    with pytest.raises(MapError) as err:
        read_bytes(big, limit=2999)
    assert str(err.value) == f"{big}: cannot read: the file has 3,000 bytes, over the " \
                             f"2,999-byte limit for input files"
    assert MAX_FILE_BYTES == 64 * 1024 * 1024


def test_the_default_limit_is_64_mib(tmp_path):
    huge = tmp_path / "huge.map"
    with open(huge, "wb") as f:
        f.truncate(MAX_FILE_BYTES + 1)  # sparse: no disk used
    with pytest.raises(MapError, match=r"huge\.map: cannot read: the file has 67,108,865 bytes, "
                                       r"over the 64 MiB limit for input files$"):
        read_bytes(huge)
