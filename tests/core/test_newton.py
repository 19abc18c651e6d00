"""The final polish's Gauss-Newton: its Hessian, its banded system and solve, and its steps."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bgtui.core.algorithms import newton, objective
from bgtui.core.algorithms.layout import Layout
from bgtui.core.algorithms.objective import Objective
from bgtui.core.geometry.nearby import LocalDistance

OPEN = np.zeros((16, 16), dtype=bool)
BLOCKED = OPEN.copy()
BLOCKED[6:9, 6:9] = True


def _curve(n: int, seed: int, wiggle: float = 0.3) -> np.ndarray:
    rng = np.random.default_rng(seed)
    q = np.column_stack([np.linspace(1.0, 14.0, n), 5.0 + wiggle * rng.normal(size=n)])
    q[0], q[-1] = (1.0, 5.0), (14.0, 5.0)
    return q


def _dense(obj: Objective, h: np.ndarray) -> np.ndarray:
    """The (2N, 2N) Hessian over every coordinate, from the piece Hessians."""
    n = obj.n_ctrl
    out = np.zeros((2 * n, 2 * n))
    for kk, k in enumerate(obj.pieces.tolist()):
        out[2 * k : 2 * k + 8, 2 * k : 2 * k + 8] += h[kk]
    return out


def test_length_hessian_is_the_exact_second_derivative():
    obj = Objective(12, LocalDistance(OPEN, 1.0, 1), 0.3, None, 8)
    q = _curve(12, 1)
    _, g, h = obj.value_grad_hess(q, 0.0, 0.0)
    eps = 1e-6
    fd = np.zeros((24, 24))
    for v in range(24):
        dq = np.zeros(24)
        dq[v] = eps
        gp = obj.value_grad(q + dq.reshape(12, 2), 0.0, 0.0)[1]
        gm = obj.value_grad(q - dq.reshape(12, 2), 0.0, 0.0)[1]
        fd[:, v] = ((gp - gm) / (2 * eps)).ravel()
    assert np.abs(_dense(obj, h) - fd).max() < 1e-6
    assert np.array_equal(g, obj.value_grad(q, 0.0, 0.0)[1])


def test_value_gradient_and_piece_values_agree():
    obj = Objective(20, LocalDistance(BLOCKED, 1.0, 1), 0.4, 0.8, 8)
    q = _curve(20, 2, 1.5)
    f, g, h = obj.value_grad_hess(q, 50.0, 7.0)
    f2, g2 = obj.value_grad(q, 50.0, 7.0)
    assert f == f2 and np.array_equal(g, g2)
    assert obj.value(q, 50.0, 7.0) == pytest.approx(f, rel=1e-12)
    assert obj.piece_values(q, 50.0, 7.0).shape == (17,)


def _residuals(obj: Objective, q: np.ndarray, weight: float, kweight: float) -> np.ndarray:
    """The hinge terms as residuals r (objective = length + r @ r), from first principles: the
    distance of each constraint sample and the curvature from its derivatives."""
    from bgtui.core.algorithms.objective import sample_curvature
    _, _, pts, p1, p2 = obj._parts(q)
    d = obj.clear(pts)[0]
    short = np.maximum(obj.threshold - d, 0.0)
    kap = sample_curvature(p1, p2)[0]
    ex = np.maximum(np.abs(kap) - obj.kvec, 0.0)
    return np.concatenate([math.sqrt(weight) * short, math.sqrt(kweight) * ex])


def test_hinge_hessian_is_twice_the_residual_jacobian_squared(monkeypatch):
    """With only the violated samples in it (no look-ahead to samples near their limit), the
    Hessian is the length's exact one plus 2 J^T J of the hinge residuals, both taken here by
    finite differences."""
    from bgtui.core.algorithms import objective as objective_module
    monkeypatch.setattr(objective_module, "NEAR_LIMIT", 1.0)
    monkeypatch.setattr(objective_module, "NEAR_CLEARANCE", 0.0)
    n = 14
    obj = Objective(n, LocalDistance(BLOCKED, 1.0, 1), 0.4, 0.02, 8)
    q = _curve(n, 7, 0.0)
    q[1:-1, 0] += 0.037          # off the cell lines, where the distance's gradient flips
    q[:, 1] = 9.6 - np.interp(q[:, 0], [1, 7.5, 14], [0, 1.0, 0])  # into the block and bent
    weight, kweight = 30.0, 4.0
    r0 = _residuals(obj, q, weight, kweight)
    assert (r0[: len(obj.threshold)] > 0).sum() > 3 and (r0[len(obj.threshold):] > 0).sum() > 3
    eps = 1e-7
    jac = np.zeros((len(r0), 2 * n))
    for v in range(2 * n):
        dq = np.zeros(2 * n)
        dq[v] = eps
        jac[:, v] = (_residuals(obj, q + dq.reshape(n, 2), weight, kweight)
                     - _residuals(obj, q - dq.reshape(n, 2), weight, kweight)) / (2 * eps)
    length_only = Objective(n, LocalDistance(OPEN, 1.0, 1), 0.0, None, 8)
    want = _dense(length_only, length_only.value_grad_hess(q, 0.0, 0.0)[2]) + 2 * jac.T @ jac
    got = _dense(obj, obj.value_grad_hess(q, weight, kweight)[2])
    assert np.abs(got - want).max() <= 1e-5 * np.abs(want).max()


def test_every_accepted_step_lowers_the_objective(monkeypatch):
    """value_grad_hess is evaluated once at each accepted point: the objective there falls
    strictly, step after step."""
    obj = Objective(30, LocalDistance(BLOCKED, 1.0, 1), 0.2, 1.0, 8)
    q = _curve(30, 5, 0.0)
    q[:, 1] = 9.5 - np.interp(q[:, 0], [1, 7.5, 14], [0, 0.8, 0])
    seen = []
    real = obj.value_grad_hess

    def spy(qq, w, kw):
        seen.append(obj.value(qq, w, kw))
        return real(qq, w, kw)

    monkeypatch.setattr(obj, "value_grad_hess", spy)
    _run(newton.gauss_newton_steps(obj, Layout(q, None, None), q, 1e3, 1e3, 40))
    assert len(seen) > 5
    assert all(b < a for a, b in zip(seen, seen[1:]))


@pytest.mark.parametrize("headings", [(None, None), (0.3, None), (None, 1.0), (0.3, 1.0)])
def test_block_system_is_the_hessian_over_the_layout_variables(headings, monkeypatch):
    monkeypatch.setattr(newton, "BLOCK", 8)       # several blocks on a short curve
    n = 40
    obj = Objective(n, LocalDistance(BLOCKED, 1.0, 1), 0.3, 2.0, 8)
    q = _curve(n, 3, 1.0)
    h0, h1 = headings
    if h0 is not None:                            # as seeded: the point on its ray, ahead
        q[1] = q[0] + 0.8 * np.array([math.cos(h0), math.sin(h0)])
    if h1 is not None:
        q[-2] = q[-1] - 0.8 * np.array([math.cos(h1), math.sin(h1)])
    layout = Layout(q, *headings)
    system = newton._System(layout, obj.pieces)
    _, _, h = obj.value_grad_hess(q, 100.0, 1.0)
    d, u = system.assemble(h, q)
    nb, m, _ = d.shape
    full = np.zeros((nb * m, nb * m))
    for b in range(nb):
        full[b * m : (b + 1) * m, b * m : (b + 1) * m] = d[b]
        if b < nb - 1:
            full[b * m : (b + 1) * m, (b + 1) * m : (b + 2) * m] = u[b]
            full[(b + 1) * m : (b + 2) * m, b * m : (b + 1) * m] = u[b].T
    x0 = layout.pack(q)
    jac = np.zeros((2 * n, len(x0)))          # d(points) / d(packed variables), numerically
    for v in range(len(x0)):
        dx = np.zeros(len(x0))
        dx[v] = 1e-7
        jac[:, v] = ((layout.unpack(x0 + dx) - layout.unpack(x0 - dx)) / 2e-7).ravel()
    want = (jac.T @ _dense(obj, h) @ jac)[np.ix_(system.perm, system.perm)]
    got = full[: system.nvar, : system.nvar]
    assert np.abs(got - want).max() <= 1e-6 * np.abs(want).max()


@settings(max_examples=40, deadline=None)
@given(nb=st.integers(1, 6), m=st.integers(1, 7), seed=st.integers(0, 2**32 - 1))
def test_block_tridiagonal_solve_matches_a_dense_solve(nb, m, seed):
    rng = np.random.default_rng(seed)
    a = rng.normal(size=(nb * m, nb * m))
    band = np.abs(np.subtract.outer(np.arange(nb * m) // m, np.arange(nb * m) // m)) <= 1
    a = a * band
    spd = a @ a.T * band + nb * m * np.eye(nb * m)   # symmetric, diagonally dominant
    d = np.stack([spd[b * m : (b + 1) * m, b * m : (b + 1) * m] for b in range(nb)])
    u = np.stack([spd[b * m : (b + 1) * m, (b + 1) * m : (b + 2) * m]
                  for b in range(nb - 1)]) if nb > 1 else np.zeros((0, m, m))
    r = rng.normal(size=nb * m)
    x = newton.solve_block_tridiagonal(d, u, r)
    assert np.allclose(spd @ x, r, atol=1e-9)


def _run(gen):
    while True:
        try:
            next(gen)
        except StopIteration as stop:
            return stop.value


def test_steps_straighten_a_free_curve_to_the_chord():
    obj = Objective(30, LocalDistance(OPEN, 1.0, 1), 0.3, None, 8)
    q = _curve(30, 4, 0.5)
    out = _run(newton.gauss_newton_steps(obj, Layout(q, None, None), q, 1.0, 1.0, 60))
    assert obj.length(out) == pytest.approx(13.0, abs=1e-4)
    assert np.array_equal(out[0], q[0]) and np.array_equal(out[-1], q[-1])


@pytest.mark.parametrize("kmax", [None, 1.0])
def test_steps_never_raise_the_objective_and_push_the_curve_out_of_the_block(kmax):
    obj = Objective(30, LocalDistance(BLOCKED, 1.0, 1), 0.2, kmax, 8)
    q = _curve(30, 5, 0.0)
    q[:, 1] = 9.5 - np.interp(q[:, 0], [1, 7.5, 14], [0, 0.8, 0])  # dips 0.3 into the block
    layout = Layout(q, None, None)
    f = [obj.value(q, 1e3, 1e3)]
    cur = q
    for tries in (1, 2, 40, 5, 5):
        cur = _run(newton.gauss_newton_steps(obj, layout, cur, 1e3, 1e3, tries))
        f.append(obj.value(cur, 1e3, 1e3))
    assert all(b <= a for a, b in zip(f, f[1:]))
    before, after = obj.violation(q), obj.violation(cur)
    assert before[0] > 0.1 and after[0] + after[1] < 1e-3 * (before[0] + before[1])
    pts = obj._parts(cur)[2]                       # the constraint samples on the curve
    over = pts[(pts[:, 0] > 6.0) & (pts[:, 0] < 9.0)]
    assert len(over) and float(over[:, 1].min()) > 9.19   # back over the block's top


def test_a_heading_point_stays_on_its_ray():
    heading = math.radians(30.0)
    obj = Objective(20, LocalDistance(OPEN, 1.0, 1), 0.3, None, 8)
    q = _curve(20, 6, 0.4)
    q[1] = q[0] + 0.8 * np.array([math.cos(heading), math.sin(heading)])
    out = _run(newton.gauss_newton_steps(obj, Layout(q, heading, None), q, 1.0, 1.0, 30))
    ray = out[1] - out[0]
    assert abs(ray[0] * math.sin(heading) - ray[1] * math.cos(heading)) < 1e-12
    assert ray @ np.array([math.cos(heading), math.sin(heading)]) > 0
    assert obj.length(out) < obj.length(q)


def test_a_heading_point_outside_the_free_set_does_not_move():
    """A repair frees only the points near a violation; a heading's point among the others
    keeps its place (the pieces it would bend are not evaluated), and only the free points
    are variables."""
    n = 20
    heading = math.radians(20.0)
    q = _curve(n, 8, 0.4)
    q[1] = q[0] + 0.8 * np.array([math.cos(heading), math.sin(heading)])
    free = np.zeros(n, dtype=bool)
    free[8:12] = True
    layout = Layout(q, heading, None, free)
    assert layout.h0 is None and len(layout.pack(q)) == 8
    moved = layout.unpack(layout.pack(q) + 0.1)
    assert np.array_equal(moved[:8], q[:8]) and np.array_equal(moved[12:], q[12:])
    with_it = Layout(q, heading, None, np.r_[True, True, free[2:]])
    assert with_it.h0 is not None and len(with_it.pack(q)) == 9


@pytest.mark.parametrize("pieces", [[2, 3, 4], [1, 3, 5], [0], list(range(9))])
def test_a_piece_subsets_gradient_is_the_sum_of_its_pieces(pieces):
    """Contiguous subsets gather the gradient by slices, others by index: both are the sum of
    the one-piece objectives' gradients."""
    n = 12
    q = _curve(n, 9, 1.2)
    clear = LocalDistance(BLOCKED, 1.0, 1)
    obj = Objective(n, clear, 0.4, 0.8, 8, np.array(pieces))
    f, g = obj.value_grad(q, 40.0, 3.0)
    parts = [Objective(n, clear, 0.4, 0.8, 8, np.array([k])).value_grad(q, 40.0, 3.0)
             for k in pieces]
    assert f == pytest.approx(sum(p[0] for p in parts), rel=1e-12)
    assert np.allclose(g, sum(p[1] for p in parts), rtol=1e-12, atol=1e-12)
    assert (obj.first is not None) == (pieces == list(range(pieces[0], pieces[-1] + 1)))


