"""The ``bgtui`` command's entry point: Ctrl+C while Python is still loading bgtui.

:func:`bgtui.cli.main` turns Ctrl+C into one line and exit 130, but only once it runs. Loading
it takes ~20 ms (argparse, typing, ...), and a Ctrl+C in that time was a KeyboardInterrupt
traceback out of an ``import``. This module imports nothing but :mod:`sys` before it is inside
a ``try``, so from here on Ctrl+C always ends in that line. (Earlier still, while Python itself
starts up, the interpreter handles it: nothing of bgtui has run.)

It also gives numpy's BLAS one thread, unless the environment says otherwise, before numpy is
loaded (only then does the setting count). bgtui's arrays are many small ones: the only BLAS
calls long enough for OpenBLAS to split across threads are dot products of ~10^4 numbers, which
take microseconds on one thread, and a thread handed such work on a busy machine waits for a
core. On a 128x128 maze, with two plans on two cores, one dot product in the objective took
13.8 ms a call on average and half of the objective's time; on one thread it vanished from the
profile.
"""

import os
import sys

#: the thread counts of the BLAS libraries numpy may be built with (OpenBLAS, MKL, OpenMP)
SINGLE_THREADED = ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "OMP_NUM_THREADS")

#: bgtui.exits.Exit.INTERRUPTED (not imported: that would reopen the window this closes)
INTERRUPTED = 130


def main() -> int:
    """Load and run :func:`bgtui.cli.main`; returns its exit code."""
    try:
        for name in SINGLE_THREADED:
            os.environ.setdefault(name, "1")
        from bgtui.cli import main as run

        return run()
    except KeyboardInterrupt:
        print("bgtui: interrupted", file=sys.stderr)
        return INTERRUPTED
