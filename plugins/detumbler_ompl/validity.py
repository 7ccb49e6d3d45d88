"""A state validity checker that OMPL calls per state and we call in batches."""

from __future__ import annotations

import operator
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import ompl.base as ob
from numpy.typing import NDArray

from detumbler._checks import as_flags, as_states
from detumbler.errors import InvalidInputError
from detumbler.protocol import BatchValidity


class BatchStateValidityChecker(ob.StateValidityChecker):
    """``ob.StateValidityChecker`` backed by a batch validity function.

    OMPL's planners call :meth:`isValid` one state at a time; detumbler's
    planners see this checker on the ``SpaceInformation`` and call
    :meth:`is_valid_batch` on whole arrays instead (the fast path of
    :class:`~detumbler_ompl.problem.OMPLProblem`). Both go through the same
    function, so every planner in a benchmark uses the same validity.

    Args:
        si: the ``ob.SpaceInformation`` of a ``RealVectorStateSpace``.
        is_valid: batch validity, ``(n, d)`` array -> ``(n,)`` bool array,
            for example ``DeploymentProblem.is_valid``.
        state_valid: optional scalar twin of ``is_valid`` for OMPL's
            per-state calls, ``tuple of d floats -> bool``. A batch function
            called on one row pays numpy's per-call overhead (about 30 us for
            ``DeploymentProblem.is_valid`` with analytic validity, against
            0.4 us for the C++ -> Python call itself); give this when the
            validity is cheap, so that OMPL's planners are not slowed by it.
            It must agree with ``is_valid`` on every state.

    Attributes:
        dim: state dimension ``d``.
        state_checks: number of states checked so far, both paths together.
    """

    def __init__(
        self,
        si: Any,
        is_valid: BatchValidity,
        state_valid: Callable[[Sequence[float]], bool] | None = None,
    ) -> None:
        super().__init__(si)
        if not callable(is_valid):
            raise InvalidInputError(
                f"is_valid must be a callable (n, d) array -> (n,) bools, got {is_valid!r}"
            )
        if state_valid is not None and not callable(state_valid):
            raise InvalidInputError(f"state_valid must be a callable or None, got {state_valid!r}")
        self._is_valid = is_valid
        self._state_valid = state_valid
        self.dim = int(si.getStateDimension())
        self.state_checks = 0
        self._row = np.empty((1, self.dim))
        # itemgetter reads the state's coordinates in C; a list comprehension
        # here doubled the cost of every per-state call of OMPL's planners.
        getter = operator.itemgetter(*range(self.dim))
        self._read = getter if self.dim > 1 else (lambda state: (getter(state),))

    def isValid(self, state: Any) -> bool:  # noqa: N802 - OMPL's name
        """Validity of one OMPL state (called from C++)."""
        self.state_checks += 1
        if self._state_valid is not None:
            return bool(self._state_valid(self._read(state)))
        row = self._row
        for i in range(self.dim):
            row[0, i] = state[i]
        return bool(as_flags("is_valid", self._is_valid(row), 1)[0])

    def is_valid_batch(self, Q: NDArray[np.float64]) -> NDArray[np.bool_]:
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
