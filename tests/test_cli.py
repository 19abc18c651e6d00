"""The headless CLI as an API: exit codes, stdout is JSON Lines, errors are one line."""

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

from bgtui.cli import Exit, main
from bgtui.io.bundled import path_of

ROOT = Path(__file__).resolve().parents[1]
PAPER = str(path_of("paper_fig2.map"))
FAST = ["--population", "20", "--generations", "5"]


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_batch_writes_an_export_and_a_json_line(tmp_path, capsys):
    out = tmp_path / "p.json"
    code, stdout, err = run(capsys, "--batch", PAPER, "--start", "0", "--goal", "15",
                            "--algorithm", "paper", "--seed", "1", *FAST, "--out", str(out))
    assert code == Exit.OK
    (line,) = stdout.splitlines()
    rec = json.loads(line)
    doc = json.loads(out.read_text())
    assert rec["type"] == "run" and rec["out"] == str(out)
    assert rec["length"] == doc["length"] and rec["feasible"] == doc["feasible"]
    assert doc["format"] == "bgtui.path/1" and doc["planner"]["algorithm"] == "paper"
    assert doc["start"] == {"cell": 0, "col": 0, "row": 0, "x": 5.0, "y": 5.0}
    assert "0 -> 15" in err


def test_col_row_queries_and_the_default_algorithm(tmp_path, capsys):
    out = tmp_path / "p.json"
    code, stdout, _ = run(capsys, "--batch", PAPER, "--start", "0,15", "--goal", "15,15",
                          "--generations", "2", "--population", "4", "--out", str(out),
                          "--quiet")
    assert code == Exit.OK
    rec = json.loads(stdout)
    assert (rec["start"], rec["goal"], rec["algorithm"]) == (240, 255, "bgtui")
    assert rec["feasible"] is True


def test_stall_generations_is_passed_to_the_planner(tmp_path, capsys):
    """bgtui's GA stops once its best stalls (3 generations, by default: on 0 -> 255 it
    converges before its 8th); --stall-generations 0 runs all 8, and the export says which
    setting it had."""
    runs = {}
    for extra in ([], ["--stall-generations", "0"]):
        out = tmp_path / f"s{len(extra)}.json"
        code, _, _ = run(capsys, "--batch", PAPER, "--start", "0", "--goal", "255", *extra,
                         "--out", str(out), "--quiet")
        assert code == Exit.OK
        doc = json.loads(out.read_text())["planner"]
        runs[len(extra)] = (doc["parameters"]["stall_generations"], doc["generations_run"])
    assert runs[2] == (0, 8)
    assert runs[0][0] == 3 and runs[0][1] < 8


def test_runs_give_one_export_per_seed_and_a_summary(tmp_path, capsys):
    code, stdout, _ = run(capsys, "--batch", PAPER, "--start", "0", "--goal", "15",
                          "--algorithm", "paper", *FAST, "--runs", "3", "--seed", "10",
                          "--out", str(tmp_path / "runs"), "--quiet")
    assert code == Exit.OK
    lines = [json.loads(x) for x in stdout.splitlines()]
    assert [x["type"] for x in lines] == ["run", "run", "run", "summary"]
    assert [x["seed"] for x in lines[:3]] == [10, 11, 12]
    assert len(list((tmp_path / "runs").glob("*.json"))) == 3
    s = lines[3]
    assert s["length_best"] == min(x["length"] for x in lines[:3])


def test_a_negative_value_in_exponent_notation_is_taken(tmp_path, capsys):
    code, stdout, _ = run(capsys, "--batch", PAPER, "--start", "0", "--goal", "15",
                          "--start-heading", "-1e1", *FAST, "--out", str(tmp_path / "h.json"))
    assert code == Exit.OK
    heading = json.loads((tmp_path / "h.json").read_text())["start"]["heading"]   # radians
    assert heading == pytest.approx(-10.0 * 3.141592653589793 / 180.0, rel=1e-12)


