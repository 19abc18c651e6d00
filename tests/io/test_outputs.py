"""Output layout and checks (bgtui.io.outputs): nothing lost, nothing half-done."""

from __future__ import annotations

import errno
import os
import zlib
from pathlib import Path

import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from bgtui.io import atomic
from bgtui.io.outputs import (
    OutputError,
    check,
    create_folders,
    export_names,
    lay_out,
    safe_stem,
    svg_files,
    wants_folder,
)


def paths(layout) -> list[str]:
    return [str(o.path) for o in layout.outputs()]


def test_one_plan_writes_the_named_file_and_its_three_pictures(tmp_path):
    layout = lay_out(str(tmp_path / "p.json"), str(tmp_path / "pic.svg"), "m", [(0, 15, 1)])
    assert paths(layout) == [str(tmp_path / n) for n in
                             ("p.json", "pic.svg", "pic.convergence.svg", "pic.curvature.svg")]
    assert layout.folders == []


def test_several_plans_or_a_trailing_slash_mean_a_folder(tmp_path):
    many = lay_out(str(tmp_path / "runs"), None, "m", [(0, 15, 0), (0, 15, 1)])
    assert paths(many) == [str(tmp_path / "runs" / "m_0-15_s0.json"),
                           str(tmp_path / "runs" / "m_0-15_s1.json")]
    slash = lay_out(str(tmp_path / "new") + "/", str(tmp_path / "pics") + "/", "m", [(3, 4, 7)])
    assert paths(slash)[:2] == [str(tmp_path / "new" / "m_3-4_s7.json"),
                                str(tmp_path / "pics" / "m_3-4_s7.svg")]
    assert [f for f, _ in slash.folders] == [tmp_path / "new", tmp_path / "pics"]
    assert wants_folder(str(tmp_path)) and not wants_folder(str(tmp_path / "x"))


def test_repeated_queries_get_distinct_names():
    assert export_names("m", [(0, 15, 0), (0, 15, 0), (1, 2, 0), (0, 15, 0)]) == [
        "m_0-15_s0.json", "m_0-15_s0_2.json", "m_1-2_s0.json", "m_0-15_s0_3.json"]


def test_a_map_name_cannot_leave_the_output_folder():
    assert safe_stem("../../etc/passwd") == "_.._etc_passwd"
    assert safe_stem("a b\x00c\\d") == "a_b_c_d"
    assert safe_stem("...") == "map" and safe_stem("") == "map"
    assert safe_stem("карта-1.2") == "карта-1.2"


def test_an_output_that_is_an_input_is_refused_by_identity_not_spelling(tmp_path):
    m = tmp_path / "m.map"
    m.write_text("x")
    (tmp_path / "sub").mkdir()
    spelled = str(tmp_path / "sub" / ".." / "m.map")
    with pytest.raises(OutputError, match=r"--out would overwrite the map file"):
        check(lay_out(spelled, None, "m", [(0, 1, 0)]), [(str(m), "the map file")])
    os.link(m, tmp_path / "hard.map")
    (tmp_path / "soft.map").symlink_to(m)
    for other in ("hard.map", "soft.map"):
        with pytest.raises(OutputError, match=r"would overwrite the map file"):
            check(lay_out(str(tmp_path / other), None, "m", [(0, 1, 0)]),
                  [(str(m), "the map file")])
    with pytest.raises(OutputError, match=r"--svg's curvature plot would overwrite the scen"):
        check(lay_out(str(tmp_path / "p.json"), str(tmp_path / "a.svg"), "m", [(0, 1, 0)]),
              [(str(tmp_path / "a.curvature.svg"), "the scenario file")])


def test_two_outputs_on_one_file_are_refused(tmp_path):
    with pytest.raises(OutputError) as err:
        check(lay_out(str(tmp_path / "p.json"), str(tmp_path / "p.json"), "m", [(0, 1, 0)]), [])
    assert str(err.value) == (f"{tmp_path / 'p.json'}: --svg and --out would both write this "
                              f"file; give them different names")
    with pytest.raises(OutputError, match="--svg's convergence plot and --out"):
        check(lay_out(str(tmp_path / "x.convergence.svg"), str(tmp_path / "x.svg"), "m",
                      [(0, 1, 0)]), [])


def test_a_device_is_an_acceptable_output_even_twice():
    layout = lay_out("/dev/null", "/dev/null", "m", [(0, 1, 0)])
    assert svg_files(Path("/dev/null")) == (Path("/dev/null"),) * 3
    check(layout, [])


