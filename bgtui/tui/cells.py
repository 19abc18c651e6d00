"""One screen line of the map as characters and style numbers (numpy only, no Textual).

Glyphs tell the cells apart without colour (NO_COLOR):

* detail view: free ``·`` (one dot at a cell's top-left), occupied ``█`` (the whole cell),
  start ``S`` and goal ``G`` (their cell in their colour; with a heading, the arrow of its
  nearest eighth after the letter: ``S→``, ``G↖``), the cursor ``[`` before the cell's key
  glyph, its cell in reverse video (on a start or goal with a heading, two characters a cell,
  the arrow stays and the bracket goes: it was hidden right after ``s`` or ``g``); the curve
  in braille dots, control points ``o``, the convex hull as dashed braille; where the curve
  crosses an occupied cell it is in reverse video.
* overview: occupied blocks as braille dots; the curve's characters in reverse video (its dots
  are the holes), so it stands out from the walls' dots without colour, and underlined too
  where it crosses an occupied dot; ``S`` and ``G`` in the character that holds them, the
  cursor's character in reverse video. Control points are not drawn there: at a block of
  cells a dot, nearly every character of the curve would hold one and hide it; nor are the
  headings' arrows (the letter fills the character).

Every function is vectorised over the line: one code point and one style number a character.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from bgtui.tui.pyramid import Pyramid
from bgtui.tui.raster import BRAILLE, DOT_BIT, Layers

Cell = tuple[int, int]

FREE, BLOCKED = "·", "█"
STYLE_NAMES = ("free", "occupied", "start", "goal", "cursor", "path", "path-blocked", "hull",
               "hull-blocked", "mark", "mark-blocked", "route", "route-blocked")
(FREE_S, OCCUPIED_S, START_S, GOAL_S, CURSOR_S, PATH_S, PATH_BLOCKED_S, HULL_S, HULL_BLOCKED_S,
 MARK_S, MARK_BLOCKED_S, ROUTE_S, ROUTE_BLOCKED_S) = range(len(STYLE_NAMES))


@dataclass(frozen=True)
class Scene:
    """What is drawn over the map."""

    layers: Layers
    start: Cell | None
    goal: Cell | None
    cursor: Cell
    hull: bool  # draw the control points' convex hull
    marks: bool  # draw the control points
    start_heading: float | None = None  # radians, map frame (None: none set)
    goal_heading: float | None = None


#: the eight arrows, counter-clockwise from the map's x axis (east)
ARROWS = "→↗↑↖←↙↓↘"


def arrow(heading: float) -> str:
    """The arrow nearest ``heading`` (radians, counter-clockwise from the x axis)."""
    return ARROWS[round(heading / (math.pi / 4)) % 8]


def _ink(codes: np.ndarray, styles: np.ndarray, blocked: np.ndarray, scene: Scene,
         line: int, a: int, b: int) -> np.ndarray:
    """Draw hull, curve and marks of screen ``line`` over characters a..b-1; returns the
    curve's dot masks (the start and goal keep them)."""
    layers = scene.layers
    bits = np.zeros(b - a, np.uint32)
    cols, mask = layers.path.row(line, a, b)
    bits[cols - a] = mask
    if scene.hull:
        cols, hmask = layers.hull.row(line, a, b)
        hull = np.zeros(b - a, np.uint32)
        hull[cols - a] = hmask
        on = hull > 0
        codes[on] = BRAILLE + hull[on]
        styles[on] = np.where(blocked[on], HULL_BLOCKED_S, HULL_S)
        bits = np.where(bits > 0, bits | hull, 0)
    on = bits > 0
    codes[on] = BRAILLE + bits[on]
    styles[on] = np.where(blocked[on], PATH_BLOCKED_S, PATH_S)
    if scene.marks:
        cols, _ = layers.marks.row(line, a, b)
        on = cols - a
        codes[on] = ord("o")
        styles[on] = np.where(blocked[on], MARK_BLOCKED_S, MARK_S)
    return bits