def test_scen_file_plans_every_query(tmp_path, capsys):
    scen = tmp_path / "q.scen"
    # y counts from the top: (0, 15) is cell 0, (15, 0) is cell 255
    scen.write_text("version 1\n0\tpaper_fig2.map\t16\t16\t0\t15\t15\t15\t190.3\n"
                    "0\tpaper_fig2.map\t16\t16\t0\t15\t15\t0\t218.5\n")
    code, stdout, _ = run(capsys, "--batch", PAPER, "--scen", str(scen), "--algorithm",
                          "paper", *FAST, "--out", str(tmp_path / "o"), "--quiet")
    assert code == Exit.OK
    recs = [json.loads(x) for x in stdout.splitlines()]
    assert [(r["start"], r["goal"]) for r in recs] == [(0, 15), (0, 255)]


@pytest.mark.parametrize("argv, code, words", [
    (["--batch", "nope.map", "--start", "0", "--goal", "1"], Exit.INPUT, "nope.map"),
    # (an occupied start or start == goal: an impossible query, with its "impossible" line;
    # test_batch.test_a_single_impossible_query_is_its_runs_result_as_in_a_suite)
    (["--batch", PAPER, "--start", "0", "--goal", "999"], Exit.QUERY, "--goal"),
    (["--batch", PAPER, "--start", "0", "--goal", "15", "--population", "1"], Exit.USAGE,
     "--population"),
    (["--batch", PAPER, "--start", "0", "--goal", "15", "--crossover", "2"], Exit.USAGE,
     "--crossover"),
    (["--batch", PAPER, "--start", "0", "--goal", "15", "--generations", "0"], Exit.USAGE,
     "--generations"),
    (["--batch", PAPER, "--start", "0", "--goal", "15", "--mutation", "x"], Exit.USAGE,
     "--mutation"),
    (["--batch", PAPER, "--start", "0", "--goal", "15", "--stall-generations", "-2"],
     Exit.USAGE, "--stall-generations must be an integer in 0..1000000"),
    (["--batch", PAPER, "--goal", "15"], Exit.USAGE, "--start"),
    (["--bogus"], Exit.USAGE, "--bogus"),
    # "-" is stdout to most tools, and wrote a file named "-"
    (["--batch", PAPER, "--start", "0", "--goal", "15", "--svg", "-"], Exit.USAGE,
     "--svg -: stdout carries the JSON lines, not the files; give a file name (./- for one "
     "named '-')"),
    # a value in exponent notation is a value, not an option ("expected one argument")
    (["--batch", PAPER, "--start", "0", "--goal", "15", "--clearance", "-1e-3"], Exit.USAGE,
     "--clearance must be a number >= 0, got -0.001"),
    (["--batch", PAPER, "--start", "0", "--goal", "15", "--clearance", "-inf"], Exit.USAGE,
     "--clearance must be a number, got '-inf'"),
])
def test_bad_input_is_one_line_and_a_nonzero_exit(tmp_path, capsys, argv, code, words):
    out = tmp_path / "never.json"
    got, stdout, err = run(capsys, *argv, "--out", str(out))
    assert got == code
    assert stdout == ""
    assert len(err.strip().splitlines()) == 1 and words in err
    assert "Traceback" not in err
    assert not out.exists()


def test_an_unreachable_goal_is_found_before_any_ga_runs(tmp_path, capsys):
    walled = tmp_path / "w.map"
    walled.write_text("type octile\nheight 3\nwidth 3\nmap\n.@.\n.@.\n.@.\n")
    got, _, err = run(capsys, "--batch", str(walled), "--start", "0", "--goal", "2",
                      "--out", str(tmp_path / "o.json"))
    assert got == Exit.QUERY and "unreachable" in err


def test_an_unwritable_output_is_reported(tmp_path, capsys):
    target = tmp_path / "missing-dir" / "p.json"
    got, _, err = run(capsys, "--batch", PAPER, "--start", "0", "--goal", "15",
                      "--algorithm", "paper", *FAST, "--out", str(target))
    assert got == Exit.OUTPUT and str(target) in err
    assert not target.exists()


