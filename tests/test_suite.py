"""Scenario suites (issue 9): every query planned, an impossible one is its own result, the
first plan starts at once, a summary table, progress, and --resume after an interruption.

In-process through main(argv) where that is enough; real processes for signals and kills."""

from __future__ import annotations

import json
import math
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bgtui.batch.suite import suite_seed
from bgtui.cli import Exit, main
from bgtui.io.bundled import path_of

PAPER = Path(path_of("paper_fig2.map"))
FAST = ["--algorithm", "paper", "--population", "20", "--generations", "5", "--workers", "1"]
TIMEOUT = 60
# (x, y) with y from the top, as MovingAI writes them: cells 0, 15, 240 and 255 are corners
CORNER = {0: (0, 15), 15: (15, 15), 240: (0, 0), 255: (15, 0), 7: (7, 15)}


def scen_line(start: int, goal: int, name: str = "m.map") -> str:
    (sx, sy), (gx, gy) = CORNER[start], CORNER[goal]
    return f"0\t{name}\t16\t16\t{sx}\t{sy}\t{gx}\t{gy}\t100\n"


def suite(folder: Path, queries, name: str = "q.scen", map_name: str = "m.map") -> Path:
    """A scenario file beside a copy of the paper map, as MovingAI lays them out."""
    (folder / map_name).write_bytes(PAPER.read_bytes())
    scen = folder / name
    scen.write_text("version 1\n" + "".join(scen_line(s, g, map_name) for s, g in queries))
    return scen


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, [json.loads(line) for line in out.splitlines()], err


def without_time(record: dict) -> dict:
    return {k: v for k, v in record.items() if k != "time"}


def table_row(err: str, name: str) -> list[str]:
    """The cells of the summary table's row for ``name``."""
    for line in err.splitlines():
        cells = line.split()
        if cells[:1] == [name]:
            return cells
    raise AssertionError(f"no row {name!r} in:\n{err}")


def test_a_suite_plans_every_query_on_the_map_it_names(tmp_path, capsys):
    scen = suite(tmp_path, [(0, 15), (240, 255), (0, 255)])
    code, recs, err = run(capsys, "--batch", "--scen", scen, *FAST, "--out", tmp_path / "o")
    assert code == Exit.OK
    assert [(r["type"], r["map"], r["start"], r["goal"]) for r in recs] == [
        ("run", "m", 0, 15), ("run", "m", 240, 255), ("run", "m", 0, 255)]
    assert [r["seed"] for r in recs] == [suite_seed(0, 0, s, g, 1)
                                         for s, g in ((0, 15), (240, 255), (0, 255))]
    for r in recs:
        doc = json.loads(Path(r["out"]).read_text())
        assert (doc["start"]["cell"], doc["goal"]["cell"], doc["length"]) == (
            r["start"], r["goal"], r["length"])
        assert doc["planner"]["seed"] == r["seed"]
    feasible = sum(r["feasible"] for r in recs)
    assert table_row(err, "m")[:4] == ["m", "3", "0", f"{feasible / 3:.1%}"]
    assert table_row(err, "all")[:3] == ["all", "3", "0"]


def test_a_record_seed_reproduces_the_run_alone(tmp_path, capsys):
    scen = suite(tmp_path, [(0, 15)])
    _, (rec,), _ = run(capsys, "--batch", "--scen", scen, *FAST, "--out", tmp_path / "o/")
    _, (alone,), _ = run(capsys, "--batch", tmp_path / "m.map", "--start", "0", "--goal", "15",
                         *FAST, "--seed", rec["seed"], "--out", tmp_path / "alone.json")
    assert without_time(alone) | {"out": rec["out"]} == without_time(rec)


@settings(max_examples=200, deadline=None)
@given(st.integers(0, 2**63 - 1), st.integers(0, 10**5), st.integers(0, 10**7),
       st.integers(0, 10**7), st.integers(1, 50))
def test_suite_seeds_are_fixed_in_range_and_differ_per_query(seed, run_, start, goal, repeat):
    s = suite_seed(seed, run_, start, goal, repeat)
    assert 0 <= s < 2**32 and s == suite_seed(seed, run_, start, goal, repeat)
    others = {suite_seed(seed, run_ + 1, start, goal, repeat),
              suite_seed(seed, run_, start, goal, repeat + 1),
              suite_seed(seed + 1, run_, start, goal, repeat)}
    assert s not in others  # a 32-bit hash collision here would be a 1 in 10^9 event


