"""Where a batch run's files go, checked before any planning so that a failure writes nothing.

:func:`lay_out` names every file a run will write: one export per plan and, with ``--svg``, the
plan picture and its two plots (``X.svg``, ``X.convergence.svg``, ``X.curvature.svg``). An
output is a folder when there are several plans, when its argument ends with ``/``, or when it
is an existing folder; exports in a folder are named ``<map>_<start>-<goal>_s<seed>.json`` and
a query that the scenario repeats gets ``_2``, ``_3``, ... so every run's export survives. The
map's name is made safe as a file name first (a JSON map's ``name`` could hold ``../``).

:func:`check` then refuses, with one line naming the file (an :class:`OutputError`):

* an output that is one of the inputs (the map, its image, the scenario), or that another
  output would also write, compared by resolved path and by same-file identity (device and
  inode), never by spelling;
* an output that exists and is neither a regular file nor a character device (a FIFO would
  block, a directory cannot be replaced); a character device such as ``/dev/null`` is written
  into directly (see :mod:`bgtui.io.atomic`) and may be named more than once;
* an output whose folder is missing, not a folder, or not writable -- the folder of the file
  a write would replace, so a symbolic link's target's (a dangling link into a missing folder
  is refused too), and writable as found by creating and removing a temporary file there, as
  the write will (root may create nothing in /proc or /sys, whatever the permission bits say).

:func:`create_folders` makes the output folders, the only thing written before planning.
"""

from __future__ import annotations

import dataclasses
import os
import re
from collections.abc import Collection, Sequence
from pathlib import Path

from bgtui.io.atomic import creatable, name_too_long, read_only, target_kind, write_target

__all__ = ["Checker", "Layout", "Namer", "Output", "OutputError", "PlanFiles", "check",
           "check_folders", "create_folders", "export_names", "lay_out", "plan_files",
           "safe_stem", "svg_files", "wants_folder"]

PLOT_SUFFIXES = (".convergence.svg", ".curvature.svg")


class OutputError(Exception):
    """An output that cannot or must not be written; the message is one line."""


@dataclasses.dataclass(frozen=True)
class Output:
    path: Path
    role: str  # how a message names it: "--out", "--svg", "the export", ...


@dataclasses.dataclass(frozen=True)
class PlanFiles:
    """The files of one plan: its export and, with --svg, its three pictures."""

    export: Output
    svgs: tuple[Output, ...] = ()


@dataclasses.dataclass(frozen=True)
class Layout:
    plans: list[PlanFiles]
    folders: list[tuple[Path, str]]  # (folder, option) to create before anything is written

    def outputs(self) -> list[Output]:
        return [o for plan in self.plans for o in (plan.export, *plan.svgs)]


def wants_folder(text: str) -> bool:
    """Whether an output argument names a folder: a trailing separator or an existing folder."""
    seps = tuple(s for s in (os.sep, os.altsep) if s)
    return text.endswith(seps) or os.path.isdir(text)


def safe_stem(name: str) -> str:
    """``name`` as a file-name stem: separators, control and shell-hostile characters become
    ``_``, no leading dot, at most 100 bytes of UTF-8 (100 characters of CJK were 300 bytes,
    and a plan's file name then too long to write); ``map`` if nothing is left."""
    stem = re.sub(r"[^\w.+-]", "_", name).lstrip(".")
    stem = stem.encode("utf-8")[:100].decode("utf-8", "ignore")
    return stem or "map"


def export_names(stem: str, keys: Sequence[tuple[int, int, int]]) -> list[str]:
    """File names for plans keyed (start cell, goal cell, seed), in order; repeats get _2, _3."""
    namer = Namer()
    return [namer.name(stem, *key) for key in keys]


class Namer:
    """Export names given one at a time (a suite names each plan as it comes): the k-th plan
    with the same stem, cells and seed gets ``_k`` (k > 1)."""

    def __init__(self) -> None:
        self._seen: dict[tuple[str, int, int, int], int] = {}

    def name(self, stem: str, start: int, goal: int, seed: int) -> str:
        key = (stem, start, goal, seed)
        self._seen[key] = self._seen.get(key, 0) + 1
        repeat = f"_{self._seen[key]}" if self._seen[key] > 1 else ""
        return f"{stem}_{start}-{goal}_s{seed}{repeat}.json"


