"""The unit every length, clearance and curvature on screen is shown in.

A ROS map's resolution is metres per cell, so its lengths are metres and curvatures 1/m. The
other formats (MovingAI, bgtui JSON) give no unit: their figures are in map units, ``u`` (the
paper's Fig. 2 map has cells of 10 u), and curvatures in 1/u.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class Units:
    length: str  # "m" or "u"

    @property
    def curvature(self) -> str:
        return f"1/{self.length}"

    def of_length(self, value: float, digits: int = 2) -> str:
        """``203.05 u``, ``0.0042 m`` (three significant digits below 1); ``-`` for a value
        that is not finite."""
        if not math.isfinite(value):
            return "-"
        if 0 < abs(value) < 1:
            return f"{value:.3g} {self.length}"
        return f"{value:.{digits}f} {self.length}"

    def of_curvature(self, value: float) -> str:
        return f"{value:.4g} {self.curvature}" if math.isfinite(value) else f"inf {self.curvature}"


METRES = Units("m")
MAP_UNITS = Units("u")


def units_for(path: str | None) -> Units:
    """Metres for a map opened from a ROS ``.yaml``; map units otherwise. (The app decides
    when a map is opened and keeps it: saved as JSON, a ROS map is still in metres.)"""
    ros = path is not None and Path(path).suffix.lower() in (".yaml", ".yml")
    return METRES if ros else MAP_UNITS
