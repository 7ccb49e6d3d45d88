"""The space of a box-bounded problem apart from its query, and the three checks on it.

:class:`BoxProblem` is the base of :class:`~detumbler.planning.problem.DeploymentProblem`
and :class:`~detumbler.planning.robot_problem.RobotProblem`: box bounds with a
tolerance, a motion-check resolution, a start and a goal (the query, replaced
by :meth:`BoxProblem.with_query`), and the checks every layer of the
validity stack answers:

* :meth:`~BoxProblem.states_free`: a batch of states;
* :meth:`~BoxProblem.state_free`: one state, in plain Python for OMPL's
  per-state calls;
* :meth:`~BoxProblem.segments_free`: straight segments at the resolution, and
  :meth:`~BoxProblem.segments_free_at` at given step counts
  (:class:`~detumbler.model.segments.Segments`).

The arguments are checked here, once; a subclass answers on checked ones
(:meth:`~BoxProblem._states_free`, :meth:`~BoxProblem._state_free`,
:meth:`~BoxProblem._segments_free`, :meth:`~BoxProblem._check_state`).
"""

from __future__ import annotations

import abc
import copy
from collections.abc import Sequence
from typing import TypeVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from detumbler.checks import as_state, as_states, as_vector
from detumbler.model.segments import Segments, ends, segments_free_by_states

__all__ = ["BoxProblem"]

_P = TypeVar("_P", bound="BoxProblem")


