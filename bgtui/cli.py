"""Command line: ``bgtui [MAP]`` opens the app; ``bgtui --batch MAP ...`` plans headless;
``bgtui serve [MAP]`` serves the app to browsers (:mod:`bgtui.serve`).

The headless CLI is an API. stdout carries data only: one JSON object per line (JSON Lines),
``{"type": "run", ...}`` for each plan and ``{"type": "summary", ...}`` per query when
``--runs`` > 1. The human summary and every error go to stderr, one line each. Exit codes are
:class:`Exit`. The batch itself is :mod:`bgtui.batch`; Textual is imported only when the app is
opened, so ``--batch`` starts fast. SIGTERM and SIGHUP end a batch (or ``reproduce``) the way
Ctrl+C does (:mod:`bgtui.signals`).
"""

from __future__ import annotations

import argparse
import math
import os
import shlex
import signal
import sys
from pathlib import Path as FsPath
from typing import TYPE_CHECKING, Any, Sequence

from bgtui import __version__
from bgtui.exits import CliError, Exit, OneLineParser
from bgtui.printable import printable
from bgtui.io.values import WHOLE

if TYPE_CHECKING:
    from collections.abc import MutableMapping

    from bgtui.io.maps import MapDocument

__all__ = ["CliError", "Exit", "build_parser", "main"]

EPILOG = (
    "Without --batch the terminal app opens on MAP (default: the paper's Fig. 2 map); it needs "
    "a terminal, and the query and planner options belong to --batch. stdout of --batch is "
    "JSON Lines; the summary and errors go to stderr. Exit codes: 0 ok, 1 internal error, "
    "2 usage or settings, 3 bad input file, 4 impossible query (in a suite: some query was, "
    "and every other one was planned), 5 cannot write output, "
    "6 --strict and a plan not certified feasible; Ctrl+C, SIGHUP and SIGTERM remove any "
    "half-written file and exit 128 + the signal (130, 129, 143); a closed stdout "
    "(| head) exits 141 quietly. bgtui serve [MAP] serves the app to web browsers "
    "(bgtui serve --help).")

# Textual's web driver, which textual-serve names in the environment of each app it starts:
# the app's stdin and stdout are then the server's pipes, not a terminal
WEB_DRIVER = "textual.drivers.web_driver:WebDriver"
# what ``bgtui serve`` imports that the bgtui[serve] extra installs
SERVE_NEEDS = ("textual_serve", "aiohttp", "aiohttp_jinja2", "jinja2")


#: BLAS's thread-count variables, set to one for a batch (and reproduce). The engine's
#: products are small (a few thousand rows), so there BLAS threads only wait for each other --
#: and for the other ``--workers`` processes, or anything else busy on the machine: four
#: maze-128 plans took 20.2 s on ``--workers 2`` with OpenBLAS's default threads (more than
#: 17.6 s on one worker), 10.0 s with one thread each. Not for the app, whose worker thread
#: shares the process with the UI: one maze-128 plan took 9.1 s on screen with one BLAS
#: thread, 6.3 s with the default two
BLAS_THREADS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def one_blas_thread(environ: "MutableMapping[str, str]" = os.environ) -> None:
    """One BLAS thread unless the user set a count; must run before numpy is imported (the
    library reads it once, when it loads). Worker processes inherit it."""
    for name in BLAS_THREADS:
        environ.setdefault(name, "1")


def bundled_map(name: str = "paper_fig2.map") -> FsPath:
    from bgtui.io.bundled import path_of

    return path_of(name)


