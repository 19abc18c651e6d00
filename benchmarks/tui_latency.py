"""How fast the app answers: key press to repaint, input while the GA runs, work per generation,
and every kind of key on big maps.

    python benchmarks/tui_latency.py [--keys 200] [--size 80x24] [--big-only] [--big-keys 40]

Runs the real app (the CLI's factory) headless in this process. A key is injected through the
driver exactly as a terminal key would be; its latency is the time until the compositor update
that repaints the grid has been rendered to terminal bytes (the headless driver skips only the
final write). A watchdog task sleeping 5 ms measures how long the event loop is ever blocked.

Figures printed:

* key press to repaint on a 64x64 map (and on 256x256), idle;
* the same while the paper configuration (population 200, 100 generations) runs, restarted
  whenever it ends, plus the longest event-loop stall during the runs;
* frame work per generation update: time in the Progress handler and in each screen update,
  and how many Progress messages were coalesced (``can_replace``);
* on maps of 1024x1024 (the MovingAI Berlin map when /work/shared/maps has it, else a
  generated one) and 5000x5000 (generated), per key: opening the map (the UI thread's part,
  once the file is read: from the call to the repaint), scrolling (arrows, shift+arrow, page
  down, end), editing (space, undo), the overview (z, arrows in it, z back) and drawing a
  result (a curve across the whole map, rasterised by the worker as in a run).

Targets: under 50 ms per key press, no stall over 100 ms.
"""

from __future__ import annotations

import argparse
import asyncio
import io
import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np
from rich.console import Console
from textual import events

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from bgtui.core.model.config import PlanConfig  # noqa: E402
from bgtui.core.model.problem import Problem  # noqa: E402
from bgtui.io.maps import MapDocument, load_document  # noqa: E402
from bgtui.tui.app import make_app  # noqa: E402
from bgtui.tui.widgets.grid_view import GridView  # noqa: E402

KEYS = ("right", "up", "left", "down")
FRAMES: list[tuple[float, float]] = []  # (wall, main-thread CPU) of every screen update


def _time_frames() -> None:
    """Time every screen update (layout if needed, compose, render): Screen._on_timer_update."""
    from textual.screen import Screen

    original = Screen._on_timer_update

    def timed(self) -> None:
        t, c = time.perf_counter(), time.thread_time()
        original(self)
        FRAMES.append((time.perf_counter() - t, time.thread_time() - c))

    Screen._on_timer_update = timed


_time_frames()


class Probe:
    """Timestamps of rendered screen updates and of grid line renders."""

    def __init__(self, app) -> None:
        self.app = app
        self.displays: list[float] = []
        self.grid_renders = 0
        self.update_seconds: list[float] = []  # the final render to terminal bytes
        self._console = Console(file=io.StringIO(), force_terminal=True, color_system="truecolor",
                                width=200, legacy_windows=False)
        original = app._display

        def display(screen, renderable) -> None:
            t0 = time.perf_counter()
            original(screen, renderable)
            if renderable is not None and hasattr(renderable, "render_segments"):
                renderable.render_segments(self._console)  # what a real terminal would get
            t1 = time.perf_counter()
            self.update_seconds.append(t1 - t0)
            self.displays.append(t1)

        app._display = display
        render_line = GridView.render_line
        probe = self

        def counting(view, y):
            probe.grid_renders += 1
            return render_line(view, y)

        GridView.render_line = counting


async def watchdog(stalls: list[float], stop: asyncio.Event) -> None:
    while not stop.is_set():
        t = time.perf_counter()
        await asyncio.sleep(0.005)
        stalls.append(time.perf_counter() - t - 0.005)


async def key_latency(app, probe: Probe, count: int, during=None) -> list[float]:
    """Latency of ``count`` arrow keys; ``during()`` runs between keys (keeps a run going)."""
    out = []
    for i in range(count):
        if during is not None:
            during()
        key = KEYS[i % len(KEYS)]
        renders = probe.grid_renders
        shown = len(probe.displays)
        t0 = time.perf_counter()
        app._driver.send_message(events.Key(key, None))
        deadline = t0 + 2.0
        while time.perf_counter() < deadline:
            await asyncio.sleep(0.0005)
            if probe.grid_renders > renders and len(probe.displays) > shown:
                done = next((t for t in probe.displays[shown:] if t > t0), None)
                if done is not None:
                    out.append(done - t0)
                    break
        await asyncio.sleep(0.02)
    return out


def summary(name: str, values: list[float], unit: float = 1000.0) -> str:
    if not values:
        return f"{name}: no samples"
    v = sorted(values)
    p95 = v[min(len(v) - 1, int(0.95 * len(v)))]
    return (f"{name}: n={len(v)} median {statistics.median(v) * unit:.1f} ms, "
            f"p95 {p95 * unit:.1f} ms, max {v[-1] * unit:.1f} ms")


