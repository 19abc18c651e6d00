"""One map in cell units with the structures the planning pipeline builds on it, each built once.

A :class:`Workspace` is made per plan and passed along (never looked up in a hidden cache): the
obstacle model, the rectangle mesh of the free cells, the meshes of the obstacles grown by a
robot's radius (relaxed for bounds, conservative for seeds) and their connected components.
Everything here is in cell units: cell ``(c, r)`` is the square ``[c, c + 1] x [r, r + 1]``.
"""

from __future__ import annotations

from collections.abc import Generator

import numpy as np

from bgtui.core.geometry import inflate
from bgtui.core.geometry.mesh import RectMesh, build_mesh, build_mesh_steps, components
from bgtui.core.geometry.obstacles import Obstacles


class Workspace:
    def __init__(self, occupied: np.ndarray, obstacles: Obstacles | None = None) -> None:
        """``obstacles``, when given, is the model of ``occupied`` already built (its own
        read-only copy is taken as the workspace's)."""
        if obstacles is not None:
            occ = obstacles.occ
        else:
            occ = np.array(occupied, dtype=bool)
            occ.flags.writeable = False
        self.occ = occ
        self.height, self.width = occ.shape
        self.obstacles = obstacles if obstacles is not None else Obstacles(occ, 1.0)
        self._mesh: RectMesh | None = None
        self._grown: dict[tuple[str, float], tuple[inflate.Lattice, RectMesh]] = {}
        self._labels: dict[int, list[int]] = {}
        self._corners: int | None = None

    @classmethod
    def build_steps(cls, occupied: np.ndarray) -> Generator[None, None, "Workspace"]:
        """A workspace built as a generator that yields while its obstacle model is built
        (:meth:`Obstacles.build_steps`); returns it."""
        occ = np.array(occupied, dtype=bool)
        occ.flags.writeable = False
        obstacles = yield from Obstacles.build_steps(occ, 1.0)
        return cls(occ, obstacles)

    def mesh(self) -> RectMesh:
        """The rectangle mesh of the free cells (clearance 0)."""
        if self._mesh is None:
            self._mesh = build_mesh(~self.occ)
        return self._mesh

    def mesh_steps(self) -> Generator[None, None, RectMesh]:
        """:meth:`mesh` as a generator that yields between the stages of building it (a
        4-million-cell map takes a tenth of a second or two)."""
        if self._mesh is None:
            self._mesh = yield from build_mesh_steps(~self.occ)
        return self._mesh

    def grown(self, how: str, radius: float, keep: bool = True
              ) -> tuple[inflate.Lattice, RectMesh]:
        """The lattice and mesh of the obstacles grown by ``radius`` cells, ``how`` being
        ``"relaxed"`` (inside the robot's disk: bounds) or ``"conservative"`` (around it).
        Kept for the rest of the plan unless ``keep`` is False."""
        gen = self.grown_steps(how, radius, keep)
        while True:
            try:
                next(gen)
            except StopIteration as stop:
                return stop.value

    def grown_steps(self, how: str, radius: float, keep: bool = True
                    ) -> Generator[None, None, tuple[inflate.Lattice, RectMesh]]:
        """:meth:`grown` as a generator that yields between the steps of the work."""
        key = (how, float(radius))
        if key in self._grown:
            return self._grown[key]
        make = inflate.relaxed_steps if how == "relaxed" else inflate.conservative_steps
        lat = yield from make(self.occ, radius)
        yield
        out = (lat, (yield from build_mesh_steps(lat.free, lat.xs, lat.ys)))
        if keep:
            self._grown[key] = out
        return out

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
        """A component label per rectangle; remembered for the meshes this workspace keeps."""
        owned = mesh is self._mesh or any(m is mesh for _, m in self._grown.values())
        key = id(mesh)
        if owned and key in self._labels:
            return self._labels[key]
        label = components(mesh)
        if owned:
            self._labels[key] = label
        return label
