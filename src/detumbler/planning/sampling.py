"""Halton sampling of a box (table 3, step 3).

The sequence is scrambled by random digit permutations (the scrambling of
:class:`scipy.stats.qmc.Halton`): in base ``b`` the ``j``-th digit of every
index goes through the same random permutation ``pi_{b,j}`` of ``0..b-1``,
drawn from a seeded :class:`numpy.random.Generator`. So a seed gives the
same samples on every run, and different seeds give different, equally
well-spread point sets. The radical inverse runs compiled, about 10-15 ns a
point per dimension (``benchmarks/bench_sampling.py``).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from functools import lru_cache

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from detumbler.checks import as_vector
from detumbler.errors import InvalidInputError
from detumbler.protocol import HasMetric, PlanningProblem

#: Most points drawn and checked between two polls of ``should_stop``.
SAMPLE_BATCH = 65536
#: Digits per base: enough for 2^53 indices in base 2.
_DIGITS = 54


def primes(d: int) -> NDArray[np.int64]:
    """The first ``d`` primes, the Halton bases."""
    return np.array(_bases_of(d), dtype=np.int64)


@lru_cache(maxsize=64)
def _bases_of(d: int) -> tuple[int, ...]:
    """The first ``d`` primes, as a tuple (cached: every sampler asks)."""
    found: list[int] = []
    c = 2
    while len(found) < d:
        if all(c % p for p in found if p * p <= c):
            found.append(c)
        c += 1
    return tuple(found)


def _permutations(
    bases: tuple[int, ...], rng: np.random.Generator, scramble: bool
) -> NDArray[np.int64]:
    """The digit permutations ``(d, _DIGITS, max base)``: ``[c, j, :b]`` permutes ``0..b-1``.

    Base ``c``'s permutations are the argsorts of the rows of
    ``rng.random((_DIGITS, b))``, drawn base after base; here drawn as one
    call (the same doubles in the same order) and sorted by a compiled stable
    insertion sort (:func:`_argsort_rows`; ``numpy.argsort`` per base gives
    the same unless two draws of a row are equal). Entries past ``b`` are 0.
    """
    d, bmax = len(bases), bases[-1]
    perms = np.zeros((d, _DIGITS, bmax), dtype=np.int64)
    if scramble:
        _argsort_rows(rng.random(_DIGITS * sum(bases)), np.array(bases, dtype=np.int64), perms)
    else:
        for c, b in enumerate(bases):
            perms[c, :, :b] = np.arange(b)
    # read-only: cached sets are shared, and one array type means one compiled kernel
    perms.flags.writeable = False
    return perms


@njit(cache=True)
def _argsort_rows(u, bases, out):  # type: ignore[no-untyped-def]
    """``out[c, j, :b]`` = the stable argsort of the ``j``-th ``b`` values of base ``c``'s block.

    ``u`` holds base 0's ``_DIGITS x b_0`` values row by row, then base 1's, ...
    """
    lo = 0
    for c in range(bases.shape[0]):
        b = bases[c]
        for j in range(out.shape[1]):
            row = u[lo : lo + b]
            idx = out[c, j]
            for i in range(b):
                # insert i after every earlier index whose key is <= its key (stable)
                k = i
                while k > 0 and row[idx[k - 1]] > row[i]:
                    idx[k] = idx[k - 1]
                    k -= 1
                idx[k] = i
            lo += b
    return out


@lru_cache(maxsize=64)
def _seeded_permutations(bases: tuple[int, ...], seed: int, scramble: bool) -> NDArray[np.int64]:
    """:func:`_permutations` from ``numpy.random.default_rng(seed)``.

    Cached: an integer seed always gives the same permutations (a seed of
    ``None`` draws fresh entropy, and is never passed here).
    """
    return _permutations(bases, np.random.default_rng(seed), scramble)


@njit(cache=True)
def _radical_inverse(first, n, bases, perms, out):  # type: ignore[no-untyped-def]
    """Scrambled radical inverse of indices ``first .. first+n-1`` in each base.

    Consecutive indices differ in few digits, so the digits are kept as an
    odometer (one increment with carries per point, no integer division) and
    each point is summed from its digits, low digit first, with the same
    scales and the same order of additions as the digit-by-digit definition:
    the points are bit-for-bit those of dividing each index by ``b``
    repeatedly (``tests/planning/test_sampling.py`` checks it).
    """
    d = bases.shape[0]
    digits = np.zeros(_DIGITS + 1, dtype=np.int64)
    scales = np.empty(_DIGITS)
    tail = np.zeros(_DIGITS + 1)
    for c in range(d):
        b = bases[c]
        # digits above the index's top digit are 0 and map to perms[c, j, 0]
        tail[:] = 0.0
        scale = 1.0
        for _ in range(_DIGITS):
            scale /= b
        for j in range(_DIGITS - 1, -1, -1):
            tail[j] = tail[j + 1] + perms[c, j, 0] * scale
            scale *= b
        scale = 1.0 / b
        for j in range(_DIGITS):
            scales[j] = scale
            scale /= b
        digits[:] = 0
        i = first
        top = 0  # number of digits of the current index
        while i > 0 and top < _DIGITS:
            digits[top] = i % b
            i //= b
            top += 1
        for r in range(n):
            x = 0.0
            for j in range(top):
                x += perms[c, j, digits[j]] * scales[j]
            out[r, c] = x + tail[top]
            j = 0
            digits[0] += 1
            while digits[j] == b and j < _DIGITS - 1:
                digits[j] = 0
                j += 1
                digits[j] += 1
            if j >= top:
                top = j + 1


class HaltonSampler:
    """Scrambled Halton points in the box ``[lower, upper]``; draws continue the sequence.

    Attributes:
        lower: ``(d,)`` lower bounds.
        upper: ``(d,)`` upper bounds.
        drawn: number of points drawn so far.
    """

    def __init__(
        self,
        lower: ArrayLike,
        upper: ArrayLike,
        seed: int | np.random.Generator | None = None,
        *,
        scramble: bool = True,
    ) -> None:
        """Start a sequence.

        Args:
            lower: ``(d,)`` lower bounds.
            upper: ``(d,)`` upper bounds, each > the lower bound.
            seed: seed or generator for the scrambling.
            scramble: False gives the plain Halton sequence (index 0 first).

        Raises:
            InvalidInputError: bounds of unequal length, NaN, or upper <= lower.
        """
        self.lower = as_vector("lower", lower)
        self.upper = as_vector("upper", upper, self.lower.shape[0])
        if (self.upper <= self.lower).any():
            raise InvalidInputError(
                f"upper bounds must exceed lower bounds, got lower={self.lower.tolist()}, "
                f"upper={self.upper.tolist()}"
            )
        d = self.lower.shape[0]
        self._bases = primes(d)
        if isinstance(seed, int | np.integer) and not isinstance(seed, bool):
            self._perms = _seeded_permutations(_bases_of(d), int(seed), scramble)
        else:  # a generator, None (fresh entropy) or another seed numpy accepts
            rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
            self._perms = _permutations(_bases_of(d), rng, scramble)
        self.drawn = 0

    def draw(self, n: int) -> NDArray[np.float64]:
        """Return the next ``n`` points, an ``(n, d)`` array."""
        d = self.lower.shape[0]
        if n <= 0:
            return np.zeros((0, d))
        u = np.empty((n, d))
        _radical_inverse(self.drawn, n, self._bases, self._perms, u)
        self.drawn += n
        return self.lower + u * (self.upper - self.lower)


class UniformSampler:
    """Seeded uniform random points of the unit cube, drawn like :class:`HaltonSampler`'s.

    Used for non-Euclidean spaces (SO3 and SE3 rows have 6 or more unit-cube
    coordinates): there the scrambled Halton sequence's high bases (7 to 17
    and up) gave measurably worse paths than uniform points at N = 1000
    (benchmarks/README.md, "OMPL state spaces"), and uniform points are
    what OMPL's FMT and BFMT sample.

    Attributes:
        drawn: number of points drawn so far.
    """

    def __init__(self, d: int, seed: int | np.random.Generator | None = None) -> None:
        """Start a stream of ``d``-dimensional points from ``seed``."""
        self._d = int(d)
        self._rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
        self.drawn = 0

    def draw(self, n: int) -> NDArray[np.float64]:
        """Return the next ``n`` points, an ``(n, d)`` array in ``[0, 1)^d``."""
        n = max(int(n), 0)
        self.drawn += n
        return self._rng.random((n, self._d))


def halton(
    n: int,
    lower: ArrayLike,
    upper: ArrayLike,
    seed: int | np.random.Generator | None = None,
) -> NDArray[np.float64]:
    """The first ``n`` scrambled Halton points in a box, an ``(n, d)`` array."""
    return HaltonSampler(lower, upper, seed).draw(n)


def sample_free(
    problem: PlanningProblem,
    n: int,
    seed: int | np.random.Generator | None = None,
    *,
    max_draws: int | None = None,
    should_stop: Callable[[], bool] | None = None,
) -> tuple[NDArray[np.float64], int]:
    """The first ``n`` valid points of a Halton sequence over the problem's box.

    Like OMPL's FMT ``num_samples``, ``n`` counts valid samples: the sequence
    is drawn in batches (sized from the valid fraction seen so far), each
    batch checked with one ``states_free`` call, until ``n`` are valid or
    ``max_draws`` points (default ``100 n``) have been drawn.

    Args:
        problem: the problem (box bounds and batch validity). When it has a
            ``metric`` (a :class:`~detumbler.planning.metric.SpaceMetric`),
            seeded uniform points of its unit cube (:class:`UniformSampler`)
            go through ``metric.from_unit`` instead.
        n: number of valid samples wanted.
        seed: seed or generator for the scrambling.
        max_draws: cap on the number of points drawn.
        should_stop: polled between batches (of at most ``SAMPLE_BATCH``
            points); when it returns True sampling ends early with what it has.

    Returns:
        ``(samples, drawn)``: an ``(m, d)`` array, ``m <= n``, in sequence
        order, and the number of points drawn (and checked).
    """
    # a non-Euclidean space (detumbler.planning.metric.SpaceMetric): uniform random
    # points of its unit cube, mapped to uniformly spread states
    metric = problem.metric if isinstance(problem, HasMetric) else None
    sampler: HaltonSampler | UniformSampler
    if metric is None:
        sampler = HaltonSampler(problem.lower, problem.upper, seed)
    else:
        sampler = UniformSampler(metric.dimension, seed)
    cap = 100 * n if max_draws is None else max_draws
    kept: list[NDArray[np.float64]] = []
    have = 0
    batch = n
    while have < n and sampler.drawn < cap:
        if should_stop is not None and should_stop():
            break
        P = sampler.draw(min(batch, cap - sampler.drawn, SAMPLE_BATCH))
        if metric is not None:
            P = metric.from_unit(P)
        P = P[np.asarray(problem.states_free(P), dtype=bool)]
        kept.append(P)
        have += P.shape[0]
        frac = max(have / sampler.drawn, 0.01)
        batch = math.ceil(1.1 * (n - have) / frac) + 16
    d = np.asarray(problem.lower).shape[0]
    samples = np.concatenate(kept)[:n] if kept else np.zeros((0, d))
    return samples, sampler.drawn
