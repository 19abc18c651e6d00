"""GA operators: encodings round trip, children stay in range, probabilities are honoured."""

import numpy as np
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from bgtui.core.algorithms import operators


@given(st.integers(1, 16), st.data())
def test_encode_decode_round_trip(bits, data):
    values = data.draw(arrays(np.int64, st.tuples(st.integers(1, 8), st.integers(1, 9)),
                              elements=st.integers(0, 2**bits - 1)))
    chrom = operators.encode(values, bits)
    assert chrom.shape == (values.shape[0], values.shape[1] * bits)
    assert np.array_equal(operators.decode(chrom, values.shape[1], bits), values)


def test_decode_is_msb_first():
    chrom = np.array([[1, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 1, 0]], dtype=np.uint8)
    assert operators.decode(chrom, 2, 8).tolist() == [[129, 2]]


def test_crossover_swaps_tails_after_one_cut():
    rng = np.random.default_rng(0)
    a = np.zeros((2, 12), np.uint8)
    a[1] = 1
    kids = operators.single_point_crossover(a, 1.0, rng)
    cut = int(np.argmax(kids[0] == 1))
    assert 1 <= cut <= 11
    assert np.array_equal(kids[0], np.r_[np.zeros(cut), np.ones(12 - cut)])
    assert np.array_equal(kids[1], 1 - kids[0])


def test_crossover_probability_zero_copies_parents():
    rng = np.random.default_rng(1)
    pop = rng.integers(0, 2, (7, 24), dtype=np.uint8)
    assert np.array_equal(operators.single_point_crossover(pop, 0.0, rng), pop)


@given(st.integers(0, 2**32 - 1))
def test_children_conserve_bits_per_column_and_stay_binary(seed):
    rng = np.random.default_rng(seed)
    pop = rng.integers(0, 2, (10, 16), dtype=np.uint8)
    kids = operators.single_point_crossover(pop, 0.5, rng)
    assert np.array_equal(kids.sum(axis=0), pop.sum(axis=0))  # crossover only swaps
    mutated = operators.bit_flip_mutation(kids, 0.1, rng)
    assert set(np.unique(mutated)) <= {0, 1}
    assert np.all((mutated != kids).sum(axis=1) <= 1)  # at most one bit per chromosome


def test_mutation_flips_exactly_one_bit_when_certain():
    rng = np.random.default_rng(2)
    pop = np.zeros((50, 32), np.uint8)
    assert np.all(operators.bit_flip_mutation(pop, 1.0, rng).sum(axis=1) == 1)


def test_roulette_follows_fitness_proportions():
    rng = np.random.default_rng(3)
    picks = operators.roulette(np.array([1.0, 3.0, 0.0, 6.0]), 100_000, rng)
    share = np.bincount(picks, minlength=4) / 100_000
    assert np.allclose(share, [0.1, 0.3, 0.0, 0.6], atol=0.01)
    assert share[2] == 0.0


def test_same_seed_same_operators():
    def run(seed):
        rng = np.random.default_rng(seed)
        pop = rng.integers(0, 2, (20, 40), dtype=np.uint8)
        pop = pop[operators.roulette(rng.random(20) + 0.1, 20, rng)]
        pop = operators.single_point_crossover(pop, 0.5, rng)
        return operators.bit_flip_mutation(pop, 0.1, rng)
    assert np.array_equal(run(7), run(7)) and not np.array_equal(run(7), run(8))
