"""How far a batch has got, on stderr: done/total, rate, ETA and how many plans were feasible.

On a terminal it is a rich progress bar (redrawn in place, stdout left alone: it carries the
JSON lines). Anywhere else (a log file, CI) it is a plain line every few seconds::

    bgtui: 120/500 runs (24.0%), 3.1 runs/s, ETA 2m03s, 110 feasible, 2 impossible

Silent with --quiet. The plain line is written by a daemon thread, so it keeps coming while one
long plan runs; both forms print through the same console as the rest of the summary.
"""

from __future__ import annotations

import threading
import time

__all__ = ["Progress", "eta_text"]

PLAIN_EVERY = 5.0  # seconds between plain lines


def eta_text(seconds: float | None) -> str:
    if seconds is None or seconds != seconds or seconds == float("inf"):
        return "-"
    s = int(round(seconds))
    if s >= 3600:
        return f"{s // 3600}h{s % 3600 // 60:02d}m"
    return f"{s // 60}m{s % 60:02d}s" if s >= 60 else f"{s}s"


class Progress:
    """Counts runs as the batch writes them; shows them as described in the module docstring.

    ``skipped`` runs (found done by --resume) count as done but not in the rate or the ETA.
    """

    def __init__(self, console, total: int, interval: float | None = None) -> None:
        self.console = console
        self.total = total
        self.done = self.skipped = self.feasible = self.impossible = 0
        self.interval = PLAIN_EVERY if interval is None else interval
        self._t0 = time.monotonic()
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._bar = None
        self._thread: threading.Thread | None = None

    def __enter__(self) -> "Progress":
        if self.console is None or self.total <= 1:
            return self
        if self.console.is_terminal:
            from rich.progress import BarColumn, MofNCompleteColumn, TextColumn
            from rich.progress import Progress as Bar

            self._bar = Bar(TextColumn("planning"), BarColumn(), MofNCompleteColumn(),
                            TextColumn("{task.fields[rate]}"), TextColumn("ETA"),
                            TextColumn("{task.fields[eta]}"),
                            TextColumn("{task.fields[feasible]}"), console=self.console,
                            redirect_stdout=False, redirect_stderr=False, transient=True)
            self._bar.start()
            self._task = self._bar.add_task("planning", total=self.total, **self._fields())
        else:
            self._thread = threading.Thread(target=self._plain_loop, name="bgtui-progress",
                                            daemon=True)
            self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        if self._bar is not None:
            self._bar.stop()
        if self._thread is not None:
            self._thread.join(timeout=1)

    def add(self, feasible: bool | None, skipped: bool = False) -> None:
        """One run written: feasible True/False, or None for an impossible query."""
        with self._lock:
            self.done += 1
            self.skipped += skipped
            self.feasible += feasible is True
            self.impossible += feasible is None
        if self._bar is not None:
            self._bar.update(self._task, completed=self.done, **self._fields())

    @property
    def elapsed(self) -> float:
        return time.monotonic() - self._t0

    def rate(self) -> float:
        """Runs planned per second since the start (runs found done by --resume left out)."""
        elapsed = time.monotonic() - self._t0
        return (self.done - self.skipped) / elapsed if elapsed > 0 else 0.0

    def eta(self) -> float | None:
        rate = self.rate()
        return (self.total - self.done) / rate if rate > 0 else None

    def _fields(self) -> dict[str, str]:
        feasible = f"{self.feasible} feasible"
        if self.impossible:
            feasible += f", {self.impossible} impossible"
        return {"rate": f"{self.rate():.1f} runs/s", "eta": eta_text(self.eta()),
                "feasible": feasible}

    def line(self) -> str:
        with self._lock:
            share = self.done / self.total if self.total else 1.0
            f = self._fields()
            return (f"bgtui: {self.done}/{self.total} runs ({share:.1%}), {f['rate']}, "
                    f"ETA {f['eta']}, {f['feasible']}")

    def _plain_loop(self) -> None:
        from rich.text import Text

        while not self._stop.wait(self.interval):
            self.console.print(Text(self.line()), soft_wrap=True)
