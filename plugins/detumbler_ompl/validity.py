"""A state validity checker that OMPL calls per state and we call in batches."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import ompl.base as ob
from numpy.typing import NDArray

from detumbler.errors import InvalidInputError

BatchValidity = Callable[[NDArray[np.float64]], NDArray[np.bool_]]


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

    Attributes:
        dim: state dimension ``d``.
        state_checks: number of states checked so far, both paths together.
    """

    def __init__(self, si: Any, is_valid: BatchValidity) -> None:
        super().__init__(si)
        if not callable(is_valid):
            raise InvalidInputError(
                f"is_valid must be a callable (n, d) array -> (n,) bools, got {is_valid!r}"
            )
        self._is_valid = is_valid
        self.dim = int(si.getStateDimension())
        self.state_checks = 0
        self._row = np.empty((1, self.dim))

    def isValid(self, state: Any) -> bool:  # noqa: N802 - OMPL's name
        """Validity of one OMPL state (called from C++)."""
        row = self._row
        for i in range(self.dim):
            row[0, i] = state[i]
        self.state_checks += 1
        return bool(self._is_valid(row)[0])

    def is_valid_batch(self, Q: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Validity of each row of an ``(n, d)`` array; returns ``(n,)`` bools."""
        Q = np.asarray(Q, dtype=float).reshape(-1, self.dim)
        self.state_checks += Q.shape[0]
        return np.asarray(self._is_valid(Q), dtype=bool).reshape(Q.shape[0])
