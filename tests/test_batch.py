"""bgtui --batch under careless and hostile input (issue 7): nothing lost, nothing hangs, no
traceback. In-process through main(argv) where that is enough; as a real process where the
case is about the process (signals, pipes, FIFOs, terminals)."""

from __future__ import annotations

import errno
import gc
import json
import math
import os
import re
import signal
import stat
import subprocess
import sys
import time
from pathlib import Path

import pytest

from bgtui.cli import Exit, main
from bgtui.io.bundled import path_of

PAPER = str(path_of("paper_fig2.map"))
EMPTY = str(path_of("empty16.map"))
FAST = ["--algorithm", "paper", "--population", "20", "--generations", "5"]
QUERY = ["--start", "0", "--goal", "15"]
TIMEOUT = 60


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def bgtui(*argv, timeout=TIMEOUT, **kwargs):
    """bgtui as a real process; never waits longer than ``timeout``."""
    kwargs.setdefault("stdin", subprocess.DEVNULL)
    kwargs.setdefault("capture_output", True)
    return subprocess.run([sys.executable, "-m", "bgtui", *map(str, argv)], text=True,
                          timeout=timeout, **kwargs)


def one_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err
    return lines[0]


def copy_map(tmp_path: Path, name: str = "m.map") -> Path:
    target = tmp_path / name
    target.write_bytes(Path(PAPER).read_bytes())
    return target


def leftovers(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.rglob("*.tmp"))


# -- data loss --------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["m.map", "m.json"])
def test_out_equal_to_the_map_is_refused_and_the_map_kept(tmp_path, capsys, name):
    if name.endswith(".json"):
        from bgtui.io.maps import load_document, save_document

        save_document(load_document(PAPER), tmp_path / name)
    else:
        copy_map(tmp_path, name)
    before = (tmp_path / name).read_bytes()
    code, out, err = run(capsys, "--batch", tmp_path / name, *QUERY, *FAST,
                         "--out", tmp_path / "." / name)
    assert code == Exit.OUTPUT and out == ""
    assert "would overwrite the map file" in one_line(err)
    assert (tmp_path / name).read_bytes() == before


def test_out_equal_to_the_scenario_or_to_the_svg_is_refused(tmp_path, capsys):
    scen = tmp_path / "q.scen"
    scen.write_text("version 1\n0\tm\t16\t16\t0\t15\t15\t15\t1\n")
    code, _, err = run(capsys, "--batch", PAPER, "--scen", scen, *FAST, "--out", scen)
    assert code == Exit.OUTPUT and "would overwrite the scenario file" in one_line(err)
    assert scen.read_text().startswith("version 1")
    code, _, err = run(capsys, "--batch", PAPER, *QUERY, *FAST, "--out", tmp_path / "p.json",
                       "--svg", tmp_path / "p.json")
    assert code == Exit.OUTPUT and "--svg and --out would both write" in one_line(err)
    assert list(tmp_path.iterdir()) == [scen]


def test_a_hard_link_to_the_map_is_the_map(tmp_path, capsys):
    m = copy_map(tmp_path)
    os.link(m, tmp_path / "alias.map")
    code, _, err = run(capsys, "--batch", m, *QUERY, *FAST, "--out", tmp_path / "alias.map")
    assert code == Exit.OUTPUT and "would overwrite the map file" in one_line(err)
    assert m.read_bytes() == Path(PAPER).read_bytes()


def null_device(tmp_path: Path) -> Path:
    """A character device to write into: a /dev/null of our own where we may make one (so a
    wrong rename could only replace the copy), else /dev/null itself."""
    try:
        own = tmp_path / "null"
        os.mknod(own, stat.S_IFCHR | 0o666, os.makedev(1, 3))
        return own
    except (PermissionError, AttributeError, OSError):
        return Path("/dev/null")


def test_out_onto_a_character_device_writes_into_it(tmp_path, capsys):
    device = null_device(tmp_path)
    code, out, _ = run(capsys, "--batch", PAPER, *QUERY, *FAST, "--out", device,
                       "--svg", device, "--quiet")
    assert code == Exit.OK and json.loads(out)["out"] == str(device)
    assert device.is_char_device()
    assert leftovers(tmp_path) == [] and sorted(os.listdir(tmp_path)) in ([], ["null"])


def test_out_onto_a_fifo_is_refused_without_blocking(tmp_path):
    os.mkfifo(tmp_path / "p.json")
    p = bgtui("--batch", PAPER, *QUERY, *FAST, "--out", tmp_path / "p.json")
    assert p.returncode == Exit.OUTPUT and p.stdout == ""
    assert one_line(p.stderr) == (f"bgtui: error: {tmp_path / 'p.json'}: --out is a FIFO (named "
                                  f"pipe), not a regular file; bgtui writes regular files and "
                                  f"character devices such as /dev/null only")
    assert (tmp_path / "p.json").is_fifo()


@pytest.mark.parametrize("stream", ["stdout", "stderr"])
def test_out_onto_the_file_a_standard_stream_goes_to_is_refused(tmp_path, stream):
    """``--out /dev/stderr 2>>log.txt``: /dev/stderr is the regular file log.txt, and the
    rename replaced it, with what was in it and the batch's own lines."""
    log = tmp_path / "log.txt"
    log.write_text("important\n")
    with open(log, "a") as sink:
        other = {"stderr": subprocess.PIPE} if stream == "stdout" else {"stdout": subprocess.PIPE}
        p = bgtui("--batch", PAPER, *QUERY, *FAST, "--out", f"/dev/{stream}",
                  capture_output=False, **{stream: sink}, **other)
    assert p.returncode == Exit.OUTPUT
    text = log.read_text()
    assert text.startswith("important\n") and "{" not in text
    if stream == "stderr":
        assert one_line(text.split("\n", 1)[1]) == (
            "bgtui: error: /dev/stderr: --out is the file standard error goes to; replacing it "
            "would lose what bgtui writes there: give a file name")
    assert leftovers(tmp_path) == []


@pytest.mark.parametrize("goal, code", [("15", Exit.OK), ("999", Exit.QUERY)])
def test_a_stderr_that_takes_nothing_leaves_the_exit_code_the_outcomes(tmp_path, goal, code):
    """``2>/dev/full``: the summary line's OSError made every batch exit 1, a written plan and
    an impossible query alike."""
    with open("/dev/full", "w") as full:
        p = bgtui("--batch", PAPER, "--start", "0", "--goal", goal, *FAST, "--out",
                  tmp_path / "p.json", capture_output=False, stdout=subprocess.PIPE, stderr=full)
    assert p.returncode == code
    assert (tmp_path / "p.json").exists() == (code == Exit.OK)
    if code == Exit.OK:
        assert json.loads(p.stdout)["out"] == str(tmp_path / "p.json")


def test_a_repeated_query_keeps_both_exports(tmp_path, capsys):
    scen = tmp_path / "twice.scen"
    scen.write_text("version 1\n" + "0\tm\t16\t16\t0\t15\t15\t15\t1\n" * 2)
    code, out, _ = run(capsys, "--batch", PAPER, "--scen", scen, *FAST, "--out",
                       tmp_path / "o", "--quiet")
    assert code == Exit.OK
    from bgtui.batch.suite import suite_seed

    outs = [json.loads(line)["out"] for line in out.splitlines()]
    seeds = [suite_seed(0, 0, 0, 15, repeat) for repeat in (1, 2)]
    assert seeds[0] != seeds[1]  # a repeat is another sample, not the same run again
    assert [Path(o).name for o in outs] == [f"paper_fig2_0-15_s{s}.json" for s in seeds]
    for o in outs:
        assert json.loads(Path(o).read_text())["format"] == "bgtui.path/1"