def test_an_impossible_query_is_that_querys_result(tmp_path, capsys):
    scen = suite(tmp_path, [(0, 15), (7, 15), (240, 255)])  # cell 7 is a wall
    code, recs, err = run(capsys, "--batch", "--scen", scen, *FAST, "--out", tmp_path / "o")
    assert code == Exit.QUERY
    assert [r["type"] for r in recs] == ["run", "impossible", "run"]
    bad = recs[1]
    assert (bad["start"], bad["goal"], bad["map"]) == (7, 15, "m")
    assert bad["error"] == "start cell 7 (7,0) is occupied"
    assert len(list((tmp_path / "o").iterdir())) == 2
    assert table_row(err, "all")[:3] == ["all", "3", "1"]
    assert err.splitlines()[-1] == (f"bgtui: 1 of 3 runs were impossible queries; first "
                                    f"{scen}: query 2: 7 -> 15: start cell 7 (7,0) is occupied")


def test_an_unreachable_goal_found_by_the_engine_is_a_result_too(tmp_path, capsys):
    (tmp_path / "w.map").write_text("type octile\nheight 3\nwidth 3\nmap\n.@.\n.@.\n.@.\n")
    scen = tmp_path / "w.scen"
    scen.write_text("version 1\n0\tw.map\t3\t3\t0\t2\t2\t2\t2\n0\tw.map\t3\t3\t0\t2\t0\t0\t2\n")
    code, recs, _ = run(capsys, "--batch", "--scen", scen, *FAST, "--out", tmp_path / "o",
                        "--quiet")
    assert code == Exit.QUERY
    assert [r["type"] for r in recs] == ["impossible", "run"]
    assert "unreachable" in recs[0]["error"] and "\n" not in recs[0]["error"]


def test_strict_refuses_the_whole_suite_before_planning(tmp_path, capsys):
    scen = suite(tmp_path, [(0, 15), (240, 255), (7, 15)])
    code, recs, err = run(capsys, "--batch", "--scen", scen, *FAST, "--strict",
                          "--out", tmp_path / "o")
    assert code == Exit.QUERY and recs == []
    assert err == f"bgtui: error: {scen}: query 3: start cell 7 (7,0) is occupied\n"
    assert not (tmp_path / "o").exists()


def test_the_first_plan_starts_before_the_other_queries_are_validated(tmp_path, capsys,
                                                                     monkeypatch):
    from bgtui.core import engine
    from bgtui.core.model import problem

    events: list[str] = []
    validate, plan = problem.Problem.validate, engine.Planner.run_to_end

    def counted_validate(self):
        events.append("validate")
        return validate(self)

    def counted_plan(self, *args):
        events.append("plan")
        return plan(self, *args)

    monkeypatch.setattr(problem.Problem, "validate", counted_validate)
    monkeypatch.setattr(engine.Planner, "run_to_end", counted_plan)
    scen = suite(tmp_path, [(0, 15)] * 40)
    code, recs, _ = run(capsys, "--batch", "--scen", scen, *FAST, "--out", tmp_path / "o",
                        "--quiet")
    assert code == Exit.OK and len(recs) == 40
    # the batch's own check of query 1 and the engine's, then query 1 is planned
    assert events[:3] == ["validate", "validate", "plan"]


def test_several_scenario_files_and_a_folder_of_maps(tmp_path, capsys):
    a = suite(tmp_path, [(0, 15)], "a.scen", "a.map")
    b = suite(tmp_path, [(240, 255), (0, 255)], "b.scen", "b.map")
    code, recs, err = run(capsys, "--batch", "--scen", a, "--scen", b, *FAST,
                          "--out", tmp_path / "o")
    assert code == Exit.OK
    assert [(r["map"], r["start"]) for r in recs] == [("a", 0), ("b", 240), ("b", 0)]
    assert table_row(err, "a")[1] == "1" and table_row(err, "b")[1] == "2"
    assert table_row(err, "all")[1] == "3"
    code, again, _ = run(capsys, "--batch", tmp_path, *FAST, "--out", tmp_path / "p",
                         "--quiet")  # the folder: every .scen in it, sorted by name
    assert code == Exit.OK
    assert [without_time(r) | {"out": ""} for r in again] == \
        [without_time(r) | {"out": ""} for r in recs]


def test_a_scenario_naming_a_missing_map_is_an_input_error(tmp_path, capsys):
    scen = tmp_path / "q.scen"
    scen.write_text("version 1\n" + scen_line(0, 15, "nowhere.map"))
    code, recs, err = run(capsys, "--batch", "--scen", scen, *FAST, "--out", tmp_path / "o")
    assert code == Exit.INPUT and recs == []
    assert err == (f"bgtui: error: {scen}: query 1: {tmp_path / 'nowhere.map'}: cannot read: "
                   f"no such file\n")
    scen.write_text("version 1\n" + scen_line(0, 15, ".."))      # it read the folder
    code, recs, err = run(capsys, "--batch", "--scen", scen, *FAST, "--out", tmp_path / "o")
    assert code == Exit.INPUT and err.startswith(f"bgtui: error: {scen}: query 1: ")


