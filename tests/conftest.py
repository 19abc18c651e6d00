"""Shared pytest set-up: a test that hangs ends the run with every thread's traceback, and a
test that leaves a process of its own running is an error (the process is killed).

And the tests run with Ctrl+C as a terminal gives it: a shell's background job (``pytest &`` in
a script) starts with SIGINT ignored, which its children inherit, so a batch the tests stop with
SIGINT planned its million generations on.

The first two guard the CI's time limit. A hang (a batch that never ended, an unbounded read of its
output) used up the whole limit with no word of where it was; and a failed test's long batch
(a million generations, meant to be stopped by a signal) kept both cores busy for the rest of
the run, slowing every later test.
"""

from __future__ import annotations

import faulthandler
import os
import signal
import sys
import time

import pytest

#: no test takes a tenth of this; one that does is stuck, and the run ends with tracebacks
HUNG_AFTER_S = 600.0

#: the real stderr, kept when pytest starts: during a test fd 2 is pytest's capture file, which
#: a dump before faulthandler's exit would go to and be lost with the process
_STDERR = None


def _children() -> dict[int, str]:
    """This process's running children (not zombies) and their command lines (Linux)."""
    me = os.getpid()
    found: dict[int, str] = {}
    try:
        pids = [int(d) for d in os.listdir("/proc") if d.isdigit()]
    except OSError:
        return found
    for pid in pids:
        try:
            with open(f"/proc/{pid}/stat", "rb") as f:
                stat = f.read()
            fields = stat[stat.rindex(b")") + 2:].split()
            if int(fields[1]) != me or fields[0] == b"Z":
                continue
            with open(f"/proc/{pid}/cmdline", "rb") as f:
                found[pid] = f.read().replace(b"\0", b" ").decode(errors="replace").strip()
        except (OSError, ValueError):
            continue
    return found


_HELPERS = ("multiprocessing.forkserver", "multiprocessing.resource_tracker",
            "multiprocessing.spawn", "--multiprocessing-fork")


def _ours(cmdline: str) -> bool:
    """A process a test started itself, not one of multiprocessing's helpers (the forkserver,
    the resource tracker, Dask's spawned workers), which outlive a test by design."""
    return not any(helper in cmdline for helper in _HELPERS)


def pytest_configure(config):
    global _STDERR
    _STDERR = os.fdopen(os.dup(2), "w")
    if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
        signal.signal(signal.SIGINT, signal.default_int_handler)  # (children: the default)


@pytest.fixture(autouse=True)
def _bounded_and_tidy():
    faulthandler.dump_traceback_later(HUNG_AFTER_S, exit=True, file=_STDERR or sys.__stderr__)
    before = set(_children()) if sys.platform.startswith("linux") else None
    try:
        yield
    finally:
        faulthandler.cancel_dump_traceback_later()
    if before is None:
        return
    deadline = time.monotonic() + 3.0  # one that was told to stop may still be on its way
    while True:
        left = {pid: cmd for pid, cmd in _children().items()
                if pid not in before and _ours(cmd)}
        if not left or time.monotonic() > deadline:
            break
        time.sleep(0.05)
    for pid in left:
        try:
            if os.getpgid(pid) == pid:  # (a session of its own: its workers go with it)
                os.killpg(pid, signal.SIGKILL)
            else:
                os.kill(pid, signal.SIGKILL)
        except OSError:
            pass
    if left:
        pytest.fail("the test left processes running (now killed): "
                    + "; ".join(f"{pid}: {cmd[:120]}" for pid, cmd in left.items()),
                    pytrace=False)
