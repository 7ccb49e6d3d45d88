"""BatchStateValidityChecker: one function for OMPL's per-state calls and our batches."""

from __future__ import annotations

import numpy as np
import ompl.base as ob
import pytest
from detumbler_ompl import BatchStateValidityChecker

from detumbler.errors import InvalidInputError


def _space_information(d: int = 3) -> ob.SpaceInformation:
    space = ob.RealVectorStateSpace(d)
    bounds = ob.RealVectorBounds(d)
    bounds.setLow(-1.0)
    bounds.setHigh(1.0)
    space.setBounds(bounds)
    si = ob.SpaceInformation(space)
    si._keep = space  # the space must outlive the information
    return si


def first_positive(Q: np.ndarray) -> np.ndarray:
    return Q[:, 0] > 0


def test_batch_and_per_state_calls_agree_and_are_counted() -> None:
    si = _space_information()
    checker = BatchStateValidityChecker(si, first_positive)
    Q = np.array([[0.5, 0.0, 0.0], [-0.5, 0.0, 0.0]])
    np.testing.assert_array_equal(checker.is_valid_batch(Q), [True, False])
    state = si.allocState()
    for q, want in zip(Q, [True, False], strict=True):
        for i in range(3):
            state[i] = q[i]
        assert checker.isValid(state) is want
    assert checker.state_checks == 4


@pytest.mark.parametrize("shape", [(2, 6), (3, 2), (2, 3, 1), (3,)])
def test_batches_of_another_shape_are_errors(shape: tuple[int, ...]) -> None:
    """Before: reshaped to (-1, 3), so (2, 6) gave 4 answers and (3,) one."""
    checker = BatchStateValidityChecker(_space_information(), first_positive)
    with pytest.raises(InvalidInputError, match=r"Q must be an \(n, 3\) array, got shape"):
        checker.is_valid_batch(np.zeros(shape))
    assert checker.state_checks == 0


def test_the_function_must_answer_once_per_state() -> None:
    """Before: an (n, 1) answer was reshaped, an (n, 2) one raised numpy's ValueError."""
    columns = BatchStateValidityChecker(_space_information(), lambda Q: np.ones((len(Q), 2), bool))
    with pytest.raises(
        InvalidInputError, match=r"one bool per state, shape \(2,\), got shape \(2, 2\)"
    ):
        columns.is_valid_batch(np.zeros((2, 3)))
    with pytest.raises(InvalidInputError, match="callable"):
        BatchStateValidityChecker(_space_information(), "magic")  # type: ignore[arg-type]
