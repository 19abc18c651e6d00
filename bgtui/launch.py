"""The ``bgtui`` command's entry point: Ctrl+C while Python is still loading bgtui.

:func:`bgtui.cli.main` turns Ctrl+C into one line and exit 130, but only once it runs. Loading
it takes ~20 ms (argparse, typing, ...), and a Ctrl+C in that time was a KeyboardInterrupt
traceback out of an ``import``. This module imports nothing but :mod:`sys` before it is inside
a ``try``, so from here on Ctrl+C always ends in that line. (Earlier still, while Python itself
starts up, the interpreter handles it: nothing of bgtui has run.)
"""

import sys

#: bgtui.exits.Exit.INTERRUPTED (not imported: that would reopen the window this closes)
INTERRUPTED = 130


def main() -> int:
    """Load and run :func:`bgtui.cli.main`; returns its exit code."""
    try:
        from bgtui.signals import note_early_sigint

        note_early_sigint()
        from bgtui.cli import main as run

        return run(exit_fast=True)
    except KeyboardInterrupt:
        print("bgtui: interrupted", file=sys.stderr)
        return INTERRUPTED