def svg_files(svg: Path) -> tuple[Path, Path, Path]:
    """The plan picture and its convergence and curvature plots; a device takes all three."""
    if target_kind(svg) == "device":
        return svg, svg, svg
    base = svg.with_suffix("") if svg.suffix.lower() == ".svg" else svg
    return (svg,) + tuple(base.with_name(base.name + s) for s in PLOT_SUFFIXES)  # type: ignore


def lay_out(out: str, svg: str | None, stem: str,
            keys: Sequence[tuple[int, int, int]]) -> Layout:
    """Every file of a run of ``keys`` plans (see the module docstring)."""
    many = len(keys) > 1
    folders: list[tuple[Path, str]] = []
    out_folder = many or wants_folder(out)
    svg_folder = svg is not None and (many or wants_folder(svg))
    if out_folder:
        folders.append((Path(out), "--out"))
        exports = [Output(Path(out) / name, "the export") for name in export_names(stem, keys)]
    else:
        exports = [Output(Path(out), "--out")]
    if svg_folder:
        folders.append((Path(svg), "--svg"))  # type: ignore[arg-type]
    return Layout([plan_files(export, svg, svg_folder) for export in exports], folders)


def plan_files(export: Output, svg: str | None, svg_folder: bool) -> PlanFiles:
    """One plan's export and, with ``svg``, its three pictures (named after the export in an
    SVG folder)."""
    if svg is None:
        return PlanFiles(export)
    first = Path(svg) / (export.path.stem + ".svg") if svg_folder else Path(svg)
    role = "the SVG" if svg_folder else "--svg"
    plan_svg, conv, curv = svg_files(first)
    return PlanFiles(export, (Output(plan_svg, role), Output(conv, f"{role}'s convergence plot"),
                              Output(curv, f"{role}'s curvature plot")))


def check(layout: Layout, inputs: Sequence[tuple[str, str]], resume: bool = False) -> None:
    """Refuse a layout that would lose data or fail part-way; ``inputs`` are (path, role).
    With ``resume`` a read-only output is let through: it may be a finished export that
    ``--resume`` only reads (the write, if one comes, refuses it then)."""
    checker = Checker(inputs, resume)
    for output in layout.outputs():
        checker.clash(output)
    for folder, option in layout.folders:
        _check_folder(folder, option)
    in_folders = {folder for folder, _ in layout.folders}
    for output in layout.outputs():
        _check_file(output, output.path.parent in in_folders, resume)


class Checker:
    """The same checks as :func:`check`, one output at a time, for a batch that streams: a
    suite checks its folders first (:func:`check_folders`) and each plan's files just before
    that plan, so the first plan does not wait for every output of a long suite."""

    def __init__(self, inputs: Sequence[tuple[str, str]], resume: bool = False) -> None:
        self._resume = resume
        self._inputs: dict[object, tuple[str, str]] = {}
        for path, role in inputs:
            for key in _identity(Path(path)):
                self._inputs.setdefault(key, (path, role))
        self._written: dict[object, Output] = {}

    def clash(self, output: Output) -> None:
        """OutputError if ``output`` is an input or another output already checked."""
        kind = target_kind(output.path)
        for key in _identity(output.path):
            if key in self._inputs:
                path, role = self._inputs[key]
                raise OutputError(f"{output.path}: {output.role} would overwrite {role} "
                                  f"({path}); choose another output name")
            if kind == "device":
                continue
            other = self._written.setdefault(key, output)
            if other is not output:
                raise OutputError(f"{output.path}: {output.role} and {other.role} would both "
                                  f"write this file; give them different names")

    def file(self, output: Output) -> None:
        """Every check of one output file: not an input or another output, a regular file
        (or a character device) in a folder it can be written in."""
        self.clash(output)
        _check_file(output, False, self._resume)

    def plan(self, files: PlanFiles, folders: Collection[Path] = ()) -> None:
        """Every check of one plan's files; ``folders`` are those already checked."""
        for output in (files.export, *files.svgs):
            self.clash(output)
            _check_file(output, output.path.parent in folders, self._resume)


def check_folders(layout: Layout) -> None:
    """The folder checks of :func:`check` alone (missing, not a folder, not writable)."""
    for folder, option in layout.folders:
        _check_folder(folder, option)


