"""The lower bound on the shared real maps (../shared/maps, see its README): the any-angle
shortest path never exceeds the optimal 8-connected length each MovingAI .scen query carries
(an 8-connected path without corner cutting is one of the paths it measures), and never the
straight line."""

from pathlib import Path

import numpy as np
import pytest

from bgtui.core.geometry import shortest
from bgtui.core.geometry.workspace import Workspace
from bgtui.io.maps import load_document, load_scen

SHARED = Path(__file__).resolve().parents[3] / "shared" / "maps" / "movingai"
SCENS = sorted(SHARED.glob("*.scen"))


def test_the_shared_scenarios_are_there():
    assert len(SCENS) >= 4


@pytest.mark.parametrize("scen", SCENS, ids=lambda p: p.stem)
def test_the_any_angle_bound_never_exceeds_the_octile_optimum(scen):
    grid = load_document(scen.with_name(scen.name.split("-random")[0] + ".map")).grid
    ws = Workspace(grid.occupied)
    queries = load_scen(scen)
    rng = np.random.default_rng(0)
    picked = [queries[i] for i in rng.choice(len(queries), 25, replace=False)]
    picked += sorted(queries, key=lambda q: -q.optimal)[:3]        # and the longest ones
    for q in picked:
        s = (q.start[0] + 0.5, q.start[1] + 0.5)
        t = (q.goal[0] + 0.5, q.goal[1] + 0.5)
        bound = shortest.run(shortest.lower_bound_path(ws, s, t, 0.0))
        assert bound is not None and bound.exact
        # the .scen value is rounded to 8 decimals
        assert bound.length <= q.optimal + 1e-7, (q, bound.length)
        assert bound.length >= np.hypot(t[0] - s[0], t[1] - s[1]) - 1e-9
