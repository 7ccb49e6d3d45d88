"""Straight segments between states: their interpolated states and the order they are visited.

Every motion check of the project reads its segments here: the problems
(:class:`~detumbler.planning.box_problem.BoxProblem`), the validity strategies,
the collision checker and its numba kernel, the OMPL adapter and the
benchmarks' problems. A :class:`Segments` holds ``m`` segments ``A[i] -> B[i]``
and the step count ``n = counts[i]`` of each; segment ``i``'s states are

    ``A[i] + (j / n) (B[i] - A[i])``, ``j = 0 .. n``

(``j = 1 .. n`` without the start; with ``exact_end`` the last one is ``B[i]``
itself, as OMPL's ``DiscreteMotionValidator`` checks it). A problem builds one
with :meth:`Segments.checked` (its one argument check) or
:meth:`Segments.at_resolution`; the layers below take it as it is.

Two visiting orders stop a segment at its first invalid state:
:func:`visiting_order` (the end, the start, then the interior coarse to fine,
the order of the kernel's ``classify_segments`` and of the collision checker)
and :func:`bisection_order` (OMPL's ``DiscreteMotionValidator``). A batch
validity function checks segments with :func:`segments_free_by_states`: all
states in one or two calls, coarse to fine.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from detumbler.checks import as_flags, as_states, positive
from detumbler.errors import InvalidInputError

__all__ = [
    "COARSE_STRIDE",
    "Segments",
    "bisection_order",
    "segments_free_by_states",
    "step_counts",
    "visiting_order",
]

#: Stride of the coarse pass of :func:`segments_free_by_states` [steps].
COARSE_STRIDE = 8


@dataclass(frozen=True, eq=False)
class Segments:
    """Straight segments ``A[i] -> B[i]`` and how finely each is checked.

    Build one with :meth:`checked` or :meth:`at_resolution`; the constructor
    itself checks nothing.

    Attributes:
        A: ``(m, d)`` C-contiguous float segment starts.
        B: ``(m, d)`` C-contiguous float segment ends.
        counts: ``(m,)`` int64 steps per segment, each >= 1.
        include_start: the states ``j = 0`` are checked too.
        exact_end: the state ``j = n`` is ``B[i]`` itself, not the interpolation at 1.
    """

    A: NDArray[np.float64]
    B: NDArray[np.float64]
    counts: NDArray[np.int64]
    include_start: bool = True
    exact_end: bool = False

    @classmethod
    def checked(
        cls,
        A: ArrayLike,
        B: ArrayLike,
        counts: ArrayLike,
        dim: int | None = None,
        include_start: bool = True,
        exact_end: bool = False,
    ) -> Segments:
        """Segments from user arrays, checked once.

        Args:
            A: ``(m, d)`` segment starts.
            B: ``(m, d)`` segment ends.
            counts: ``(m,)`` integer steps per segment, each >= 1.
            dim: the required ``d`` (``None``: any).
            include_start: check the start states too.
            exact_end: the last state is ``B[i]`` itself.

        Returns:
            A :class:`Segments`.

        Raises:
            InvalidInputError: ``A`` or ``B`` is not an ``(m, d)`` array, their
                shapes differ, or ``counts`` is not ``m`` integers >= 1.
        """
        Am, Bm = ends(A, B, dim)
        raw = np.asarray(counts)
        if (
            raw.shape != (Am.shape[0],)
            or not np.issubdtype(raw.dtype, np.integer)
            or (raw.size and raw.min() < 1)
        ):
            raise InvalidInputError(f"counts must be {Am.shape[0]} integers >= 1, got {raw!r}")
        n = np.ascontiguousarray(raw, dtype=np.int64)
        return cls(np.ascontiguousarray(Am), np.ascontiguousarray(Bm), n, include_start, exact_end)

    @classmethod
    def at_resolution(
        cls, A: NDArray[np.float64], B: NDArray[np.float64], resolution: float
    ) -> Segments:
        """Checked ``(m, d)`` float segments at :func:`step_counts` steps, both ends checked."""
        A, B = np.ascontiguousarray(A), np.ascontiguousarray(B)
        return cls(A, B, step_counts(A, B, resolution))

    def __len__(self) -> int:
        return int(self.A.shape[0])

    @property
    def first(self) -> int:
        """The first step checked: 0 with the start, else 1."""
        return 0 if self.include_start else 1

    def offsets(self) -> NDArray[np.int64]:
        """``(m + 1,)`` row offsets of each segment's states in :meth:`states`."""
        offsets = np.zeros(len(self) + 1, dtype=np.int64)
        np.cumsum(self.counts + 1 - self.first, out=offsets[1:])
        return offsets

    def states(self) -> NDArray[np.float64]:
        """Every segment's states, stacked in order of ``j``: ``(offsets()[-1], d)`` [rad]."""
        return _interpolate(self.A, self.B, self.counts, self.offsets(), self.first, self.exact_end)

    def segment(self, i: int) -> NDArray[np.float64]:
        """Segment ``i``'s states in order of ``j``, ``(n + 1 - first, d)``."""
        a, b, n = self.A[i], self.B[i], int(self.counts[i])
        j = np.arange(self.first, n + 1)
        S = a + (j / n)[:, None] * (b - a)
        if self.exact_end:
            S[-1] = b
        return S

    def map_ends(self, f: Callable[[NDArray[np.float64]], NDArray[np.float64]]) -> Segments:
        """The same steps between ``f(A)`` and ``f(B)`` (``f`` affine keeps the states' images)."""
        return Segments(f(self.A), f(self.B), self.counts, self.include_start, self.exact_end)


