"""The batch's one writer: each run's export, its SVGs, then its JSON line, in task order.

Outcomes arrive here in the order of the tasks, whoever planned them. For each: the SVGs, then
the export, each written atomically (:mod:`bgtui.io.atomic`), then the ``{"type": "run"}``
line, so a line on stdout names a complete export with its pictures; a run ``--resume`` found
done is reported from its export, exactly as it was when it was planned. A signal between a
run's SVGs and its export removes those SVGs (:meth:`Writer.recover`): pictures of a run with
no export were left behind. An impossible query is a ``{"type":
"impossible"}`` line. After the last run of a query planned ``--runs`` times comes its
``{"type": "summary"}`` line. :meth:`Writer.close` prints the suite's table and decides the
exit code.
"""

from __future__ import annotations

import json
import os
import sys
from typing import Any

from bgtui.batch.report import Figures, failure_reason, run_record, run_statistics
from bgtui.exits import CliError, Exit
from bgtui.printable import printable
from bgtui.signals import held

__all__ = ["Writer"]


class Writer:
    def __init__(self, args, batch, suite: bool) -> None:
        from bgtui.batch.report import PlanLines, SuiteTable

        self.args, self.batch = args, batch
        self.console = None
        if not args.quiet:
            from rich.console import Console

            self.console = Console(stderr=True, highlight=False)
            if self.console.width < 20:    # COLUMNS=0 printed nothing at all, 1 an empty table
                self.console = Console(stderr=True, highlight=False, width=80)
        self.lines = None if suite else PlanLines(self.console)
        self.table = SuiteTable() if suite else None
        self.progress = None
        self.failures: list[dict[str, Any]] = []
        self.impossible: list[str] = []
        self.stale: list[str] = []  # files at impossible runs' names, from an earlier batch
        self.done = self.resumed = 0
        self._group: list[Figures] = []
        self._group_task = None
        self._current = None
        self._drawn: list[str] = []  # the SVGs of the run being written, so far

    def finish(self, task, handle) -> None:
        """Write what ``handle()`` gives for ``task`` (see the module docstring)."""
        from bgtui.batch import emit

        outcome = handle()
        resumed = isinstance(outcome, dict)
        stem = self.batch.stems[task.map_key]
        self._close_group(task)
        if not resumed and outcome.error is not None:
            start, goal = task.cells
            if self.args.strict:
                raise CliError(Exit.QUERY, f"{task.where}{outcome.error}")
            record = {"type": "impossible", "map": stem, "start": start, "goal": goal,
                      "algorithm": task.job.config.algorithm, "seed": task.job.config.seed,
                      "error": outcome.error}
            stale = _stale(task)
            if stale:
                record["stale"] = stale
            with held():
                emit(record)
                self.impossible.append(f"{task.where}{start} -> {goal}: {outcome.error}")
                self.stale += stale
                self._count(stem, None, False)
            return
        self._current = task
        doc = outcome if resumed else self._write(task, outcome)
        self._report(task, doc, resumed)

    def _report(self, task, doc: dict[str, Any], resumed: bool) -> None:
        from bgtui.batch import emit

        stem = self.batch.stems[task.map_key]
        record = run_record(doc)
        with held():  # the line and the count go together, or neither does
            emit({"type": "run", "map": stem, "out": str(task.files.export.path), **record})
            self._current = None
            self._drawn = []      # this run's pictures are its own now, with its line
            if not doc["feasible"]:
                self.failures.append(doc)
            self._group.append(Figures.of(record))
            self._group_task = task
            self._count(stem, record, resumed)
        if self.lines is not None:
            self.lines.run(doc, str(task.files.export.path))

    def _write(self, task, outcome) -> dict[str, Any]:
        """The SVGs, then the export, all or nothing (:func:`~bgtui.io.atomic.atomic_write_all`:
        written one by one, a failure of the export left the run's new SVGs with no export):
        an export that is there says its run is complete."""
        from bgtui.io.atomic import atomic_write_all

        self._drawn = []
        path = str(task.files.export.path)
        roles = {str(out.path): "the SVG" for out in task.files.svgs}
        roles[path] = "the export"
        files = [(str(out.path), text.encode("utf-8"))
                 for out, text in zip(task.files.svgs, outcome.svgs)]
        try:
            atomic_write_all(files + [(path, outcome.text.encode("utf-8"))],
                             replaced=self._drawn.append)
        except OSError as exc:
            where = exc.filename if exc.filename in roles else path
            raise CliError(Exit.OUTPUT, f"{where}: cannot write {roles[where]}: "
                                        f"{exc.strerror or exc}")
        return json.loads(outcome.text)

    def recover(self) -> None:
        """After an interruption: a run whose export was already in place when the signal
        came is reported too, so the lines and the summary cover every export written."""
        from bgtui.batch.suite import finished_export

        task, self._current = self._current, None
        drawn, self._drawn = self._drawn, []
        if task is not None:
            doc = finished_export(task)
            if doc is not None:
                self._report(task, doc, False)
                return
            for path in drawn:                 # pictures of a run that has no export
                try:
                    os.unlink(path)
                except OSError:
                    pass

    def _count(self, stem: str, record, resumed: bool) -> None:
        self.done += 1
        self.resumed += resumed
        if self.table is not None:
            self.table.add(stem, record, resumed)
        if self.progress is not None:
            self.progress.add(None if record is None else record["feasible"], resumed)

    def _close_group(self, task) -> None:
        """The --runs summary of the query before ``task`` (None: the last query)."""
        from bgtui.batch import emit

        last = self._group_task
        if last is None or (task is not None and task.index // self.args.runs ==
                            last.index // self.args.runs):
            return
        if len(self._group) > 1:
            stats = run_statistics(self._group)
            start, goal = last.cells
            emit({"type": "summary", "map": self.batch.stems[last.map_key], "start": start,
                  "goal": goal, **stats})
            if self.lines is not None:
                self.lines.stats(start, goal, stats)
        self._group, self._group_task = [], None

    def close(self, interrupted: bool, why: str = "interrupted") -> int:
        """The suite's table (also when interrupted, or stopped by an error: it covers what
        was written, under a title that begins with ``why``); the exit code when the batch
        ran to its end."""
        if not interrupted:
            self._close_group(None)
        if self.table is not None and self.console is not None and self.table.done:
            total = self.batch.total
            took = f" in {self.progress.elapsed:.1f} s" if self.progress is not None else ""
            title = (f"{why}: {self.done} of {total} runs written{took}" if interrupted
                     else f"{total} runs{took}")
            if self.resumed:
                title += f" ({self.resumed} found done by --resume)"
            self.table.print(self.console, title)
        if interrupted:
            return int(Exit.INTERRUPTED)
        if self.args.strict and self.failures:
            doc = self.failures[0]
            print(f"bgtui: --strict: {len(self.failures)} of {self.done} plans not certified "
                  f"feasible; first {doc['start']['cell']} -> {doc['goal']['cell']} seed "
                  f"{doc['planner']['seed']}: {failure_reason(doc)}", file=sys.stderr)
            return int(Exit.INFEASIBLE)
        if self.stale:
            n = len(self.stale)
            which = ("1 file at the name of an impossible run was" if n == 1 else
                     f"{n} files at the names of impossible runs were")
            first = ":" if n == 1 else "; first"
            print(f"bgtui: warning: {which} not written by this batch (left as "
                  f"{'it was' if n == 1 else 'they were'}){first} {printable(self.stale[0])}",
                  file=sys.stderr)
        if self.impossible:
            print(f"bgtui: {len(self.impossible)} of {self.done} runs were impossible "
                  f"queries; first {printable(self.impossible[0])}", file=sys.stderr)
            return int(Exit.QUERY)
        return int(Exit.OK)


def _stale(task) -> list[str]:
    """The files already at an impossible run's names (its export, its SVGs): most likely an
    earlier batch's, planned when the query was possible (a map edited since). They are left
    as they were -- never delete what the user has -- and named, so that nobody takes them for
    this batch's."""
    from bgtui.io.atomic import target_kind

    seen: list[str] = []
    for out in (task.files.export, *task.files.svgs):
        # a file, not a device (/dev/null takes every run's output) nor a name given twice
        if target_kind(out.path) == "file" and str(out.path) not in seen:
            seen.append(str(out.path))
    return seen