def test_two_maps_with_one_name_are_refused_before_planning(tmp_path, capsys):
    (tmp_path / "x").mkdir()
    (tmp_path / "y").mkdir()
    a = suite(tmp_path / "x", [(0, 15)])
    b = suite(tmp_path / "y", [(0, 15)])
    code, _, err = run(capsys, "--batch", "--scen", a, "--scen", b, *FAST,
                       "--out", tmp_path / "o")
    assert code == Exit.OUTPUT
    assert "would both name their exports m_..." in err and len(err.splitlines()) == 1


def test_an_export_onto_an_input_is_refused_when_its_turn_comes(tmp_path, capsys):
    scen = suite(tmp_path, [(0, 15), (240, 255)])
    out = tmp_path / "o"
    out.mkdir()
    second = out / f"m_240-255_s{suite_seed(0, 0, 240, 255, 1)}.json"
    os.link(tmp_path / "m.map", second)  # the second export would overwrite the map
    code, recs, err = run(capsys, "--batch", "--scen", scen, *FAST, "--out", out)
    assert code == Exit.OUTPUT and [r["start"] for r in recs] == [0]
    assert err.splitlines()[-1] == (f"bgtui: error: {second}: the export would overwrite the "
                                    f"map file ({tmp_path / 'm.map'}); choose another output "
                                    f"name")
    assert table_row(err, "all")[1] == "1"  # the summary covers what was written
    assert (tmp_path / "m.map").read_bytes() == PAPER.read_bytes()


# -- --resume ---------------------------------------------------------------------------------
def test_resume_plans_only_what_is_missing_and_reports_it_all(tmp_path, capsys, monkeypatch):
    from bgtui.core import engine

    scen = suite(tmp_path, [(0, 15), (240, 255), (0, 255), (15, 240)])
    code, full, _ = run(capsys, "--batch", "--scen", scen, *FAST, "--out", tmp_path / "o",
                        "--quiet")
    assert code == Exit.OK
    Path(full[1]["out"]).unlink()
    stale = Path(full[3]["out"])  # another batch's settings under the same name
    doc = json.loads(stale.read_text())
    doc["planner"]["parameters"]["population"] = 21
    stale.write_text(json.dumps(doc))
    kept = Path(full[0]["out"]).read_bytes()
    planned = []
    real = engine.Planner.run_to_end
    monkeypatch.setattr(engine.Planner, "run_to_end",
                        lambda self, *a: planned.append(self.problem.start) or real(self, *a))
    code, again, err = run(capsys, "--batch", "--scen", scen, *FAST, "--out", tmp_path / "o",
                           "--resume")
    assert code == Exit.OK
    assert planned == [(0, 15), (15, 0)]  # query 2 (240 -> 255) and query 4 (15 -> 240)
    assert [without_time(r) for r in again] == [without_time(r) for r in full]
    assert [r["time"] for r in again][0::2] == [r["time"] for r in full][0::2]
    assert Path(full[0]["out"]).read_bytes() == kept
    assert "4 runs" in err and "(2 found done by --resume)" in err


def test_resume_removes_only_the_leftovers_of_files_it_writes(tmp_path, capsys):
    """--resume removes what a killed batch's atomic writes left (.NAME.XXXXXXXX.tmp) -- for
    a suite and for one query's --runs alike (nothing was removed there) -- and nothing
    else: a file of the user's that looked like one (.results.json.backup.tmp, or a leftover
    name of a file this batch does not write) was removed too."""
    scen = suite(tmp_path, [(0, 15), (240, 255)])
    out = tmp_path / "o"
    code, recs, _ = run(capsys, "--batch", "--scen", scen, *FAST, "--out", out, "--quiet")
    assert code == Exit.OK
    mine = [".results.json.backup.tmp", ".notes.json.0123abcd.tmp", ".x.json.zz.tmp"]
    ours = f".{Path(recs[1]['out']).name}.89abcdef.tmp"
    for name in mine + [ours]:
        (out / name).write_text("keep?")
    code, _, _ = run(capsys, "--batch", "--scen", scen, *FAST, "--out", out, "--resume")
    assert code == Exit.OK
    assert sorted(n for n in os.listdir(out) if n.endswith(".tmp")) == sorted(mine)
    (tmp_path / "one").mkdir()
    one = suite(tmp_path / "one", [(0, 15)])                 # one query, to files
    (tmp_path / "lo").mkdir()
    files = (tmp_path / "lo" / "res.json", tmp_path / "lo" / "pic.svg")
    q1 = ("--batch", "--scen", one, *FAST, "--out", files[0], "--svg", files[1])
    assert run(capsys, *q1, "--quiet")[0] == Exit.OK
    cut = [f.with_name(f".{f.name}.0a0b0c0d.tmp") for f in files]
    for f in cut:
        f.write_text("cut short")
    assert run(capsys, *q1, "--resume")[0] == Exit.OK
    assert not any(f.exists() for f in cut)
    single = tmp_path / "single"
    query = ("--batch", PAPER, "--start", "0", "--goal", "15", *FAST, "--runs", "2",
             "--out", single)
    code, recs, _ = run(capsys, *query, "--quiet")
    assert code == Exit.OK
    left = single / f".{Path(recs[0]['out']).name}.00ff00ff.tmp"
    left.write_text("cut short")
    code, _, _ = run(capsys, *query, "--resume")
    assert code == Exit.OK and not left.exists()