async def idle_keys(doc: MapDocument, size: tuple[int, int], count: int) -> list[float]:
    app = make_app(doc, None, size_hint=size, cursor_blink=False)
    async with app.run_test() as pilot:
        probe = Probe(app)
        await pilot.pause()
        return await key_latency(app, probe, count)


async def keys_during_runs(doc: MapDocument, size: tuple[int, int], count: int) -> dict:
    app = make_app(doc, None, size_hint=size, cursor_blink=False)
    async with app.run_test() as pilot:
        probe = Probe(app)
        await pilot.pause()
        screen = app.main
        handler_seconds: list[float] = []
        generations = 0
        handled = 0
        cls = type(screen)
        original = cls.on_progress

        def on_progress(self, message) -> None:
            nonlocal handled
            t0 = time.perf_counter()
            original(self, message)
            handler_seconds.append(time.perf_counter() - t0)
            handled += 1

        cls.on_progress = on_progress  # Textual dispatches through the class
        problem = Problem(doc.grid, doc.start, doc.goal)
        config = PlanConfig.for_algorithm("paper", population=200, generations=100)
        runs = 0

        def keep_running() -> None:
            nonlocal runs, generations
            if not screen.running:
                if runs:
                    generations += config.generations + 1
                screen.start_run(problem, config)
                runs += 1

        stalls: list[float] = []
        stop = asyncio.Event()
        dog = asyncio.create_task(watchdog(stalls, stop))
        probe.update_seconds.clear()
        FRAMES.clear()
        t0 = time.perf_counter()
        keys = await key_latency(app, probe, count, during=keep_running)
        wall = time.perf_counter() - t0
        stop.set()
        await dog
        screen._supersede_run()
        while any(w.is_running for w in app.workers):
            await asyncio.sleep(0.01)
        cls.on_progress = original
        return {"keys": keys, "stalls": stalls, "handler": handler_seconds,
                "frames": [w for w, _ in FRAMES], "frames_cpu": [c for _, c in FRAMES],
                "runs": runs, "wall": wall, "handled": handled, "generations": generations}


async def until_shown(probe: Probe, shown: int, t0: float, timeout: float = 5.0) -> float:
    """Seconds from ``t0`` until a screen update after the ``shown``-th has been rendered."""
    deadline = t0 + timeout
    while time.perf_counter() < deadline:
        await asyncio.sleep(0.0005)
        done = next((t for t in probe.displays[shown:] if t > t0), None)
        if done is not None:
            return done - t0
    return math.inf


async def press(app, probe: Probe, key: str) -> float:
    """One key through the driver, as a terminal sends it; seconds to its repaint."""
    shown = len(probe.displays)
    t0 = time.perf_counter()
    app._driver.send_message(events.Key(key, key if len(key) == 1 else None))
    latency = await until_shown(probe, shown, t0)
    await asyncio.sleep(0.02)
    return latency


def long_curve(grid) -> tuple:
    """A curve across the whole map (bottom-left to top-right, bending), as the planner's
    result would be: many cubic pieces, in map units."""
    from bgtui.core.curves.bezier import Path

    cs = grid.cell_size
    t = np.linspace(0.0, 1.0, 400)
    pts = np.column_stack([t * grid.width, grid.height * (t + 0.15 * np.sin(6 * t)) / 1.2])
    pts = np.clip(pts, 0.5, [grid.width - 0.5, grid.height - 0.5]) * cs
    segments = tuple(np.array([pts[i], (2 * pts[i] + pts[i + 1]) / 3,
                               (pts[i] + 2 * pts[i + 1]) / 3, pts[i + 1]])
                     for i in range(len(pts) - 1))
    return Path(segments), pts[::8]


