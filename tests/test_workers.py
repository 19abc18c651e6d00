"""Every core, then a cluster (issue 9): a process pool and a real Dask LocalCluster on
loopback give the records and exports of a sequential run, byte for byte apart from timings."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

from bgtui.cli import Exit, main

ROOT = Path(__file__).resolve().parents[1]
MAPS = Path(__file__).resolve().parents[2] / "shared" / "maps" / "movingai"  # ../shared
SETTINGS = ["--algorithm", "paper", "--population", "30", "--generations", "8", "--quiet"]


def den_suite(tmp_path: Path, queries: int = 8) -> Path:
    """The first queries of the shipped den312d scenario, beside a copy of its map."""
    (tmp_path / "den312d.map").write_bytes((MAPS / "den312d.map").read_bytes())
    lines = (MAPS / "den312d-random-1.scen").read_text().splitlines()
    scen = tmp_path / "den.scen"
    scen.write_text("\n".join(lines[: queries + 1]) + "\n")
    return scen


def batch(capsys, tmp_path: Path, scen: Path, out: str, *extra) -> tuple[list[dict], dict]:
    code = main(["--batch", "--scen", str(scen), *SETTINGS, "--out", str(tmp_path / out),
                 *map(str, extra)])
    stdout, err = capsys.readouterr()
    assert code == Exit.OK, err
    records = [json.loads(line) for line in stdout.splitlines()]
    exports = {p.name: timeless(json.loads(p.read_text()))
               for p in sorted((tmp_path / out).iterdir())}
    return [timeless(r) | {"out": Path(r["out"]).name} for r in records], exports


def timeless(doc: dict) -> dict:
    """A record or an export without what measures time."""
    doc = dict(doc)
    doc.pop("time", None)
    if "planner" in doc:
        doc["planner"] = {k: v for k, v in doc["planner"].items() if k != "timings"}
        doc["metrics"] = {k: v for k, v in doc["metrics"].items() if k != "time"}
    return doc


def test_worker_counts_give_the_sequential_records_and_exports(tmp_path, capsys):
    scen = den_suite(tmp_path)
    sequential = batch(capsys, tmp_path, scen, "w1", "--workers", "1")
    assert len(sequential[0]) == 8 and len(sequential[1]) == 8
    for workers in ("2", "3"):
        assert batch(capsys, tmp_path, scen, f"w{workers}", "--workers", workers) == sequential


def test_dask_local_cluster_gives_the_sequential_records_and_exports(tmp_path, capsys):
    import distributed  # noqa: F401  (never skipped: the test extra installs Dask)

    scen = den_suite(tmp_path, 6)
    sequential = batch(capsys, tmp_path, scen, "seq", "--workers", "1")
    on_dask = batch(capsys, tmp_path, scen, "dask", "--dask", "local", "--workers", "2")
    assert on_dask == sequential


def test_dask_at_an_address_sends_each_map_once_per_worker(tmp_path, capsys):
    from distributed import LocalCluster, wait

    from bgtui.batch.work import DaskRunner, Job, plan
    from bgtui.core.model.config import PlanConfig
    from bgtui.io.maps import load_scen, load_map

    scen = den_suite(tmp_path, 4)
    grid = load_map(tmp_path / "den312d.map")
    cfg = PlanConfig.for_algorithm("paper", population=30, generations=8)
    jobs = [Job(0, (q.start, q.goal), cfg) for q in load_scen(scen)]
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=False, protocol="tcp",
                      host="127.0.0.1", dashboard_address=None) as cluster:
        runner = DaskRunner({0: grid}, cluster.scheduler_address, 1)
        (key,) = [f.key for f in runner.maps.values()]
        held = runner.client.has_what()
        assert len(held) == 2 and all(keys == (key,) for keys in held.values())  # broadcast
        futures = [runner.client.submit(plan, runner.maps[0], job, pure=False) for job in jobs]
        wait(futures)
        deps = runner.client.run_on_scheduler(
            lambda dask_scheduler: {k: sorted(d.key for d in ts.dependencies)
                                    for k, ts in dask_scheduler.tasks.items()})
        assert all(deps[f.key] == [key] for f in futures)  # each task takes the map's key
        outcomes = [f.result() for f in futures]
        runner.close()
    local = [plan(grid, job) for job in jobs]
    assert [timeless(json.loads(o.text)) for o in outcomes] == \
        [timeless(json.loads(o.text)) for o in local]


def test_a_remote_scheduler_gives_the_sequential_records(tmp_path, capsys):
    from distributed import LocalCluster

    scen = den_suite(tmp_path, 4)
    sequential = batch(capsys, tmp_path, scen, "seq", "--workers", "1")
    with LocalCluster(n_workers=1, threads_per_worker=2, processes=False, protocol="tcp",
                      host="127.0.0.1", dashboard_address=None) as cluster:
        got = batch(capsys, tmp_path, scen, "dask", "--dask", cluster.scheduler_address)
    assert got == sequential


def test_dask_without_the_extra_is_one_line(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)  # as if not installed
    scen = den_suite(tmp_path, 2)
    code = main(["--batch", "--scen", str(scen), *SETTINGS, "--dask", "local",
                 "--out", str(tmp_path / "o")])
    out, err = capsys.readouterr()
    assert code == Exit.USAGE and out == ""
    assert err == ("bgtui: error: --dask needs Dask's distributed scheduler: pip install "
                   "'bgtui[dask]'\n")


def test_an_unreachable_scheduler_is_one_line(tmp_path, capsys):
    scen = den_suite(tmp_path, 2)
    code = main(["--batch", "--scen", str(scen), *SETTINGS, "--dask", "tcp://127.0.0.1:9",
                 "--out", str(tmp_path / "o")])
    out, err = capsys.readouterr()
    assert code == Exit.USAGE and out == ""
    assert err.startswith("bgtui: error: --dask tcp://127.0.0.1:9: cannot reach the "
                          "scheduler: ") and len(err.splitlines()) == 1


@pytest.mark.parametrize("argv, words", [
    (["--workers", "0"], "--workers must be an integer in 1..1024, got 0"),
    (["--dask", "tcp://127.0.0.1:9", "--workers", "2"], "--workers goes with --dask local"),
])
def test_bad_worker_settings_are_one_line(tmp_path, capsys, argv, words):
    scen = den_suite(tmp_path, 2)
    code = main(["--batch", "--scen", str(scen), *SETTINGS, *argv, "--out", str(tmp_path / "o")])
    out, err = capsys.readouterr()
    assert code == Exit.USAGE and out == "" and words in err and len(err.splitlines()) == 1


@pytest.mark.parametrize("signum, code", [("SIGINT", Exit.INTERRUPTED), ("SIGHUP", Exit.HANGUP),
                                          ("SIGTERM", Exit.TERMINATED)])
def test_a_signal_to_the_whole_group_of_a_dask_local_batch_is_one_line(tmp_path, signum, code):
    """Ctrl+C reaches the batch and the LocalCluster's worker processes: tracebacks came with
    the batch's line, a graceful close waited for the workers' plans, and the scheduler logged
    an ERROR for the maps lost with them. Once the workers run (a plan is written), only the
    batch's line comes, and an aborted batch stops its workers at once."""
    import os
    import signal
    import subprocess
    import time

    runs = tmp_path / "runs"
    p = subprocess.Popen(
        [sys.executable, "-m", "bgtui", "--batch", str(ROOT / "maps" / "paper_fig2.map"),
         "--start", "0", "--goal", "15", "--algorithm", "paper", "--generations", "150",
         "--population", "200", "--runs", "12", "--dask", "local", "--workers", "2",
         "--out", str(runs)],
        stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        start_new_session=True)
    deadline = time.monotonic() + 120
    while not list(runs.glob("*.json")) and time.monotonic() < deadline:
        time.sleep(0.02)                     # the cluster is up once a plan is written
    os.killpg(p.pid, getattr(signal, signum))
    out, err = p.communicate(timeout=120)
    assert p.returncode == code
    said = "bgtui: interrupted" + ("" if signum == "SIGINT" else f" by {signum}")
    assert err.splitlines()[-1] == said and "Traceback" not in err and "ERROR" not in err, err
    exports = sorted(runs.glob("*.json"))
    assert len(out.splitlines()) == len(exports)  # every export its line, and no other