def test_resume_finds_the_leftovers_of_long_names_and_of_links(tmp_path, capsys):
    """A leftover lies beside the file a write replaces: a symbolic link's target, where
    --resume did not look; and a name too long for '.NAME.XXXXXXXX.tmp' has a shortened
    NAME, which the old pattern did not know."""
    from bgtui.io.atomic import temp_stem

    (tmp_path / "real").mkdir()
    (tmp_path / "real" / "target.json").write_text("{}")
    link = tmp_path / "link.json"
    link.symlink_to(Path("real") / "target.json")
    long = tmp_path / ("L" * 245 + ".json")
    lefts = [tmp_path / "real" / ".target.json.0123abcd.tmp",
             tmp_path / f".{temp_stem(long)}.0a0b0c0d.tmp"]
    assert temp_stem(long) != long.name
    for left in lefts:
        left.write_text("cut short")
    for out in (link, long):
        code, _, _ = run(capsys, "--batch", PAPER, "--start", "0", "--goal", "15", *FAST,
                         "--out", out, "--resume", "--quiet")
        assert code == Exit.OK
    assert not any(left.exists() for left in lefts)
    assert link.is_symlink() and json.loads(link.read_text())["format"] == "bgtui.path/1"
    assert json.loads(long.read_text())["format"] == "bgtui.path/1"


@pytest.mark.parametrize("algorithm, replanned", [("bgtui", True), ("paper", False)])
def test_resume_plans_again_what_an_older_planner_made(tmp_path, capsys, algorithm,
                                                        replanned):
    """Exports name their planner's revision: bgtui's default changed its GA's weight growth,
    and --resume kept its older plans (same settings, other paths) beside new ones. An export
    without one is revision 1: the paper's GA has not changed since."""
    out = tmp_path / "p.json"
    query = ("--batch", PAPER, "--start", "0", "--goal", "15", "--algorithm", algorithm,
             "--population", "4" if algorithm == "bgtui" else "20", "--generations", "2",
             "--out", out, "--quiet")
    assert run(capsys, *query)[0] == Exit.OK
    doc = json.loads(out.read_text())
    assert doc["planner"]["revision"] == (3 if algorithm == "bgtui" else 1)
    del doc["planner"]["revision"]                       # as an older bgtui wrote it
    out.write_text(json.dumps(doc))
    before = out.read_bytes()
    assert run(capsys, *query[:-1], "--resume", "--quiet")[0] == Exit.OK
    assert (out.read_bytes() != before) == replanned


def test_resume_keeps_the_export_of_a_map_whose_name_is_not_utf8(tmp_path, capsys):
    """The export holds such a name with U+FFFD for its bytes, and --resume compares the map
    with what the export would hold: it planned every such run again."""
    name = os.fsdecode(b"n\xe9.map")
    target = tmp_path / name
    target.write_bytes(PAPER.read_bytes())
    out = tmp_path / "p.json"
    query = ("--batch", target, "--start", "0", "--goal", "15", *FAST, "--out", out, "--quiet")
    assert run(capsys, *query)[0] == Exit.OK
    assert json.loads(out.read_text())["map"]["name"] == "n\ufffd"
    before = (out.read_bytes(), out.stat().st_ino)
    assert run(capsys, *query, "--resume")[0] == Exit.OK
    assert (out.read_bytes(), out.stat().st_ino) == before