async def big_map_keys(doc: MapDocument, size: tuple[int, int], count: int) -> dict:
    """Latency of each kind of key on ``doc`` (see the module docstring)."""
    from bgtui.tui import raster

    small = load_document(ROOT / "maps" / "paper_fig2.map")
    app = make_app(small, None, size_hint=size, cursor_blink=False)
    out: dict[str, list[float]] = {}
    async with app.run_test() as pilot:
        probe = Probe(app)
        await pilot.pause()
        main = app.main
        shown = len(probe.displays)
        t0 = time.perf_counter()
        main._replace_document(doc, None)
        out["open (UI thread, after the read)"] = [await until_shown(probe, shown, t0)]
        await pilot.pause(0.2)
        main.grid_view.move_cursor(doc.grid.width // 2, doc.grid.height // 2)
        await pilot.pause(0.1)
        plan = [("arrow", ("right", "up", "left", "down")), ("shift+arrow", ("shift+right",
                "shift+up", "shift+left", "shift+down")), ("page down/up", ("pagedown",
                "pageup")), ("end/home", ("end", "home")), ("space (edit)", ("space",)),
                ("u (undo)", ("u",))]
        for name, keys in plan:
            out[name] = [await press(app, probe, keys[i % len(keys)]) for i in range(count)]
        out["z (to the overview)"], out["z (back)"] = [], []
        out["arrow in the overview"] = []
        for _ in range(max(3, count // 8)):
            out["z (to the overview)"].append(await press(app, probe, "z"))
            for key in ("right", "up", "left", "down"):
                out["arrow in the overview"].append(await press(app, probe, key))
            out["z (back)"].append(await press(app, probe, "z"))
        path, ctrl = long_curve(doc.grid)
        view = main.grid_view
        out["draw a result"] = []
        for i in range(max(3, count // 8)):
            overlay = raster.overlay(path, ctrl, doc.grid)  # in the worker, during a run
            overlay.layers(view.zoom.dots)
            shown = len(probe.displays)
            t0 = time.perf_counter()
            view.set_overlay(overlay if i % 2 == 0 else None)
            out["draw a result"].append(await until_shown(probe, shown, t0))
            await asyncio.sleep(0.02)
    return out


def generated(side: int) -> MapDocument:
    """A deterministic cluttered map of side x side cells (walls with gaps, 8 % blocks)."""
    sys.path.insert(0, str(ROOT / "tests" / "tui"))
    from tui_helpers import large_doc

    return large_doc(side)


def big_maps(size: tuple[int, int], count: int) -> None:
    berlin = Path("/work/shared/maps/movingai/Berlin_0_1024.map")
    maps = [("1024x1024 " + ("Berlin_0_1024.map" if berlin.is_file() else "generated"),
             (lambda: load_document(berlin)) if berlin.is_file() else (lambda: generated(1024))),
            ("5000x5000 generated", lambda: generated(5000))]
    for name, load in maps:
        t0 = time.perf_counter()
        doc = load()
        read = time.perf_counter() - t0
        print(f"{name} map (read in {read:.2f} s, off the UI thread in the app), "
              f"{count} presses per key:")
        for what, values in asyncio.run(big_map_keys(doc, size, count)).items():
            finite = [v for v in values if math.isfinite(v)]
            print("  " + summary(what, finite) + ("" if len(finite) == len(values)
                                                   else f" ({len(values) - len(finite)} "
                                                        f"never repainted)"))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--keys", type=int, default=200, help="key presses per measurement")
    parser.add_argument("--size", default="80x24", help="terminal size, WxH")
    parser.add_argument("--big-keys", type=int, default=40,
                        help="presses per key on the 1024x1024 and 5000x5000 maps")
    parser.add_argument("--big-only", action="store_true",
                        help="only the 1024x1024 and 5000x5000 figures")
    args = parser.parse_args(argv)
    size = tuple(int(v) for v in args.size.lower().split("x"))
    if args.big_only:
        big_maps(size, args.big_keys)
        return 0
    m64 = load_document(ROOT / "maps" / "cluttered64.map")
    doc64 = MapDocument(m64.grid, start=_free(m64, 0), goal=_free(m64, -1))
    paper = load_document(ROOT / "maps" / "paper_fig2.map")
    paper = MapDocument(paper.grid, start=(0, 0), goal=(15, 15))
    sys.path.insert(0, str(ROOT / "tests" / "tui"))
    from tui_helpers import large_doc

    print(f"terminal {size[0]}x{size[1]}, {args.keys} key presses per figure")
    print(summary("key -> repaint, 64x64 map, idle",
                  asyncio.run(idle_keys(doc64, size, args.keys))))
    print(summary("key -> repaint, 256x256 map, idle",
                  asyncio.run(idle_keys(large_doc(), size, args.keys))))
    for name, doc in (("paper 16x16 map", paper), ("64x64 map", doc64)):
        r = asyncio.run(keys_during_runs(doc, size, args.keys))
        print(summary(f"key -> repaint during paper-config runs ({name})", r["keys"]))
        print(f"  longest event-loop stall: {max(r['stalls']) * 1000:.1f} ms "
              f"({sum(s > 0.1 for s in r['stalls'])} over 100 ms) over {r['wall']:.1f} s, "
              f"{r['runs']} runs")
        print("  " + summary("Progress handler per update", r["handler"]))
        print("  " + summary("screen update, wall (layout + compose + render)", r["frames"]))
        print("  " + summary("screen update, UI-thread CPU", r["frames_cpu"]))
        if r["generations"]:
            print(f"  Progress messages handled: {r['handled']} for ~{r['generations']} "
                  f"generations of finished runs (the rest coalesced by can_replace)")
    big_maps(size, args.big_keys)
    return 0


def _free(doc: MapDocument, which: int) -> tuple[int, int]:
    import numpy as np

    rows, cols = np.nonzero(~doc.grid.occupied)
    order = np.lexsort((cols, rows))
    i = order[which]
    return int(cols[i]), int(rows[i])


if __name__ == "__main__":
    raise SystemExit(main())
