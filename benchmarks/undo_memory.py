"""What an edit costs in memory: resident set size as the app is edited on a large map.

    python benchmarks/undo_memory.py [--side 5000] [--edits 30]

Runs the real app (the CLI's factory) headless in this process on an empty ``side x side`` map
and toggles ``--edits`` cells with the space key, one undo step each, then draws a 100-cell wall
with the mouse-stroke API (one step). RSS is read from ``/proc/self/status`` after a garbage
collection. The first few edits raise it once (each edit builds a new immutable grid, and the
allocator keeps the high-water mark of those copies); the figure that matters is the growth per
edit after them. Every edit stays
undoable, so whatever undo keeps shows up here.

Target: the growth per edit is proportional to the cells the edit changed (bytes, not the
``side * side`` bytes of a copy of the grid).
"""

from __future__ import annotations

import argparse
import asyncio
import gc
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from bgtui.core.model.grid import Grid  # noqa: E402
from bgtui.io.maps import MapDocument  # noqa: E402
from bgtui.tui.app import make_app  # noqa: E402


WARM_UP = 5


def rss_mb() -> float:
    gc.collect()
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    raise RuntimeError("no VmRSS in /proc/self/status (Linux only)")


async def measure(side: int, edits: int) -> None:
    doc = MapDocument(Grid.empty(side, side, name=f"empty{side}"))
    app = make_app(doc, size_hint=(100, 30), cursor_blink=False)
    async with app.run_test() as pilot:
        await pilot.pause()
        main = app.main
        base = rss_mb()
        print(f"{side}x{side} map ({side * side / 2**20:.1f} MiB of cells), app up: "
              f"RSS {base:.0f} MB")
        for i in range(edits):
            main.grid_view.move_cursor(i % side, i // side)
            await pilot.press("space")
            await pilot.pause()
            if i + 1 == WARM_UP:
                first = rss_mb()
                print(f"after {WARM_UP} edits: RSS {first:.0f} MB ({first - base:+.0f} MB: "
                      f"the grid copies an edit makes, paid once)")
        after = rss_mb()
        print(f"after {edits} one-cell edits, each undoable: RSS {after:.0f} MB, "
              f"{(after - first) / (edits - WARM_UP):+.2f} MB per edit after the first {WARM_UP}")
        main.editor.begin_stroke()
        main._stroke_value = True
        main._paint([(c, side // 2) for c in range(100)])
        main.editor.end_stroke()
        await pilot.pause()
        stroke = rss_mb()
        print(f"after a 100-cell stroke: RSS {stroke:.0f} MB, {stroke - after:+.2f} MB")
        for _ in range(edits + 1):
            await pilot.press("u")
        await pilot.pause()
        undone = rss_mb()
        occupied = int(main.editor.grid.occupied.sum())
        print(f"after undoing all of it: RSS {undone:.0f} MB, {occupied} cells occupied")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--side", type=int, default=5000, help="map side in cells")
    parser.add_argument("--edits", type=int, default=30, help="one-cell edits to make")
    args = parser.parse_args(argv)
    if args.edits <= WARM_UP:
        parser.error(f"--edits must be more than {WARM_UP}")
    asyncio.run(measure(args.side, args.edits))


if __name__ == "__main__":
    main()