def test_resume_keeps_an_export_whose_pictures_went_to_a_device(tmp_path, capsys):
    """--svg /dev/null is an allowed output, and a device is never a regular file: --resume
    planned every such run again."""
    out = tmp_path / "p.json"
    query = ("--batch", PAPER, "--start", "0", "--goal", "15", *FAST, "--out", out,
             "--svg", "/dev/null")
    assert run(capsys, *query, "--quiet")[0] == Exit.OK
    kept = out.stat().st_mtime_ns, out.read_bytes()
    assert run(capsys, *query, "--resume")[0] == Exit.OK
    assert (out.stat().st_mtime_ns, out.read_bytes()) == kept     # (a plan's time differs)


def test_resume_draws_again_the_pictures_of_another_plan(tmp_path, capsys):
    """--resume looked only for the SVGs: planned again without --svg (other settings, same
    names), the export was this plan's and the pictures the last one's, and --resume kept
    them as this plan's. Each SVG names the plan it was drawn with now; one that names
    another, or none (an older bgtui's), is drawn again with its plan."""
    from bgtui.io.export import plan_digest
    from bgtui.io.svg import MARK_BYTES, mark_of

    out, pic = tmp_path / "x.json", tmp_path / "x.svg"
    pics = [pic, tmp_path / "x.convergence.svg", tmp_path / "x.curvature.svg"]
    query = ("--batch", PAPER, "--start", "0", "--goal", "15", *FAST, "--out", out)
    assert run(capsys, *query, "--svg", pic, "--clearance", "4", "--quiet")[0] == Exit.OK
    old = [p.read_bytes() for p in pics]
    assert run(capsys, *query, "--quiet")[0] == Exit.OK      # the export only, another plan
    assert [p.read_bytes() for p in pics] == old

    def drawn_with() -> set[str | None]:
        return {mark_of(p.read_bytes()[:MARK_BYTES]) for p in pics}

    digest = plan_digest(json.loads(out.read_text()))
    assert digest not in drawn_with()
    assert run(capsys, *query, "--svg", pic, "--resume", "--quiet")[0] == Exit.OK
    assert drawn_with() == {plan_digest(json.loads(out.read_text()))}
    length = json.loads(out.read_text())["length"]
    assert f"length {length:.3f}" in pic.read_text()               # the picture's own words
    kept = [p.read_bytes() for p in [out, *pics]]
    assert run(capsys, *query, "--svg", pic, "--resume", "--quiet")[0] == Exit.OK
    assert [p.read_bytes() for p in [out, *pics]] == kept           # this plan's: kept
    pic.write_bytes(pic.read_bytes()[MARK_BYTES:])                  # as an older bgtui drew it
    assert run(capsys, *query, "--svg", pic, "--resume", "--quiet")[0] == Exit.OK
    assert drawn_with() == {plan_digest(json.loads(out.read_text()))}


def test_a_plan_planned_again_has_the_same_pictures(tmp_path, capsys):
    """The pictures' mark leaves out all that measures time (planner.timings and
    metrics.time, a review found the second): the same plan twice draws the same bytes, and
    --resume keeps pictures of the same plan written again without --svg."""
    pics = {}
    for name in ("a", "b"):
        (tmp_path / name).mkdir()
        query = ("--batch", PAPER, "--start", "0", "--goal", "15", *FAST,
                 "--out", tmp_path / name / "x.json", "--svg", tmp_path / name / "x.svg")
        assert run(capsys, *query, "--quiet")[0] == Exit.OK
        pics[name] = [(tmp_path / name / f).read_bytes()
                      for f in ("x.svg", "x.convergence.svg", "x.curvature.svg")]
    assert pics["a"] == pics["b"]
    assert run(capsys, *query[:-2], "--quiet")[0] == Exit.OK     # b's export again, no --svg
    export = (tmp_path / "b" / "x.json").read_bytes()
    assert run(capsys, *query, "--resume", "--quiet")[0] == Exit.OK
    assert (tmp_path / "b" / "x.json").read_bytes() == export     # kept: its pictures' plan


def test_resume_with_svg_plans_again_an_export_with_a_nan(tmp_path, capsys):
    """A hand edit no export holds (a NaN, which json reads) ended --resume --svg in an
    internal error: the pictures' check could not digest it. It is planned again."""
    query = ("--batch", PAPER, "--start", "0", "--goal", "15", *FAST,
             "--out", tmp_path / "x.json", "--svg", tmp_path / "x.svg")
    assert run(capsys, *query, "--quiet")[0] == Exit.OK
    doc = json.loads((tmp_path / "x.json").read_text())
    doc["metrics"]["smoothness"] = math.nan
    (tmp_path / "x.json").write_text(json.dumps(doc))
    code, recs, err = run(capsys, *query, "--resume")
    assert code == Exit.OK, err
    assert math.isfinite(json.loads((tmp_path / "x.json").read_text())["metrics"]["smoothness"])


