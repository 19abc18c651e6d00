"""Genetic operators of the paper (Section III-D, III-E), vectorised over the whole population.

Each takes the random generator as an argument; none touches global random state.
Chromosomes are ``uint8`` bit arrays of shape ``(P, L)`` (most significant bit of each gene
first).
"""

from __future__ import annotations

import numpy as np


def roulette(fitness: np.ndarray, count: int, rng: np.random.Generator) -> np.ndarray:
    """Indices of ``count`` parents drawn with probability ``f_i / sum f`` (eq. 10).

    One uniform draw per pick against the cumulative fitness ("spinning the wheel" ``count``
    times). Fitness must be positive.
    """
    cum = np.cumsum(fitness, dtype=float)
    picks = rng.random(count) * cum[-1]
    return np.minimum(np.searchsorted(cum, picks, side="right"), len(fitness) - 1)


def single_point_crossover(parents: np.ndarray, probability: float,
                           rng: np.random.Generator) -> np.ndarray:
    """Pairs rows (0, 1), (2, 3), ...; each pair crosses with ``probability``.

    A crossing pair swaps every bit after a random cut point ``c`` in ``1 .. L-1`` (so each
    child keeps at least one bit of each parent). An odd last row passes through unchanged.
    """
    children = parents.copy()
    pairs = len(parents) // 2
    n_bits = parents.shape[1]
    if pairs == 0 or n_bits < 2:
        return children
    crossing = rng.random(pairs) < probability
    cut = rng.integers(1, n_bits, size=pairs)
    swap = (np.arange(n_bits)[None, :] >= cut[:, None]) & crossing[:, None]
    a = children[0 : 2 * pairs : 2]  # views: the tails are swapped in place, by XOR
    b = children[1 : 2 * pairs : 2]
    d = (a ^ b) & swap.view(np.uint8)
    a ^= d
    b ^= d
    return children


def bit_flip_mutation(chromosomes: np.ndarray, probability: float,
                      rng: np.random.Generator) -> np.ndarray:
    """Each chromosome, with ``probability``, has the bit at one random point complemented."""
    out = chromosomes.copy()
    hit = np.flatnonzero(rng.random(len(out)) < probability)
    pos = rng.integers(0, out.shape[1], size=len(hit))
    out[hit, pos] ^= 1
    return out


def decode(chromosomes: np.ndarray, genes: int, bits: int) -> np.ndarray:
    """Gene values ``(P, genes)`` from bit rows ``(P, genes * bits)``, MSB first."""
    weights = (1 << np.arange(bits - 1, -1, -1)).astype(np.int64)
    return chromosomes.reshape(len(chromosomes), genes, bits).astype(np.int64) @ weights


def encode(values: np.ndarray, bits: int) -> np.ndarray:
    """Inverse of :func:`decode`: ``(P, genes)`` integers in ``[0, 2^bits)`` to bit rows."""
    v = np.asarray(values, dtype=np.int64)
    shifts = np.arange(bits - 1, -1, -1)
    return ((v[..., None] >> shifts) & 1).astype(np.uint8).reshape(v.shape[0], -1)
