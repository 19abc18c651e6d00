"""What every front end shares about ending: the exit codes, the one-line error, its parser.

A leaf module (it imports nothing of bgtui's) so that ``bgtui.cli``, the batch driver and
``bgtui reproduce`` agree on them without importing one another. ``bgtui.cli`` re-exports
:class:`Exit` and :class:`CliError`; the README documents every code.
"""

from __future__ import annotations

import argparse
import re
from enum import IntEnum
from typing import Any

__all__ = ["CliError", "Exit", "OneLineParser"]


class Exit(IntEnum):
    """Process exit codes (documented in the README and ``bgtui --help``)."""

    OK = 0
    FAILURE = 1  # an unexpected internal error (please report it)
    USAGE = 2  # bad command-line arguments or planner settings
    INPUT = 3  # a map or scenario file is missing, unreadable, too large or malformed
    QUERY = 4  # start/goal outside the map, occupied, equal, or the goal unreachable
    OUTPUT = 5  # an output file cannot be written (or would overwrite an input)
    INFEASIBLE = 6  # --strict, and some plan was not certified feasible
    HANGUP = 129  # SIGHUP: 128 + 1
    INTERRUPTED = 130  # Ctrl-C (SIGINT): 128 + 2
    BROKEN_PIPE = 141  # stdout's reader went away (128 + SIGPIPE), exits without a message
    TERMINATED = 143  # SIGTERM: 128 + 15


class CliError(Exception):
    """A one-line message for stderr and the exit code that goes with it."""

    def __init__(self, code: Exit, message: str) -> None:
        super().__init__(message)
        self.code = code


_NEGATIVE = re.compile(r"^-(?:\.?\d|inf|nan)", re.IGNORECASE)


class OneLineParser(argparse.ArgumentParser):
    """An argparse parser whose errors are one line (a CliError), not usage + error.

    A value that starts like a negative number (``-1e1``, ``-1e-3``, ``-inf``) is a value,
    not an option: argparse's own test takes only ``-N`` and ``-N.N`` (before Python 3.12),
    and ``--start-heading -1e1`` failed as "expected one argument"."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = _NEGATIVE


    def error(self, message: str) -> None:  # type: ignore[override]
        # "argument --seed: --seed must be ..." says the option twice
        message = re.sub(r"^argument (\S+): \1 ", r"\1 ", message)
        raise CliError(Exit.USAGE, f"{message} (see {self.prog} --help)")