def test_a_suite_stopped_by_an_output_it_cannot_write_says_stopped(tmp_path, capsys):
    """Each run's files are checked before that run: a FIFO where the second export goes
    stops the suite there (exit 5), and its table said "interrupted", as for a signal."""
    scen = suite(tmp_path, [(0, 15), (240, 255), (0, 255)])
    (tmp_path / "o").mkdir()
    os.mkfifo(tmp_path / "o" / f"m_240-255_s{suite_seed(0, 0, 240, 255, 1)}.json")
    code, recs, err = run(capsys, "--batch", "--scen", scen, *FAST, "--out", tmp_path / "o")
    assert code == Exit.OUTPUT and len(recs) == 1
    assert "stopped: 1 of 3 runs written" in err and "interrupted" not in err
    assert "FIFO" in err.splitlines()[-1]


def _edits():
    """Hand edits of an export (a review's), each of which ended --resume in an internal
    error or was reported as it read."""
    def drop(*keys):
        def edit(doc):
            d = doc
            for k in keys[:-1]:
                d = d[k]
            del d[keys[-1]]
        return edit

    def put(value, *keys):
        def edit(doc):
            d = doc
            for k in keys[:-1]:
                d = d[k]
            d[keys[-1]] = value
        return edit

    return {"no gap": drop("gap"), "no algorithm": drop("planner", "algorithm"),
            "timings a list": put([1], "planner", "timings"),
            "total a string": put("abc", "planner", "timings", "total"),
            "bound a string": put("x", "lower_bound"),
            "generation null": put(None, "planner", "generation_found"),
            "x of 10**400": put(10**400, "start", "x"),
            "feasible 'no'": put("no", "feasible"),
            "no bound, a gap": put(None, "lower_bound"),
            "feasible through a wall": put(False, "collision_free"),
            "a negative time": put(-1.0, "planner", "timings", "total"),
            "shorter than the bound": lambda doc: doc.update(length=5.0, gap=5.0 / doc[
                "lower_bound"] - 1.0)}


@pytest.mark.parametrize("edit", list(_edits()))
def test_resume_plans_a_hand_edited_export_again(tmp_path, capsys, edit):
    query = ("--batch", PAPER, "--start", "0", "--goal", "15", *FAST, "--runs", "2",
             "--out", tmp_path / "o")
    code, first, _ = run(capsys, *query, "--quiet")
    assert code == Exit.OK
    edited, kept = Path(first[0]["out"]), Path(first[1]["out"])
    untouched = kept.read_bytes()
    doc = json.loads(edited.read_text())
    _edits()[edit](doc)
    edited.write_text(json.dumps(doc))
    code, again, err = run(capsys, *query, "--resume")
    assert code == Exit.OK, err
    timeless = [[{k: v for k, v in r.items() if not k.startswith("time")} for r in recs]
                for recs in (again, first)]
    assert timeless[0] == timeless[1]
    again_doc = json.loads(edited.read_text())                # planned and written again
    assert again_doc["feasible"] is True and again_doc["gap"] == first[0]["gap"]
    assert kept.read_bytes() == untouched                     # the other one was kept


def test_a_gap_written_as_0_below_1e_9_is_read_as_bgtui_wrote_it():
    """PlanResult.gap writes 0 for a gap under 1e-9: an export of a length 3e-12 over its
    bound is genuine, not to be planned again on every --resume."""
    from bgtui.batch.suite import _readable

    doc = {"feasible": True, "collision_free": True, "curvature_ok": True, "length": 10.0,
           "lower_bound": 10.0 / (1 + 3e-12), "gap": 0.0, "max_curvature": 0.0,
           "certificate": "clear", "start": {"cell": 0}, "goal": {"cell": 5},
           "planner": {"algorithm": "bgtui", "seed": 0, "generation_found": 2,
                       "timings": {"total": 0.1}}}
    assert _readable(doc)
    assert not _readable({**doc, "gap": 1e-6})


def test_resume_plans_a_deeply_nested_file_again(tmp_path, capsys):
    query = ("--batch", PAPER, "--start", "0", "--goal", "15", *FAST, "--out",
             tmp_path / "o.json")
    assert run(capsys, *query, "--quiet")[0] == Exit.OK
    (tmp_path / "o.json").write_text("[" * 100_000)
    code, again, err = run(capsys, *query, "--resume")
    assert code == Exit.OK and len(again) == 1 and "found done" not in err


def test_resume_with_other_settings_plans_everything_again(tmp_path, capsys):
    scen = suite(tmp_path, [(0, 15), (240, 255)])
    run(capsys, "--batch", "--scen", scen, *FAST, "--out", tmp_path / "o", "--quiet")
    code, again, err = run(capsys, "--batch", "--scen", scen, *FAST, "--generations", "6",
                           "--out", tmp_path / "o", "--resume")
    assert code == Exit.OK and len(again) == 2
    assert "found done" not in err
    for r in again:
        assert json.loads(Path(r["out"]).read_text())["planner"]["parameters"][
            "generations"] == 6


