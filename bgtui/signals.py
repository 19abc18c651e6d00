"""SIGTERM and SIGHUP end a run the way Ctrl+C does.

Python turns SIGINT into KeyboardInterrupt, so an interrupted export removes its temporary file
(``bgtui.io.atomic`` cleans up on any exception) and the CLI prints one line. SIGTERM and SIGHUP
would kill the process on the spot, leaving ``.p.json.XXXX.tmp`` behind and saying nothing.
Inside :func:`like_ctrl_c` they raise :class:`Terminated` instead, a BaseException like
KeyboardInterrupt (so no ``except Exception`` swallows it), and the CLI exits with
``128 + signal`` after the same clean-up. A second signal while the first one is being handled
is ignored, so it cannot interrupt the clean-up itself.

:func:`held` keeps Ctrl+C, SIGTERM and SIGHUP waiting for the length of a block that must not
be cut in two (a batch reporting a run: its JSON line and its count in the summary; a Dask
cluster starting); they are delivered as soon as the block ends.
"""

from __future__ import annotations

import contextlib
import signal
import sys
import threading
from collections.abc import Iterator

__all__ = ["Terminated", "blocked", "early_interrupt", "held", "like_ctrl_c",
           "note_early_sigint", "raise_if_received", "received"]

#: the first signal :func:`like_ctrl_c`'s handlers turned into an exception (see received)
_received: int | None = None


#: SIGINTs the bgtui command's first handler saw (see note_early_sigint)
_early: list[int] = []


def _note_early(signum: int, frame: object) -> None:
    _early.append(signum)
    raise KeyboardInterrupt


def note_early_sigint() -> None:
    """SIGINT's handler while bgtui loads (the bgtui command sets it first thing): a
    KeyboardInterrupt as Python's own, and a note of it. An import can swallow the interrupt
    (numpy turns it into an ImportError, which a module importing something optional
    catches): the run went on to its end and exited 0 as if no Ctrl+C had come (1 of 12 in a
    benchmark). :func:`early_interrupt` hands SIGINT back and raises what was swallowed."""
    if signal.getsignal(signal.SIGINT) is signal.default_int_handler:
        signal.signal(signal.SIGINT, _note_early)


def early_interrupt() -> None:
    """Give SIGINT back to Python's own handler if :func:`note_early_sigint`'s is still in
    place, and raise the KeyboardInterrupt of a Ctrl+C that came meanwhile."""
    if signal.getsignal(signal.SIGINT) is _note_early:
        signal.signal(signal.SIGINT, signal.default_int_handler)
    if _early:
        _early.clear()
        raise KeyboardInterrupt


def received() -> int | None:
    """The signal a :func:`like_ctrl_c` block was stopped by, if any. Its exception can be
    lost: raised inside a ``__del__`` or a garbage-collector callback (Dask's has one),
    Python prints "Exception ignored" and goes on, and the run then fails of what the signal
    did to its helpers. Whoever sees that failure asks here, and ends as the signal would."""
    return _received


def raise_if_received() -> None:
    """Raise the exception of a signal whose own exception was lost (see :func:`received`):
    KeyboardInterrupt for SIGINT, else :class:`Terminated`. Nothing if none came."""
    if _received is not None:
        raise KeyboardInterrupt() if _received == signal.SIGINT else Terminated(_received)

_SIGNALS = tuple(getattr(signal, name) for name in ("SIGTERM", "SIGHUP") if hasattr(signal, name))


class Terminated(BaseException):
    """The process received SIGTERM or SIGHUP (``signum``)."""

    def __init__(self, signum: int) -> None:
        self.signum = signum
        super().__init__(signal.Signals(signum).name)

    @property
    def name(self) -> str:
        return signal.Signals(self.signum).name


@contextlib.contextmanager
def like_ctrl_c(note_sigint: bool = False) -> Iterator[None]:
    """Within the block, SIGTERM and SIGHUP raise :class:`Terminated` (main thread only).
    With ``note_sigint`` (the batch) SIGINT goes through the same handler, which raises
    KeyboardInterrupt as Python's does, so that :func:`received` knows of it too; otherwise
    Python's own stays (asyncio, as ``bgtui serve`` runs it, puts its own in place of that
    one only)."""
    global _received
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    fired = False
    _received = None            # (a block is one run of the command: an earlier one's is over)

    def handler(signum: int, frame: object) -> None:
        global _received
        nonlocal fired
        if fired:
            return
        fired = True
        if _received is None:
            _received = signum
        if signum == signal.SIGINT:
            raise KeyboardInterrupt
        raise Terminated(signum)

    # SIGINT too, only to note it (it raises KeyboardInterrupt, as Python's own handler does)
    catch = (*_SIGNALS, signal.SIGINT) if note_sigint and signal.getsignal(
        signal.SIGINT) is signal.default_int_handler else _SIGNALS
    previous = {sig: signal.signal(sig, handler) for sig in catch}
    unraisable = sys.unraisablehook
    if note_sigint:
        def lost(info: "sys.UnraisableHookArgs") -> None:
            # a signal's exception raised in a __del__ or a GC callback: noted already (see
            # received), not worth Python's "Exception ignored" traceback
            if not isinstance(info.exc_value, (KeyboardInterrupt, Terminated)):
                unraisable(info)
        sys.unraisablehook = lost
    try:
        yield
    finally:
        sys.unraisablehook = unraisable
        for sig, old in previous.items():
            signal.signal(sig, old)


@contextlib.contextmanager
def blocked(*names: str) -> Iterator[None]:
    """Within the block the named signals (those the platform has) are blocked in this
    thread's mask, where the platform can block signals; threads and processes started
    meanwhile keep the mask. One that came meanwhile is handled when the block ends."""
    sigs = {getattr(signal, n) for n in names if hasattr(signal, n)}
    if not sigs or not hasattr(signal, "pthread_sigmask"):
        yield
        return
    before = signal.pthread_sigmask(signal.SIG_BLOCK, sigs)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, before)


@contextlib.contextmanager
def held() -> Iterator[None]:
    """Within the block, SIGINT, SIGTERM and SIGHUP are only noted (main thread); when it ends
    their handlers are back and the first one noted is raised again, so it is handled then.

    Not a signal mask: a signal to the process goes to any thread that does not block it, and
    Python runs its handler in the main thread all the same. With a pool's or Dask's threads
    about, a masked Ctrl+C still broke into a batch's report of a run between its JSON line
    and the note that the line was out, and the run was reported twice (CI: 2 lines for 1
    export). Nor would a mask do while threads or processes start: they keep it for life."""
    names = [n for n in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, n)]
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    noted: list[int] = []
    before: dict[str, object] = {}
    try:      # (inside: a signal between two of these still finds every handler put back)
        for n in names:
            before[n] = signal.signal(getattr(signal, n), lambda signum, frame:
                                      noted.append(signum))
        yield
    finally:
        # SIGINT's last: its own handler raises at once, and the others must be back by then
        for n in sorted(before, key=lambda n: n == "SIGINT"):
            signal.signal(getattr(signal, n), before[n])
        if noted:
            signal.raise_signal(noted[0])