def build_parser() -> argparse.ArgumentParser:
    """The parser; options in its "query" and "planner" groups are --batch options."""
    from bgtui.core.model.config import SEED_MAX, STALL_TOLERANCE, PlanConfig

    def stall(algorithm: str) -> int:
        return PlanConfig.for_algorithm(algorithm).stall_generations

    p = OneLineParser(
        prog="bgtui",
        description="Smooth collision-free path planning for mobile robots on grid maps with a "
        "genetic algorithm over Bezier control points (Song, Wang, Sheng).",
        epilog=EPILOG,
    )
    p.add_argument("map", nargs="?", help="map file: MovingAI .map, ROS .yaml, bgtui .json; "
                   "with --batch also a folder of MovingAI maps and their .scen files")
    p.add_argument("--version", action="version", version=f"bgtui {__version__}")
    p.add_argument("--batch", action="store_true", help="plan headless and export JSON")
    q = p.add_argument_group("query (with --batch)")
    q.add_argument("--start", type=_cell("--start"),
                   help="start: a cell number (col + row*width), col,row, or @x,y -- a point "
                   "in the map frame (the map's units and origin; metres on a ROS map); "
                   "without --start and --goal, a bgtui JSON map's stored start and goal")
    q.add_argument("--goal", type=_cell("--goal"), help="goal: a cell number, col,row or @x,y")
    q.add_argument("--start-heading", type=_float("--start-heading"), dest="start_heading",
                   metavar="DEG", help="the robot's heading at the start, degrees "
                   "counter-clockwise from the map's x axis: the path leaves along it")
    q.add_argument("--goal-heading", type=_float("--goal-heading"), dest="goal_heading",
                   metavar="DEG", help="the heading to arrive with at the goal, degrees")
    q.add_argument("--scen", action="append", metavar="FILE",
                   help="MovingAI .scen file (or a folder of them): plan every query in it, "
                   "on the map each query names (beside the file) or on MAP; give it again "
                   "for more files")
    q.add_argument("--out", help="export file; a folder when there are several plans or when "
                   "it ends with /")
    q.add_argument("--svg", help="also write an SVG picture (map, control points, hull, path) "
                   "and its .convergence.svg and .curvature.svg plots; a folder when there "
                   "are several plans or when it ends with /")
    q.add_argument("--strict", action="store_true",
                   help="exit 6 if any plan is not certified feasible")
    q.add_argument("--quiet", action="store_true", help="no summary or progress on stderr")
    q.add_argument("--resume", action="store_true",
                   help="skip the runs whose export is already there, complete, with the same "
                   "settings (after an interrupted batch)")
    q.add_argument("--workers", type=_int("--workers"), metavar="N",
                   help="plan N runs at once in a pool of processes (default: the number of "
                   "cores); 1 plans in this process")
    q.add_argument("--dask", metavar="ADDRESS",
                   help="plan on a Dask distributed scheduler at ADDRESS (tcp://host:8786), "
                   "or 'local' for a LocalCluster of --workers processes on this machine; "
                   "needs pip install 'bgtui[dask]'")
    g = p.add_argument_group("planner (with --batch; defaults are the algorithm's own)")
    g.add_argument("--algorithm", default=None,
                   help="bgtui (default: smooth, certified, near-shortest) or paper (the "
                   "paper's GA, faithfully)")
    g.add_argument("--seed", type=_int("--seed"), default=None,
                   help=f"random seed, 0..{SEED_MAX} (default 0)")
    g.add_argument("--runs", type=_int("--runs"), default=None,
                   help="seeds per query: seed, seed+1, ... (1..100000, default 1)")
    g.add_argument("--population", type=_int("--population"))
    g.add_argument("--generations", type=_int("--generations"),
                   help="generations of the GA (fewer if it converges: --stall-generations)")
    g.add_argument("--stall-generations", type=_int("--stall-generations"),
                   dest="stall_generations", metavar="N",
                   help=f"stop the GA once its best, penalty-free to {STALL_TOLERANCE:.1%}%, "
                   f"gained less than that in N generations; 0 runs them all (default: "
                   f"{stall('bgtui')} for bgtui; {stall('paper')} for paper, whose best "
                   f"often stays put for many generations before it moves)")
    g.add_argument("--crossover", type=_float("--crossover"), help="crossover probability")
    g.add_argument("--mutation", type=_float("--mutation"), help="mutation probability")
    g.add_argument("--penalty", type=_float("--penalty"), help="penalty per infeasible sample")
    g.add_argument("--control-points", type=_int("--control-points"), dest="control_points")
    g.add_argument("--samples", type=_int("--samples"),
                   help="sampled points: along the paper GA's curve (default 100, at most "
                   "10000), or constraint samples a B-spline piece for bgtui (default 8, at "
                   "most 32)")
    g.add_argument("--curve", choices=("bezier", "polyline"), default=None,
                   help="polyline: the paper GA's non-smooth comparison (Table I); "
                   "--algorithm paper only")
    g.add_argument("--max-curvature", type=_curvature, dest="max_curvature", metavar="K",
                   help="the robot's curvature limit, 1/map unit (1 / its minimum turning "
                   "radius); 'none' lifts it, 'cell' is a turning radius of one cell (1 / "
                   "cell size), bgtui's default; for paper the default is none")
    g.add_argument("--min-turn-radius", type=_float("--min-turn-radius"), dest="turn_radius",
                   metavar="R", help="the same limit given as the minimum turning radius")
    g.add_argument("--clearance", type=_float("--clearance"), metavar="R",
                   help="the robot's radius: keep more than this distance from obstacles and "
                   "the map border (map units)")
    g.add_argument("--robot-radius", type=_float("--robot-radius"), dest="robot_radius",
                   metavar="R", help="the same as --clearance")
    p.set_defaults(_batch_only=[a for group in (q, g) for a in group._group_actions])
    return p




