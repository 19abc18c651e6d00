"""One map in cell units with the structures the planning pipeline builds on it, each built once.

A :class:`Workspace` is made per plan and passed along (never looked up in a hidden cache): the
obstacle model, the rectangle mesh of the free cells, the meshes of the obstacles grown by a
robot's radius (relaxed for bounds, conservative for seeds) and their connected components.
Everything here is in cell units: cell ``(c, r)`` is the square ``[c, c + 1] x [r, r + 1]``.
"""

from __future__ import annotations

from collections import deque

import numpy as np

from bgtui.core.geometry import inflate
from bgtui.core.geometry.mesh import RectMesh, build_mesh
from bgtui.core.geometry.obstacles import Obstacles


class Workspace:
    def __init__(self, occupied: np.ndarray) -> None:
        occ = np.array(occupied, dtype=bool)
        occ.flags.writeable = False
        self.occ = occ
        self.height, self.width = occ.shape
        self.obstacles = Obstacles(occ, 1.0)
        self._mesh: RectMesh | None = None
        self._grown: dict[tuple[str, float], tuple[inflate.Lattice, RectMesh]] = {}
        self._labels: dict[int, list[int]] = {}
        self._corners: int | None = None

    def mesh(self) -> RectMesh:
        """The rectangle mesh of the free cells (clearance 0)."""
        if self._mesh is None:
            self._mesh = build_mesh(~self.occ)
        return self._mesh

    def grown(self, how: str, radius: float) -> tuple[inflate.Lattice, RectMesh]:
        """The lattice and mesh of the obstacles grown by ``radius`` cells, ``how`` being
        ``"relaxed"`` (inside the robot's disk: bounds) or ``"conservative"`` (around it)."""
        key = (how, float(radius))
        if key not in self._grown:
            make = inflate.relaxed if how == "relaxed" else inflate.conservative
            lat = make(self.occ, radius)
            self._grown[key] = (lat, build_mesh(lat.free, lat.xs, lat.ys))
        return self._grown[key]

    def corner_count(self) -> int:
        if self._corners is None:
            from bgtui.core.geometry.tangent import corner_count

            self._corners = corner_count(self.occ)
        return self._corners

    def connected(self, mesh: RectMesh, a: tuple[float, float], b: tuple[float, float]) -> bool:
        """Whether points a and b lie in one connected piece of the mesh's free space."""
        ra, rb = mesh.rects_at(*a), mesh.rects_at(*b)
        if not ra or not rb:
            return False
        labels = self.components(mesh)
        return bool({labels[k] for k in ra} & {labels[k] for k in rb})

    def components(self, mesh: RectMesh) -> list[int]:
        """A component label per rectangle (rectangles joined across shared edges)."""
        key = id(mesh)
        if key not in self._labels:
            label = [-1] * mesh.size
            current = 0
            for seed in range(mesh.size):
                if label[seed] >= 0:
                    continue
                label[seed] = current
                todo = deque([seed])
                while todo:
                    k = todo.popleft()
                    for edges in (mesh.bottom[k], mesh.top[k]):
                        for _, _, nb in edges:
                            if label[nb] < 0:
                                label[nb] = current
                                todo.append(nb)
                current += 1
            self._labels[key] = label
        return self._labels[key]
