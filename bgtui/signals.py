"""SIGTERM and SIGHUP end a run the way Ctrl+C does.

Python turns SIGINT into KeyboardInterrupt, so an interrupted export removes its temporary file
(``bgtui.io.atomic`` cleans up on any exception) and the CLI prints one line. SIGTERM and SIGHUP
would kill the process on the spot, leaving ``.p.json.XXXX.tmp`` behind and saying nothing.
Inside :func:`like_ctrl_c` they raise :class:`Terminated` instead, a BaseException like
KeyboardInterrupt (so no ``except Exception`` swallows it), and the CLI exits with
``128 + signal`` after the same clean-up. A second signal while the first one is being handled
is ignored, so it cannot interrupt the clean-up itself.

:func:`held` keeps Ctrl+C, SIGTERM and SIGHUP waiting for the length of a block that must not
be cut in two (a batch reporting a run: its JSON line and its count in the summary); they are
delivered as soon as the block ends.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator

__all__ = ["Terminated", "held", "like_ctrl_c"]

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
def like_ctrl_c() -> Iterator[None]:
    """Within the block, SIGTERM and SIGHUP raise :class:`Terminated` (main thread only)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    fired = False

    def handler(signum: int, frame: object) -> None:
        nonlocal fired
        if fired:
            return
        fired = True
        raise Terminated(signum)

    previous = {sig: signal.signal(sig, handler) for sig in _SIGNALS}
    try:
        yield
    finally:
        for sig, old in previous.items():
            signal.signal(sig, old)


_HELD = tuple(getattr(signal, name) for name in ("SIGINT", "SIGTERM", "SIGHUP")
              if hasattr(signal, name))


@contextlib.contextmanager
def held() -> Iterator[None]:
    """Within the block, SIGINT, SIGTERM and SIGHUP wait (main thread, where the platform can
    block signals); a signal that came meanwhile is handled when the block ends."""
    if (not hasattr(signal, "pthread_sigmask")
            or threading.current_thread() is not threading.main_thread()):
        yield
        return
    before = signal.pthread_sigmask(signal.SIG_BLOCK, _HELD)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, before)
