"""Generators that are steps of the one pipeline: how one passes another's steps on."""

from __future__ import annotations

from collections.abc import Generator
from typing import TypeVar

T = TypeVar("T")
Y = TypeVar("Y")


def finish(gen: Generator[object, None, T]) -> T:
    """Run ``gen`` to its end, all at once; its return value (for callers that do not report
    or stop the work between its steps)."""
    while True:
        try:
            next(gen)
        except StopIteration as stop:
            return stop.value


def relay(gen: Generator[object, None, T], item: Y) -> Generator[Y, None, T]:
    """Run ``gen`` to its end, yielding ``item`` for each of its steps (so a driver can report
    and stop the work between them); its return value."""
    while True:
        try:
            next(gen)
        except StopIteration as stop:
            return stop.value
        yield item