def create_folders(layout: Layout) -> list[Path]:
    """Make the output folders (after :func:`check`); OutputError if one cannot be made.
    Returns the folders made (missing parents too), outermost first, so that a batch that
    fails before it writes anything can take them away again."""
    made: list[Path] = []
    for folder, option in layout.folders:
        # a level at a time, keeping those mkdir itself made: worked out from the path's text
        # beforehand, 'new/../mine/sub' counted the user's own 'mine' as made (it looked
        # missing while 'new' was), and it was taken away after an error
        for level in [*reversed(folder.parents), folder]:
            try:
                os.mkdir(level)
            except FileExistsError:
                continue
            except OSError as exc:
                if level != folder and level.is_dir():      # (a root, a mount point, ...)
                    continue
                raise OutputError(f"{folder}: cannot create the {option} folder: "
                                  f"{exc.strerror or exc}") from None
            made.append(level)
        if not folder.is_dir():
            raise OutputError(f"{folder}: cannot create the {option} folder: "
                              f"{_kind(folder)} is in the way")
    return made


def _identity(path: Path) -> list[object]:
    """Keys that are equal for two names of one file: the resolved path, and for an existing
    file its (device, inode)."""
    keys: list[object] = [os.path.normcase(os.path.realpath(path))]
    try:
        info = os.stat(path)
        keys.append((info.st_dev, info.st_ino))
    except OSError:
        pass
    return keys


def _check_folder(folder: Path, option: str) -> None:
    if folder.exists():
        if not folder.is_dir():
            raise OutputError(f"{folder}: {option} must be a folder here (several plans, or a "
                              f"name ending in '/'), but it is {_kind(folder)}")
        if not os.access(folder, os.W_OK | os.X_OK):
            raise OutputError(f"{folder}: cannot write into the {option} folder: "
                              f"permission denied")
        failed = creatable(folder)
        if failed is not None:
            raise OutputError(f"{folder}: cannot write into the {option} folder: "
                              f"{failed.strerror or failed}")
        return
    ancestor = folder.parent
    while not ancestor.exists() and ancestor != ancestor.parent:
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise OutputError(f"{folder}: cannot create the {option} folder: {ancestor} is "
                          f"{_kind(ancestor)}")
    if not os.access(ancestor, os.W_OK | os.X_OK):
        raise OutputError(f"{folder}: cannot create the {option} folder: permission denied "
                          f"in {ancestor}")


def _check_file(output: Output, checked_parent: bool, resume: bool = False) -> None:
    kind = target_kind(output.path)
    if kind == "a directory":
        raise OutputError(f"{output.path}: {output.role} is a folder; give a file name")
    if kind.startswith("this process's"):
        raise OutputError(f"{output.path}: {output.role} is the file {kind[15:]} goes to; "
                          f"replacing it would lose what bgtui writes there: give a file name")
    if kind not in ("new", "file", "device"):
        raise OutputError(f"{output.path}: {output.role} is {kind}, not a regular file; bgtui "
                          f"writes regular files and character devices such as /dev/null only")
    if kind == "device":
        return
    locked = read_only(output.path) if kind == "file" and not resume else None
    if locked:
        raise OutputError(f"{output.path}: cannot write {output.role}: {locked}; bgtui does not "
                          f"replace a file that may not be written")
    target = write_target(output.path)
    parent = target.parent
    if name_too_long(target):         # (in a folder still to be made too: 255 bytes)
        raise OutputError(f"{output.path}: cannot write {output.role}: its name is longer "
                          f"than {parent} allows")
    if checked_parent and parent == output.path.parent:
        return
    if not parent.exists():
        raise OutputError(f"{output.path}: cannot write {output.role}: no such folder "
                          f"{parent}")
    if not parent.is_dir():
        raise OutputError(f"{output.path}: cannot write {output.role}: {parent} is "
                          f"{_kind(parent)}")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise OutputError(f"{output.path}: cannot write {output.role}: permission denied in "
                          f"{parent}")
    failed = creatable(parent)
    if failed is not None:
        raise OutputError(f"{output.path}: cannot write {output.role}: cannot create a file in "
                          f"{parent}: {failed.strerror or failed}")


def _kind(path: Path) -> str:
    kind = target_kind(path)
    return {"file": "a file", "device": "a character device", "new": "missing"}.get(kind, kind)