def test_a_trailing_slash_means_a_folder(tmp_path, capsys):
    code, out, _ = run(capsys, "--batch", PAPER, *QUERY, *FAST, "--out",
                       f"{tmp_path / 'newdir'}/", "--quiet")
    assert code == Exit.OK
    assert (tmp_path / "newdir").is_dir()
    assert json.loads(out)["out"] == str(tmp_path / "newdir" / "paper_fig2_0-15_s0.json")
    assert [p.name for p in (tmp_path / "newdir").iterdir()] == ["paper_fig2_0-15_s0.json"]


def test_an_unwritable_svg_is_found_before_planning_and_nothing_is_written(tmp_path, capsys):
    t0 = time.perf_counter()
    code, out, err = run(capsys, "--batch", PAPER, *QUERY, "--algorithm", "paper",
                         "--generations", "100000", "--out", tmp_path / "p.json",
                         "--svg", tmp_path / "missing" / "p.svg")
    assert code == Exit.OUTPUT and out == ""
    assert one_line(err) == (f"bgtui: error: {tmp_path / 'missing' / 'p.svg'}: cannot write "
                             f"--svg: no such folder {tmp_path / 'missing'}")
    assert list(tmp_path.iterdir()) == []
    assert time.perf_counter() - t0 < 5  # 100000 generations would take minutes


