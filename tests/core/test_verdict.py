"""Verdicts judged a few segments a step (``judge_steps``) are the verdicts on the whole path.

The engine judges long paths in chunks so that a cancel never waits long; where the chunks
fall must not change what is decided: feasibility, the clearance a clear path keeps, the
curvature bound an acceptable path is proven within. A failure may be reported for a different
segment than the whole-path certifier happens to find first, but it must be a real one.
"""

from __future__ import annotations

import numpy as np
import pytest

from bgtui.core.curves.bezier import Path, composite_c2
from bgtui.core.curves.curvature import certify_curvature
from bgtui.core.geometry.collision import certify
from bgtui.core.geometry.obstacles import Obstacles
from bgtui.core.verdict import judge, judge_steps

RNG = np.random.default_rng(3)
OCC = RNG.random((16, 16)) < 0.12
OCC[:5] = False                      # a free band along the bottom, where paths can be clear
OBSTACLES = Obstacles(OCC, 1.0)
# paths across the whole map (nearly all collide) and along the band (most are clear)
PATHS = [composite_c2(RNG.random((int(RNG.integers(3, 12)), 2)) * scale + 0.5, 5)
         for scale in ([15.0, 15.0], [15.0, 2.0]) for _ in range(15)]


def stepped(path, clearance, limit, chunk):
    steps = judge_steps(path, OBSTACLES, clearance, limit, chunk=chunk)
    judged = []
    while True:
        try:
            judged.append(next(steps))
        except StopIteration as stop:
            return stop.value, judged


@pytest.mark.parametrize("clearance, limit", [(0.0, None), (0.2, None), (0.0, 0.5),
                                              (0.2, 5.0)])
@pytest.mark.parametrize("chunk", [1, 2, 3, 7])
def test_chunks_decide_what_the_whole_path_decides(clearance, limit, chunk):
    kinds = set()
    for path in PATHS:
        whole = judge(path, OBSTACLES, clearance, limit)
        verdict, judged = stepped(path, clearance, limit, chunk)
        n = len(path.segments)
        assert judged == list(range(chunk, n, chunk))            # progress, chunk by chunk
        assert (verdict.collision_free, verdict.curvature_ok) == (whole.collision_free,
                                                                  whole.curvature_ok)
        kinds.add((whole.collision_free, whole.curvature_ok))
        if whole.collision_free:
            assert verdict.collision.min_clearance == pytest.approx(
                whole.collision.min_clearance, abs=1e-12)
        else:                                 # the segment named really is in collision
            k = verdict.collision.segment
            assert not certify(Path([path.segments[k]]), OBSTACLES, clearance=clearance).feasible
        if limit is not None and whole.curvature_ok:
            assert verdict.curvature.bound == pytest.approx(whole.curvature.bound, rel=1e-12)
        elif limit is not None and verdict.curvature.segment is not None:
            k = verdict.curvature.segment
            assert not certify_curvature(Path([path.segments[k]]), limit).ok
    # the cases are not all alike: some paths collide, some keep the clearance
    assert {k[0] for k in kinds} == {True, False}
