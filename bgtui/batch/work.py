"""Planning a batch's jobs: in this process, in a pool of processes, or on a Dask cluster.

Every runner plans a :class:`Job` with the same function, :func:`plan`, which returns the
export's text (and the SVGs' texts) instead of writing them. The batch's own process writes
every file and every JSON line, in the jobs' order (:mod:`bgtui.batch`), so a worker that is
killed leaves nothing half-written behind and no output depends on which worker planned what:
a job's seed is fixed before it is scheduled, and the engine is deterministic given its seed.

Maps travel once per worker, never per job: a job names its map by a key. The process pool
hands every worker the maps when it starts (its initializer); on Dask they are scattered to
every worker (``broadcast=True``) and each job gets the map's future, which the worker already
holds.

A pool worker hands its outcome back in a file of the batch's private spool folder, never
through the pool's result pipe, which carries only a few bytes per job: a worker stopped by the
batch (Ctrl+C, a closed stdout) while it sent a large result left half a message in that pipe,
and the pool's own thread waited for the rest forever, so the batch never ended. A pipe write
of at most PIPE_BUF bytes is all or nothing.
"""

from __future__ import annotations

import dataclasses
import errno
import os
import pickle
import re
import shutil
import signal
import tempfile
import threading
import traceback
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from bgtui.core.engine import Planner
from bgtui.core.model.config import PlanConfig
from bgtui.core.model.grid import Grid
from bgtui.core.model.problem import PlanError, Problem
from bgtui.exits import CliError, Exit
from bgtui.io import export
from bgtui.signals import blocked, held, raise_if_received

try:
    import fcntl
except ImportError:  # (not on Windows: a killed batch's spool stays there)
    fcntl = None  # type: ignore[assignment]

__all__ = ["DaskRunner", "Inline", "Job", "Outcome", "PoolRunner", "plan"]

#: jobs in flight per worker: enough that a slow job does not leave the others idle while its
#: results wait to be written in order, few enough that the waiting exports stay small
IN_FLIGHT = 4

_CLOEXEC = getattr(os, "O_CLOEXEC", 0)


@dataclass(frozen=True)
class Job:
    """What a worker needs to plan one run: the map's key, the query and the settings."""

    map_key: int
    ends: tuple[Any, ...]  # Problem's start, goal, start_point, goal_point and headings
    config: PlanConfig
    svg: bool = False
    units: str | None = None    # "m": the map's are metres (the export says so)
    turn_radius: float | None = None   # the limit given as --min-turn-radius (the export says so)


@dataclass(frozen=True)
class Outcome:
    """A planned run (the export's text and the SVGs') or why its query is impossible."""

    text: str | None
    svgs: tuple[str, ...] = ()
    error: str | None = None


def plan(grid: Grid, job: Job) -> Outcome:
    """Plan ``job`` on ``grid``; an impossible query (PlanError) is the outcome, not an error."""
    problem = Problem(grid, *job.ends, units=job.units)
    try:
        # a Ctrl+C whose exception Python's import machinery swallowed stops it at its next step
        result = Planner(problem, job.config).run_to_end(raise_if_received)
    except PlanError as exc:
        return Outcome(None, error=" ".join(str(exc).split()))
    if job.turn_radius is not None and result.curvature_limit_source == "--max-curvature":
        # (the engine knows the limit as a curvature; the user gave it as a radius)
        result = dataclasses.replace(
            result, curvature_limit_source=f"--min-turn-radius {job.turn_radius:g}")
    doc = export.to_document(result, job.units)
    text = export.document_text(doc)
    pictures: tuple[str, ...] = ()
    if job.svg:
        from bgtui.io import svg

        # each names its plan, so that --resume keeps only pictures of the export beside them
        digest = export.plan_digest(doc)
        pictures = tuple(svg.marked(picture, digest) for picture in (
            svg.plan_svg(result), svg.convergence_svg(result), svg.curvature_svg(result)))
    return Outcome(text, pictures)


Handle = Callable[[], Outcome]


class Inline:
    """One worker: this process, one job at a time (planned when its outcome is asked for)."""

    window = 1

    def __init__(self, maps: Mapping[int, Grid]) -> None:
        self.maps = maps

    def submit(self, job: Job) -> Handle:
        return lambda: plan(self.maps[job.map_key], job)

    def close(self, abort: bool = False) -> None:
        pass


# -- a pool of processes on this machine --------------------------------------------------------
_MAPS: Mapping[int, Grid] = {}


def _start_worker(maps: Mapping[int, Grid]) -> None:
    """A pool worker's start: keep the maps; Ctrl+C is the batch's to handle, not the worker's
    (the terminal sends SIGINT to the whole process group; the batch then stops the pool);
    and end with the batch, even when it was killed (SIGKILL leaves it no time to stop its
    workers, and a worker holds its queue's pipe open itself, so it would wait forever)."""
    global _MAPS
    _MAPS = maps
    import multiprocessing

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    parent = multiprocessing.parent_process()
    if parent is not None:
        threading.Thread(target=_end_with, args=(parent,), daemon=True).start()


