"""Hypervolume, dominance and knee against independent references (hand values, Monte Carlo)."""
from __future__ import annotations

import numpy as np
import pytest

from trenchopt.indicators import Normalisation, hypervolume, knee, non_dominated


def test_hypervolume_2d_by_hand():
    F = np.array([[0.0, 1.0], [0.5, 0.5], [1.0, 0.0]])
    # three boxes against (1.1, 1.1): staircase area
    assert hypervolume(F, [1.1, 1.1]) == pytest.approx(1.1 * 0.1 + 0.6 * 0.5 + 0.1 * 0.5)


@pytest.mark.parametrize("dim", [2, 3])
def test_hypervolume_against_monte_carlo(dim):
    rng = np.random.default_rng(7)
    F = rng.random((25, dim))
    F = F[non_dominated(F)]
    ref = np.full(dim, 1.1)
    samples = rng.random((400_000, dim)) * 1.1
    dominated = np.zeros(len(samples), dtype=bool)
    for f in F:
        dominated |= np.all(samples >= f, axis=1)
    mc = dominated.mean() * 1.1**dim
    assert hypervolume(F, ref) == pytest.approx(mc, abs=4 * np.sqrt(mc * (1.1**dim - mc) / len(samples)))


def test_points_beyond_the_reference_add_nothing():
    assert hypervolume(np.array([[2.0, 0.0], [0.0, 2.0]]), [1.0, 1.0]) == 0.0


def test_non_dominated():
    F = np.array([[1, 1], [2, 2], [0, 3], [1, 1.0000001], [3, 0]])
    assert non_dominated(F).tolist() == [True, False, True, False, True]


def test_knee_is_the_bend_of_an_l_shaped_front():
    F = np.array([[0.0, 10.0], [0.1, 2.0], [0.2, 1.0], [1.0, 0.5], [5.0, 0.0]])
    assert knee(F) == 2


def test_normalisation_maps_ideal_to_zero_nadir_to_one():
    F = np.array([[2.0, 30.0], [4.0, 10.0]])
    Z = Normalisation.of(F)(F)
    assert Z.tolist() == [[0.0, 1.0], [1.0, 0.0]]
