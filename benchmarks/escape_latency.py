"""How fast escape stops a plan in the app, measured as a person sees it: in tmux.

    python benchmarks/escape_latency.py [--trials 20] [--map MAP --start C,R --goal C,R]

tmux runs ``bgtui MAP`` in a 120x34 terminal, with the query remembered for the map (in a
temporary ``$XDG_CONFIG_HOME``, so the user's own remembered queries are untouched); ``r``
starts a plan and, after a random moment of it (seeded; uniform over the middle 90 % of a
whole run, timed first the same way), escape is sent with ``tmux send-keys``. The figure is
the time from sending escape to the screen (``capture-pane``) showing that the run was
stopped ("cancelling: ..." or, before any path existed, "cancelled ..."), then to the
certified best-so-far being shown. Textual holds a lone escape
back about 0.1 s (it cannot yet tell it from the start of an escape sequence), and that is in
the figure, as it is in what the user sees. Needs tmux. Figures, not assertions.

Default: the biggest shared map, the nav2 warehouse (1006 x 1674 cells of 3 cm), corner to
corner.
"""

from __future__ import annotations

import argparse
import json
import random
import shlex
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
WAREHOUSE = ROOT.parent / "shared" / "maps" / "ros" / "nav2" / "warehouse.yaml"
SESSION = "bgtui-escape-latency"
KEEPER = SESSION + "-keeper"
STOPPED = ("cancelling", "cancelled")


def tmux(*args: str) -> str:
    return subprocess.run(["tmux", *args], capture_output=True, text=True).stdout


def screen() -> str:
    return tmux("capture-pane", "-t", SESSION, "-p")


def status(text: str) -> str:
    lines = [line for line in text.splitlines() if line.strip()]
    return lines[-2].strip() if len(lines) >= 2 else ""


def wait_for(words: tuple[str, ...], seconds: float, poll: float = 0.002) -> str | None:
    """The status line once it holds one of ``words``; a capture every ``poll`` seconds at
    most (each is a tmux process: back to back they would take CPU from the app)."""
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        text = status(screen())
        if any(w in text for w in words):
            return text
        time.sleep(poll)
    return None


def fresh_session(command: str) -> None:
    """The app in a new session of its own. An idle session (KEEPER) keeps the tmux server up:
    killing the last session stops the server, and a session created meanwhile can die with
    it (one trial in 12 'did not open' that way)."""
    tmux("new-session", "-d", "-s", KEEPER, "sleep 86400")
    tmux("kill-session", "-t", SESSION)
    tmux("new-session", "-d", "-s", SESSION, "-x", "120", "-y", "34", command)


def _whole_run(command: str) -> float | None:
    """Seconds from ``r`` to the finished run's status, as the screen shows them."""
    fresh_session(command)
    if wait_for(("ready",), 30) is None:
        return None
    time.sleep(0.3)
    t0 = time.monotonic()
    tmux("send-keys", "-t", SESSION, "r")
    if wait_for(("done:",), 120, poll=0.01) is None:
        return None
    return time.monotonic() - t0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--map", type=Path, default=WAREHOUSE)
    ap.add_argument("--start", default="999,1623", help="col,row")
    ap.add_argument("--goal", default="11,13", help="col,row")
    ap.add_argument("--trials", type=int, default=20)
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    if shutil.which("tmux") is None:
        print("escape_latency: needs tmux", file=sys.stderr)
        return 2
    from bgtui.io.maps import load_map

    path = args.map.resolve()
    grid = load_map(path)
    start = [int(v) for v in args.start.split(",")]
    goal = [int(v) for v in args.goal.split(",")]
    rng = random.Random(args.seed)
    to_stop: list[float] = []
    to_best: list[float] = []
    with tempfile.TemporaryDirectory(prefix="bgtui-escape-") as config:
        (Path(config) / "bgtui").mkdir()
        (Path(config) / "bgtui" / "queries.json").write_text(json.dumps(
            {str(path): {"size": [grid.width, grid.height], "start": start, "goal": goal}}))
        command = shlex.join(["env", f"XDG_CONFIG_HOME={config}", sys.executable, "-m",
                              "bgtui", str(path)])
        print(f"{path.name} ({grid.width}x{grid.height}), {args.start} -> {args.goal}, "
              f"{args.trials} trials")
        try:
            whole = _whole_run(command)
            if whole is None:
                print("escape_latency: a whole run did not finish in 120 s", file=sys.stderr)
                return 1
            print(f"a whole run takes {whole:.2f} s on screen; escape lands in "
                  f"{0.05 * whole:.2f}..{0.95 * whole:.2f} s")
            for trial in range(args.trials):
                fresh_session(command)
                if wait_for(("ready",), 30) is None:
                    print(f"  trial {trial}: the app did not open: {status(screen())!r}")
                    continue
                time.sleep(0.3)
                tmux("send-keys", "-t", SESSION, "r")
                time.sleep(whole * (0.05 + 0.9 * rng.random()))
                before = status(screen())
                if before.startswith("done:"):
                    print(f"  trial {trial}: the run had finished before escape")
                    continue
                t0 = time.monotonic()
                tmux("send-keys", "-t", SESSION, "Escape")
                seen = wait_for((*STOPPED, "done:"), 5)
                t1 = time.monotonic()
                if seen is None:
                    print(f"  trial {trial}: not stopped in 5 s; before escape: {before[:70]!r}")
                    continue
                if seen.startswith("done:"):          # escape came in the run's last moments
                    print(f"  trial {trial}: the run finished {1000 * (t1 - t0):.0f} ms after "
                          f"escape, before it took effect ({before.split('  ')[0][:40]})")
                    continue
                to_stop.append(t1 - t0)
                shown = ""
                if "cancelling" in seen:   # the best so far, if any, is certified and shown
                    end = wait_for(("cancelled", "done:"), 10, poll=0.005)
                    if end is None:
                        shown = ", best so far not shown within 10 s"
                    elif "before any path" in end:
                        shown = ", no path yet"
                    else:
                        to_best.append(time.monotonic() - t0)
                        shown = f", best so far shown after {1000 * to_best[-1]:.0f} ms"
                print(f"  trial {trial}: stopped after {1000 * (t1 - t0):.0f} ms{shown} "
                      f"({before.split('  ')[0][:40]})")
        finally:
            tmux("kill-session", "-t", SESSION)
            tmux("kill-session", "-t", KEEPER)
    if to_stop:
        print(f"escape -> stopped: median {1000 * statistics.median(to_stop):.0f} ms, worst "
              f"{1000 * max(to_stop):.0f} ms (n={len(to_stop)})")
    if to_best:
        print(f"escape -> certified best so far shown: median "
              f"{1000 * statistics.median(to_best):.0f} ms, worst {1000 * max(to_best):.0f} ms "
              f"(n={len(to_best)})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
