"""The bgtui.path/1 export: the bytes are the contract, and every figure is the curve's own."""

import dataclasses
import hashlib
import json
import math
import re

import numpy as np
import pytest
from syrupy.extensions.single_file import SingleFileSnapshotExtension, WriteMode

from bgtui.core.curves import bezier
from bgtui.core.geometry.collision import certify
from bgtui.core.model.config import PlanConfig
from bgtui.core.engine import Planner
from bgtui.core.model.grid import Grid
from bgtui.core.model.problem import Problem
from bgtui.io import export


class JSONSnapshot(SingleFileSnapshotExtension):
    _write_mode = WriteMode.TEXT
    _file_extension = "json"


GRID = Grid.from_rows([
    "........",
    "..@@....",
    "..@@..@.",
    "......@.",
], name="golden")


def golden_result(curve: str = "polyline"):
    prob = Problem(GRID, (0, 0), (7, 3))
    cfg = PlanConfig.for_algorithm("paper", population=8, generations=3, control_points=2,
                                   samples=20, curve=curve, seed=3)
    r = Planner(prob, cfg).run_to_end()
    # timings are the only thing that varies between runs
    return dataclasses.replace(r, timings={k: 0.0 for k in r.timings})


def _to_12_digits(text: str) -> str:
    """The export's text with every decimal fraction rounded to 12 significant digits:
    numpy's arccos (in the smoothness) and libm differ in the last bit between CPUs (AVX2
    and AVX-512 machines gave 0.25649491771004446 and ...435), and the bytes must not depend
    on the machine that made the snapshot; everything else is compared as written."""
    return re.sub(r"-?\d+\.\d+(?:e[-+]?\d+)?",
                  lambda m: repr(float(f"{float(m[0]):.12g}")), text)


def test_polyline_export_bytes_are_stable(snapshot):
    text = export.dumps(golden_result())
    decimals = re.findall(r"-?\d+\.\d+(?:e[-+]?\d+)?", text)
    assert decimals and all(d == repr(float(d)) for d in decimals)  # as Python writes them
    assert _to_12_digits(text) == snapshot(extension_class=JSONSnapshot)


def test_a_polyline_export_writes_null_curvature_at_every_corner_and_only_there():
    """A polyline turns on the spot at its joins: the samples there have unbounded
    curvature, written as null (the geometry audit found 0.0, the piece before's, at all 7
    corners of a paper-map plan); everywhere else it is 0. A corner is where the heading
    changes from one sample to the next (a sample at a join has the incoming heading)."""
    from bgtui.io.bundled import path_of
    from bgtui.io.maps import load_document

    grid = load_document(path_of("paper_fig2.map")).grid
    cfg = PlanConfig.for_algorithm("paper", curve="polyline", seed=7)
    doc = json.loads(export.dumps(Planner(Problem(grid, (0, 0), (15, 15)), cfg).run_to_end()))
    samples = doc["samples"]
    turns = {i for i in range(len(samples) - 1)
             if abs(samples[i + 1]["heading"] - samples[i]["heading"]) > 1e-9}
    nulls = {i for i, sample in enumerate(samples) if sample["curvature"] is None}
    assert len(turns) >= 3 and nulls == turns
    assert all(sample["curvature"] == 0.0 for i, sample in enumerate(samples) if i not in nulls)
    assert doc["metrics"]["max_curvature"] is None