def test_a_file_name_is_shown_never_obeyed(tmp_path, capsys):
    """A name's escape, newline or bidi override is printed as its escape: the error stays one
    line, and the plan's line names the export without sending the terminal a clear-screen."""
    missing = tmp_path / "no\x1b[2J\nsuch\u202e.map"
    got, _, err = run(capsys, "--batch", str(missing), "--start", "0", "--goal", "15",
                      "--out", str(tmp_path / "o.json"))
    assert got == Exit.INPUT
    shown = f"{tmp_path}/no\\x1b[2J\\nsuch\\u202e.map"
    assert err == f"bgtui: error: {shown}: cannot read: no such file\n"
    out = tmp_path / "p\x1b]0;title\x07.json"
    got, stdout, err = run(capsys, "--batch", PAPER, "--start", "0", "--goal", "15",
                           "--algorithm", "paper", *FAST, "--out", str(out))
    assert got == Exit.OK and out.exists()
    assert json.loads(stdout)["out"] == str(out)               # JSON escapes it itself
    assert err.endswith("-> " + str(tmp_path) + "/p\\x1b]0;title\\x07.json\n")
    assert "\x1b" not in err and "\x07" not in err


def test_strict_exits_6_when_a_plan_is_not_certified(tmp_path, capsys):
    # two individuals, one generation: the paper's GA cannot avoid the walls on 0 -> 240
    got, stdout, _ = run(capsys, "--batch", PAPER, "--start", "0", "--goal", "240",
                         "--algorithm", "paper", "--population", "2", "--generations", "1",
                         "--strict", "--quiet", "--out", str(tmp_path / "p.json"))
    rec = json.loads(stdout)
    assert got == (Exit.OK if rec["feasible"] else Exit.INFEASIBLE)


def test_version_and_help():
    for flag, word in (("--version", "bgtui 0."), ("--help", "--batch")):
        p = subprocess.run([sys.executable, "-m", "bgtui", flag], capture_output=True,
                           text=True, timeout=60)
        assert p.returncode == 0 and word in p.stdout


def test_batch_as_a_real_process_imports_no_textual(tmp_path):
    out = tmp_path / "p.json"
    code = ("import runpy, sys; sys.argv = ['bgtui'] + sys.argv[1:];"
            "from bgtui.cli import main; rc = main();"
            "bad = [m for m in sys.modules if m.split('.')[0] in "
            "('textual', 'plotext', 'textual_plotext')];"
            "print('UI:', bad, file=sys.stderr); raise SystemExit(rc)")
    p = subprocess.run([sys.executable, "-c", code, "--batch", PAPER, "--start", "0",
                        "--goal", "15", "--algorithm", "paper", *FAST, "--out", str(out)],
                       capture_output=True, text=True, env={**os.environ, "NO_COLOR": "1"},
                       timeout=60)
    assert p.returncode == 0, p.stderr
    assert "UI: []" in p.stderr
    assert json.loads(p.stdout)["out"] == str(out)
    assert json.loads(Path(out).read_text())["format"] == "bgtui.path/1"