def _end_with(parent) -> None:
    import multiprocessing.connection

    multiprocessing.connection.wait([parent.sentinel])
    os._exit(1)


def _ready() -> None:
    """A first job: the pool is up once a worker has run it."""


_SPOOL = "bgtui-batch-"
#: a spool folder's name (mkdtemp's eight characters after the batch's pid) and its files
_SPOOL_NAME = re.compile(re.escape(_SPOOL) + r"[0-9]+-[a-z0-9_]{8}")
_SPOOL_FILE = re.compile(r"[0-9]+\.pickle|lock")


class SpoolError(OSError):
    """A worker could not leave its outcome in the spool (a full or failing TMPDIR)."""


def _temp_folder_error(exc: OSError, what: str) -> CliError:
    where = f" ({exc.filename})" if exc.filename else ""
    return CliError(Exit.OUTPUT, f"{what}{where}: {exc.strerror or exc}; set TMPDIR to a "
                                 f"short, writable folder with room, or plan with "
                                 f"--workers 1")


#: errors starting the pool that are about TMPDIR, where its socket and spool live: full,
#: read-only, not allowed, gone (the socket's path too long has no errno: see below)
_TMPDIR_ERRNOS = frozenset(getattr(errno, name) for name in (
    "ENOSPC", "EDQUOT", "EROFS", "EACCES", "EPERM", "ENOENT", "ENOTDIR", "ENAMETOOLONG")
    if hasattr(errno, name))


def _pool_start_error(exc: OSError) -> CliError:
    """The one line for an OSError while the pool starts: TMPDIR's fault (a socket path
    too long, full, read-only) says to set TMPDIR; anything else (no more processes or open
    files allowed, no memory) says what the system refused, and to plan with fewer workers."""
    what = "cannot start the worker processes"
    if exc.errno in _TMPDIR_ERRNOS or (exc.errno is None and "AF_UNIX" in str(exc)):
        return _temp_folder_error(exc, what)
    return CliError(Exit.FAILURE, f"{what}: {exc.strerror or exc}; plan with fewer --workers, "
                                  f"or --workers 1")


def _lock(folder: str) -> int:
    """Create the spool's lock file and hold an exclusive lock on it for the batch's life (an
    open file, not a process id: it tells a live batch from a dead one in another container
    or on another host sharing TMPDIR too). -1 where the platform has no flock."""
    if fcntl is None:
        return -1
    # locked under another name, then renamed: a spool whose "lock" exists is locked (a
    # folder holding "lock.new" is not a spool to any other batch's sweep meanwhile)
    new = os.path.join(folder, "lock.new")
    fd = os.open(new, os.O_RDWR | os.O_CREAT | os.O_EXCL | _CLOEXEC, 0o600)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
    except OSError:  # (no locks on this filesystem, ENOLCK: the spool is left unlocked)
        os.close(fd)
        os.unlink(new)
        return -1
    os.rename(new, os.path.join(folder, "lock"))
    return fd


def _remove_stale_spools(folder: str) -> None:
    """Remove the spool folders of pooled batches that are gone (killed: SIGKILL leaves no
    time to remove one). Only folders of exactly a spool's name, this user's, holding only a
    spool's files, and whose lock no one holds: a live batch holds its own, wherever it runs."""
    if fcntl is None:
        return
    uid = os.getuid() if hasattr(os, "getuid") else None
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return
    for entry in entries:
        if not _SPOOL_NAME.fullmatch(entry.name):
            continue
        try:
            if (not entry.is_dir(follow_symlinks=False)
                    or uid is not None and entry.stat(follow_symlinks=False).st_uid != uid):
                continue
            files = list(os.scandir(entry.path))
            if not all(_SPOOL_FILE.fullmatch(f.name) and f.is_file(follow_symlinks=False)
                       for f in files) or "lock" not in {f.name for f in files}:
                continue                  # not a spool as a batch leaves one: not ours to touch
            fd = os.open(os.path.join(entry.path, "lock"),
                         os.O_RDONLY | _CLOEXEC | getattr(os, "O_NOFOLLOW", 0))
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                continue                  # held: that batch is running
            finally:
                os.close(fd)
            shutil.rmtree(entry.path, ignore_errors=True)
        except OSError:
            continue


class WorkerTraceback(Exception):
    """Where a worker's exception was raised, as text: the cause of the exception the batch
    raises again for it, so that ``BGTUI_DEBUG=1`` shows the worker's stack, not only the
    batch's side of the pool."""