def test_a_map_name_with_path_separators_stays_in_the_output_folder(tmp_path, capsys):
    from bgtui.io.maps import load_document, save_document
    import dataclasses

    doc = load_document(PAPER)
    evil = dataclasses.replace(doc, grid=doc.grid.with_name("../../escaped"))
    save_document(evil, tmp_path / "evil.json")
    code, out, _ = run(capsys, "--batch", tmp_path / "evil.json", *QUERY, *FAST, "--runs", "2",
                       "--out", tmp_path / "o", "--quiet")
    assert code == Exit.OK
    assert sorted(p.name for p in (tmp_path / "o").iterdir()) == [
        "_.._escaped_0-15_s0.json", "_.._escaped_0-15_s1.json"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["evil.json", "o"]


def long_run(tmp_path: Path) -> subprocess.Popen:
    """A batch that plans for minutes, started as its own process."""
    return subprocess.Popen(
        [sys.executable, "-m", "bgtui", "--batch", PAPER, *QUERY, "--algorithm", "paper",
         "--generations", "1000000", "--population", "200", "--runs", "3", "--quiet",
         "--out", str(tmp_path / "runs")],  # (--quiet: no progress line after 5 s, loaded)
        stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


@pytest.mark.parametrize("signum, code", [(signal.SIGTERM, Exit.TERMINATED),
                                          (signal.SIGHUP, Exit.HANGUP),
                                          (signal.SIGINT, Exit.INTERRUPTED)])
def test_sigterm_and_sighup_end_a_run_like_ctrl_c(tmp_path, signum, code):
    p = long_run(tmp_path)
    deadline = time.monotonic() + TIMEOUT
    while not (tmp_path / "runs").exists() and time.monotonic() < deadline:
        time.sleep(0.05)  # the folder is made once every check has passed: planning has begun
    time.sleep(0.3)
    p.send_signal(signum)
    out, err = p.communicate(timeout=TIMEOUT)
    assert p.returncode == code == 128 + signum
    name = signal.Signals(signum).name
    expected = "bgtui: interrupted" if signum == signal.SIGINT else f"bgtui: interrupted by {name}"
    assert one_line(err) == expected and out == ""
    assert list((tmp_path / "runs").iterdir()) == []


@pytest.mark.parametrize("signum, code", [(signal.SIGHUP, Exit.HANGUP),
                                          (signal.SIGTERM, Exit.TERMINATED),
                                          (signal.SIGINT, Exit.INTERRUPTED)])
def test_a_signal_to_the_whole_group_of_a_pooled_batch_is_one_line(tmp_path, signum, code):
    """A closing terminal hangs up on every process of its group: the batch, its workers,
    the forkserver and multiprocessing's resource tracker. Only the batch answers; it stops
    the rest and says one line (a hung-up resource tracker printed a traceback per queue)."""
    p = subprocess.Popen(
        [sys.executable, "-m", "bgtui", "--batch", PAPER, *QUERY, "--algorithm", "paper",
         "--generations", "1000000", "--population", "200", "--runs", "4", "--workers", "2",
         "--quiet", "--out", str(tmp_path / "runs")],  # (no progress line after 5 s, loaded)
        stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        start_new_session=True)
    deadline = time.monotonic() + TIMEOUT
    while not (tmp_path / "runs").exists() and time.monotonic() < deadline:
        time.sleep(0.05)
    time.sleep(1.5)                                 # the pool is up and its workers planning
    os.killpg(p.pid, signum)
    out, err = p.communicate(timeout=TIMEOUT)
    assert p.returncode == code
    name = signal.Signals(signum).name
    expected = "bgtui: interrupted" if signum == signal.SIGINT else f"bgtui: interrupted by {name}"
    assert err == expected + "\n" and out == ""


def test_a_signal_during_the_export_write_removes_the_temp_file(tmp_path, capsys, monkeypatch):
    from bgtui.io import atomic

    real_fsync = os.fsync

    def fsync_then_sigterm(fd):
        real_fsync(fd)
        if os.path.basename(os.readlink(f"/proc/self/fd/{fd}")).endswith(".tmp"):
            os.kill(os.getpid(), signal.SIGTERM)  # arrives while the temp file exists

    monkeypatch.setattr(atomic.os, "fsync", fsync_then_sigterm)
    code, out, err = run(capsys, "--batch", PAPER, *QUERY, *FAST, "--out",
                         tmp_path / "p.json")
    assert code == Exit.TERMINATED
    assert err.strip().splitlines()[-1] == "bgtui: interrupted by SIGTERM" and out == ""
    assert list(tmp_path.iterdir()) == []
    assert signal.getsignal(signal.SIGTERM) == signal.SIG_DFL  # handlers are put back


# -- hangs and unbounded work -----------------------------------------------------------------
@pytest.mark.parametrize("make, what", [
    (lambda d: os.mkfifo(d / "m.map") or d / "m.map", "it is a FIFO (named pipe)"),
    (lambda d: (d / "m.map").symlink_to("/dev/zero") or d / "m.map",
     "it is a character device"),
    (lambda d: Path("/dev/zero"), "it is a character device"),
    # (with --start and --goal: a folder of maps goes with its .scen files, which it says)
    (lambda d: (d / "m.map").mkdir() or d / "m.map", "is a folder; a folder of maps is planned "
                                                     "from its .scen files"),
])
def test_a_map_that_is_not_a_regular_file_is_refused_without_hanging(tmp_path, make, what):
    path = make(tmp_path)
    p = bgtui("--batch", path, *QUERY, *FAST, "--out", tmp_path / "p.json", timeout=20)
    assert p.returncode == Exit.INPUT
    assert one_line(p.stderr).startswith(f"bgtui: error: {path}: " + (
        what if what.startswith("is a folder") else f"cannot read: {what}"))


def test_a_fifo_scenario_is_refused_without_hanging(tmp_path):
    os.mkfifo(tmp_path / "q.scen")
    p = bgtui("--batch", PAPER, "--scen", tmp_path / "q.scen", *FAST, "--out", tmp_path / "o",
              timeout=20)
    assert p.returncode == Exit.INPUT and "it is a FIFO" in one_line(p.stderr)


def test_a_map_over_the_size_limit_is_refused_by_its_size(tmp_path, capsys):
    big = tmp_path / "big.map"
    with open(big, "wb") as f:
        f.truncate(64 * 1024 * 1024 + 1)
    code, _, err = run(capsys, "--batch", big, *QUERY, "--out", tmp_path / "p.json")
    assert code == Exit.INPUT
    assert one_line(err).endswith("the file has 67,108,865 bytes, over the 64 MiB limit for "
                                  "input files")


def test_settings_that_need_absurd_memory_are_refused_up_front(capsys, tmp_path, monkeypatch):
    monkeypatch.setattr("bgtui.core.model.config.physical_memory", lambda: 16 * 2**30)
    code, out, err = run(capsys, "--batch", PAPER, *QUERY, "--algorithm", "paper",
                         "--population", "100000", "--samples", "10000",
                         "--out", tmp_path / "p.json")
    assert code == Exit.USAGE and out == ""
    line = one_line(err)
    assert line.startswith("bgtui: error: these settings need about 37 GiB of memory")
    assert "more than this machine's 16 GiB" in line
    assert line.endswith("lower --population or --samples")
    code, _, err = run(capsys, "--batch", PAPER, *QUERY, "--runs", "100000000",
                       "--out", tmp_path / "r")
    assert code == Exit.USAGE
    assert one_line(err) == ("bgtui: error: --runs must be an integer in 1..100000 (each run "
                             "writes its own export), got 100000000")
    assert list(tmp_path.iterdir()) == []


# -- tracebacks and wrong answers -------------------------------------------------------------
def test_a_closed_stdout_stops_quietly_with_every_export_complete(tmp_path):
    p = subprocess.Popen([sys.executable, "-m", "bgtui", "--batch", PAPER, *QUERY, *FAST,
                          "--runs", "4", "--out", str(tmp_path / "runs"), "--quiet"],
                         stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE)
    p.stdout.close()  # the reader goes away before the first line, as `| head -0` would
    _, err = p.communicate(timeout=TIMEOUT)  # (it hung once, on CI: see test_workers.py)
    assert p.returncode == Exit.BROKEN_PIPE
    assert err == b""
    exports = sorted((tmp_path / "runs").iterdir())
    assert 1 <= len(exports) < 4 and leftovers(tmp_path) == []
    for e in exports:
        assert json.loads(e.read_text())["format"] == "bgtui.path/1"


def test_a_full_stdout_is_an_output_error(tmp_path):
    with open("/dev/full", "w") as full:
        p = bgtui("--batch", PAPER, *QUERY, *FAST, "--out", tmp_path / "p.json", "--quiet",
                  stdout=full, stderr=subprocess.PIPE, capture_output=False)
    assert p.returncode == Exit.OUTPUT
    assert one_line(p.stderr) == ("bgtui: error: stdout: cannot write the JSON lines: No space "
                                  "left on device")


@pytest.mark.parametrize("how", ["at exec (>&-)", "after start"])
def test_a_closed_stdout_is_found_before_planning(tmp_path, how):
    argv = ["--batch", PAPER, *QUERY, *FAST, "--out", str(tmp_path / "p.json")]
    if how == "after start":
        p = subprocess.run([sys.executable, "-c", "import os, sys; os.close(1); "
                            "from bgtui.cli import main; sys.exit(main(sys.argv[1:]))", *argv],
                           stdin=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                           timeout=TIMEOUT)
    else:
        p = subprocess.run([sys.executable, "-m", "bgtui", *argv], preexec_fn=lambda: os.close(1),
                           stdin=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                           timeout=TIMEOUT)
    assert p.returncode == Exit.OUTPUT
    assert one_line(p.stderr) == ("bgtui: error: stdout is closed; --batch writes a JSON line "
                                  "there for each plan")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("cell, code, words", [
    ("a,b", Exit.USAGE, "--start must be a cell number, col,row (at most 18 ASCII digits "
                        "each) or @x,y, got 'a,b'"),
    ("1,", Exit.USAGE, "--start must be a cell number, col,row (at most 18 ASCII digits each) "
                       "or @x,y, got '1,'"),
    ("9" * 19, Exit.USAGE, "at most 18 ASCII digits each"),
    ("@inf,5", Exit.USAGE, "--start @x,y must be two finite numbers, got '@inf,5'"),
    ("@1e309,5", Exit.USAGE, "--start @x,y must be two finite numbers, got '@1e309,5'"),
    ("1_0", Exit.USAGE, "got '1_0'"),
    ("\u0663", Exit.USAGE, "got '\u0663'"),
    ("1,2,3", Exit.USAGE, "got '1,2,3'"),
    ("300", Exit.QUERY, "--start '300': cell 300 is outside the 16x16 map"),
    ("16,0", Exit.QUERY, "--start '16,0' is outside the 16x16 map"),
])
def test_a_malformed_cell_is_a_bad_argument_and_a_missing_one_an_impossible_query(
        tmp_path, capsys, cell, code, words):
    got, out, err = run(capsys, "--batch", PAPER, "--start", cell, "--goal", "15", *FAST,
                        "--out", tmp_path / "p.json")
    assert got == code and out == "" and words in one_line(err)


@pytest.mark.parametrize("start, goal, error", [
    ("7", "15", "start cell 7 (7,0) is occupied"),
    ("0", "0", "start and goal are the same cell"),
])
def test_a_single_impossible_query_is_its_runs_result_as_in_a_suite(
        tmp_path, capsys, start, goal, error):
    """An occupied start printed its error with nothing on stdout, where a robot too wide
    (found by the engine) and every impossible query of a suite have an "impossible" line:
    a script reading the lines had a record for some impossible queries and not others. Each
    run has its line now, the batch exits 4, and the folder made for them is left empty no
    more. --strict refuses the query before anything, as it refuses a suite."""
    code, out, err = run(capsys, "--batch", PAPER, "--start", start, "--goal", goal, *FAST,
                         "--runs", "2", "--out", tmp_path / "runs" / "deep/")
    assert code == Exit.QUERY
    records = [json.loads(line) for line in out.splitlines()]
    assert [(r["type"], r["seed"], r["error"]) for r in records] == [
        ("impossible", 0, error), ("impossible", 1, error)]
    assert records[0]["start"] == int(start) and records[0]["goal"] == int(goal)
    assert one_line(err) == f"bgtui: 2 of 2 runs were impossible queries; first {start} -> " \
                            f"{goal}: {error}"
    assert list(tmp_path.iterdir()) == []
    code, out, err = run(capsys, "--batch", PAPER, "--start", start, "--goal", goal, *FAST,
                         "--strict", "--out", tmp_path / "p.json")
    assert code == Exit.QUERY and out == "" and one_line(err) == f"bgtui: error: {error}"
    assert list(tmp_path.iterdir()) == []


def test_an_impossible_run_names_the_files_an_earlier_batch_left_at_its_names(tmp_path, capsys):
    """A batch planned 0 -> 15; the map was edited (the goal walled in) and the same batch run
    again: the query is impossible now, and its old export and pictures stayed in the folder
    with no word, as if this batch had made them (a black-box review). They are still left
    as they were, byte for byte, but the run's line lists them and a warning names them."""
    m = copy_map(tmp_path)
    out_dir = tmp_path / "out"
    argv = ["--batch", m, *QUERY, *FAST, "--out", f"{out_dir}/", "--svg", f"{out_dir}/"]
    code, _, _ = run(capsys, *argv)
    assert code == Exit.OK
    before = {p.name: p.read_bytes() for p in out_dir.iterdir()}
    assert len(before) == 4
    lines = m.read_text().split("\n")
    row = lines.index("map") + 16          # row 0 is the last line; the goal is cell (15, 0)
    lines[row] = lines[row][:15] + "@"
    m.write_text("\n".join(lines))
    code, out, err = run(capsys, *argv)
    assert code == Exit.QUERY
    (record,) = [json.loads(line) for line in out.splitlines()]
    assert record["type"] == "impossible" and record["error"].startswith("goal cell 15")
    assert sorted(Path(p).name for p in record["stale"]) == sorted(before)
    assert {p.name: p.read_bytes() for p in out_dir.iterdir()} == before
    assert err.splitlines()[0] == (
        f"bgtui: warning: 4 files at the names of impossible runs were not written by this "
        f"batch (left as they were); first {record['stale'][0]}")
    code, out, err = run(capsys, "--batch", m, *QUERY, *FAST, "--out", tmp_path / "new.json")
    assert code == Exit.QUERY and "stale" not in json.loads(out) and "warning" not in err
    # a device takes any run's output: it is nobody's stale file (a review)
    code, out, err = run(capsys, "--batch", m, *QUERY, *FAST, "--out", "/dev/null",
                         "--svg", "/dev/null")
    assert code == Exit.QUERY and "stale" not in json.loads(out) and "warning" not in err


def test_a_read_only_export_is_refused_before_planning(tmp_path, capsys):
    """--out onto a file nobody may write (chmod a-w) replaced it: the atomic rename needs only
    the folder's permission. It is an output error before any plan, the file as it was."""
    out = tmp_path / "kept.json"
    out.write_text("the user's")
    out.chmod(0o444)
    code, stdout, err = run(capsys, "--batch", PAPER, *QUERY, *FAST, "--out", out)
    assert code == Exit.OUTPUT and stdout == "" and out.read_text() == "the user's"
    assert one_line(err) == (f"bgtui: error: {out}: cannot write --out: it is read-only (mode "
                             f"0444); bgtui does not replace a file that may not be written")
    # a finished export made read-only to keep it: --resume only reads it (a review found
    # --resume refusing it, exit 5), and a run still to plan there is refused when written
    done = tmp_path / "done.json"
    assert run(capsys, "--batch", PAPER, *QUERY, *FAST, "--out", done)[0] == Exit.OK
    done.chmod(0o444)
    kept = done.read_bytes()
    code, stdout, _ = run(capsys, "--batch", PAPER, *QUERY, *FAST, "--out", done, "--resume")
    assert code == Exit.OK and json.loads(stdout)["type"] == "run" and done.read_bytes() == kept
    code, _, err = run(capsys, "--batch", PAPER, *QUERY, *FAST, "--out", out, "--resume")
    assert code == Exit.OUTPUT and out.read_text() == "the user's"
    assert "it is read-only (mode 0444); refusing to replace it" in one_line(err)


def test_out_dash_is_refused_not_a_file_named_dash(tmp_path, capsys, monkeypatch):
    """--out - wrote a file named '-' (a review); most tools read '-' as stdout, which here
    carries the JSON lines. It is refused, and ./- still names such a file."""
    monkeypatch.chdir(tmp_path)
    code, out, err = run(capsys, "--batch", PAPER, *QUERY, *FAST, "--out", "-")
    assert code == Exit.USAGE and out == "" and list(tmp_path.iterdir()) == []
    assert one_line(err).startswith("bgtui: error: --out -: stdout carries the JSON lines")
    code, out, err = run(capsys, "--batch", PAPER, *QUERY, *FAST, "--out", "./-")
    doc = json.loads((tmp_path / "-").read_text())
    assert code == Exit.OK and (doc["start"]["cell"], doc["goal"]["cell"]) == (0, 15)


def test_seed_states_its_real_range(tmp_path, capsys):
    for seed in ("-1", "9223372036854775808"):
        code, _, err = run(capsys, "--batch", PAPER, *QUERY, "--seed", seed,
                           "--out", tmp_path / "p.json")
        assert code == Exit.USAGE
        assert one_line(err) == (f"bgtui: error: --seed must be an integer in "
                                 f"0..9223372036854775807, got {seed}")
    code, _, err = run(capsys, "--batch", PAPER, *QUERY, "--seed", "9223372036854775807",
                       "--runs", "2", "--out", tmp_path / "r")
    assert code == Exit.USAGE and "needs seeds up to 9223372036854775808" in one_line(err)


def test_strict_quiet_still_says_why(tmp_path, capsys):
    # (a limit of 1e-4 on the paper map: a turning radius of 44 map diagonals, which the
    # paper's curve round the walls cannot keep, and a collision-free one at this seed)
    code, out, err = run(capsys, "--batch", PAPER, "--start", "0", "--goal", "15", *FAST,
                         "--max-curvature", "0.0001", "--strict", "--quiet",
                         "--out", tmp_path / "p.json")
    assert code == Exit.INFEASIBLE and json.loads(out)["feasible"] is False
    assert re.fullmatch(r"bgtui: --strict: 1 of 1 plans not certified feasible; first "
                        r"0 -> 15 seed 0: max \|curvature\| [0-9.]+ is over the limit 0.0001 "
                        r"\(--max-curvature\)", one_line(err))


def test_strict_names_the_limit_a_clearance_implies():
    """With a clearance and --max-curvature none the limit is 1 / clearance (the radius of the
    shortest path's arcs), which the settings alone do not give: saying why the plan failed
    was an internal error (formatting None), exit 1, after the export was written. The
    reason takes the limit the export says the verdict applied."""
    from bgtui.batch.report import failure_reason
    doc = {"collision_free": True, "curvature_ok": False, "max_curvature": 0.3,
           "curvature_limit": 0.24226,
           "curvature_limit_source": "1 / clearance: the radius of the shortest path's arcs"}
    assert failure_reason(doc) == ("max |curvature| 0.3000 is over the limit 0.24226 (1 / "
                                   "clearance: the radius of the shortest path's arcs)")


def test_with_a_heading_none_is_no_limit_at_all(tmp_path, capsys):
    """The query that failed against 1 / clearance (0.24226) when --max-curvature none still
    capped it: arriving along a heading may need a tighter turn, so with one, none is no limit
    and the plan is certified (exit 0 under --strict)."""
    code, out, err = run(capsys, "--batch", path_of("cluttered64.map"),
                         "--start", "37,62", "--goal", "22,36", "--seed", "345",
                         "--clearance", "4.1278", "--max-curvature", "none",
                         "--goal-heading", "-107", "--workers", "1", "--strict", "--quiet",
                         "--out", tmp_path / "p.json")
    doc = json.loads((tmp_path / "p.json").read_text())
    assert code == Exit.OK and json.loads(out)["feasible"] is True
    assert doc["curvature_limit"] is None and doc["curvature_limit_source"] == "none"


def test_a_curvature_failure_never_reads_clear(tmp_path, capsys):
    code, _, err = run(capsys, "--batch", PAPER, "--start", "0", "--goal", "15", *FAST,
                       "--max-curvature", "0.0001", "--out", tmp_path / "p.json")
    assert code == Exit.OK
    line = one_line(err)
    assert re.search(r"NOT feasible \(max \|curvature\| [0-9.]+ is over the limit 0.0001 "
                     r"\(--max-curvature\)\);", line)
    assert "clear" not in line


def test_summary_prints_labels_and_file_names_literally(tmp_path, capsys):
    folder = tmp_path / "[red]x"
    folder.mkdir()
    code, _, err = run(capsys, "--batch", PAPER, *QUERY, *FAST, "--out", folder / "[b]p.json")
    assert code == Exit.OK
    line = one_line(err)
    assert line.startswith("0 -> 15 [paper, seed 0]: feasible (clear); length ")
    assert line.endswith(f"-> {folder / '[b]p.json'}")


def test_a_movingai_header_that_counts_too_few_rows_is_a_warning(tmp_path, capsys):
    short = tmp_path / "short.map"
    short.write_text("type octile\nheight 2\nwidth 3\nmap\n...\n...\n.@.\n")
    code, out, err = run(capsys, "--batch", short, "--start", "0", "--goal", "2", *FAST,
                         "--out", tmp_path / "p.json", "--quiet")
    assert code == Exit.OK and json.loads(out)["goal"] == 2
    assert one_line(err) == (f"bgtui: warning: {short}: line 7: the header says height 2, but "
                             f"a map row follows; only the first 2 rows are used")


def test_a_folder_as_a_ros_image_is_not_not_found(tmp_path, capsys):
    (tmp_path / "img.pgm").mkdir()
    (tmp_path / "m.yaml").write_text("image: img.pgm\nresolution: 1\norigin: [0, 0, 0]\n")
    code, _, err = run(capsys, "--batch", tmp_path / "m.yaml", *QUERY,
                       "--out", tmp_path / "p.json")
    assert code == Exit.INPUT
    assert one_line(err) == (f"bgtui: error: {tmp_path / 'm.yaml'}: its image "
                             f"{tmp_path / 'img.pgm'}: cannot read: it is a directory")


def test_an_internal_error_is_one_line_with_the_traceback_on_request(tmp_path, capsys,
                                                                     monkeypatch):
    from bgtui.core import engine

    def broken(*args, **kwargs):
        raise ZeroDivisionError("a bug")

    monkeypatch.setattr(engine.Planner, "run_to_end", broken)
    code, _, err = run(capsys, "--batch", PAPER, *QUERY, "--out", tmp_path / "p.json")
    assert code == Exit.FAILURE
    assert one_line(err) == ("bgtui: internal error: ZeroDivisionError: a bug (please report "
                             "it; BGTUI_DEBUG=1 shows the traceback)")
    monkeypatch.setenv("BGTUI_DEBUG", "1")
    with pytest.raises(ZeroDivisionError):
        main(["--batch", PAPER, *QUERY, "--out", str(tmp_path / "p.json")])


def test_the_command_ends_an_interrupted_run_at_once(tmp_path, capsys, monkeypatch):
    """The bgtui command (exit_fast) ends the process as soon as the interrupt's line is out:
    Python freeing what a run built (a big map's search) took 2.4-14 s after Ctrl+C. In-process
    callers (these tests) get the code back instead."""
    from bgtui import batch, cli, launch

    def interrupted(args):
        raise KeyboardInterrupt

    ended = []

    def os_exit(code):
        ended.append(code)
        raise SystemExit(code)          # (the test process must go on)

    monkeypatch.setattr(batch, "run", interrupted)
    monkeypatch.setattr(cli.os, "_exit", os_exit)
    monkeypatch.setattr(sys, "argv", ["bgtui", "--batch", str(PAPER), *QUERY, "--out",
                                      str(tmp_path / "p.json")])
    with pytest.raises(SystemExit):
        launch.main()
    assert ended == [Exit.INTERRUPTED] and one_line(capsys.readouterr().err) == \
        "bgtui: interrupted"
    assert main(["--batch", str(PAPER), *QUERY, "--out", str(tmp_path / "p.json")]) == \
        Exit.INTERRUPTED and ended == [Exit.INTERRUPTED]


def test_a_ctrl_c_an_import_swallowed_is_raised_once_bgtui_takes_over(tmp_path, capsys,
                                                                       monkeypatch):
    """A Ctrl+C while bgtui loads can be swallowed by the import it interrupts (numpy makes
    an ImportError of it, which an optional import catches): the run then went to its end
    and exited 0 (1 of 12 signals in cancel_latency.py). The bgtui command's first handler
    notes it, and the CLI raises it once it takes Ctrl+C over."""
    from bgtui import signals

    before = signal.getsignal(signal.SIGINT)
    signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        signals.note_early_sigint()
        try:
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.05)
        except KeyboardInterrupt:
            pass                                  # what the import made of it
        assert signal.getsignal(signal.SIGINT) is not signal.default_int_handler
        code, _, err = run(capsys, "--batch", PAPER, *QUERY, "--out", tmp_path / "p.json")
        assert code == Exit.INTERRUPTED and one_line(err) == "bgtui: interrupted"
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
        assert not (tmp_path / "p.json").exists()
        code, _, _ = run(capsys, "--batch", PAPER, *QUERY, "--out", tmp_path / "p.json")
        assert code == Exit.OK                    # it was raised once
    finally:
        signal.signal(signal.SIGINT, before)


@pytest.mark.parametrize("made_of", ["cause", "context"])
def test_a_ctrl_c_that_a_loading_module_turned_into_an_error_is_an_interrupt(
        tmp_path, capsys, monkeypatch, made_of):
    """Ctrl+C while bgtui loads surfaced as what the import made of it -- a RuntimeError
    from a class being built ('Error calling __set_name__'), numpy's ImportError -- and the
    batch said 'internal error' and exited 1 (a review: 2 in 200 early signals). It is an
    interrupt: one line, exit 130."""
    from bgtui import batch

    def loading(args):
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt as exc:
            if made_of == "cause":
                raise ImportError("Importing the numpy C-extensions failed") from exc
            raise RuntimeError("Error calling __set_name__ on 'Field' instance")

    monkeypatch.setattr(batch, "run", loading)
    code, _, err = run(capsys, "--batch", PAPER, *QUERY, "--out", tmp_path / "p.json")
    assert code == Exit.INTERRUPTED == 130 and one_line(err) == "bgtui: interrupted"


def test_the_ros_image_is_an_input_too(tmp_path, capsys):
    from bgtui.io.maps import load_document
    from bgtui.io.ros import write_ros

    write_ros(load_document(PAPER).grid, tmp_path / "m.yaml")
    before = (tmp_path / "m.pgm").read_bytes()
    code, _, err = run(capsys, "--batch", tmp_path / "m.yaml", *QUERY, *FAST,
                       "--out", tmp_path / "m.pgm")
    assert code == Exit.OUTPUT
    assert one_line(err) == (f"bgtui: error: {tmp_path / 'm.pgm'}: --out would overwrite the "
                             f"map's image ({tmp_path / 'm.pgm'}); choose another output name")
    assert (tmp_path / "m.pgm").read_bytes() == before


def test_a_movingai_batch_imports_neither_pyyaml_nor_pillow(tmp_path):
    code = ("import sys; from bgtui.cli import main; rc = main(sys.argv[1:]);"
            "print(sorted(m for m in ('yaml', 'PIL') if m in sys.modules), file=sys.stderr);"
            "raise SystemExit(rc)")
    p = subprocess.run([sys.executable, "-c", code, "--batch", PAPER, *QUERY, *FAST, "--quiet",
                        "--out", str(tmp_path / "p.json")], capture_output=True, text=True,
                       timeout=TIMEOUT)
    assert p.returncode == 0 and p.stderr.strip() == "[]"


def test_an_empty_svg_name_is_a_usage_error(tmp_path, capsys):
    code, out, err = run(capsys, "--batch", PAPER, "--start", "0", "--goal", "15", *FAST,
                         "--out", tmp_path / "p.json", "--svg", "")
    assert code == Exit.USAGE and out == ""
    assert err == "bgtui: error: --svg needs a file name (or FOLDER/), got an empty one\n"
    assert list(tmp_path.iterdir()) == []


def test_a_signal_between_a_runs_pictures_and_its_export_leaves_neither(tmp_path, capsys,
                                                                         monkeypatch):
    """The SVGs are put in place before the export (an export there says its run is
    complete): a SIGTERM between them left the pictures of a run with no export and no line.
    They are removed now. (The interrupt is raised where the export would be renamed into
    place, after the pictures were.)"""
    from bgtui.io import atomic

    real = os.replace

    def interrupted(src, dst):
        if str(dst).endswith(".json"):
            raise KeyboardInterrupt
        return real(src, dst)

    monkeypatch.setattr(atomic.os, "replace", interrupted)
    code, out, err = run(capsys, "--batch", PAPER, *QUERY, *FAST, "--out", tmp_path / "p.json",
                         "--svg", tmp_path / "p.svg")
    assert code == Exit.INTERRUPTED and out == ""
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def test_a_batch_that_fails_before_writing_takes_away_the_folders_it_made(tmp_path, capsys):
    """--dask's address is tried once the output folders are made: a bad one left an empty
    new/a/b/ behind its error. A folder the user had stays."""
    (tmp_path / "new").mkdir()
    out = tmp_path / "new" / "a" / "b"
    scen = tmp_path / "s.scen"
    scen.write_text("version 1\n" + "".join(
        f"0\t{PAPER}\t16\t16\t{a}\t0\t{b}\t0\t1\n" for a, b in ((0, 15), (1, 14))))
    code, out_, err = run(capsys, "--batch", "--scen", scen, *FAST, "--out", f"{out}/",
                          "--dask", "garbage:::", "--quiet")
    assert code == Exit.USAGE and out_ == "" and err.startswith("bgtui: error: --dask")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["new", "s.scen"]
    assert list((tmp_path / "new").iterdir()) == []


def test_a_signal_as_a_picture_is_made_durable_still_takes_it_away(tmp_path, capsys,
                                                                    monkeypatch):
    """A picture in place is reported to the writer before its folder is synced: an interrupt
    in that sync left an SVG with no export."""
    from bgtui.io import atomic

    def interrupted(folder):
        raise KeyboardInterrupt

    monkeypatch.setattr(atomic, "_fsync_directory", interrupted)
    code, out, _ = run(capsys, "--batch", PAPER, *QUERY, *FAST, "--out", tmp_path / "p.json",
                       "--svg", tmp_path / "p.svg")
    assert code == Exit.INTERRUPTED and out == ""
    assert list(tmp_path.iterdir()) == []


def test_an_impossible_querys_scenario_is_named_as_it_is(tmp_path, capsys):
    scen = tmp_path / "q\x1b[31mRED.scen"
    scen.write_text(f"version 1\n0\t{PAPER}\t16\t16\t0\t0\t15\t0\t1\n")
    code, _, err = run(capsys, "--batch", "--scen", scen, *FAST, "--clearance", "6", "--out",
                       tmp_path / "o.json")
    assert code == Exit.QUERY and "\x1b" not in err and "q\\x1b[31mRED.scen" in err


def test_an_export_that_cannot_be_written_leaves_the_pictures_as_they_were(tmp_path, capsys,
                                                                            monkeypatch):
    """A run's SVGs and export are written all or nothing: a full disk at the export left
    the run's new SVGs (over the last run's) and no export."""
    from bgtui.io import atomic

    svg = tmp_path / "p.svg"
    for name in ("p.svg", "p.convergence.svg", "p.curvature.svg"):
        (tmp_path / name).write_text("the last run's")
    real = os.fsync

    def full(fd):                    # the disk fills up as the export is staged
        if Path(os.readlink(f"/proc/self/fd/{fd}")).name.startswith(".p.json."):
            raise OSError(errno.ENOSPC, "No space left on device")
        return real(fd)

    monkeypatch.setattr(atomic.os, "fsync", full)
    code, out, err = run(capsys, "--batch", PAPER, *QUERY, *FAST, "--out", tmp_path / "p.json",
                         "--svg", svg)
    assert code == Exit.OUTPUT and out == ""
    assert err == f"bgtui: error: {tmp_path}/p.json: cannot write the export: No space left on " \
                  f"device\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "p.convergence.svg", "p.curvature.svg", "p.svg"]
    assert all(p.read_text() == "the last run's" for p in tmp_path.iterdir())


@pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")
def test_a_signal_whose_exception_was_lost_is_still_known():
    """A signal's exception raised inside a ``__del__`` (or a garbage-collector callback, as
    Dask's is) is only reported by Python, and the run goes on: a SIGTERM to a Dask batch's
    group then ended in 'internal error' when the killed workers' plans were found lost.
    The signal is remembered, so the batch ends as it would have (and a new run forgets it)."""
    from bgtui.signals import Terminated, like_ctrl_c, raise_if_received, received

    class Swallows:
        def __del__(self):
            os.kill(os.getpid(), signal.SIGTERM)
            for _ in range(1000):          # the handler runs here, between bytecodes
                pass

    with like_ctrl_c(note_sigint=True):
        Swallows()
        gc.collect()
        assert received() == signal.SIGTERM
        with pytest.raises(Terminated):
            raise_if_received()
    with like_ctrl_c(note_sigint=True):
        assert received() is None
        raise_if_received()                  # nothing came: nothing raised
    with like_ctrl_c():                      # only a batch replaces Python's SIGINT handler
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_a_held_block_is_not_cut_by_a_signal_another_thread_takes():
    """A batch reports a run (its JSON line, then the note that it is out) in a held block.
    With a pool's or Dask's threads about, the held block masked the signal in the main thread
    only: the kernel gave a Ctrl+C to another thread, Python ran its handler in the main thread
    all the same, inside the block, and the run was reported twice (2 lines for 1 export, in
    CI). The signal waits for the block's end, whichever thread takes it."""
    import threading
    import time

    from bgtui.signals import held

    stop = threading.Event()
    other = threading.Thread(target=stop.wait)
    other.start()
    done = []
    try:
        with pytest.raises(KeyboardInterrupt):
            with held():
                os.kill(os.getpid(), signal.SIGINT)
                time.sleep(0.2)               # the handler would run here, were it not held
                done.append("the block's end")
    finally:
        stop.set()
        other.join()
    assert done == ["the block's end"]
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_a_ctrl_c_as_a_held_block_ends_leaves_every_handler_as_it_was(monkeypatch):
    """A review: a Ctrl+C just after SIGINT's own handler was put back raised out of the
    block with SIGTERM's still the one that only notes, so every later SIGTERM was noted and
    dropped. SIGINT's is put back last."""
    from bgtui import signals

    real = signal.signal
    ran = []
    before = real(signal.SIGTERM, lambda signum, frame: ran.append(signum))

    class Interrupting:               # signal, but a Ctrl+C comes as SIGINT's handler is back
        def __getattr__(self, name):
            return getattr(signal, name)

        def signal(self, sig, handler):
            old = real(sig, handler)
            if sig == signal.SIGINT and handler is signal.default_int_handler:
                os.kill(os.getpid(), signal.SIGINT)
            return old

    monkeypatch.setattr(signals, "signal", Interrupting())
    try:
        with pytest.raises(KeyboardInterrupt):
            with signals.held():
                pass
        monkeypatch.setattr(signals, "signal", signal)
        os.kill(os.getpid(), signal.SIGTERM)
        assert ran == [signal.SIGTERM]
    finally:
        real(signal.SIGTERM, before)


@pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")
def test_a_batch_whose_signal_was_lost_still_stops(tmp_path, capsys, monkeypatch):
    """A Ctrl+C whose KeyboardInterrupt was raised in a ``__del__`` (Dask's futures have
    one) was only reported, and the batch ran to the end and exited 0. It stops after the
    run it was writing, as the signal asked."""
    from bgtui.batch import writer

    real = writer.Writer._report

    class Swallows:
        def __del__(self):
            os.kill(os.getpid(), signal.SIGINT)
            for _ in range(1000):
                pass

    def report(self, task, doc, resumed):
        real(self, task, doc, resumed)
        Swallows()
        gc.collect()

    monkeypatch.setattr(writer.Writer, "_report", report)
    code, out, err = run(capsys, "--batch", PAPER, *QUERY, *FAST, "--runs", "3",
                         "--workers", "1", "--out", tmp_path / "runs")
    assert code == Exit.INTERRUPTED
    assert len(out.splitlines()) == 1 and len(list((tmp_path / "runs").iterdir())) == 1
    assert err.splitlines()[-1] == "bgtui: interrupted"


def test_a_summary_gives_the_gap_of_its_feasible_plans_only():
    """A curve through a wall is shorter than the bound: with none feasible the summary's
    gap_median was -32 %, and with one feasible of eight it was the infeasible ones' median."""
    from bgtui.batch.report import Figures, run_statistics

    def run(length, feasible):
        return Figures(length, feasible, 5, 0.1, length / 100.0 - 1.0, 100.0)
    mixed = run_statistics([run(90.0, False), run(95.0, False), run(102.0, True),
                            run(104.0, True), run(80.0, False)])
    assert mixed["gap_median"] == pytest.approx(0.03)
    assert mixed["feasible_rate"] == 0.4 and mixed["length_median"] == 95.0
    assert mixed["feasible_length_median"] == 103.0
    assert run_statistics([run(68.0, False), run(70.0, False)])["gap_median"] is None


def test_a_plan_shorter_than_the_shortest_says_it_is_not_clear(tmp_path, capsys):
    """A plan through a wall read "gap -0.72% over ..." on its line, as if it beat the
    shortest path (a review); the app's panel already said why. The line says it too."""
    import io

    from rich.console import Console

    from bgtui.batch.report import PlanLines

    code, _, _ = run(capsys, "--batch", PAPER, *QUERY, "--algorithm", "paper", *FAST,
                     "--out", tmp_path / "p.json")
    doc = json.loads((tmp_path / "p.json").read_text())
    lines = io.StringIO()
    said = PlanLines(Console(file=lines, width=400, highlight=False))
    said.run(doc, "p.json")
    assert doc["gap"] > 0 and "not clear" not in lines.getvalue()
    doc.update(feasible=False, collision_free=False, length=0.9928 * doc["lower_bound"],
               gap=0.9928 - 1.0, certificate="segment 3 enters occupied cell (4, 5)")
    said.run(doc, "p.json")
    last = lines.getvalue().splitlines()[-1]
    assert (f"gap -0.72% over {doc['lower_bound']:.2f} (below the shortest clear path: this "
            f"one is not clear)") in last


@pytest.mark.parametrize("columns", ["0", "1"])
def test_a_console_of_no_width_still_gets_its_lines(tmp_path, capsys, monkeypatch, columns):
    """COLUMNS=0 printed no summary line at all, and COLUMNS=1 an empty suite table (a
    review): a console narrower than a line is taken as 80 columns."""
    monkeypatch.setenv("COLUMNS", columns)
    code, _, err = run(capsys, "--batch", PAPER, *QUERY, "--algorithm", "paper",
                       "--out", tmp_path / "p.json")
    assert code == Exit.OK and "-> 15 [paper, seed 0]: feasible" in err


def test_a_noted_ctrl_c_stops_the_plan_at_its_next_step(monkeypatch):
    """A Ctrl+C whose exception Python's import machinery swallowed (a module lock's
    callback, where exceptions are ignored) is noted, and was raised only after the first
    run was written: a big map's whole plan (a review). The plan stops at its next step."""
    from bgtui import signals
    from bgtui.batch import work
    from bgtui.core.engine import Planner
    from bgtui.core.model.config import PlanConfig
    from bgtui.io.maps import load_map

    steps = []
    real = Planner.run

    def counted(self):
        for p in real(self):
            steps.append(p)
            yield p

    monkeypatch.setattr(Planner, "run", counted)
    monkeypatch.setattr(signals, "_received", signal.SIGINT)
    job = work.Job(0, ((0, 0), (15, 0), None, None, None, None),
                   PlanConfig.for_algorithm("bgtui", seed=0), False)
    with pytest.raises(KeyboardInterrupt):
        work.plan(load_map(str(PAPER)), job)
    assert len(steps) == 1


# -- a map's own query ----------------------------------------------------------------------
def _stored_query_map(tmp_path: Path, name: str, **query) -> Path:
    from bgtui.io.jsonmap import write_json_map
    from bgtui.io.maps import load_document

    target = tmp_path / name
    target.write_text(write_json_map(load_document(PAPER).grid, **query))
    return target


def test_without_start_and_goal_a_json_map_plans_its_stored_query(tmp_path, capsys):
    """A bgtui JSON map that stores a start and a goal (as the app saves them) is planned
    with them, and with their headings unless the options give others; a map that stores
    none, or only one of --start and --goal, is a usage error before any plan."""
    stored = _stored_query_map(tmp_path, "q.json", start=(0, 0), goal=(15, 1),
                               start_heading=90.0)
    short = ["--generations", "2"]
    code, _, err = run(capsys, "--batch", stored, *short, "--out", tmp_path / "a.json",
                       "--quiet")
    assert code == Exit.OK, err
    doc = json.loads((tmp_path / "a.json").read_text())
    assert (doc["start"]["cell"], doc["goal"]["cell"]) == (0, 15 + 16)
    assert doc["start"]["heading"] == pytest.approx(math.pi / 2) and "heading" not in doc["goal"]
    code, _, err = run(capsys, "--batch", stored, *short, "--start-heading", "0",
                       "--goal-heading", "0", "--out", tmp_path / "b.json", "--quiet")
    assert code == Exit.OK, err
    doc = json.loads((tmp_path / "b.json").read_text())
    assert doc["start"]["heading"] == 0.0 and doc["goal"]["heading"] == 0.0
    # options given: the map's query, headings and all, is not used
    code, _, err = run(capsys, "--batch", stored, *FAST, *QUERY, "--out", tmp_path / "c.json",
                       "--quiet")
    doc = json.loads((tmp_path / "c.json").read_text())
    assert code == Exit.OK and (doc["goal"]["cell"], "heading" in doc["start"]) == (15, False)
    bare = _stored_query_map(tmp_path, "bare.json")
    code, _, err = run(capsys, "--batch", bare, *FAST, "--out", tmp_path / "d.json")
    assert code == Exit.USAGE and one_line(err) == (
        f"bgtui: error: --batch needs --start and --goal (or --scen FILE): {bare} stores no "
        f"start and goal")
    code, _, err = run(capsys, "--batch", stored, *FAST, "--start", "0", "--out",
                       tmp_path / "e.json")
    assert code == Exit.USAGE and one_line(err) == (
        "bgtui: error: --batch needs --start and --goal (or --scen FILE)")
    # the paper's GA keeps no heading: the map's own is refused as an option's is
    code, _, err = run(capsys, "--batch", stored, *FAST, "--out", tmp_path / "f.json")
    assert code == Exit.USAGE and one_line(err) == (
        f"bgtui: error: {stored} stores a start heading, which needs --algorithm bgtui: the "
        f"paper's GA cannot leave or arrive along a heading")
    half = _stored_query_map(tmp_path, "half.json", start=(0, 0))
    code, _, err = run(capsys, "--batch", half, *FAST, "--out", tmp_path / "g.json")
    assert code == Exit.USAGE and one_line(err).endswith(f"{half} stores no goal")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.json", "b.json", "bare.json",
                                                          "c.json", "half.json", "q.json"]