def hooked(tmp_path: Path, code: str, **extra: str) -> dict[str, str]:
    """An environment whose Python processes (a batch, its forkserver and workers) run
    ``code`` first, as a ``sitecustomize`` in ``tmp_path``."""
    import os

    (tmp_path / "sitecustomize.py").write_text(code)
    return dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(tmp_path), *filter(None, [os.environ.get("PYTHONPATH")])]), **extra)


# A pipe takes a write of at most PIPE_BUF bytes whole or not at all; a longer message goes in
# pieces when the reader is slow. This makes every longer message go in slow pieces, in a
# pool's workers as in the batch, and the run of seed 0 (the batch's first line) wait before
# it sends, so that other workers are half-way through sending theirs when it arrives.
_SLOW_PIPE = '''
import multiprocessing.connection as connection, time
_send = connection.Connection._send
def _send_in_pieces(self, buf, *rest):
    if len(buf) <= 4096:
        return _send(self, buf, *rest)
    if b'"seed": 0,' in buf:
        time.sleep(1.0)
        return _send(self, buf, *rest)
    for i in range(0, len(buf), 4096):
        _send(self, buf[i:i + 4096], *rest)
        time.sleep(0.5)
connection.Connection._send = _send_in_pieces
'''


def test_a_pooled_batch_stopped_while_workers_send_their_results_ends(tmp_path):
    """The reader of stdout goes away after the first line. The batch stops its workers, and
    those that were sending a result left half a message in the pool's result pipe; the pool's
    thread waited for the rest for ever, and so did the batch (CI timed out on it). Workers
    now leave their outcomes in files and send a few bytes."""
    import os
    import signal
    import subprocess

    env = hooked(tmp_path, _SLOW_PIPE)
    p = subprocess.Popen(
        [sys.executable, "-m", "bgtui", "--batch", str(ROOT / "maps" / "paper_fig2.map"),
         "--start", "0", "--goal", "15", "--algorithm", "paper", "--population", "20",
         "--generations", "5", "--runs", "8", "--workers", "4",
         "--out", str(tmp_path / "runs"), "--quiet"],
        stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env,
        start_new_session=True)
    p.stdout.close()  # as `| head -0` would
    try:
        _, err = p.communicate(timeout=30)
    except subprocess.TimeoutExpired:
        os.killpg(p.pid, signal.SIGKILL)
        p.communicate()
        pytest.fail("the batch did not end after its stdout was closed")
    assert p.returncode == Exit.BROKEN_PIPE and err == b""
    assert 1 <= len(list((tmp_path / "runs").iterdir())) < 8