@dataclass(frozen=True)
class _Raised:
    """A worker's exception and its traceback, as left in the spool."""

    exc: BaseException
    traceback: str


def _plan_in_worker(job: Job, out: str) -> None:
    """Plan ``job`` and leave its outcome (or the exception that ended it) in the file ``out``;
    the pool's result pipe then carries only None (see the module docstring)."""
    try:
        outcome: Outcome | _Raised = plan(_MAPS[job.map_key], job)
    except Exception as exc:  # a bug: the batch raises it, as if it had been planned there
        outcome = _Raised(exc, traceback.format_exc())
    try:
        with open(out, "wb") as f:
            pickle.dump(outcome, f, protocol=pickle.HIGHEST_PROTOCOL)
    except OSError as exc:
        raise SpoolError(exc.errno, exc.strerror, out) from None


class PoolRunner:
    """``workers`` processes (forkserver where the platform has it: no threads or signal
    handlers of the batch are inherited, and each worker starts from a server that has
    already imported the engine)."""

    def __init__(self, maps: Mapping[int, Grid], workers: int) -> None:
        from concurrent.futures import ProcessPoolExecutor  # a single plan never needs it

        import multiprocessing

        methods = multiprocessing.get_all_start_methods()
        ctx = multiprocessing.get_context("forkserver" if "forkserver" in methods else "spawn")
        if ctx.get_start_method() == "forkserver":
            ctx.set_forkserver_preload(["bgtui.batch.work"])
        self.window = IN_FLIGHT * workers
        self.pool = None
        self.lock = -1
        # where workers leave their outcomes: this batch's own folder, readable by it alone
        # (a killed batch's is removed by the next pooled batch)
        try:
            folder = tempfile.gettempdir()
            _remove_stale_spools(folder)
            self.spool = tempfile.mkdtemp(prefix=f"{_SPOOL}{os.getpid()}-", dir=folder)
        except OSError as exc:
            raise _temp_folder_error(exc, "cannot make a folder for the workers' results") \
                from None
        self.jobs = 0
        # Start the pool now, with stderr pointed at the null device: the forkserver and so
        # every worker inherit it. A worker has nothing to say there (what it does, and any
        # error, comes back with its result), but one still starting when an interrupted
        # batch goes away would print a traceback over the batch's one-line message. And
        # with SIGHUP blocked: the helpers (multiprocessing's resource tracker, the
        # forkserver, the workers) keep the mask, so a terminal that closes hangs up on the
        # batch alone, which stops them as it does on Ctrl+C; hung up on too, the resource
        # tracker died and its relaunch printed a KeyError traceback for every queue. The
        # batch's own SIGHUP waits meanwhile and is handled when the mask is restored.
        saved, null = None, None
        try:
            self.lock = _lock(self.spool)
            saved, null = os.dup(2), os.open(os.devnull, os.O_WRONLY)
            with blocked("SIGHUP"):
                os.dup2(null, 2)
                _start_resource_tracker()
                self.pool = ProcessPoolExecutor(workers, mp_context=ctx,
                                                initializer=_start_worker,
                                                initargs=(dict(maps),))
                self.pool.submit(_ready).result()
        except BaseException as exc:  # (Ctrl+C or SIGTERM while it starts: what started stops)
            self.close(abort=True)
            if isinstance(exc, OSError):
                raise _pool_start_error(exc) from None
            if isinstance(exc, EOFError):   # the forkserver died: it could not fork a worker
                raise CliError(Exit.FAILURE, "cannot start the worker processes: the process "
                                             "server could not fork them (a process or memory "
                                             "limit?); plan with fewer --workers, or "
                                             "--workers 1") from None
            raise
        finally:
            if saved is not None:
                os.dup2(saved, 2)
                os.close(saved)
            if null is not None:
                os.close(null)

    def submit(self, job: Job) -> Handle:
        from concurrent.futures.process import BrokenProcessPool

        self.jobs += 1
        out = os.path.join(self.spool, f"{self.jobs}.pickle")
        future = self.pool.submit(_plan_in_worker, job, out)

        def outcome() -> Outcome:
            try:
                future.result()
                with open(out, "rb") as f:
                    done = pickle.load(f)  # (this batch's own file, in its own 0700 folder)
                os.unlink(out)
            except BrokenProcessPool:
                raise CliError(Exit.FAILURE, "a worker process died (killed, or out of "
                                             "memory?); finished exports are complete, rerun "
                                             "with --resume") from None
            except OSError as exc:   # (SpoolError: the worker's write)
                raise _temp_folder_error(exc, "cannot hand a plan back from a worker") \
                    from None
            if isinstance(done, _Raised):
                raise done.exc from WorkerTraceback(done.traceback.rstrip())
            return done
        return outcome

    def close(self, abort: bool = False) -> None:
        try:
            self._stop(abort)
        finally:
            shutil.rmtree(self.spool, ignore_errors=True)
            if self.lock >= 0:
                os.close(self.lock)
                self.lock = -1

    def _stop(self, abort: bool) -> None:
        if self.pool is None:
            return
        if not abort:
            self.pool.shutdown(wait=True)
            return
        # stop now: running jobs are killed (their results were never going to be written),
        # queued ones dropped. The workers go first: one still starting would otherwise find
        # the pool's queues gone and say so on stderr. The pool's workers are the only
        # processes the batch starts.
        import multiprocessing

        children = multiprocessing.active_children()
        for child in children:
            child.terminate()
        for child in children:
            child.join(timeout=5)
            if child.is_alive():  # (a worker stuck in the kernel, say: it goes now)
                child.kill()
                child.join(timeout=5)
        # wait for the pool's own thread, which sees its workers gone at once: left running,
        # it was still at interpreter exit, whose wake-up of it wrote to a closed pipe and
        # printed an OSError traceback after the batch's one line
        self.pool.shutdown(wait=True, cancel_futures=True)