def test_a_heading_with_a_folder_of_maps_is_refused(tmp_path, capsys):
    """A folder plans its scenarios' queries, which have no headings: a heading given with
    one was dropped, silently (it is refused with --scen)."""
    (tmp_path / "maps").mkdir()
    code, _, err = run(capsys, "--batch", tmp_path / "maps", "--start-heading", "90",
                       "--out", tmp_path / "o/")
    assert code == Exit.USAGE and one_line(err) == (
        "bgtui: error: --start-heading and --goal-heading go with --start and --goal, not "
        "with --scen or a folder")
    assert not (tmp_path / "o").exists()


def test_an_export_of_a_map_in_metres_says_so(tmp_path, capsys):
    """A ROS map's lengths are metres, but its export held the same fields as a MovingAI
    map's, and the batch line wrote 'length 2.7257' bare (a review). The export's map says
    "units": "m" (map units, as before, say nothing), the line says m and 1/m, and --resume
    plans again an export whose units are not the map's (one of an earlier bgtui, or of the
    same map saved in other units)."""
    from bgtui.io.maps import load_document
    from bgtui.io.ros import write_ros

    grid = load_document(PAPER).grid
    write_ros(grid, tmp_path / "m.yaml")
    query = ("--batch", tmp_path / "m.yaml", *QUERY, *FAST, "--out", tmp_path / "p.json")
    code, _, err = run(capsys, *query)
    doc = json.loads((tmp_path / "p.json").read_text())
    assert code == Exit.OK and doc["map"]["units"] == "m"
    assert re.search(r"length [0-9.]+ m, gap .* over [0-9.]+ m; max \|curvature\| [0-9.]+ 1/m",
                     err)
    code, _, err = run(capsys, "--batch", PAPER, *QUERY, *FAST, "--out", tmp_path / "q.json")
    assert "units" not in json.loads((tmp_path / "q.json").read_text())["map"]
    assert re.search(r"length [0-9.]+, gap .* over [0-9.]+; max \|curvature\| [0-9.]+;", err)
    del doc["map"]["units"]                          # as an earlier bgtui wrote it
    (tmp_path / "p.json").write_text(json.dumps(doc))
    before = (tmp_path / "p.json").read_text()
    assert run(capsys, *query, "--resume", "--quiet")[0] == Exit.OK
    again = (tmp_path / "p.json").read_text()
    assert again != before and json.loads(again)["map"]["units"] == "m"
    assert run(capsys, *query, "--resume", "--quiet")[0] == Exit.OK
    assert (tmp_path / "p.json").read_text() == again


