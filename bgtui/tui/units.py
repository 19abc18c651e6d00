"""The unit every length, clearance and curvature on screen is shown in.

A ROS map's resolution is metres per cell, so its lengths are metres and curvatures 1/m. The
other formats (MovingAI, bgtui JSON) give no unit: their figures are in map units, ``u`` (the
paper's Fig. 2 map has cells of 10 u), and curvatures in 1/u.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from bgtui.io.document import MapDocument


@dataclass(frozen=True)
class Units:
    length: str  # "m" or "u"

    @property
    def curvature(self) -> str:
        return f"1/{self.length}"

    @property
    def saved(self) -> str | None:
        """The units a saved map or an export names: "m", or None for map units."""
        return "m" if self.length == "m" else None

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


def units_for(path: str | None, doc: "MapDocument | None" = None) -> Units:
    """Metres for a map opened from a ROS ``.yaml`` or one that says it is in metres (a JSON
    map saved from a ROS map); map units otherwise. (The app decides when a map is opened and
    keeps it: a new map made from a ROS map is in metres too, and saved so.)"""
    ros = path is not None and Path(path).suffix.lower() in (".yaml", ".yml")
    return METRES if ros or (doc is not None and doc.units == "m") else MAP_UNITS