# -- a Dask cluster -------------------------------------------------------------------------------
def _start_resource_tracker() -> None:
    """Start multiprocessing's resource tracker with SIGHUP blocked (the pool's and a Dask
    cluster's): hung up on with the rest of the process group, it died and its relaunch
    printed a KeyError traceback for every queue."""
    from multiprocessing import resource_tracker

    with blocked("SIGHUP"):
        resource_tracker.ensure_running()


class DaskRunner:
    """Jobs on a Dask distributed scheduler at ``address``, or on a LocalCluster of
    ``workers`` single-threaded processes on loopback when ``address`` is ``"local"``."""

    def __init__(self, maps: Mapping[int, Grid], address: str, workers: int) -> None:
        import logging

        try:
            from distributed import Client, LocalCluster
        except ImportError:
            raise CliError(Exit.USAGE, "--dask needs Dask's distributed scheduler: "
                                       "pip install 'bgtui[dask]'") from None
        self.cluster = None
        self.local = address == "local"
        try:
            if address == "local":
                # a signal while the cluster starts is noted and acted on once it is up, so
                # that it can be closed: interrupted inside LocalCluster(), it was left to
                # Dask's exit handler, which printed an AssertionError traceback. Dask's own
                # logs are silenced: the cluster is this batch's, which says what fails in
                # its own words (workers killed by a signal to the process group made the
                # scheduler log ERRORs over the batch's one line)
                _start_resource_tracker()
                # (SIGINT and SIGHUP blocked meanwhile: the cluster's threads and worker
                # processes keep them so, as the pool's workers ignore SIGINT and its helpers
                # keep SIGHUP blocked, and Ctrl+C or a hang-up to the whole process group
                # reaches the batch alone, which stops them; each worker died of it,
                # printing its traceback, and the batch could fail on their lost plans)
                with held(), blocked("SIGINT", "SIGHUP"):
                    self.cluster = LocalCluster(n_workers=workers, threads_per_worker=1,
                                                processes=True, host="127.0.0.1",
                                                dashboard_address=None,
                                                silence_logs=logging.CRITICAL)
                    self.client = Client(self.cluster)
            else:
                self.client = Client(address, timeout="10s")
        except (OSError, TimeoutError, ValueError) as exc:
            self.close()
            reason = " ".join(str(exc).split()) or type(exc).__name__
            raise CliError(Exit.USAGE, f"--dask {address}: cannot reach the scheduler: "
                                       f"{reason}") from None
        except BaseException:
            self.close(abort=True)
            raise
        nthreads = sum(self.client.nthreads().values()) or workers
        self.window = IN_FLIGHT * nthreads
        self.maps = {key: self.client.scatter(grid, broadcast=True, hash=False)
                     for key, grid in maps.items()}

    def submit(self, job: Job) -> Handle:
        future = self.client.submit(plan, self.maps[job.map_key], job, pure=False)
        return future.result

    def close(self, abort: bool = False) -> None:
        if abort and (self.cluster is not None or self.local):
            # stop now: the LocalCluster's workers are this process's children; a graceful
            # close waited for their plans (4 s after Ctrl+C, its results never written)
            import logging
            import multiprocessing

            # (the scheduler would log an ERROR for each worker's maps lost with it; the
            # cluster set its loggers' own levels)
            for name in [n for n in logging.root.manager.loggerDict
                         if n == "distributed" or n.startswith("distributed.")]:
                logging.getLogger(name).setLevel(logging.CRITICAL)
            children = multiprocessing.active_children()
            for child in children:
                child.terminate()
            for child in children:
                child.join(timeout=5)
        client = getattr(self, "client", None)
        if client is not None:
            client.close()
        if self.cluster is not None:
            self.cluster.close()