def test_an_impossible_robot_on_a_map_in_metres_names_the_metres(tmp_path, capsys):
    """The refusal of a robot too wide on a ROS map gave its lengths bare, where the rest of
    the batch says m (a review)."""
    from bgtui.io.maps import load_document
    from bgtui.io.ros import write_ros

    write_ros(load_document(PAPER).grid, tmp_path / "m.yaml")       # 10 m cells
    code, out, _ = run(capsys, "--batch", tmp_path / "m.yaml", *QUERY, "--clearance", "6",
                       "--out", tmp_path / "p.json")
    assert code == Exit.QUERY
    assert json.loads(out)["error"] == ("the start (5, 5) is 5 m from the map border; a robot "
                                        "of radius 6 m does not fit there")
    code, out, _ = run(capsys, "--batch", tmp_path / "m.yaml", *QUERY, "--max-curvature",
                       "1e-320", "--out", tmp_path / "p.json")
    assert code == Exit.QUERY and json.loads(out)["error"].startswith(
        "a turning radius of 1/(1e-320 1/m) is more than 1000 times the map's diagonal "
        "(226.3 m)")
    code, out, _ = run(capsys, "--batch", tmp_path / "m.yaml", "--start", "@5,5", "--goal",
                       "@5.000000001,5", "--out", tmp_path / "p.json")
    assert code == Exit.QUERY and json.loads(out)["error"] == (
        "start and goal are 1e-09 m apart, closer than 1e-05 m (a millionth of a cell): the "
        "same point for planning")