def test_a_hang_up_while_the_pool_starts_stops_the_pool(tmp_path, capsys, monkeypatch):
    """SIGHUP is held while the pool starts and acted on once it is up. Raised there, it left
    the half-made pool running, to Python's exit handlers, which raced the pool's thread and
    printed an OSError traceback (Bad file descriptor) after the batch's line, 3 times in 8."""
    import multiprocessing
    import os
    import signal
    import threading
    from concurrent.futures import ProcessPoolExecutor

    submit = ProcessPoolExecutor.submit

    def hung_up_on(self, fn, *args, **kwargs):
        if fn.__name__ == "_ready":  # the first job, which waits for the pool to be up
            os.kill(os.getpid(), signal.SIGHUP)
        return submit(self, fn, *args, **kwargs)

    monkeypatch.setattr(ProcessPoolExecutor, "submit", hung_up_on)
    code = main(["--batch", str(ROOT / "maps" / "paper_fig2.map"), "--start", "0", "--goal",
                 "15", *SETTINGS, "--runs", "4", "--workers", "2", "--out",
                 str(tmp_path / "runs")])
    out, err = capsys.readouterr()
    assert (code, err, out) == (Exit.HANGUP, "bgtui: interrupted by SIGHUP\n", "")
    workers = [c for c in multiprocessing.active_children() if c.is_alive()]
    pool_threads = [t for t in threading.enumerate()
                    if type(t).__name__ == "_ExecutorManagerThread" and t.is_alive()]
    assert workers == [] and pool_threads == []