def _int(option: str):
    def conv(text: str) -> int:
        if not WHOLE.fullmatch(text.strip()):
            raise argparse.ArgumentTypeError(f"{option} must be an integer, got {text!r}")
        return int(text)
    return conv


def _float(option: str):
    from bgtui.io.values import FLOAT

    def conv(text: str) -> float:
        v = float(text) if FLOAT.fullmatch(text.strip()) else math.nan
        if not math.isfinite(v):
            raise argparse.ArgumentTypeError(f"{option} must be a number, got {text!r}")
        return v
    return conv


def _cell(option: str):
    """The form of a cell argument, checked before any map is read: a malformed one is a bad
    argument (exit 2); one the map does not have is an impossible query (4)."""
    from bgtui.io.values import FLOAT, INT

    def conv(text: str) -> str:
        if text.strip().startswith("@"):
            parts = text.strip()[1:].split(",")
            if (len(parts) != 2 or not all(FLOAT.fullmatch(v.strip()) for v in parts)
                    or not all(math.isfinite(float(v)) for v in parts)):   # 1e309 is inf
                raise argparse.ArgumentTypeError(
                    f"{option} @x,y must be two finite numbers, got {text!r}")
            return text
        parts = text.split(",")
        if len(parts) > 2 or not all(INT.fullmatch(part.strip()) for part in parts):
            raise argparse.ArgumentTypeError(
                f"{option} must be a cell number, col,row (at most 18 ASCII digits each) or "
                f"@x,y, got {text!r}")
        return text
    return conv


def _curvature(text: str) -> float | str:
    """--max-curvature: a number, 'none' (no limit) or 'cell' (one turn per cell)."""
    from bgtui.core.model.config import CELL

    word = text.strip().lower()
    if word in ("none", CELL):
        return word
    return _float("--max-curvature")(text)


class _Diagnostics:
    """Standard error for messages: a write it cannot take (``2>/dev/full``, a closed pipe)
    is dropped and the rest go to /dev/null, so that the exit code stays the outcome's (a
    plan written, a query impossible), not 1 for an OSError while saying so."""

    def __init__(self, stream: Any) -> None:
        self._stream = stream

    def write(self, text: str) -> int:
        try:
            return self._stream.write(text)
        except OSError:
            self._lose()
            return len(text)

    def flush(self) -> None:
        try:
            self._stream.flush()
        except OSError:
            self._lose()

    def _lose(self) -> None:
        self._stream = open(os.devnull, "w")

    def __getattr__(self, name: str) -> Any:
        return getattr(self._stream, name)


