"""The grid workspace of the paper (Song, Wang, Sheng, Sections III-B and III-C).

An occupancy grid of ``width x height`` square cells of side ``cell_size`` workspace units. The
origin is the bottom-left corner of cell 0, x grows to the right, y grows up. Cells are numbered
from the bottom-left, row by row::

    number = col + row * width                      (eq. 8, generalised from 16)
    centre = ((col + 1/2) * cell_size, (row + 1/2) * cell_size)   (eq. 7)

All geometry in the engine is in the *local* frame (cell 0's bottom-left corner at (0, 0)); the
map's ``origin`` (a ROS map's world position of that corner) is added only when exporting.

The GA needs every n-bit gene to decode to a real cell (the paper's Remark 1), so a map that is
not ``2^n x 2^n`` is embedded in the next power-of-two square with the extra cells occupied. Gene
numbers count on that square (``col + row * side``); they are translated back to map cells before
anything leaves the engine, so padding never reaches an export or the screen.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np


class MapError(ValueError):
    """A map or a query on it that cannot be used; the message is one line for the user."""


#: cell sizes (map units) a map may have, nanometres to a million km in metres: far beyond
#: them a map's figures per unit overflow a float (at a ROS resolution of 1e-300 the export's
#: smoothness, per unit squared, was infinite and the export failed)
MIN_CELL = 1e-9
MAX_CELL = 1e9
#: an origin at most this many cells from 0: a float keeps ~16 digits, so points of a map
#: placed farther out lose their sub-cell places when the origin is added (at 1e308 a whole
#: path collapsed to one point and was still reported as 30 long)
ORIGIN_CELLS = 1e9


#: decimals a map-frame coordinate is shown with, at most (half the smallest cell, 5e-10,
#: needs 10)
COORDINATE_DECIMALS = 12
#: significant digits a map-frame coordinate is shown with, at most: what a float holds
COORDINATE_DIGITS = 15


@functools.lru_cache(maxsize=64)
def coordinate_decimals(cell_size: float, origin: tuple[float, float]) -> int:
    """The decimals that show a map's cell centres in its frame: those of half a cell and
    those of the origin, each to a billionth of a cell (at most :data:`COORDINATE_DECIMALS`):
    ``:g`` showed ``500000`` for every cell of a map at x 500000 on 5 cm cells, and the half
    cell's alone showed the centre 7.5 of a map at x 2.5 on 10-unit cells as 8 (reviews)."""
    tolerance = 1e-9 * cell_size     # (1e-6 let a 2.000001 cell's centres drift by 0.25)

    def need(value: float) -> int:
        return next((d for d in range(COORDINATE_DECIMALS)
                     if abs(round(value, d) - value) <= tolerance), COORDINATE_DECIMALS)

    return max(need(cell_size / 2), need(origin[0]), need(origin[1]))


def coordinate_text(value: float, cell_size: float,
                    origin: tuple[float, float] = (0.0, 0.0)) -> str:
    """A map-frame coordinate in fixed point, with :func:`coordinate_decimals` decimals (no
    more than a float's :data:`COORDINATE_DIGITS` digits hold): ``500000.025`` on 5 cm cells,
    ``25`` on 10-unit cells from (0, 0)."""
    whole = len(f"{abs(value):.0f}")
    if whole > COORDINATE_DIGITS:       # (1e15 and up: the digits past a float's are noise)
        return np.format_float_positional(value + 0.0, precision=COORDINATE_DIGITS,
                                          unique=False, fractional=False, trim="-")
    decimals = min(coordinate_decimals(cell_size, tuple(origin)),
                   COORDINATE_DIGITS - whole)
    text = f"{value:.{decimals}f}"
    return text[1:] if text.startswith("-") and float(text) == 0 else text


