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
    assert p.states_free(S).all()
    # the valid set is half the box (2 pi^3 of 4 pi^3)
    assert 1800 < drawn < 2400


def test_bad_bounds() -> None:
    with pytest.raises(InvalidInputError, match="exceed"):
        HaltonSampler([0.0, 1.0], [1.0, 1.0])
    with pytest.raises(InvalidInputError):
        HaltonSampler([0.0, np.nan], [1.0, 1.0])


def _reference_radical_inverse(
    first: int, n: int, bases: np.ndarray, perms: np.ndarray
) -> np.ndarray:
    """The scrambled radical inverse by its definition: divide each index by b repeatedly."""
    digits = perms.shape[1]
    out = np.empty((n, bases.shape[0]))
    for c, b in enumerate(int(v) for v in bases):
        scale = 1.0
        for _ in range(digits):
            scale /= b
        tail = [0.0] * (digits + 1)
        for j in range(digits - 1, -1, -1):
            tail[j] = tail[j + 1] + float(perms[c, j, 0]) * scale
            scale *= b
        for r in range(n):
            i, x, scale, j = first + r, 0.0, 1.0 / b, 0
            while i > 0 and j < digits:
                x += float(perms[c, j, i % b]) * scale
                i //= b
                scale /= b
                j += 1
            out[r, c] = x + tail[j]
    return out


@pytest.mark.parametrize("first", [0, 1, 7, 2**20 - 3, 3**25 - 2, 2**45 + 11])
def test_odometer_kernel_is_bit_for_bit_the_definition(first: int) -> None:
    s = HaltonSampler(np.zeros(5), np.ones(5), seed=3)
    s.drawn = first
    got = s.draw(400)
    want = _reference_radical_inverse(first, 400, s._bases, s._perms)
    np.testing.assert_array_equal(got, want)


def _reference_permutations(d: int, rng: np.random.Generator, scramble: bool) -> np.ndarray:
    """The digit permutations as first written: one ``rng.random``, one argsort per base."""
    bases = primes(d)
    perms = np.zeros((d, 54, int(bases[-1])), dtype=np.int64)
    for c, b in enumerate(int(v) for v in bases):
        if scramble:
            perms[c, :, :b] = np.argsort(rng.random((54, b)), axis=1)
        else:
            perms[c, :, :b] = np.arange(b)
    return perms


@pytest.mark.parametrize("d", [1, 2, 3, 6, 9])
@pytest.mark.parametrize("seed", [0, 1, 12345, np.int64(7)])
def test_permutations_are_those_of_one_argsort_per_base(d: int, seed: int) -> None:
    want = _reference_permutations(d, np.random.default_rng(seed), True)
    for _ in range(2):  # a cached set the second time
        s = HaltonSampler(np.zeros(d), np.ones(d), seed=seed)
        np.testing.assert_array_equal(s._perms, want)
    np.testing.assert_array_equal(
        HaltonSampler(np.zeros(d), np.ones(d), seed=np.random.default_rng(seed))._perms, want
    )
    plain = HaltonSampler(np.zeros(d), np.ones(d), seed=seed, scramble=False)
    np.testing.assert_array_equal(
        plain._perms, _reference_permutations(d, np.random.default_rng(), False)
    )


def test_cached_permutations_are_read_only_and_none_draws_afresh() -> None:
    s = HaltonSampler(np.zeros(3), np.ones(3), seed=5)
    with pytest.raises(ValueError, match="read-only"):
        s._perms[0, 0, 0] = 1
    a = HaltonSampler(np.zeros(3), np.ones(3), seed=None).draw(50)
    b = HaltonSampler(np.zeros(3), np.ones(3), seed=None).draw(50)
    assert not np.array_equal(a, b)
