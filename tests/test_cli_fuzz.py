"""Fuzzing the command line: random arguments and random file contents never give a traceback,
an internal error, a hang, a lost input or a half-written file.

Most examples run in-process through ``main(argv)`` (fast); a handful run as real processes
under a timeout, with the inputs that used to hang (a FIFO, /dev/zero) among the files.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from bgtui.cli import Exit, main

GOOD_MAP = "type octile\nheight 4\nwidth 4\nmap\n....\n.@@.\n....\n....\n"
GOOD_SCEN = "version 1\n0\tm.map\t4\t4\t0\t3\t3\t0\t4.2\n0\tm.map\t4\t4\t0\t3\t3\t0\t4.2\n"
GOOD_JSON = json.dumps({"format": "bgtui.map/1", "width": 3, "height": 2,
                        "rows": ["..@", "..."], "start": [0, 0], "goal": [2, 0]})
GOOD_YAML = "image: m.pgm\nresolution: 0.5\norigin: [1, 2, 0]\nmode: trinary\n"
GOOD_PGM = b"P5 3 2 255\n\xfe\xfe\x00\xfe\xfe\xfe"

# values for every option: (valid and cheap, then malformed, out of range, other scripts' digits)
VALUES = {
    "--start": (["0", "3", "1,0", "0,3", "0,0"],
                ["7", "a,b", "1,", "1_0", "\u0663", "-1", "9" * 20, ""]),
    "--goal": (["15", "12", "3,0", "2", "2,0"], [",", "+3", " 5 ", "x", "5"]),
    "--algorithm": (["paper", "bgtui"], ["Paper", ""]),
    "--seed": (["0", "1", "9223372036854775807"], ["-1", "9223372036854775808", "1e3"]),
    "--runs": (["1", "2"], ["0", "100001", "x"]),
    "--population": (["2", "3"], ["1", "100001", "\u0663"]),
    "--generations": (["1", "2"], ["0", "1000001", "1.5"]),
    "--crossover": (["0.5", "1", "-0"], ["2", "nan"]),
    "--mutation": (["0.1", "0", "1e-400"], ["inf"]),
    "--penalty": (["10", "0", "1e6", "1e308"], ["-1"]),
    "--control-points": (["0", "1", "3"], ["257", "-2"]),
    "--samples": (["2", "5"], ["1", "100001"]),
    "--curve": (["bezier", "polyline"], ["spline"]),
    "--max-curvature": (["0.5", "1e-9"], ["0", "-1", "x"]),
    "--clearance": (["0", "0.1", "3"], ["-1", "nan"]),
    "--workers": (["1", "1", "1", "2"], ["0", "1025", "x"]),
}
FLAGS = ["--strict", "--quiet", "--batch", "--bogus", "--version", "--resume"]
FILES = ["m.map", "m.json", "m.yaml", "q.scen", "m.pgm", "missing.map", "folder.map", "m.txt"]
OUTS = ["p.json", "out/", "runs", "m.map", "q.scen", "m.pgm", "folder.map", "/dev/null",
        "no/such/p.json"]


def mutate(text: str, edits: list[tuple[int, int, str]]) -> str:
    """``text`` with each (position, length, replacement) edit applied in turn."""
    for pos, length, new in edits:
        i = pos % (len(text) + 1)
        text = text[:i] + new + text[i + length:]
    return text


edits = st.lists(st.tuples(st.integers(0, 200), st.integers(0, 3),
                           st.text(alphabet=".@GT\n\t 0123456789-:[],{}#x\u0663", max_size=3)),
                 max_size=4)


@st.composite
def contents(draw):
    """Random files: valid ones, edited valid ones, and noise."""
    files = {}
    for name, good in (("m.map", GOOD_MAP), ("q.scen", GOOD_SCEN), ("m.json", GOOD_JSON),
                       ("m.yaml", GOOD_YAML)):
        kind = draw(st.sampled_from(["good", "good", "good", "edited", "noise"]))
        files[name] = (good if kind == "good" else mutate(good, draw(edits)) if kind == "edited"
                       else draw(st.text(max_size=60))).encode("utf-8", "surrogatepass")
    files["m.pgm"] = draw(st.sampled_from([GOOD_PGM, GOOD_PGM[:9], b"\x89PNG\r\n\x1a\nxx"]))
    files["m.txt"] = draw(st.binary(max_size=20))
    return files


@st.composite
def command_lines(draw):
    """Mostly command lines a user might type (so that plans run and files are written), with
    a bad value here and there; one in four is chaos."""
    chaos = draw(st.integers(0, 3)) == 0
    bad = st.integers(0, 1 if chaos else 7).map(lambda n: n == 0)

    def value(option: str) -> str:
        good, wrong = VALUES[option]
        return draw(st.sampled_from(wrong if draw(bad) else good))

    argv = [] if chaos and draw(st.booleans()) else ["--batch"]
    argv.append(draw(st.sampled_from(FILES if chaos else ["m.map", "m.json", "m.yaml"])))
    if draw(st.integers(0, 3)) == 0:
        argv += ["--scen", draw(st.sampled_from(FILES)) if chaos else "q.scen"]
    else:
        argv += ["--start", value("--start"), "--goal", value("--goal")]
    others = sorted(set(VALUES) - {"--start", "--goal", "--workers"})
    for option in draw(st.lists(st.sampled_from(others), max_size=5, unique=True)):
        argv += [option, value(option)]
    argv += ["--workers", value("--workers")]  # mostly 1: a pool per example would be slow
    argv += ["--out", draw(st.sampled_from(OUTS if chaos or draw(bad) else OUTS[:3]))]
    if draw(st.booleans()):
        argv += ["--svg", draw(st.sampled_from(["p.svg", "pics/", "p.json", "m.map"]))]
    if chaos:
        argv += draw(st.lists(st.sampled_from(FLAGS), max_size=2))
        return draw(st.permutations(argv)) if draw(st.booleans()) else argv
    return argv + draw(st.lists(st.sampled_from(["--strict", "--quiet", "--resume"]),
                                max_size=2))


def lay_out(folder: Path, files: dict[str, bytes]) -> dict[str, bytes]:
    for name, data in files.items():
        (folder / name).write_bytes(data)
    (folder / "folder.map").mkdir()
    return files


def inputs_of(argv: list[str]) -> set[str]:
    """The files a command line reads: every known file not given to --out or --svg."""
    names = {a for i, a in enumerate(argv)
             if a in FILES and (i == 0 or argv[i - 1] not in ("--out", "--svg"))}
    return names | ({"m.pgm"} if "m.yaml" in names else set())


def check_outcome(folder: Path, files: dict[str, bytes], inputs: set[str], code: int, out: str,
                  err: str) -> None:
    assert code in {int(e) for e in Exit} - {Exit.FAILURE}, err  # FAILURE is a bug
    assert "Traceback" not in err and "Exception ignored" not in err
    for line in out.splitlines():
        if not line.startswith("bgtui "):  # --version prints on stdout
            json.loads(line)  # stdout of --batch is data only
    if code not in (Exit.OK, Exit.INFEASIBLE):
        last = err.splitlines()[-1]
        # an impossible query found while planning (say a turning radius over 1000 map
        # diagonals: --max-curvature 1e-9) is the summary's count, with the first one's reason
        assert last.startswith("bgtui: error: ") or (
            code == Exit.QUERY and re.match(r"bgtui: \d+ of \d+ runs were impossible queries; "
                                            r"first ", last)), err
    for name in inputs & set(files):  # no input is ever overwritten
        assert (folder / name).read_bytes() == files[name], name
    assert not list(folder.rglob("*.tmp")), "a temporary file was left behind"


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(command_lines(), contents())
def test_random_command_lines_in_process(argv, files):
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        lay_out(folder, files)
        cwd = os.getcwd()
        os.chdir(folder)
        stdout, stderr = io.StringIO(), io.StringIO()
        try:
            with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
                try:
                    code = main(argv)
                except SystemExit as exc:  # --version exits through argparse
                    code = int(exc.code or 0)
        finally:
            os.chdir(cwd)
        check_outcome(folder, files, inputs_of(argv), code, stdout.getvalue(),
                      stderr.getvalue())


SPECIAL = ["fifo.map", "zero.map", "fifo.scen", "fifo.json"]


@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(command_lines(), contents(), st.sampled_from(SPECIAL), st.sampled_from(["map", "scen",
                                                                               "out"]))
def test_random_command_lines_as_processes_never_hang(argv, files, special, where):
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        lay_out(folder, files)
        os.mkfifo(folder / "fifo.map")
        os.mkfifo(folder / "fifo.scen")
        os.mkfifo(folder / "fifo.json")
        os.symlink("/dev/zero", folder / "zero.map")
        argv = list(argv)
        if where == "map":
            argv[argv.index(next(a for a in argv if a in FILES))] = special
        elif where == "scen":
            argv += ["--scen", special]
        else:
            argv += ["--out", special]
        p = subprocess.run([sys.executable, "-m", "bgtui", *argv], cwd=folder,
                           stdin=subprocess.DEVNULL, capture_output=True, text=True, timeout=60)
        check_outcome(folder, files, inputs_of(argv), p.returncode, p.stdout, p.stderr)
        for name in ("fifo.map", "fifo.scen", "fifo.json"):
            assert (folder / name).is_fifo()
