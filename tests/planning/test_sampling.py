"""Halton sampling: the plain sequence, scrambling, box scaling, valid-sample counts."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.stats import qmc

from detumbler.errors import InvalidInputError
from detumbler.planning.problem import DeploymentProblem
from detumbler.planning.sampling import HaltonSampler, halton, primes, sample_free


def test_plain_sequence_matches_scipy_and_continues() -> None:
    s = HaltonSampler(np.zeros(4), np.ones(4), scramble=False)
    got = np.vstack([s.draw(300), s.draw(700)])
    np.testing.assert_allclose(got, qmc.Halton(4, scramble=False).random(1000), atol=1e-15)
    assert s.drawn == 1000


def test_scrambled_is_seeded_and_well_spread() -> None:
    a = halton(2000, [0, 0, 0], [1, 1, 1], seed=3)
    np.testing.assert_array_equal(a, halton(2000, [0, 0, 0], [1, 1, 1], seed=3))
    assert not np.array_equal(a, halton(2000, [0, 0, 0], [1, 1, 1], seed=4))
    # discrepancy far below uniform random points (measured ~1.6e-6 vs ~2.5e-4)
    rand = np.random.default_rng(0).random((2000, 3))
    assert qmc.discrepancy(a) < 0.1 * qmc.discrepancy(rand)


def test_box_scaling() -> None:
    lo, hi = np.array([-3.0, 0.0, 1.0]), np.array([3.0, 0.5, 1.5])
    P = halton(500, lo, hi, seed=1)
    assert P.shape == (500, 3)
    assert np.all(P >= lo) and np.all(P <= hi)
    np.testing.assert_allclose(P.mean(axis=0), (lo + hi) / 2, atol=0.02 * (hi - lo).max())


def test_primes() -> None:
    np.testing.assert_array_equal(primes(6), [2, 3, 5, 7, 11, 13])


def test_sample_free_counts_valid_samples() -> None:
    p = DeploymentProblem.paper()
    S, drawn = sample_free(p, 1000, seed=0)
    assert S.shape == (1000, 3)
    assert p.is_valid(S).all()
    # the valid set is half the box (2 pi^3 of 4 pi^3)
    assert 1800 < drawn < 2400


def test_bad_bounds() -> None:
    with pytest.raises(InvalidInputError, match="exceed"):
        HaltonSampler([0.0, 1.0], [1.0, 1.0])
    with pytest.raises(InvalidInputError):
        HaltonSampler([0.0, np.nan], [1.0, 1.0])
