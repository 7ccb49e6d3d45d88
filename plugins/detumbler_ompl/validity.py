"""Validity checkers that OMPL calls per state or motion and we call in batches."""

from __future__ import annotations

import operator
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import ompl.base as ob
from numpy.typing import NDArray

from detumbler.checks import as_flags, as_states
from detumbler.errors import InvalidInputError
from detumbler.protocol import BatchValidity
from detumbler_ompl._spaces import SpaceLayout


class BatchStateValidityChecker(ob.StateValidityChecker):
    """``ob.StateValidityChecker`` backed by a batch validity function.

    OMPL's planners call :meth:`isValid` one state at a time; detumbler's
    planners see this checker on the ``SpaceInformation`` and call
    :meth:`states_free` on whole arrays instead (the fast path of
    :class:`~detumbler_ompl.problem.OMPLProblem`). Both go through the same
    function, so every planner in a benchmark uses the same validity.

    Args:
        si: the ``ob.SpaceInformation`` of a supported space (a real vector
            space, SO2, SO3, SE2, SE3 or a compound of these).
        is_valid: batch validity, ``(n, d)`` array -> ``(n,)`` bool array,
            for example ``DeploymentProblem.states_free``. Rows are the space's
            array form (:mod:`detumbler_ompl._spaces`: SE2 ``x, y, yaw``;
            SE3 ``x, y, z`` and a quaternion ``x, y, z, w``; ...).
        state_valid: optional scalar twin of ``is_valid`` for OMPL's
            per-state calls, ``tuple of d floats -> bool``. A batch function
            called on one row pays numpy's per-call overhead, many times the
            C++ -> Python call itself (``benchmarks/README.md`` records
            both); give this when the validity is cheap, so that
            OMPL's planners are not slowed by it.
            It must agree with ``is_valid`` on every state.
        segments_valid: optional batch motion twin of ``is_valid`` for
            detumbler's planners, ``(A, B, counts) -> (m,)`` bools: True where
            ``is_valid`` holds at every state OMPL's motion validator checks
            on ``A[i] -> B[i]`` in a real vector space (``A[i] + (j / n)
            (B[i] - A[i])`` for ``j = 1 .. n - 1`` and ``B[i]`` itself, ``n =
            counts[i]``), for example ``DeploymentProblem.segments_free_at``
            with ``include_start=False, exact_end=True``. It may stop a motion
            at its first invalid state; it must agree with ``is_valid``.

    Attributes:
        dim: width ``d`` of a row (the state dimension of a real vector space).
        state_checks: number of states checked so far, both paths together
            (a motion through ``segments_valid`` counts the states it covers,
            whether or not it stopped early).
        segments_valid: the ``segments_valid`` given, or ``None``.
    """

    def __init__(
        self,
        si: Any,
        is_valid: BatchValidity,
        state_valid: Callable[[Sequence[float]], bool] | None = None,
        segments_valid: Callable[[NDArray[np.float64], NDArray[np.float64], NDArray[np.int64]], Any]
        | None = None,
    ) -> None:
        super().__init__(si)
        if not callable(is_valid):
            raise InvalidInputError(
                f"is_valid must be a callable (n, d) array -> (n,) bools, got {is_valid!r}"
            )
        if state_valid is not None and not callable(state_valid):
            raise InvalidInputError(f"state_valid must be a callable or None, got {state_valid!r}")
        if segments_valid is not None and not callable(segments_valid):
            raise InvalidInputError(
                f"segments_valid must be a callable or None, got {segments_valid!r}"
            )
        self._is_valid = is_valid
        self._state_valid = state_valid
        self.segments_valid = segments_valid
        layout = SpaceLayout(si.getStateSpace())
        self.dim = layout.columns
        self.state_checks = 0
        self._row = np.empty((1, self.dim))
        self._read: Callable[[Any], Sequence[float]]
        if layout.euclidean:
            # itemgetter reads the state's coordinates in C; a list comprehension
            # here doubled the cost of every per-state call of OMPL's planners.
            getter = operator.itemgetter(*range(self.dim))
            self._read = getter if self.dim > 1 else (lambda state: (getter(state),))
        else:
            self._read = layout.to_list

    def isValid(self, state: Any) -> bool:  # noqa: N802 - OMPL's name
        """Validity of one OMPL state (called from C++)."""
        self.state_checks += 1
        if self._state_valid is not None:
            return bool(self._state_valid(self._read(state)))
        row = self._row
        row[0, :] = self._read(state)
        return bool(as_flags("is_valid", self._is_valid(row), 1)[0])

    def states_free(self, Q: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Validity of each row.

        Args:
            Q: ``(n, d)`` array of states.

        Returns:
            ``(n,)`` bool array.

        Raises:
            InvalidInputError: ``Q`` is not an ``(n, d)`` array, or the batch
                function does not return one bool per row.
        """
        Q = as_states("Q", Q, self.dim)
        self.state_checks += Q.shape[0]
        return as_flags("is_valid", self._is_valid(Q), Q.shape[0])

    #: Old name of :meth:`states_free`.
    is_valid_batch = states_free

    def segments_free(
        self, A: NDArray[np.float64], B: NDArray[np.float64], counts: NDArray[np.int64]
    ) -> NDArray[np.bool_]:
        """``segments_valid(A, B, counts)`` as an ``(m,)`` bool array (it must be set).

        Raises:
            InvalidInputError: no ``segments_valid`` was given, or it does
                not return one bool per motion.
        """
        if self.segments_valid is None:
            raise InvalidInputError("this checker has no segments_valid function")
        self.state_checks += int(np.sum(counts))
        return as_flags("segments_valid", self.segments_valid(A, B, counts), A.shape[0])


class BatchMotionValidator(ob.MotionValidator):
    """``ob.MotionValidator`` backed by a batch motion function.

    Set it with ``si.setMotionValidator(BatchMotionValidator(si, motions_valid))``.
    OMPL's planners call :meth:`checkMotion` one motion at a time; detumbler's
    planners call the batch function on all the motions of a round at once
    (unless built with ``batch=False``). Both go through the same function.

    Args:
        si: the ``ob.SpaceInformation``.
        motions_valid: ``(A, B) -> (m,)`` bools for the motions ``A[i] -> B[i]``,
            ``A`` and ``B`` ``(m, d)`` arrays of rows (the space's array form,
            as for :class:`BatchStateValidityChecker`).

    Attributes:
        dim: width ``d`` of a row.
        motion_checks: number of motions checked so far, both paths together.
    """

    def __init__(
        self,
        si: Any,
        motions_valid: Callable[[NDArray[np.float64], NDArray[np.float64]], Any],
    ) -> None:
        super().__init__(si)
        if not callable(motions_valid):
            raise InvalidInputError(
                f"motions_valid must be a callable (A, B) -> (m,) bools, got {motions_valid!r}"
            )
        self._motions_valid = motions_valid
        self._layout = SpaceLayout(si.getStateSpace())
        self.dim = self._layout.columns
        self.motion_checks = 0

    def checkMotion(self, s1: Any, s2: Any, *last_valid: Any) -> bool:  # noqa: N802 - OMPL's name
        """Validity of one motion (called from C++); ``last_valid`` is not filled in."""
        a = self._layout.to_array(s1)[None, :]
        b = self._layout.to_array(s2)[None, :]
        return bool(self.segments_free(a, b)[0])

    def segments_free(
        self,
        A: NDArray[np.float64],
        B: NDArray[np.float64],
        poll: Callable[[], None] | None = None,
    ) -> NDArray[np.bool_]:
        """Validity of each motion ``A[i] -> B[i]``, an ``(m,)`` bool array.

        Args:
            A: ``(m, d)`` motion starts.
            B: ``(m, d)`` motion ends.
            poll: called between chunks of :data:`MOTION_CHUNK` motions (the
                planners' termination poll, which may raise).

        Raises:
            InvalidInputError: ``A`` or ``B`` is not an ``(m, d)`` array, or
                the function does not return one bool per motion.
        """
        A = as_states("A", A, self.dim)
        B = as_states("B", B, self.dim)
        out = np.empty(A.shape[0], dtype=bool)
        for lo in range(0, A.shape[0], MOTION_CHUNK):
            if poll is not None and lo > 0:
                poll()
            a, b = A[lo : lo + MOTION_CHUNK], B[lo : lo + MOTION_CHUNK]
            self.motion_checks += a.shape[0]
            out[lo : lo + a.shape[0]] = as_flags(
                "motions_valid", self._motions_valid(a, b), a.shape[0]
            )
        return out


#: Motions per call of a :class:`BatchMotionValidator`'s function from detumbler's planners.
MOTION_CHUNK = 4096