def main(argv: Sequence[str] | None = None, exit_fast: bool = False) -> int:
    """Run bgtui with ``argv`` (default: the process's arguments); returns the exit code.

    With ``exit_fast`` (the ``bgtui`` command) an interrupted run ends the process as soon as
    its line is printed (every clean-up has run by then): Python freeing what the run built
    took 2.4 s after Ctrl+C on a 2000 x 2000 map and 14 s on a 7000 x 7000 one."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if sys.stderr is None:  # started with stderr closed: messages must not land on stdout
        sys.stderr = open(os.devnull, "w")
    elif not isinstance(sys.stderr, _Diagnostics):
        sys.stderr = _Diagnostics(sys.stderr)
    from bgtui.signals import Terminated, early_interrupt, like_ctrl_c

    try:
        if argv[:1] == ["reproduce"]:
            one_blas_thread()
            early_interrupt()
            from bgtui.reproduce import main as reproduce_main

            with like_ctrl_c(note_sigint=True):
                return int(reproduce_main(argv[1:]))
        if argv[:1] == ["serve"]:
            early_interrupt()
            with like_ctrl_c():
                return _serve(argv[1:])
        args = build_parser().parse_args(argv)
        early_interrupt()         # (the parser loads numpy)
        if not args.batch:
            return _open_app(args)
        one_blas_thread()
        with like_ctrl_c(note_sigint=True):
            from bgtui import batch       # (a Ctrl+C while it loads is an interrupt too)

            return batch.run(args)
    except CliError as exc:
        print(f"bgtui: error: {printable(str(exc))}", file=sys.stderr)
        return int(exc.code)
    except KeyboardInterrupt:
        print("bgtui: interrupted", file=sys.stderr)
        return _interrupted(int(Exit.INTERRUPTED), exit_fast)
    except Terminated as exc:
        print(f"bgtui: interrupted by {exc.name}", file=sys.stderr)
        return _interrupted(128 + exc.signum, exit_fast)
    except BrokenPipeError:  # stdout's reader went away: stop quietly, as Unix tools do
        from bgtui.batch import silence_stdout

        silence_stdout()
        return int(Exit.BROKEN_PIPE)
    except MemoryError:
        print("bgtui: error: out of memory; lower --population, --samples or "
              "--control-points", file=sys.stderr)
        return int(Exit.USAGE)
    except Exception as exc:  # a bug: still one line, and the traceback on request
        signum = _signal_behind(exc)
        if signum is not None:
            # a Ctrl+C while a module loads surfaces as what the import makes of it (a
            # RuntimeError from a class being built, numpy's ImportError): it was an interrupt
            print("bgtui: interrupted" if signum == signal.SIGINT else
                  f"bgtui: interrupted by {signal.Signals(signum).name}", file=sys.stderr)
            return _interrupted(128 + signum, exit_fast)
        if os.environ.get("BGTUI_DEBUG"):
            raise
        reason = printable(" ".join(str(exc).split()))
        print(f"bgtui: internal error: {type(exc).__name__}: {reason} (please report it; "
              f"BGTUI_DEBUG=1 shows the traceback)", file=sys.stderr)
        return int(Exit.FAILURE)


def _interrupted(code: int, exit_fast: bool) -> int:
    """``code``, or with ``exit_fast`` the end of the process with it, now."""
    if exit_fast:
        for stream in (sys.stdout, sys.stderr):
            try:
                if stream is not None:
                    stream.flush()
            except (OSError, ValueError):
                pass
        os._exit(code)
    return code


def _signal_behind(exc: BaseException) -> int | None:
    """The signal an exception came of: a KeyboardInterrupt or Terminated among its causes
    and contexts, or one the batch's handler noted (see bgtui.signals.received)."""
    from bgtui.signals import Terminated, received

    seen: set[int] = set()
    cur: BaseException | None = exc
    while cur is not None and id(cur) not in seen:
        seen.add(id(cur))
        if isinstance(cur, KeyboardInterrupt):
            return int(signal.SIGINT)
        if isinstance(cur, Terminated):
            return cur.signum
        cur = cur.__cause__ or cur.__context__
    late = received()
    return None if late is None else int(late)