def pooled(tmp_path: Path, out: str, env: dict | None = None):
    import subprocess

    return subprocess.run(
        [sys.executable, "-m", "bgtui", "--batch", str(ROOT / "maps" / "paper_fig2.map"),
         "--start", "0", "--goal", "15", "--algorithm", "paper", "--population", "20",
         "--generations", "5", "--runs", "4", "--workers", "2", "--out", str(tmp_path / out),
         "--quiet"], stdin=subprocess.DEVNULL, capture_output=True, text=True, env=env,
        timeout=60)


def test_only_the_spools_of_batches_that_are_gone_are_removed(tmp_path):
    """A batch holds a lock on its spool for its life: another batch, in another container
    or on another host sharing TMPDIR, cannot see its process id, and removed a live batch's
    spool (which then failed on its missing outcomes). Nor is anything else of that name
    touched: a folder holding anything but a spool's files, or of a near name, stays."""
    import fcntl
    import os

    tmp = tmp_path / "tmp"
    tmp.mkdir()
    live, dead = tmp / "bgtui-batch-999999999-abcd_123", tmp / "bgtui-batch-999999998-abcd_123"
    users = [tmp / "bgtui-batch-999999997-mydata", tmp / "bgtui-batch-999999996-abcdefgh"]
    for spool in (live, dead, *users):
        spool.mkdir()
    for spool in (live, dead):
        (spool / "lock").touch()
        (spool / "3.pickle").write_bytes(b"half an outcome")
    (users[0] / "lock").touch()
    (users[1] / "lock").touch()
    (users[1] / "archive.pickle").mkdir()
    (users[1] / "archive.pickle" / "notes.txt").write_text("mine")
    with open(live / "lock") as held:
        fcntl.flock(held, fcntl.LOCK_EX)        # as the live batch does, wherever it runs
        p = pooled(tmp_path, "runs", dict(os.environ, TMPDIR=str(tmp)))
        assert p.returncode == Exit.OK, p.stderr
        assert sorted(tmp.glob("bgtui-batch-*")) == sorted([live, *users])
        assert (live / "3.pickle").read_bytes() == b"half an outcome"
    assert (users[1] / "archive.pickle" / "notes.txt").read_text() == "mine"


_FULL_TMPDIR = '''
import errno, os, pickle
_dump = pickle.dump
def dump(obj, file, *args, **kwargs):
    if "bgtui-batch-" in getattr(file, "name", ""):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
    return _dump(obj, file, *args, **kwargs)
pickle.dump = dump
'''


def test_a_full_tmpdir_is_an_output_error(tmp_path):
    """A worker that cannot leave its outcome in TMPDIR (full) is an output error that says
    what to do, not an internal error."""

    env = hooked(tmp_path, _FULL_TMPDIR, TMPDIR=str(tmp_path))
    p = pooled(tmp_path, "runs", env)
    assert p.returncode == Exit.OUTPUT and p.stdout == ""
    assert p.stderr.startswith(f"bgtui: error: cannot hand a plan back from a worker "
                               f"({tmp_path}/bgtui-batch-")
    assert p.stderr.endswith(".pickle): No space left on device; set TMPDIR to a short, "
                             "writable folder with room, or plan with --workers 1\n")
    assert list(tmp_path.glob("bgtui-batch-*")) == [] and list(tmp_path.glob("runs/*")) == []


def test_no_folder_for_the_workers_results_is_an_output_error(tmp_path, capsys, monkeypatch):
    import errno
    import tempfile

    def refused(*args, **kwargs):
        raise PermissionError(errno.EACCES, "Permission denied", "/scratch/bgtui-batch-1-x")

    monkeypatch.setattr(tempfile, "mkdtemp", refused)
    code = main(["--batch", str(ROOT / "maps" / "paper_fig2.map"), "--start", "0", "--goal",
                 "15", *SETTINGS, "--runs", "4", "--workers", "2", "--out",
                 str(tmp_path / "runs")])
    out, err = capsys.readouterr()
    assert (code, out) == (Exit.OUTPUT, "")
    assert err == ("bgtui: error: cannot make a folder for the workers' results "
                   "(/scratch/bgtui-batch-1-x): Permission denied; set TMPDIR to a short, "
                   "writable folder with room, or plan with --workers 1\n")