def test_a_limit_given_as_a_turning_radius_is_recorded_as_one(tmp_path, capsys):
    """--min-turn-radius R was recorded as '--max-curvature' in the export's
    curvature_limit_source (and in a failure's reason), an option the user never typed."""
    from bgtui.batch.suite import suite_seed

    code, _, _ = run(capsys, "--batch", PAPER, *QUERY, *FAST, "--min-turn-radius", "20",
                     "--out", tmp_path / "r.json", "--quiet")
    doc = json.loads((tmp_path / "r.json").read_text())
    assert code == Exit.OK
    assert (doc["curvature_limit"], doc["curvature_limit_source"]) == (
        0.05, "--min-turn-radius 20")
    run(capsys, "--batch", PAPER, *QUERY, *FAST, "--max-curvature", "0.05",
        "--out", tmp_path / "k.json", "--quiet")
    assert json.loads((tmp_path / "k.json").read_text())["curvature_limit_source"] == (
        "--max-curvature")
    (tmp_path / "m.map").write_bytes(Path(PAPER).read_bytes())
    (tmp_path / "q.scen").write_text("version 1\n0\tm.map\t16\t16\t0\t15\t15\t15\t100\n")
    code, _, _ = run(capsys, "--batch", "--scen", tmp_path / "q.scen", *FAST,
                     "--min-turn-radius", "20", "--out", f"{tmp_path / 'o'}/", "--quiet")
    [export] = (tmp_path / "o").iterdir()
    assert export.name == f"m_0-15_s{suite_seed(0, 0, 0, 15, 1)}.json"
    assert json.loads(export.read_text())["curvature_limit_source"] == "--min-turn-radius 20"