@pytest.mark.parametrize("preset", [None, "2"])
def test_bgtui_runs_blas_on_one_thread_unless_told(tmp_path, preset):
    """BLAS reads its thread count once, when numpy loads: bgtui sets it before that (one
    thread: the engine's products are small, and threads only contend with --workers), and a
    count the user set stays."""
    code = ("import os, sys; sys.argv = ['bgtui'] + sys.argv[1:];"
            "from bgtui.cli import main; early = 'numpy' in sys.modules; rc = main();"
            "print('numpy early:', early, {n: os.environ.get(n) for n in "
            "('OPENBLAS_NUM_THREADS', 'OMP_NUM_THREADS', 'MKL_NUM_THREADS')}, file=sys.stderr);"
            "raise SystemExit(rc)")
    env = {k: v for k, v in os.environ.items()
           if k not in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")}
    if preset:
        env["OPENBLAS_NUM_THREADS"] = preset
    p = subprocess.run([sys.executable, "-c", code, "--batch", PAPER, "--start", "0",
                        "--goal", "15", "--algorithm", "paper", *FAST,
                        "--out", str(tmp_path / "p.json")],
                       capture_output=True, text=True, env=env, timeout=60)
    assert p.returncode == 0, p.stderr
    want = {"OPENBLAS_NUM_THREADS": preset or "1", "OMP_NUM_THREADS": "1",
            "MKL_NUM_THREADS": "1"}
    assert f"numpy early: False {want}" in p.stderr


@pytest.mark.parametrize("entry", ["bgtui.cli", "bgtui.launch"])
def test_only_a_batch_sets_blas_threads(entry):
    """The app keeps BLAS's own thread count (its worker shares the process with the UI, and
    one thread made a maze-128 plan 9.1 s on screen instead of 6.3 s): a command line that
    opens no batch leaves the variables alone -- through the installed command's entry point
    too (bgtui.launch), which once set them for everything."""
    names = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
    call = "main(['--version'])" if entry == "bgtui.cli" else \
        "sys.argv = ['bgtui', '--version']; main()"
    code = (f"import os, sys; from {entry} import main\n"
            f"try:\n    {call}\nexcept SystemExit:\n    pass\n"
            f"print([os.environ.get(n) for n in {names!r}])")
    env = {k: v for k, v in os.environ.items() if k not in names}
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                       timeout=60)
    assert p.returncode == 0, p.stderr
    assert p.stdout.strip().endswith("[None, None, None]")


@pytest.mark.parametrize("module", ["bgtui.cli", "bgtui.signals"])
def test_ctrl_c_while_bgtui_loads_is_one_line(module):
    """Ctrl+C while the command is still importing bgtui (~20 ms of argparse, typing, ...)
    was a KeyboardInterrupt traceback out of an import: the entry point catches it and exits
    130 with the same line as Ctrl+C later on. The interrupt is raised by an import hook the
    moment ``module`` starts loading, so the test does not depend on timing."""
    code = ("import sys\n"
            "class Hook:\n"
            "    def find_spec(self, name, path=None, target=None):\n"
            f"        if name == {module!r}:\n"
            "            raise KeyboardInterrupt\n"
            "sys.meta_path.insert(0, Hook())\n"
            "from bgtui.launch import main\n"
            "raise SystemExit(main())\n")
    p = subprocess.run([sys.executable, "-c", code, "--batch", PAPER, "--start", "0",
                        "--goal", "15"], capture_output=True, text=True, timeout=60)
    assert (p.returncode, p.stderr, p.stdout) == (Exit.INTERRUPTED, "bgtui: interrupted\n", "")


def test_the_command_and_python_m_start_at_the_launcher():
    """The installed ``bgtui`` script and ``python -m bgtui`` both enter through
    :func:`bgtui.launch.main`, which is where the loading-time Ctrl+C is caught."""
    import tomllib

    scripts = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["scripts"]
    assert scripts == {"bgtui": "bgtui.launch:main"}
    assert "from bgtui.launch import main" in (ROOT / "bgtui" / "__main__.py").read_text()


def test_the_paper_algorithm_with_a_heading_is_refused(tmp_path, capsys):
    """Its one Bezier curve through cell centres cannot be pinned to a heading: the export
    said ``feasible`` with the heading recorded while the curve left at 35 deg, not 45."""
    out = tmp_path / "p.json"
    code, _, err = run(capsys, "--batch", PAPER, "--start", "0", "--goal", "15", "--algorithm",
                       "paper", "--start-heading", "45", "--out", str(out))
    assert code == Exit.USAGE and not out.exists()
    assert err.strip() == ("bgtui: error: --start-heading needs --algorithm bgtui: the paper's "
                           "GA cannot leave or arrive along a heading (its curve would ignore "
                           "it)")