def detail_line(occupied: np.ndarray, z: int, line: int, c0: int, c1: int,
                scene: Scene) -> tuple[np.ndarray, np.ndarray]:
    """Screen ``line`` of the detail view at zoom ``z``, cells c0..c1-1 (``occupied`` row 0 at
    the bottom); 2z characters a cell."""
    h = occupied.shape[0]
    row, sub = h - 1 - line // z, line % z
    k = 2 * z
    a, b = k * c0, k * c1
    occ = np.repeat(occupied[row, c0:c1], k)
    pos = np.arange(b - a) % k
    dot = (pos == 0) & (sub == 0)
    codes = np.where(occ, ord(BLOCKED), np.where(dot, ord(FREE), ord(" "))).astype(np.uint32)
    styles = np.where(occ, OCCUPIED_S, FREE_S).astype(np.uint8)
    bits = _ink(codes, styles, occ, scene, line, a, b)
    for cell, key, sid, heading in ((scene.start, "S", START_S, scene.start_heading),
                                    (scene.goal, "G", GOAL_S, scene.goal_heading)):
        if cell is not None and cell[1] == row and c0 <= cell[0] < c1:
            j = k * (cell[0] - c0)
            part = bits[j:j + k]
            codes[j:j + k] = np.where(part > 0, BRAILLE + part, ord(" "))
            if sub == 0:
                codes[j] = ord(key)
                if heading is not None:
                    codes[j + 1] = ord(arrow(heading))
            styles[j:j + k] = sid
    col, crow = scene.cursor
    if crow == row and c0 <= col < c1:
        j = k * (col - c0)
        if sub == 0:
            key = ("S" if scene.start == (col, row) else "G" if scene.goal == (col, row)
                   else BLOCKED if occupied[row, col] else FREE)
            heading = (scene.start_heading if key == "S" else
                       scene.goal_heading if key == "G" else None)
            glyphs = "[" + key + (arrow(heading) if heading is not None else "")
            if len(glyphs) > k:            # two characters a cell: the arrow, not the bracket
                glyphs = glyphs[1:]        # (the cell's reverse video marks the cursor)
            codes[j:j + len(glyphs)] = [ord(g) for g in glyphs]
        styles[j:j + k] = CURSOR_S
    return codes, styles


def overview_line(pyramid: Pyramid, level: int, line: int, x0: int, x1: int,
                  scene: Scene) -> tuple[np.ndarray, np.ndarray]:
    """Screen ``line`` of the overview at ``level`` (a dot is 2^level x 2^level cells),
    characters x0..x1-1."""
    h, _ = pyramid.shape
    occ = pyramid.dots(level, 4 * line, 4 * line + 4, 2 * x0, 2 * x1)  # (4, 2n)
    n = x1 - x0
    quad = occ.reshape(4, n, 2)
    walls = (quad * DOT_BIT[:, None, :]).sum(axis=(0, 2)).astype(np.uint32)
    codes = np.where(walls > 0, BRAILLE + walls, ord(" ")).astype(np.uint32)
    styles = np.full(n, OCCUPIED_S, np.uint8)
    path = scene.layers.path.row(line, x0, x1)
    crossed = np.zeros(n, bool)
    crossed[path[0] - x0] = (walls[path[0] - x0] & path[1]) > 0
    _ink(codes, styles, crossed, dataclasses.replace(scene, marks=False), line, x0, x1)
    styles[styles == PATH_S] = ROUTE_S
    styles[styles == PATH_BLOCKED_S] = ROUTE_BLOCKED_S
    m = 1 << level

    def char_of(cell: Cell) -> int | None:
        col, row = cell
        if (h - 1 - row) // (4 * m) != line:
            return None
        x = col // (2 * m)
        return x - x0 if x0 <= x < x1 else None

    for cell, key, sid in ((scene.start, "S", START_S), (scene.goal, "G", GOAL_S)):
        j = char_of(cell) if cell is not None else None
        if j is not None:
            codes[j], styles[j] = ord(key), sid
    j = char_of(scene.cursor)
    if j is not None:
        styles[j] = CURSOR_S
    return codes, styles


def runs(codes: np.ndarray, styles: np.ndarray) -> list[tuple[str, int]]:
    """The line as text runs of one style each."""
    text = codes.astype("<u4").tobytes().decode("utf-32-le")
    cuts = [0, *(np.flatnonzero(styles[1:] != styles[:-1]) + 1).tolist(), len(text)]
    return [(text[i:j], int(styles[i])) for i, j in zip(cuts, cuts[1:])]