@pytest.mark.parametrize("pieces", [None, np.arange(3, 37), np.r_[0:9, 20:30]])
def test_an_objective_in_chunks_adds_up_to_the_whole(pieces, monkeypatch):
    """A long curve's evaluation runs a chunk of pieces at a time, yielding between chunks
    (at --samples 32 one evaluation took up to 1.3 s on a 128x128 maze, unstoppable): the
    chunks' value is the whole one's exactly, their gradient and piece Hessians its own up to
    rounding, and every chunk is a step."""
    monkeypatch.setattr(objective, "CHUNK_SAMPLES", 40)         # 5 pieces of 8 samples
    n = 40
    q = _curve(n, 11, 1.5)
    obj = Objective(n, LocalDistance(BLOCKED, 1.0, 1), np.linspace(0.2, 0.5, n - 3), 0.8, 8,
                    pieces)
    whole = Objective(n, LocalDistance(BLOCKED, 1.0, 1), np.linspace(0.2, 0.5, n - 3), 0.8, 8,
                      pieces)
    chunks = obj.chunks()
    assert len(chunks) == -(-len(obj.pieces) // 5) > 1
    assert np.array_equal(np.concatenate([c.pieces for c in chunks]), obj.pieces)
    f, g, h = whole.value_grad_hess(q, 50.0, 7.0)
    steps, (fc, gc, hc) = _count(obj.value_grad_hess_steps(q, 50.0, 7.0))
    assert steps == len(chunks)
    assert fc == pytest.approx(f, rel=1e-12) and f > whole.length(q)    # penalties included
    assert np.allclose(gc, g, rtol=1e-12, atol=1e-12)
    assert np.allclose(hc, h, rtol=1e-12, atol=1e-12)
    steps, value = _count(obj.value_steps(q, 50.0, 7.0))
    assert steps == len(chunks) and value == whole.value(q, 50.0, 7.0)


def _count(gen):
    steps = 0
    while True:
        try:
            next(gen)
        except StopIteration as stop:
            return steps, stop.value
        steps += 1


def test_a_stage_of_quick_iterations_still_yields_every_tick(monkeypatch):
    """Each iteration's Hessian restarted the clock without yielding, so a stage whose
    iterations each took less than the tick never yielded (a warehouse robot's polish: 20
    of 9 ms, 180 ms in one step, which escape waited for)."""
    import time as time_module

    obj = Objective(30, LocalDistance(OPEN, 1.0, 1), 0.3, None, 8)
    real = obj.value_grad_hess_steps

    def slow(*args):
        time_module.sleep(0.02)                 # one chunk: no yields of its own
        return (yield from real(*args))

    monkeypatch.setattr(obj, "value_grad_hess_steps", slow)
    q = _curve(30, 4, 0.5)
    t0 = time_module.perf_counter()
    steps, _ = _count(newton.gauss_newton_steps(obj, Layout(q, None, None), q, 1.0, 1.0, 20,
                                                tick=0.05))
    elapsed = time_module.perf_counter() - t0
    assert elapsed > 0.2 and steps >= 2 + elapsed / 0.25


@settings(max_examples=40, deadline=None)
@given(seeds=st.lists(st.integers(0, 10_000), min_size=1, max_size=6),
       pieces=st.sampled_from([None, [2, 3, 4, 5], [0, 3, 7], [8]]),
       kmax=st.sampled_from([None, 0.8]), wiggle=st.floats(0.0, 2.5),
       per_piece=st.sampled_from([3, 8, 13]))
def test_many_polygons_at_once_are_each_what_one_alone_gives(seeds, pieces, kmax, wiggle,
                                                             per_piece):
    """The GA evaluates a family's children in one call: each value and gradient must be the
    one that polygon gets alone, bit for bit (the sums are taken per polygon, in the same
    order), through walls and out of the map, with and without a curvature limit, on any
    subset of pieces."""
    n = 12
    clear = LocalDistance(BLOCKED, 1.0, 1)
    obj = Objective(n, clear, np.linspace(0.2, 0.5, n - 3), kmax, per_piece,
                    None if pieces is None else np.array(pieces))
    qs = np.stack([_curve(n, s, wiggle) for s in seeds])
    qs[::2, :, 1] += 1.5                  # every other polygon through the block
    qs[1::3, 4:7, 1] -= 6.0               # and some out of the map (their samples come last)
    fs, gs = obj.value_grad_many(qs, 40.0, 3.0)
    assert len(fs) == len(seeds) and gs.shape == qs.shape
    for q, f, g in zip(qs, fs, gs):
        f1, g1 = obj.value_grad(q, 40.0, 3.0)
        assert f == f1 and np.array_equal(g, g1)


@settings(max_examples=40, deadline=None)
@given(n=st.integers(4, 40), batch=st.integers(1, 4), seed=st.integers(0, 2**32 - 1),
       subset=st.sampled_from(["all", "window", "scattered", "chunk"]),
       kmax=st.sampled_from([None, 0.8]))
def test_the_runs_of_pieces_give_each_pieces_own_products(n, batch, seed, subset, kmax):
    """Samples and gradients are made a run of pieces sharing a basis at a time (the two end
    pieces each side alone, the gradient in even blocks with odd runs' last piece alone); they
    must be what each piece's own (S, 4) by (4, 2) and (4, S) by (S, 2) products give, on
    every subset of pieces an objective is made for, and on the views it is cut into."""
    rng = np.random.default_rng(seed)
    k = n - 3
    pieces = {"all": None, "window": np.arange(k // 3, k - k // 4),
              "scattered": np.unique(rng.integers(0, k, max(1, k // 2))),
              "chunk": None}[subset]
    obj = Objective(n, LocalDistance(BLOCKED, 1.0, 1), 0.3, kmax, 5, pieces)
    if subset == "chunk":
        lo = int(rng.integers(0, k))
        obj = obj._view(lo, int(rng.integers(lo + 1, k + 1)))
    qs = rng.normal(0.0, 20.0, (batch, n, 2))
    np.testing.assert_allclose(obj._samples(qs), obj.w @ qs[:, obj.idx], rtol=1e-13,
                               atol=1e-11)
    gy = rng.normal(0.0, 1.0, (batch, len(obj.pieces), obj.w.shape[1], 2))
    np.testing.assert_allclose(obj._gather(gy), obj.wt @ gy, rtol=1e-13, atol=1e-12)


def _rosenbrock(shift: float):
    """A Rosenbrock valley (value, gradient) whose start may sit where it is not finite."""
    def fun(x: np.ndarray) -> tuple[float, np.ndarray]:
        a, b = x[0] - shift, x[1]
        with np.errstate(over="ignore", invalid="ignore"):
            f = float((1 - a) ** 2 + 100 * (b - a * a) ** 2)
            g = np.array([-2 * (1 - a) - 400 * a * (b - a * a), 200 * (b - a * a)])
        if not math.isfinite(f):
            return math.inf, g
        return f, g
    return fun


@pytest.mark.parametrize("group", [None, 2])
@pytest.mark.parametrize("iters", [0, 1, 7, 60])
def test_lbfgs_in_lockstep_takes_each_runs_own_steps(iters, group):
    """Runs in lockstep share evaluations only: every run ends where it ends alone, value
    for value, including one whose start is not finite and runs that stop early. In groups,
    each call takes at most a group, and the driver can yield before every call (a big
    population's round is many calls: it must not run them all unstoppably)."""
    starts = [np.array([-1.2, 1.0]), np.array([3.0, -2.0]), np.array([1e200, 1e200]),
              np.array([1.0, 1.0]), np.array([0.5, 40.0])]
    funs = [_rosenbrock(s) for s in (0.0, 0.5, 0.0, 0.0, -1.0)]
    rounds = []

    def many(runs, xs):
        rounds.append(list(runs))
        return [funs[i](x) for i, x in zip(runs, xs)]

    gen = objective.lbfgs_many_steps(many, starts, iters, tick=0.0 if group else math.inf,
                                     group=group)
    yields = 0
    try:
        while True:
            next(gen)
            yields += 1
    except StopIteration as stop:
        together = stop.value
    if group:
        assert max(len(r) for r in rounds) <= group and yields == len(rounds)
        rounds = [sum(rounds[:3], [])] + rounds[3:]         # the first round: three calls
    alone = [objective.lbfgs(f, x, iters) for f, x in zip(funs, starts)]
    for (x, f), (x1, f1) in zip(together, alone):
        assert np.array_equal(x, x1) and (f == f1 or (math.isinf(f) and math.isinf(f1)))
    assert rounds[0] == [0, 1, 2, 3, 4]                    # every start evaluated, once
    assert all(2 not in r for r in rounds[1:])              # the non-finite start stops there
    if iters == 60:
        assert len(rounds[-1]) < len(starts)                # some ran out before others
        assert together[0][1] < 1e-3                        # and it did minimise