def _open_app(args: argparse.Namespace) -> int:
    given = [a for a in args._batch_only if getattr(args, a.dest) != a.default]
    if given:
        name = given[0].option_strings[0]
        raise CliError(Exit.USAGE, f"{name} is a --batch option; add --batch to plan headless "
                                   f"(see bgtui --help)")
    served = os.environ.get("TEXTUAL_DRIVER") == WEB_DRIVER
    if not served and not all(s is not None and s.isatty() for s in (sys.stdin, sys.stdout)):
        raise CliError(Exit.USAGE, "the app needs a terminal on stdin and stdout; for a "
                                   "script or a pipe use bgtui --batch")
    path = args.map or str(bundled_map())
    doc = _load_map(path)
    from bgtui.tui.app import make_app

    app = make_app(doc, path)
    app.run()
    # a crash's traceback is Textual's to print; the exit says it happened (it said 0)
    return int(Exit.FAILURE) if app.return_code else int(Exit.OK)


def _load_map(path: str) -> MapDocument:
    """The map the app opens, or the one-line error (exit 3) the app would refuse it with."""
    from bgtui.core.model.grid import MapError
    from bgtui.io.maps import load_document

    try:
        return load_document(path)
    except MapError as exc:
        raise CliError(Exit.INPUT, str(exc))


def build_serve_parser() -> argparse.ArgumentParser:
    p = OneLineParser(
        prog="bgtui serve",
        description="Serve the app to web browsers (textual-serve): each browser tab that "
        "opens the page gets its own app on MAP, as bgtui MAP opens it in a terminal. Needs "
        "pip install 'bgtui[serve]'.",
        epilog="Ctrl+C, SIGTERM and SIGHUP stop the server and every app it started "
        "(exit 130, 143, 129). Anyone who can reach the address can use the app, and "
        "through it read and write files as you: keep the default 127.0.0.1 (and an SSH "
        "tunnel) unless the network is yours.")
    p.add_argument("map", nargs="?", help="map file: MovingAI .map, ROS .yaml, bgtui .json "
                   "(default: the paper's Fig. 2 map)")
    p.add_argument("--host", default="127.0.0.1",
                   help="address to listen on (default 127.0.0.1, this machine only; "
                   "0.0.0.0 for every network interface)")
    p.add_argument("--port", type=_int("--port"), default=8000,
                   help="port to listen on, 1..65535 (default 8000)")
    return p


def _serve(argv: Sequence[str]) -> int:
    """``bgtui serve``: the map is checked and the extra found before anything listens."""
    args = build_serve_parser().parse_args(list(argv))
    if not 1 <= args.port <= 65535:
        raise CliError(Exit.USAGE, f"--port must be in 1..65535, got {args.port}")
    if not args.host.strip() or any(c.isspace() or not c.isprintable() for c in args.host):
        raise CliError(Exit.USAGE, f"--host must be a host name or an address, "
                                   f"got {args.host!r}")
    path = args.map or str(bundled_map())
    _load_map(path)
    try:
        from bgtui.serve import AppServer
    except ImportError as exc:
        if (exc.name or "").split(".")[0] not in SERVE_NEEDS:
            raise
        raise CliError(Exit.USAGE, "bgtui serve needs textual-serve: "
                                   "pip install 'bgtui[serve]'")
    # each session runs what `bgtui MAP` runs, with this Python, on the same file whatever
    # the app's working folder; exec: the shell textual-serve starts becomes the app, so the
    # process the server stops (or kills) is the app itself
    command = "exec " + shlex.join([sys.executable, "-m", "bgtui",
                                    str(FsPath(path).absolute())])
    name = FsPath(path).name
    AppServer(command, host=args.host, port=args.port, title=f"bgtui {name}",
              label=name).run()
    return int(Exit.OK)


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