def test_fifos_and_folders_and_missing_folders_are_refused_up_front(tmp_path):
    os.mkfifo(tmp_path / "fifo.json")
    with pytest.raises(OutputError, match=r"fifo\.json: --out is a FIFO \(named pipe\), not a "
                                          r"regular file"):
        check(lay_out(str(tmp_path / "fifo.json"), None, "m", [(0, 1, 0)]), [])
    with pytest.raises(OutputError, match=r"x\.svg: cannot write --svg: no such folder"):
        check(lay_out(str(tmp_path / "p.json"), str(tmp_path / "nope" / "x.svg"), "m",
                      [(0, 1, 0)]), [])
    (tmp_path / "file").write_text("")
    with pytest.raises(OutputError, match=r"--out must be a folder here .* but it is a file"):
        check(lay_out(str(tmp_path / "file"), None, "m", [(0, 1, 0), (0, 1, 1)]), [])
    with pytest.raises(OutputError, match=r"cannot create the --out folder: .*file is a file"):
        check(lay_out(str(tmp_path / "file" / "runs"), None, "m", [(0, 1, 0), (0, 1, 1)]), [])
    (tmp_path / "runs" / "m_0-1_s0.json").mkdir(parents=True)
    with pytest.raises(OutputError, match=r"m_0-1_s0\.json: the export is a folder"):
        check(lay_out(str(tmp_path / "runs"), None, "m", [(0, 1, 0), (0, 1, 1)]), [])


def test_a_dangling_link_is_checked_where_the_write_would_go(tmp_path):
    """A write follows a symbolic link, so the link's target's folder is the one checked: a
    link into a missing folder is refused before planning, not after it."""
    (tmp_path / "dangling.json").symlink_to(tmp_path / "gone" / "x.json")
    with pytest.raises(OutputError, match=r"dangling\.json: cannot write --out: no such folder "
                                          r".*gone$"):
        check(lay_out(str(tmp_path / "dangling.json"), None, "m", [(0, 1, 0)]), [])
    (tmp_path / "gone").mkdir()
    check(lay_out(str(tmp_path / "dangling.json"), None, "m", [(0, 1, 0)]), [])


def test_a_folder_that_takes_no_new_file_is_refused_whatever_its_permission_bits():
    """Linux's /proc: its permission bits let root write, yet no file can be created there:
    the check creates (and removes) a temporary file, as the write would."""
    with pytest.raises(OutputError, match=r"^/proc/x\.json: cannot write --out: "):
        check(lay_out("/proc/x.json", None, "m", [(0, 1, 0)]), [])
    with pytest.raises(OutputError, match=r"^/proc: cannot write into the --out folder: "):
        check(lay_out("/proc/", None, "m", [(0, 1, 0), (0, 1, 1)]), [])


def test_the_write_check_leaves_nothing_behind(tmp_path):
    check(lay_out(str(tmp_path / "p.json"), str(tmp_path / "p.svg"), "m", [(0, 1, 0)]), [])
    check(lay_out(str(tmp_path / "runs") + "/", None, "m", [(0, 1, 0), (0, 1, 1)]), [])
    assert list(tmp_path.iterdir()) == []


def test_folders_are_created_only_when_asked(tmp_path):
    layout = lay_out(str(tmp_path / "a" / "b") + "/", None, "m", [(0, 1, 0)])
    check(layout, [])
    assert not (tmp_path / "a").exists()
    create_folders(layout)
    assert (tmp_path / "a" / "b").is_dir()


def test_writing_several_files_is_all_or_none(tmp_path, monkeypatch):
    """atomic_write_all: a failure while staging (a full disk at the third file) or writing a
    device among them (/dev/full) leaves every file as it was; written in turn, the first
    ones were replaced already."""
    a, b, c = tmp_path / "a.svg", tmp_path / "b.svg", tmp_path / "c.svg"
    a.write_text("old a")
    (tmp_path / "full").symlink_to("/dev/full")
    with pytest.raises(OSError) as err:
        atomic.atomic_write_all([(a, b"new a"), (tmp_path / "full", b"x"), (c, b"new c")])
    assert err.value.errno == errno.ENOSPC and err.value.filename == str(tmp_path / "full")
    assert a.read_text() == "old a" and not c.exists()
    real, calls = os.fsync, []

    def fsync(fd):
        calls.append(fd)
        if len(calls) == 3:
            raise OSError(errno.ENOSPC, "No space left on device")
        real(fd)

    monkeypatch.setattr(atomic.os, "fsync", fsync)
    with pytest.raises(OSError):
        atomic.atomic_write_all([(a, b"new a"), (b, b"new b"), (c, b"new c")])
    assert a.read_text() == "old a" and not b.exists() and not c.exists()
    monkeypatch.setattr(atomic.os, "fsync", real)
    atomic.atomic_write_all([(a, b"new a"), (b, b"new b"), (Path("/dev/null"), b"")])
    assert a.read_text() == "new a" and b.read_text() == "new b"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.svg", "b.svg", "full"]