@dataclass(frozen=True, eq=False)
class Grid:
    """An occupancy grid. ``occupied[row, col]`` is True for a blocked cell; row 0 is the bottom.

    The array is stored read-only, so a Grid can be shared between threads and used as a value.
    Use :meth:`with_cells` to make an edited copy.
    """

    occupied: np.ndarray
    cell_size: float = 10.0
    origin: tuple[float, float] = (0.0, 0.0)
    name: str = ""
    _side: int = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        occ = self.occupied
        # a read-only bool array that owns its memory is taken as it is (an edit of a big map
        # would copy it twice otherwise); anything else is copied, so no caller can change it
        if not (isinstance(occ, np.ndarray) and occ.dtype == bool and occ.base is None
                and not occ.flags.writeable):
            occ = np.array(occ, dtype=bool, copy=True)
        if occ.ndim != 2 or occ.shape[0] < 1 or occ.shape[1] < 1:
            raise MapError("a map needs at least one row and one column")
        if not (np.isfinite(self.cell_size) and self.cell_size > 0):
            raise MapError(f"cell size must be a positive number, got {self.cell_size!r}")
        if not MIN_CELL <= self.cell_size <= MAX_CELL:
            raise MapError(f"cell size must be between {MIN_CELL:g} and {MAX_CELL:g} map units, "
                           f"got {self.cell_size!r}")
        ox, oy = (float(v) for v in self.origin)
        if not (np.isfinite(ox) and np.isfinite(oy)):
            raise MapError("map origin must be finite")
        if max(abs(ox), abs(oy)) > ORIGIN_CELLS * self.cell_size:
            raise MapError(f"map origin ({ox!r}, {oy!r}) is more than {ORIGIN_CELLS:g} cells of "
                           f"{self.cell_size!r} from 0: points there cannot be told apart")
        occ.flags.writeable = False
        object.__setattr__(self, "occupied", occ)
        object.__setattr__(self, "cell_size", float(self.cell_size))
        object.__setattr__(self, "origin", (ox, oy))
        side = 1
        while side < max(occ.shape):
            side *= 2
        object.__setattr__(self, "_side", side)

    # -- construction -------------------------------------------------------------------------
    @classmethod
    def empty(cls, width: int, height: int, cell_size: float = 10.0, name: str = "") -> "Grid":
        if width < 1 or height < 1:
            raise MapError(f"map size must be at least 1x1, got {width}x{height}")
        return cls(np.zeros((height, width), dtype=bool), cell_size=cell_size, name=name)

    @classmethod
    def from_rows(cls, rows: list[str], cell_size: float = 10.0, name: str = "",
                  blocked: str = "@") -> "Grid":
        """Rows as text, the *first* string being the *top* row (as a map is read on screen)."""
        if not rows:
            raise MapError("a map needs at least one row")
        width = len(rows[0])
        for i, r in enumerate(rows):
            if len(r) != width:
                raise MapError(f"row {i + 1} has {len(r)} cells, expected {width}")
        occ = np.array([[ch in blocked for ch in r] for r in reversed(rows)], dtype=bool)
        return cls(occ, cell_size=cell_size, name=name)

    def to_rows(self, free: str = ".", blocked: str = "@") -> list[str]:
        """Inverse of :meth:`from_rows`: top row first."""
        return ["".join(blocked if v else free for v in row) for row in self.occupied[::-1]]

    def with_cells(self, cells: dict[tuple[int, int], bool]) -> "Grid":
        """A copy with ``{(col, row): occupied}`` applied."""
        occ = self.occupied.copy()
        for (c, r), v in cells.items():
            occ[r, c] = v
        occ.flags.writeable = False           # taken by the new grid without a second copy
        return Grid(occ, cell_size=self.cell_size, origin=self.origin, name=self.name)

    def with_name(self, name: str) -> "Grid":
        return Grid(self.occupied, cell_size=self.cell_size, origin=self.origin, name=name)

    # -- value semantics ----------------------------------------------------------------------
    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Grid):
            return NotImplemented
        return (self.occupied.shape == other.occupied.shape
                and bool(np.array_equal(self.occupied, other.occupied))
                and self.cell_size == other.cell_size and self.origin == other.origin
                and self.name == other.name)

    def __hash__(self) -> int:
        return hash((self.occupied.shape, self.occupied.tobytes(), self.cell_size, self.origin,
                     self.name))

    # -- sizes --------------------------------------------------------------------------------
    @property
    def width(self) -> int:
        return int(self.occupied.shape[1])

    @property
    def height(self) -> int:
        return int(self.occupied.shape[0])

    @property
    def extent(self) -> tuple[float, float]:
        """Workspace size in units: (width * cell_size, height * cell_size)."""
        return (self.width * self.cell_size, self.height * self.cell_size)

    @property
    def side(self) -> int:
        """Side of the power-of-two square the map is padded to (the paper's 2^n)."""
        return self._side

    @property
    def bits(self) -> int:
        """Bits per gene: n with 2^n x 2^n = side^2 cells, so a gene holds 2n bits."""
        return 2 * (self._side.bit_length() - 1)

    def padded(self) -> np.ndarray:
        """The ``side x side`` occupancy used by the GA; padding cells are occupied."""
        pad = np.ones((self._side, self._side), dtype=bool)
        pad[: self.height, : self.width] = self.occupied
        return pad

    # -- cell numbering (eq. 7, 8) --------------------------------------------------------------
    def in_bounds(self, col: int, row: int) -> bool:
        return 0 <= col < self.width and 0 <= row < self.height

    def number(self, col: int, row: int) -> int:
        """Map cell number of (col, row): col + row * width."""
        return int(col + row * self.width)

    def cell(self, number: int) -> tuple[int, int]:
        """(col, row) of a map cell number; MapError if outside the map."""
        if not 0 <= number < self.width * self.height:
            raise MapError(f"cell {number} is outside the {self.width}x{self.height} map "
                           f"(cells 0..{self.width * self.height - 1})")
        return int(number % self.width), int(number // self.width)

    def center(self, col: int, row: int) -> tuple[float, float]:
        """Centre of a cell in local workspace units (eq. 7)."""
        return ((col + 0.5) * self.cell_size, (row + 0.5) * self.cell_size)

    def cell_at(self, x: float, y: float) -> tuple[int, int]:
        """Cell containing a local point (eq. 8): (floor(x / size), floor(y / size))."""
        return int(np.floor(x / self.cell_size)), int(np.floor(y / self.cell_size))

    def is_free(self, col: int, row: int) -> bool:
        return self.in_bounds(col, row) and not bool(self.occupied[row, col])

    # -- genes: numbers on the padded square ---------------------------------------------------
    def gene_centers(self, genes: np.ndarray) -> np.ndarray:
        """Centres (..., 2) of padded-square cell numbers ``genes`` (eq. 7 with 16 -> side)."""
        g = np.asarray(genes, dtype=np.int64)
        out = np.empty(g.shape + (2,), dtype=float)
        out[..., 0] = (g % self._side + 0.5) * self.cell_size
        out[..., 1] = (g // self._side + 0.5) * self.cell_size
        return out

    def gene_of(self, col: int, row: int) -> int:
        return int(col + row * self._side)

    def gene_to_cell(self, gene: int) -> tuple[int, int]:
        return int(gene % self._side), int(gene // self._side)

    def parse_cell(self, text: str, what: str = "cell") -> tuple[int, int]:
        """A cell given by a user as ``N`` (a cell number) or ``col,row``; MapError if bad.

        Numbers are ASCII digits with an optional sign, at most 18 of them: Python's ``int``
        also takes ``1_0`` and other scripts' digits (``٣``), which are not cell numbers.
        """
        def whole(part: str) -> int:
            p = part.strip()
            digits = p[1:] if p[:1] in ("+", "-") else p
            if not (digits.isascii() and digits.isdigit() and len(digits) <= 18):
                raise ValueError(part)
            return int(p)

        s = text.strip()
        try:
            if "," in s:
                a, b = s.split(",", 1)
                col, row = whole(a), whole(b)
            else:
                col, row = self.cell(whole(s))
        except ValueError as exc:
            if isinstance(exc, MapError):
                raise MapError(f"{what} {text!r}: {exc}") from None
            raise MapError(f"{what} {text!r} is not a cell number or col,row") from None
        if not self.in_bounds(col, row):
            raise MapError(f"{what} {text!r} is outside the {self.width}x{self.height} map")
        return col, row
