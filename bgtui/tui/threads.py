"""Waiting for blocking work without blocking the event loop, and without keeping the app from
exiting."""

from __future__ import annotations

import asyncio
import threading
from typing import Callable, TypeVar

T = TypeVar("T")


async def in_daemon_thread(fn: Callable[..., T], *args: object) -> T:
    """``fn(*args)`` in a new daemon thread, awaited without blocking the event loop.

    Not Textual's thread worker: that runs in asyncio's default executor, whose threads
    ``asyncio.run`` joins when the app exits, and a read the kernel blocks (a FIFO with no
    writer) cannot be interrupted, so the app could never quit. A daemon thread is abandoned at
    exit instead. Cancelling the awaiting task stops the wait, not the thread; its late result
    is dropped.
    """
    loop = asyncio.get_running_loop()
    future: asyncio.Future[T] = loop.create_future()

    def settle(ok: bool, value: object) -> None:
        if not future.done():
            if ok:
                future.set_result(value)  # type: ignore[arg-type]
            else:
                future.set_exception(value)  # type: ignore[arg-type]

    def run() -> None:
        try:
            value, ok = fn(*args), True
        except BaseException as exc:  # handed to the awaiting task, which decides
            value, ok = exc, False
        try:
            loop.call_soon_threadsafe(settle, ok, value)
        except RuntimeError:  # the app (its event loop) has closed meanwhile
            pass

    threading.Thread(target=run, name=f"bgtui-{getattr(fn, '__name__', 'call')}",
                     daemon=True).start()
    return await future