@given(st.text(alphabet=st.characters(blacklist_characters="/\x00"), min_size=1,
               max_size=300))
def test_a_temporary_name_always_fits_and_names_its_file(name):
    """.NAME.XXXXXXXX.tmp, with NAME the file's own name or, where that would pass the 255
    bytes a name may have, its longest start that fits, ~, and a CRC of the whole name: the
    write of a valid name of 242-255 bytes failed after the plan ('File name too long')."""
    assume(name not in (".", ".."))                  # (no file is named so)
    try:                                    # nor so: only \udc80-\udcff stand for bytes
        os.fsencode(name)
    except UnicodeEncodeError:
        assume(False)
    target = Path("/tmp") / name
    stem = atomic.temp_stem(target)
    temp = f".{stem}.0123abcd.tmp"
    assert len(os.fsencode(temp)) <= 255
    assert atomic.temp_stem_of(temp) == stem
    raw = os.fsencode(name)
    if len(raw) <= 255 - 14:
        assert stem == name
    else:
        short = os.fsencode(stem)
        assert short.endswith(b"~%08x" % zlib.crc32(raw))
        assert raw.startswith(short[:-9]) and len(os.fsencode(temp)) >= 247
        if not any("\udc80" <= ch <= "\udcff" for ch in name):   # a UTF-8 name:
            short[:-9].decode("utf-8")        # cut between characters, not inside one


def test_a_name_of_255_bytes_is_written_and_one_of_256_refused_before(tmp_path):
    longest = tmp_path / ("a" * 250 + ".json")
    atomic.atomic_write_text(longest, "{}")
    assert longest.read_text() == "{}" and os.listdir(tmp_path) == [longest.name]
    layout = lay_out(str(tmp_path / ("b" * 251 + ".json")), None, "m", [(0, 15, 1)])
    with pytest.raises(OutputError, match="its name is longer than .* allows"):
        check(layout, [])


def test_a_loop_of_symbolic_links_is_refused_before_planning(tmp_path):
    (tmp_path / "one").symlink_to("two")
    (tmp_path / "two").symlink_to("one")
    assert atomic.target_kind(tmp_path / "one") == "a loop of symbolic links"
    layout = lay_out(str(tmp_path / "one"), None, "m", [(0, 15, 1)])
    with pytest.raises(OutputError, match="is a loop of symbolic links, not a regular file"):
        check(layout, [])


def test_a_stem_is_at_most_100_bytes_and_a_name_in_a_folder_to_be_made_is_checked(tmp_path):
    """A map named with 90 CJK characters gave a 270-byte stem: its plans' names were too
    long to write, found after the plan (in a folder still to be made the names were not
    checked at all)."""
    stem = safe_stem("\u6f22" * 90)
    assert len(stem.encode("utf-8")) <= 100 and stem == "\u6f22" * 33
    assert safe_stem("a" * 150) == "a" * 100
    layout = lay_out(str(tmp_path / "new" / ("b" * 251 + ".json")), None, "m", [(0, 15, 1)])
    with pytest.raises(OutputError, match="its name is longer than"):
        check(layout, [])


def test_only_the_folders_mkdir_made_are_the_batchs(tmp_path):
    """'new/../mine/sub': 'mine' looked missing while 'new' was, so it counted as made, and a
    failed batch took the user's (empty) folder away."""
    (tmp_path / "mine").mkdir()
    folder = tmp_path / "new" / ".." / "mine" / "sub"
    made = create_folders(lay_out(f"{folder}/", None, "m", [(0, 15, 1), (1, 14, 1)]))
    assert made == [tmp_path / "new", folder]
    assert (tmp_path / "mine" / "sub").is_dir()