class BoxProblem(abc.ABC):
    """A single-query problem on a box in R^d (PlanningProblem).

    Attributes:
        start: start state, ``(dim,)`` array.
        goal: goal state, ``(dim,)`` array.
        lower: lower box bounds, ``(dim,)`` array.
        upper: upper box bounds, ``(dim,)`` array.
        dim: state size.
        tolerance: slack on the bounds (and a subclass's constraints): a
            state is within them when it violates none by more than this.
        resolution: largest step between states checked along a motion.
    """

    def _set_box(
        self,
        lower: NDArray[np.float64],
        upper: NDArray[np.float64],
        tolerance: float,
        resolution: float,
    ) -> None:
        """Set the space: bounds, tolerance (checked by the caller) and resolution."""
        self.lower, self.upper = lower, upper
        self.dim = int(lower.shape[0])
        self.tolerance = tolerance
        self.resolution = resolution
        self._lo = lower - tolerance
        self._hi = upper + tolerance
        self._state_bounds = list(zip(self._lo.tolist(), self._hi.tolist(), strict=True))

    def _set_query(self, start: ArrayLike, goal: ArrayLike) -> None:
        """Set and check the start and goal (:meth:`_check_state`)."""
        self.start = as_vector("start", start, self.dim)
        self.goal = as_vector("goal", goal, self.dim)
        self._check_state("start", self.start)
        self._check_state("goal", self.goal)

    def with_query(self: _P, start: ArrayLike, goal: ArrayLike) -> _P:
        """A shallow copy with another start and goal (checked like the constructor's).

        The copy shares the space: bounds, validity and its checker.

        Raises:
            InvalidInputError: start or goal of the wrong shape.
            InvalidStateError: start or goal outside the bounds or invalid.
        """
        other = copy.copy(self)
        other._set_query(start, goal)
        return other

    def in_bounds(self, Q: ArrayLike) -> NDArray[np.bool_]:
        """Box-bound check (with ``tolerance``) of each state.

        Args:
            Q: ``(n, dim)`` array, or one ``(dim,)`` state (then ``n = 1``).
                NaN rows are out of bounds.

        Returns:
            ``(n,)`` bool array.

        Raises:
            InvalidInputError: ``Q`` has another shape.
        """
        Qm = as_states("Q", Q, self.dim, single=True)
        lo, hi = self._lo, self._hi
        ok: NDArray[np.bool_] = (Qm[:, 0] >= lo[0]) & (Qm[:, 0] <= hi[0])
        for i in range(1, self.dim):
            ok &= (Qm[:, i] >= lo[i]) & (Qm[:, i] <= hi[i])
        return ok

    def states_free(self, Q: ArrayLike) -> NDArray[np.bool_]:
        """Validity of each row: within the bounds and valid.

        Args:
            Q: ``(n, dim)`` array, or one ``(dim,)`` state (then ``n = 1``).
                NaN rows are invalid.

        Returns:
            ``(n,)`` bool array.

        Raises:
            InvalidInputError: ``Q`` has another shape (nothing is reshaped:
                ``(n, 2 dim)`` or ``(dim, n)`` is an error), or the validity
                does not return one bool per state.
        """
        return self._states_free(as_states("Q", Q, self.dim, single=True))

    def state_free(self, q: Sequence[float]) -> bool:
        """Validity of one state, the scalar twin of :meth:`states_free`.

        For per-state callers such as OMPL's planners: the bounds in plain
        Python, then the validity's own one-state check, with none of the
        batch path's array checks.

        Args:
            q: ``dim`` floats; NaN is invalid.

        Returns:
            True when ``states_free(q)`` is.
        """
        for x, (lo, hi) in zip(q, self._state_bounds, strict=True):
            if not lo <= x <= hi:
                return False
        return self._state_free(q)

    def segments_free(self, A: ArrayLike, B: ArrayLike) -> NDArray[np.bool_]:
        """Validity of straight segments ``A[i] -> B[i]`` at ``resolution``.

        Each segment is split into ``ceil(|B - A| / resolution)`` equal steps
        and every step end (both endpoints included) is checked
        (:meth:`Segments.at_resolution <detumbler.model.segments.Segments.at_resolution>`).

        Args:
            A: ``(m, dim)`` segment starts (for one segment, see :meth:`segment_free`).
            B: ``(m, dim)`` segment ends.

        Returns:
            ``(m,)`` bool array.

        Raises:
            InvalidInputError: the ends are not two ``(m, dim)`` arrays of one shape.
        """
        Am, Bm = ends(A, B, self.dim)
        return self._segments_free(Segments.at_resolution(Am, Bm, self.resolution))

    def segments_free_at(
        self,
        A: ArrayLike,
        B: ArrayLike,
        counts: ArrayLike,
        include_start: bool = True,
        exact_end: bool = False,
    ) -> NDArray[np.bool_]:
        """Validity of straight segments at given step counts.

        Segment ``i`` is valid when :meth:`states_free` holds at every state
        ``A[i] + (j / n) (B[i] - A[i])``, ``n = counts[i]``, ``j = 0 .. n``
        (``j = 1 .. n`` without the start; with ``exact_end`` the last state
        is ``B[i]`` itself, as OMPL's motion validator checks it).
        :meth:`segments_free` is this at ``ceil(|B - A| / resolution)`` steps.

        Args:
            A: ``(m, dim)`` segment starts.
            B: ``(m, dim)`` segment ends.
            counts: ``(m,)`` integer steps per segment, each >= 1.
            include_start: check the start states too.
            exact_end: the last state is ``B[i]``, not the interpolation at 1.

        Returns:
            ``(m,)`` bool array.

        Raises:
            InvalidInputError: ``A`` or ``B`` is not an ``(m, dim)`` array,
                their shapes differ, or ``counts`` is not ``m`` integers >= 1.
        """
        segments = Segments.checked(
            A, B, counts, dim=self.dim, include_start=include_start, exact_end=exact_end
        )
        return self._segments_free(segments)

    def segment_free(self, a: ArrayLike, b: ArrayLike) -> bool:
        """Validity of one straight segment ``a -> b`` at ``resolution``.

        Raises:
            InvalidInputError: ``a`` or ``b`` is not a ``(dim,)`` state.
        """
        av, bv = as_state("a", a, self.dim), as_state("b", b, self.dim)
        return bool(self.segments_free(av[None, :], bv[None, :])[0])

    # what a subclass answers, on checked arguments ------------------------

    @abc.abstractmethod
    def _states_free(self, Q: NDArray[np.float64]) -> NDArray[np.bool_]:
        """:meth:`states_free` of a checked ``(n, dim)`` float array (bounds included)."""

    @abc.abstractmethod
    def _state_free(self, q: Sequence[float]) -> bool:
        """:meth:`state_free` of ``dim`` floats within the bounds."""

    def _segments_free(self, segments: Segments) -> NDArray[np.bool_]:
        """Checked segments: by default :meth:`_states_free` on their states, coarse to fine."""
        return segments_free_by_states(self._states_free, segments)

    @abc.abstractmethod
    def _check_state(self, name: str, q: NDArray[np.float64]) -> None:
        """Raise :class:`~detumbler.errors.InvalidStateError` if ``q`` is invalid or outside."""

    # Old names, kept for users (nothing inside the project calls them):
    #: Old name of :meth:`states_free`.
    is_valid = states_free
    #: Old name of :meth:`state_free`.
    is_valid_state = state_free
    #: Old name of :meth:`segments_free`.
    motions_valid = segments_free
    #: Old name of :meth:`segments_free_at`.
    motions_valid_at = segments_free_at
    #: Old name of :meth:`segment_free`.
    motion_valid = segment_free