# -- issue 7: the command line as a careless user meets it ------------------------------------
def bgtui(*argv, **kwargs):
    kwargs.setdefault("stdin", subprocess.DEVNULL)
    return subprocess.run([sys.executable, "-m", "bgtui", *argv], capture_output=True,
                          text=True, timeout=60, **kwargs)


@pytest.mark.parametrize("option", [["--start", "0"], ["--goal", "15"], ["--out", "x.json"],
                                    ["--scen", "q.scen"], ["--svg", "x.svg"], ["--runs", "2"],
                                    ["--strict"], ["--quiet"], ["--seed", "1"],
                                    ["--algorithm", "paper"], ["--max-curvature", "0.1"]])
def test_batch_options_without_batch_are_an_error(tmp_path, capsys, option):
    code, out, err = run(capsys, PAPER, *option)
    assert code == Exit.USAGE and out == ""
    assert err == (f"bgtui: error: {option[0]} is a --batch option; add --batch to plan "
                   f"headless (see bgtui --help)\n")
    assert not (tmp_path / "x.json").exists()


def test_without_batch_and_without_a_terminal_nothing_starts(tmp_path):
    p = bgtui(PAPER, "--start", "0", "--goal", "15", "--out", str(tmp_path / "x.json"))
    assert p.returncode == Exit.USAGE and p.stdout == ""
    assert "--start is a --batch option" in p.stderr
    p = bgtui(PAPER)  # stdin and stdout are not terminals: the app must not draw into a pipe
    assert p.returncode == Exit.USAGE and p.stdout == ""
    assert p.stderr == ("bgtui: error: the app needs a terminal on stdin and stdout; for a "
                        "script or a pipe use bgtui --batch\n")


def test_an_app_that_crashed_exits_1(monkeypatch, capsys):
    """Textual prints a crash's traceback and ends the app with return code 1; bgtui exited
    0 after it, so a script (or serve) could not tell a crash from a quit."""
    from bgtui.tui import app as tui_app

    class Ended:
        def __init__(self, code):
            self.return_code = None
            self._code = code

        def run(self):
            self.return_code = self._code

    for code, want in ((1, Exit.FAILURE), (0, Exit.OK)):
        monkeypatch.setattr(tui_app, "make_app", lambda doc, path, code=code: Ended(code))
        monkeypatch.setattr(sys.stdin, "isatty", lambda: True, raising=False)
        monkeypatch.setattr(sys.stdout, "isatty", lambda: True, raising=False)
        assert main([PAPER]) == want


def test_help_documents_exit_codes_and_signals():
    p = bgtui("--help")
    text = " ".join(p.stdout.split())
    assert p.returncode == 0
    for words in ("5 cannot write output", "SIGHUP and SIGTERM remove any half-written file and "
                  "exit 128 + the signal (130, 129, 143)", "exits 141 quietly",
                  "random seed, 0..9223372036854775807"):
        assert words in text


@pytest.mark.parametrize("argv, words", [
    (["--seeds", "x"], "--seeds must be an integer, got 'x' (see bgtui reproduce --help)"),
    (["--seeds", "1_0"], "--seeds must be an integer, got '1_0'"),       # as --batch takes it
    (["--seeds", "\u0663"], "--seeds must be an integer, got '\u0663'"),
    (["--max-curvature", "inf"], "--max-curvature must be a number, got 'inf'"),
    (["--seeds", "0"], "--seeds must be an integer in 1..1000, got 0"),
    (["--seeds", "1000000"], "--seeds must be an integer in 1..1000, got 1000000"),
    (["--max-curvature", "-1"], "--max-curvature must be a number > 0, got -1.0"),
    # before any row runs (it was an internal error after the paper GA's rows)
    (["--max-curvature", "1e-6"], "--max-curvature 1e-06: a turning radius of 1e+06 is more "
                                  "than 1000 times the map's diagonal"),
    (["--bogus"], "unrecognized arguments: --bogus"),
])
def test_reproduce_errors_are_one_line(capsys, argv, words):
    code, out, err = run(capsys, "reproduce", *argv)
    assert code == Exit.USAGE and out == ""
    assert len(err.splitlines()) == 1 and err.startswith("bgtui: error: ") and words in err