def test_resume_reads_an_export_without_a_newer_setting_as_what_it_did(tmp_path, capsys):
    """An export written before --stall-generations existed ran every generation: --resume
    takes it as made with 0, and plans it again for a run that stops on a stall."""
    scen = suite(tmp_path, [(0, 15), (240, 255)])
    zero = [*FAST, "--stall-generations", "0"]
    _, full, _ = run(capsys, "--batch", "--scen", scen, *zero, "--out", tmp_path / "o",
                     "--quiet")
    for r in full:                         # as an older bgtui wrote it
        path = Path(r["out"])
        doc = json.loads(path.read_text())
        del doc["planner"]["parameters"]["stall_generations"]
        path.write_text(json.dumps(doc))
    before = [Path(r["out"]).read_bytes() for r in full]
    code, _, err = run(capsys, "--batch", "--scen", scen, *zero, "--out", tmp_path / "o",
                       "--resume")
    assert code == Exit.OK and "(2 found done by --resume)" in err
    assert [Path(r["out"]).read_bytes() for r in full] == before
    code, _, err = run(capsys, "--batch", "--scen", scen, *FAST, "--stall-generations", "3",
                       "--out", tmp_path / "o", "--resume")
    assert code == Exit.OK and "found done" not in err
    path = Path(full[0]["out"])                 # (review) a number no setting can be
    path.write_text(path.read_text().replace('"penalty": 10.0', '"penalty": 1' + "0" * 400))
    code, _, err = run(capsys, "--batch", "--scen", scen, *FAST, "--out", tmp_path / "o",
                       "--resume")
    assert code == Exit.OK and "internal error" not in err


def test_resume_replans_when_the_walls_or_the_headings_differ(tmp_path, capsys, monkeypatch):
    """An export certifies its curve against the walls it was planned on, for the headings it
    was asked: --resume kept one after a wall was drawn across its path (reporting a path
    through the wall as feasible) and one planned without the headings now asked. Both are
    planned again; an unchanged map and query are still found done."""
    from bgtui.core import engine

    planned = []
    real = engine.Planner.run_to_end
    monkeypatch.setattr(engine.Planner, "run_to_end",
                        lambda self, *a: planned.append(1) or real(self, *a))
    empty = tmp_path / "e.map"
    empty.write_bytes(Path(path_of("empty16.map")).read_bytes())
    query = ["--batch", empty, "--start", "0,8", "--goal", "15,8", "--generations", "2",
             "--out", tmp_path / "p.json", "--quiet"]
    code, (first,), _ = run(capsys, *query)
    assert code == Exit.OK and first["length"] == pytest.approx(150.0) and planned == [1]
    code, _, err = run(capsys, *query, "--resume")
    assert code == Exit.OK and planned == [1]                     # the same: kept
    rows = empty.read_text().splitlines()
    top = rows.index("map") + 1                                   # text rows, top first
    for r in range(top + 3, top + 13):                            # a wall across row 8
        rows[r] = rows[r][:7] + "@" + rows[r][8:]
    empty.write_text("\n".join(rows) + "\n")
    code, (walled,), _ = run(capsys, *query, "--resume")
    assert code == Exit.OK and planned == [1, 1]
    assert walled["feasible"] and walled["length"] > 160.0        # round the wall, not through
    code, _, _ = run(capsys, *query, "--resume", "--start-heading", "90")
    assert code == Exit.OK and planned == [1, 1, 1]
    doc = json.loads((tmp_path / "p.json").read_text())
    assert doc["start"]["heading"] == pytest.approx(1.5707963267948966)


def bgtui_process(*argv, env=None) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "bgtui", *map(str, argv)],
                            stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env)


def wait_for_exports(folder: Path, count: int) -> None:
    deadline = time.monotonic() + TIMEOUT
    while time.monotonic() < deadline:
        if folder.is_dir() and len(list(folder.glob("*.json"))) >= count:
            return
        time.sleep(0.02)
    raise AssertionError(f"fewer than {count} exports in {folder} after {TIMEOUT} s")


SLOW = ["--algorithm", "paper", "--population", "200", "--generations", "150"]