def ends(
    A: ArrayLike, B: ArrayLike, dim: int | None = None
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Segment starts and ends as two ``(m, dim)`` float arrays of one shape.

    Raises:
        InvalidInputError: ``A`` or ``B`` is not an ``(m, d)`` array, or their
            shapes differ.
    """
    Am = as_states("A", A, dim)
    Bm = as_states("B", B, Am.shape[1])
    if Am.shape != Bm.shape:
        raise InvalidInputError(
            f"A and B must have equal shapes (m, {Am.shape[1]}), got {Am.shape} and {Bm.shape}"
        )
    return Am, Bm


def step_counts(
    A: NDArray[np.float64], B: NDArray[np.float64], resolution: float
) -> NDArray[np.int64]:
    """``ceil(|B[i] - A[i]| / resolution)`` steps per segment, at least 1: ``(m,)`` int64."""
    norms = np.linalg.norm(B - A, axis=1)
    return np.maximum(np.ceil(norms / resolution), 1.0).astype(np.int64)


@njit(cache=True)
def _interpolate(A, B, steps, offsets, first, exact_end):  # type: ignore[no-untyped-def]
    """States ``A[i] + j / steps[i] (B[i] - A[i])``, ``j = first..steps[i]``, stacked.

    With ``exact_end`` row ``steps[i]`` is ``B[i]`` itself.
    """
    d = A.shape[1]
    P = np.empty((offsets[-1], d))
    for i in range(A.shape[0]):
        k = steps[i]
        for j in range(first, k + 1):
            s = j / k
            r = offsets[i] + j - first
            for c in range(d):
                if exact_end and j == k:
                    P[r, c] = B[i, c]
                else:
                    P[r, c] = A[i, c] + s * (B[i, c] - A[i, c])
    return P


@lru_cache(maxsize=256)
def visiting_order(n: int, include_start: bool) -> tuple[int, ...]:
    """The order in which a segment of ``n`` steps is checked, stopping at a failure.

    The end ``n``, the start ``0`` (when included), then the interior coarse
    to fine: the multiples of the largest power of two below ``n``, then the
    odd multiples of each half of it, down to the odd numbers. The kernel's
    compiled ``classify_segments`` (:mod:`detumbler.model.classify`) visits
    the same order.
    """
    order = [n] + ([0] if include_start else [])
    level = 1
    while 2 * level < n:
        level *= 2
    while level > 0:
        order.extend(range(level, n, 2 * level))
        level //= 2
    return tuple(order)


@lru_cache(maxsize=256)
def bisection_order(nd: int) -> tuple[int, ...]:
    """The interior indices ``1 .. nd - 1`` in OMPL's ``DiscreteMotionValidator`` order.

    OMPL checks the middle of the queue's front range ``(lo, hi)`` first and
    queues its two halves, breadth first.
    """
    order: list[int] = []
    ranges = [(1, nd - 1)] if nd >= 2 else []
    head = 0
    while head < len(ranges):
        lo, hi = ranges[head]
        head += 1
        mid = (lo + hi) // 2
        order.append(mid)
        if lo < mid:
            ranges.append((lo, mid - 1))
        if hi > mid:
            ranges.append((mid + 1, hi))
    return tuple(order)


def segments_free_by_states(
    states_free: Callable[[NDArray[np.float64]], ArrayLike], segments: Segments
) -> NDArray[np.bool_]:
    """Check segments with a batch state check: True where every state is free.

    With both ends checked and :data:`COARSE_STRIDE` steps or more a segment
    on average, the states go in two calls, coarse to fine: every
    :data:`COARSE_STRIDE`-th state and the ends first, then the other states
    of the segments still free, so a blocked segment costs a fraction of its
    states; otherwise all states go in one call. The verdicts are those of
    checking every state.

    Args:
        states_free: batch state check, ``(n, d) -> (n,)`` bools.
        segments: the segments.

    Returns:
        ``(m,)`` bool array.

    Raises:
        InvalidInputError: ``states_free`` does not return one bool per state.
    """
    m = len(segments)
    if m == 0:
        return np.zeros(0, dtype=bool)
    offsets = segments.offsets()
    P = segments.states()
    total = P.shape[0]
    steps = segments.counts
    if not segments.include_start or total < (COARSE_STRIDE + 1) * m:
        ok = as_flags("is_valid", states_free(P), total)
        return np.logical_and.reduceat(ok, offsets[:-1])
    seg = np.repeat(np.arange(m), steps + 1)
    j = np.arange(total) - offsets[seg]
    coarse = (j % COARSE_STRIDE == 0) | (j == steps[seg])
    first = np.flatnonzero(coarse)
    ok_first = as_flags("is_valid", states_free(P[first]), first.size)
    free = np.bincount(seg[first[~ok_first]], minlength=m) == 0
    rest = np.flatnonzero(~coarse & free[seg])
    if rest.size:
        ok_rest = as_flags("is_valid", states_free(P[rest]), rest.size)
        free &= np.bincount(seg[rest[~ok_rest]], minlength=m) == 0
    return free


def segments_at_resolution(
    states_free: Callable[[NDArray[np.float64]], ArrayLike],
    A: ArrayLike,
    B: ArrayLike,
    resolution: float,
) -> NDArray[np.bool_]:
    """Check straight segments ``A[i] -> B[i]`` at ``resolution`` with a batch state check.

    :func:`segments_free_by_states` on :meth:`Segments.at_resolution`, after
    checking the arguments: for problems whose validity is one batch function
    (the benchmarks' ball, a user's problem).

    Args:
        states_free: batch state check, ``(n, d) -> (n,)`` bools.
        A: segment starts, ``(m, d)`` array [rad].
        B: segment ends, ``(m, d)`` array [rad], the shape of ``A``.
        resolution: largest step between checked states [rad], > 0.

    Returns:
        ``(m,)`` bool array, True where every checked state is free.

    Raises:
        InvalidInputError: ``A`` or ``B`` is not an ``(m, d)`` array, their
            shapes differ, ``resolution`` is not > 0, or ``states_free`` does
            not return one bool per state.
    """
    Am, Bm = ends(A, B)
    step = positive("resolution", resolution)
    return segments_free_by_states(states_free, Segments.at_resolution(Am, Bm, step))