def test_export_figures_are_what_the_curve_really_has(tmp_path):
    r = golden_result("bezier")
    out = tmp_path / "p.json"
    export.write(r, str(out))
    doc = json.loads(out.read_text())
    segs = [np.array(s) for s in doc["segments"]]
    path = bezier.Path(tuple(segs))
    assert doc["length"] == pytest.approx(path.length(), rel=1e-12)
    assert doc["feasible"] == certify(path, GRID).feasible
    assert doc["max_curvature"] == pytest.approx(path.max_abs_curvature(), rel=1e-9)
    s = doc["samples"]
    assert s[0]["s"] == 0.0 and s[-1]["s"] == pytest.approx(doc["length"], rel=1e-9)
    assert (s[-1]["x"], s[-1]["y"]) == (75.0, 35.0)
    assert max(abs(x["curvature"]) for x in s) <= doc["max_curvature"] * (1 + 1e-9)
    cells = bytes(int(v) for row in GRID.occupied.tolist() for v in row)   # row 0 first
    assert doc["map"] == {"name": "golden", "width": 8, "height": 4, "cell_size": 10.0,
                          "origin": [0.0, 0.0],
                          "occupancy_sha256": hashlib.sha256(cells).hexdigest()}
    walled = GRID.occupied.copy()
    walled[2, 5] = not walled[2, 5]                       # one cell more or less: another one
    assert export.occupancy_digest(Grid(walled)) != doc["map"]["occupancy_sha256"]
    assert len(doc["planner"]["history"]) == 4
    assert doc["planner"]["parameters"]["population"] == 8


def test_map_origin_shifts_every_exported_coordinate(tmp_path):
    grid = Grid(GRID.occupied, cell_size=0.5, origin=(-2.0, 3.0), name="ros")
    prob = Problem(grid, (0, 0), (7, 3))
    cfg = PlanConfig.for_algorithm("paper", population=6, generations=2, control_points=2,
                                   curve="polyline", seed=1)
    doc = export.to_document(Planner(prob, cfg).run_to_end())
    assert doc["start"]["x"] == pytest.approx(-2.0 + 0.25)
    assert doc["start"]["y"] == pytest.approx(3.0 + 0.25)
    assert doc["segments"][0][0] == [doc["start"]["x"], doc["start"]["y"]]
    assert doc["goal"]["cell"] == 7 + 3 * 8


def test_a_map_named_with_bytes_that_are_not_utf8_exports_a_valid_name():
    """A file name that is not UTF-8 reaches Python with lone surrogates; the export's map
    name holds U+FFFD for them, so the export is valid Unicode (it held ``n\\udce9``, which
    Python could not encode to UTF-8 and jq read as U+FFFD)."""
    name = b"n\xe9-\xff".decode("utf-8", "surrogateescape")
    grid = Grid(GRID.occupied, name=name)
    cfg = PlanConfig.for_algorithm("paper", population=6, generations=2, control_points=2,
                                   curve="polyline", seed=1)
    text = export.dumps(Planner(Problem(grid, (0, 0), (7, 3)), cfg).run_to_end())
    assert json.loads(text)["map"]["name"] == "n\ufffd-\ufffd"
    text.encode("utf-8")                                 # no lone surrogate left anywhere


def test_a_failed_write_leaves_the_old_file(tmp_path, monkeypatch):
    out = tmp_path / "p.json"
    out.write_text("old")
    r = golden_result()
    monkeypatch.setattr(export, "dumps", lambda *_: (_ for _ in ()).throw(OSError("disk")))
    with pytest.raises(OSError):
        export.write(r, str(out))
    assert out.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["p.json"]


def test_non_finite_values_are_written_as_null():
    r = dataclasses.replace(golden_result(), lower_bound=math.inf, max_curvature=math.inf)
    doc = json.loads(export.dumps(r))
    assert doc["lower_bound"] is None and doc["gap"] is None and doc["max_curvature"] is None


@pytest.mark.parametrize("curve", ["polyline", "bezier"])
def test_the_plan_digest_is_the_same_for_a_document_and_its_file(curve):
    """A batch worker marks its SVGs with the digest of the document it writes, and --resume
    compares it with the digest of the file read back: the two must agree (also with the
    units a ROS map adds), and what measures time must not enter it."""
    import json

    result = golden_result(curve)
    for units in (None, "m"):
        doc = export.to_document(result, units)
        read = json.loads(export.dumps(result, units))
        assert export.plan_digest(doc) == export.plan_digest(read)
        read["planner"]["timings"] = {"total": 123.0}
        read["metrics"]["time"] = 123.0
        assert export.plan_digest(doc) == export.plan_digest(read)
        read["length"] += 1e-9
        assert export.plan_digest(doc) != export.plan_digest(read)