@pytest.mark.parametrize("workers", ["1", "2"])
def test_sigterm_leaves_finished_exports_and_a_summary_of_them(tmp_path, workers):
    scen = suite(tmp_path, [(0, 15), (240, 255), (0, 255), (15, 240)] * 10)
    p = bgtui_process("--batch", "--scen", scen, *SLOW, "--workers", workers,
                      "--out", tmp_path / "o")
    wait_for_exports(tmp_path / "o", 2)
    p.send_signal(signal.SIGTERM)
    out, err = p.communicate(timeout=TIMEOUT)
    assert p.returncode == Exit.TERMINATED
    assert err.splitlines()[-1] == "bgtui: interrupted by SIGTERM"
    assert "Traceback" not in err
    recs = [json.loads(line) for line in out.splitlines()]
    exports = sorted((tmp_path / "o").iterdir())
    assert sorted(Path(r["out"]).name for r in recs) == [e.name for e in exports]
    assert 2 <= len(exports) < 40
    for e in exports:
        assert json.loads(e.read_text())["format"] == "bgtui.path/1"
    assert table_row(err, "all")[1] == str(len(exports))
    assert re.search(rf"interrupted: {len(exports)} of 40 runs written", err)


def test_a_killed_batch_resumes_without_redoing_finished_work(tmp_path):
    scen = suite(tmp_path, [(0, 15), (240, 255), (0, 255), (15, 240)] * 5)
    (tmp_path / "tmp").mkdir()
    env = dict(os.environ, TMPDIR=str(tmp_path / "tmp"))
    p = bgtui_process("--batch", "--scen", scen, *SLOW, "--workers", "2",
                      "--out", tmp_path / "o", env=env)
    wait_for_exports(tmp_path / "o", 3)
    p.kill()  # no clean-up at all: only the atomic writes protect the exports
    p.communicate(timeout=TIMEOUT)
    spools = list((tmp_path / "tmp").glob("bgtui-batch-*"))  # its workers' outcomes
    assert [s.name.startswith(f"bgtui-batch-{p.pid}-") for s in spools] == [True]
    done = {e.name: e.read_bytes() for e in (tmp_path / "o").glob("*.json")}
    assert 3 <= len(done) < 20
    for data in done.values():
        assert json.loads(data)["format"] == "bgtui.path/1"
    p = subprocess.run([sys.executable, "-m", "bgtui", "--batch", "--scen", str(scen), *SLOW,
                        "--workers", "2", "--out", str(tmp_path / "o"), "--resume"],
                       stdin=subprocess.DEVNULL, capture_output=True, text=True,
                       timeout=TIMEOUT * 3, env=env)
    assert p.returncode == Exit.OK, p.stderr
    assert list((tmp_path / "tmp").glob("bgtui-batch-*")) == []  # the killed one's too
    recs = [json.loads(line) for line in p.stdout.splitlines()]
    assert len(recs) == 20 and len(list((tmp_path / "o").iterdir())) == 20  # no leftovers
    assert f"({len(done)} found done by --resume)" in p.stderr
    for name, data in done.items():
        assert (tmp_path / "o" / name).read_bytes() == data  # finished work untouched


# -- progress -----------------------------------------------------------------------------------
def test_progress_is_a_plain_line_every_few_seconds_when_not_a_terminal(tmp_path, capsys,
                                                                        monkeypatch):
    from bgtui.batch import progress

    monkeypatch.setattr(progress, "PLAIN_EVERY", 0.05)
    scen = suite(tmp_path, [(0, 15), (240, 255)] * 3)
    code, _, err = run(capsys, "--batch", "--scen", scen, "--algorithm", "paper",
                       "--workers", "1", "--out", tmp_path / "o")
    assert code == Exit.OK
    lines = [x for x in err.splitlines() if x.startswith("bgtui: ") and " runs (" in x]
    assert lines, err
    for line in lines:
        assert re.fullmatch(r"bgtui: [0-6]/6 runs \([0-9.]+%\), [0-9.]+ runs/s, ETA "
                            r"(-|[0-9]+s|[0-9]+m[0-9]{2}s), [0-6] feasible", line), line


def test_progress_bar_on_a_terminal_shows_done_rate_eta_and_feasible():
    import io

    from rich.console import Console

    from bgtui.batch.progress import Progress

    screen = io.StringIO()
    console = Console(file=screen, force_terminal=True, width=120, color_system=None)
    with Progress(console, 10) as bar:
        for feasible in (True, False, None):
            bar.add(feasible)
        bar._bar.refresh()
        text = screen.getvalue()
    assert "3/10" in text and "runs/s" in text and "ETA" in text
    assert "1 feasible, 1 impossible" in text


def test_eta_text():
    from bgtui.batch.progress import eta_text

    assert [eta_text(v) for v in (None, float("inf"), 4.4, 65, 3600 * 2 + 60 * 5)] == [
        "-", "-", "4s", "1m05s", "2h05m"]
