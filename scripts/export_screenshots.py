"""Save an SVG screenshot of the app for the README: ``docs/screenshot.svg``.

    python scripts/export_screenshots.py [--size 120x36] [--out docs/screenshot.svg]

The app is built by the CLI's own factory on the bundled paper map (Fig. 2), which opens with
the paper's Fig. 3(a) query (cell 0 to cell 255); a seeded run of the default algorithm is
planned, the convex hull switched on, and the screen exported once the result is shown. The
clock is frozen, the cursor does not blink and the theme is textual-dark whatever the user
chose last, so the picture is reproducible.
"""

from __future__ import annotations

import argparse
import asyncio
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from bgtui.io.bundled import path_of  # noqa: E402
from bgtui.io.maps import load_document  # noqa: E402
from bgtui.tui.app import make_app  # noqa: E402


async def screenshot(size: tuple[int, int], timeout: float = 60.0) -> str:
    source = str(path_of("paper_fig2.map"))
    doc = load_document(source)
    app = make_app(doc, source, size_hint=size, clock=lambda: 0.0, cursor_blink=False,
                   theme="textual-dark")
    async with app.run_test() as pilot:
        await pilot.pause()
        main = app.main
        if (main.editor.doc.start, main.editor.doc.goal) != ((0, 0), (15, 15)):
            raise SystemExit("export_screenshots: the paper map did not open with 0 -> 255")
        await pilot.press("r")
        waited = 0.0
        while app.main.result is None or not app.main.settled:
            if waited > timeout:
                raise SystemExit("export_screenshots: the run did not finish")
            await pilot.pause(0.05)
            waited += 0.05
        await app.workers.wait_for_complete()
        await pilot.press("h")
        await pilot.pause()
        return app.export_screenshot(title="bgtui")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--size", default="120x36", help="terminal size WxH")
    parser.add_argument("--out", default=str(ROOT / "docs" / "screenshot.svg"))
    args = parser.parse_args(argv)
    width, height = (int(v) for v in args.size.lower().split("x"))
    svg = asyncio.run(screenshot((width, height)))
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(svg, encoding="utf-8")
    print(f"wrote {out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
