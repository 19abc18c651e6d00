"""Messages the planning worker posts to the main screen (``post_message`` is thread-safe).

Each carries the ``run_id`` of the run it belongs to, so the screen can drop messages of a run
that was superseded (a new run, a map edit) while they were in flight.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from textual.message import Message

from bgtui.core import records
from bgtui.tui.raster import Overlay

if TYPE_CHECKING:
    from bgtui.core.model.result import PlanResult


class Progress(Message, bubble=False):
    """One step: the engine's progress, and the curve already rasterised for the grid (None,
    like ``curvature``, while the engine prepares and has no best curve yet).

    A newer Progress of the same run supersedes a queued one (``can_replace``), so a fast engine
    cannot flood the UI; nothing is lost, because each carries the whole history.
    """

    def __init__(self, run_id: int, progress: records.Progress, overlay: Overlay | None,
                 curvature: tuple[np.ndarray, np.ndarray] | None) -> None:
        super().__init__()
        self.run_id = run_id
        self.progress = progress
        self.overlay = overlay
        self.curvature = curvature

    def can_replace(self, message: Message) -> bool:
        return isinstance(message, Progress) and message.run_id == self.run_id


class RunFinished(Message, bubble=False):
    """The run ended (all generations, or cancelled by the user): the certified result."""

    def __init__(self, run_id: int, result: "PlanResult", overlay: Overlay,
                 curvature: tuple[np.ndarray, np.ndarray]) -> None:
        super().__init__()
        self.run_id = run_id
        self.result = result
        self.overlay = overlay
        self.curvature = curvature  # (s, kappa) of result.samples(), for the Fig. 5 plot


class RunFailed(Message, bubble=False):
    """The run could not start or broke, or was ``cancelled`` before it had any path to show;
    ``error`` is one line for the user."""

    def __init__(self, run_id: int, error: str, cancelled: bool = False) -> None:
        super().__init__()
        self.run_id = run_id
        self.error = error
        self.cancelled = cancelled