def test_reproduce_json_is_strict_json(capsys, monkeypatch):
    """A feasible polyline's curvature is inf: printed as Infinity, which JavaScript's, Go's
    and Rust's parsers refuse; non-finite values are null, as in an export."""
    from bgtui import reproduce

    row = {"query": "0 -> 15", "paper": {"max_curvature_max": math.inf, "gap_max": math.nan,
                                         "rows": [1.5, -math.inf]}}
    monkeypatch.setattr(reproduce, "measure", lambda seeds, kmax, progress=None: [row])
    code, out, _ = run(capsys, "reproduce", "--seeds", "1", "--json")

    def refuse(name):
        raise ValueError(name)

    doc = json.loads(out, parse_constant=refuse)
    assert code == Exit.OK and doc["rows"] == [
        {"query": "0 -> 15", "paper": {"max_curvature_max": None, "gap_max": None,
                                       "rows": [1.5, None]}}]


def test_numbers_are_ascii_digits(tmp_path, capsys):
    for option, value in (("--population", "1_0"), ("--generations", "\u0663"),
                          ("--crossover", "0_5"), ("--mutation", "nan"), ("--penalty", "inf")):
        code, _, err = run(capsys, "--batch", PAPER, "--start", "0", "--goal", "15", option,
                           value, "--out", str(tmp_path / "p.json"))
        assert code == Exit.USAGE
        assert err.startswith(f"bgtui: error: {option} must be a")
        assert f"got {value!r}" in err and len(err.splitlines()) == 1


def test_max_curvature_cell_is_the_word_its_error_offers(tmp_path, capsys):
    """The error for a bad --max-curvature offers 'cell'; 'cell' is then taken: one turning
    radius of one cell, the default's limit (0.1 on the paper map's 10-unit cells)."""
    code, _, err = run(capsys, "--batch", PAPER, "--start", "0", "--goal", "15",
                       "--max-curvature", "0", "--out", str(tmp_path / "x.json"))
    assert code == Exit.USAGE and "'none' or 'cell'" in err
    out = tmp_path / "c.json"
    code, _, _ = run(capsys, "--batch", PAPER, "--start", "0", "--goal", "15",
                     "--max-curvature", "Cell", *FAST, "--out", str(out))
    doc = json.loads(out.read_text())
    assert code == Exit.OK and doc["curvature_limit"] == pytest.approx(0.1)


def test_a_turning_radius_whose_inverse_overflows_says_so(tmp_path, capsys):
    code, out, err = run(capsys, "--batch", PAPER, "--start", "0", "--goal", "15",
                         "--min-turn-radius", "1e-320", "--out", str(tmp_path / "x.json"))
    assert code == Exit.USAGE and out == ""
    assert err == ("bgtui: error: --min-turn-radius 1e-320 is too small: its curvature limit, "
                   "1/R, is beyond a float\n")


def test_a_heading_of_2_to_the_63_degrees_is_8_degrees(tmp_path, capsys):
    """2^63 = 8 (mod 360): the curve leaves along 8 deg, as with --start-heading 8."""
    paths = []
    for heading in ("9223372036854775808", "8"):
        out = tmp_path / f"{len(paths)}.json"
        code, _, err = run(capsys, "--batch", str(path_of("empty16.map")), "--start", "0,0",
                           "--goal", "15,15", "--start-heading", heading, *FAST,
                           "--out", str(out))
        assert code == Exit.OK, err
        paths.append(json.loads(out.read_text())["control_points"])
    assert paths[0] == paths[1]
    (x0, y0), (x1, y1) = paths[0][:2]
    assert math.degrees(math.atan2(y1 - y0, x1 - x0)) == pytest.approx(8.0)