def test_a_tmpdir_too_long_for_the_pools_socket_is_an_output_error(tmp_path):
    """multiprocessing's forkserver listens on a socket in TMPDIR, whose path may have at most
    107 bytes: a longer one was an internal error."""
    import os

    tmp = tmp_path / ("t" * 100)
    tmp.mkdir()
    p = pooled(tmp_path, "runs", dict(os.environ, TMPDIR=str(tmp)))
    assert p.returncode == Exit.OUTPUT and p.stdout == ""
    assert p.stderr == ("bgtui: error: cannot start the worker processes: AF_UNIX path too "
                        "long; set TMPDIR to a short, writable folder with room, or plan with "
                        "--workers 1\n")
    assert list(tmp.glob("bgtui-batch-*")) == []


# the batch cannot start the process server (fork_exec fails as it does at a process limit),
# or the process server cannot fork the workers
_NO_SERVER = '''
import errno, os, multiprocessing.util as util
def spawnv_passfds(*args, **kwargs):
    raise BlockingIOError(errno.EAGAIN, os.strerror(errno.EAGAIN))
util.spawnv_passfds = spawnv_passfds
'''
_NO_WORKERS = '''
import errno, os
def fork():
    raise BlockingIOError(errno.EAGAIN, os.strerror(errno.EAGAIN))
os.fork = fork
'''


@pytest.mark.parametrize("hook, says", [
    (_NO_SERVER, "Resource temporarily unavailable"),
    (_NO_WORKERS, "the process server could not fork them (a process or memory limit?)")],
    ids=["no process server", "no workers"])
def test_a_refused_worker_process_says_so_not_to_set_tmpdir(tmp_path, hook, says):
    """A process limit while the pool starts is not TMPDIR's fault (the line said to set
    TMPDIR), nor an internal error (the forkserver's failure to fork was an EOFError): the
    line says what was refused and to use fewer workers."""
    env = hooked(tmp_path, hook, TMPDIR=str(tmp_path))
    p = pooled(tmp_path, "runs", env)
    assert p.returncode == Exit.FAILURE and p.stdout == ""
    assert p.stderr == (f"bgtui: error: cannot start the worker processes: {says}; plan with "
                        f"fewer --workers, or --workers 1\n")
    assert list(tmp_path.glob("bgtui-batch-*")) == [] and list(tmp_path.glob("runs/*")) == []


_BUG_IN_THE_ENGINE = '''
import bgtui.core.engine as engine
def broken_run(self):
    raise ZeroDivisionError("a bug deep in a worker")
engine.Planner.run = broken_run
'''


@pytest.mark.parametrize("debug", [False, True])
def test_a_bug_in_a_worker_is_one_line_and_its_stack_on_request(tmp_path, debug):
    """A worker's exception comes back through the spool: the batch's line names it, and
    BGTUI_DEBUG=1 shows the worker's own stack (it showed the batch's side alone)."""
    env = hooked(tmp_path, _BUG_IN_THE_ENGINE, TMPDIR=str(tmp_path))
    env.pop("BGTUI_DEBUG", None)
    if debug:
        env["BGTUI_DEBUG"] = "1"
    p = pooled(tmp_path, "runs", env)
    assert p.returncode == Exit.FAILURE and p.stdout == ""
    if not debug:
        assert p.stderr == ("bgtui: internal error: ZeroDivisionError: a bug deep in a worker "
                            "(please report it; BGTUI_DEBUG=1 shows the traceback)\n")
    else:
        worker, _, batch = p.stderr.partition("The above exception was the direct cause")
        assert "bgtui.batch.work.WorkerTraceback: Traceback" in worker
        assert 'sitecustomize.py", line 4, in broken_run' in worker
        assert "in _plan_in_worker" in worker
        assert batch.rstrip().endswith("ZeroDivisionError: a bug deep in a worker")
    assert list(tmp_path.glob("bgtui-batch-*")) == [] and list(tmp_path.glob("runs/*")) == []
