"""Shared input checks: state arrays keep their shape or are refused, never reshaped."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from detumbler.checks import as_flags, as_numbers, as_state, as_states
from detumbler.errors import InvalidInputError


def test_states_pass_through_without_a_copy() -> None:
    Q = np.zeros((4, 3))
    assert as_states("Q", Q, 3) is Q
    assert as_states("Q", Q) is Q
    assert as_states("Q", np.zeros((0, 3)), 3).shape == (0, 3)
    assert as_states("Q", [[1, 2, 3]], 3).dtype == np.float64
    assert as_states("Q", np.array([[True, False]]), 2).dtype == np.float64


def test_nan_and_inf_pass_the_shape_check() -> None:
    Q = as_states("Q", [[np.nan, np.inf, -np.inf]], 3)
    assert np.isnan(Q[0, 0]) and np.isinf(Q[0, 1:]).all()


def test_one_state_only_where_asked() -> None:
    np.testing.assert_array_equal(as_states("Q", [1.0, 2.0, 3.0], 3, single=True), [[1, 2, 3]])
    with pytest.raises(InvalidInputError, match=r"Q must be an \(n, 3\) array, got shape \(3,\)"):
        as_states("Q", [1.0, 2.0, 3.0], 3)
    with pytest.raises(InvalidInputError, match=r"or one \(3,\) state, got shape \(2,\)"):
        as_states("Q", [1.0, 2.0], 3, single=True)
    np.testing.assert_array_equal(as_state("a", [1, 2], 2), [1.0, 2.0])
    with pytest.raises(InvalidInputError, match=r"a must be one \(2,\) state, got shape \(1, 2\)"):
        as_state("a", [[1, 2]], 2)


@pytest.mark.parametrize(
    "shape", [(2, 6), (3, 2), (2, 3, 1), (2, 2), (6,), (), (1, 1, 3), (3, 0), (0,)]
)
def test_other_shapes_are_refused_naming_both(shape: tuple[int, ...]) -> None:
    with pytest.raises(InvalidInputError, match="got shape") as info:
        as_states("Q", np.zeros(shape), 3, single=True)
    assert "(n, 3)" in str(info.value) and str(shape) in str(info.value)


@pytest.mark.parametrize(
    "bad", [["a", "b"], [["1.0", "2.0"]], np.array([[1j, 2.0]]), [[1.0, 2.0], [3.0]], {"q": 1}]
)
def test_non_numbers_are_refused(bad: object) -> None:
    with pytest.raises(InvalidInputError, match="numbers"):
        as_states("Q", bad, 2)  # type: ignore[arg-type]


def test_as_numbers_takes_reals_of_any_shape_and_no_objects() -> None:
    from fractions import Fraction

    assert as_numbers("x", 2).shape == () and as_numbers("x", np.int32(2)).dtype == np.float64
    for bad in (np.array(["1.0"], dtype=object), [Fraction(1, 2)], [1.0, None]):
        with pytest.raises(InvalidInputError, match="real numbers, got dtype object"):
            as_numbers("x", bad)


def test_flags_need_one_bool_per_state() -> None:
    np.testing.assert_array_equal(as_flags("f", [1, 0], 2), [True, False])
    for bad in (True, [[True], [False]], [True, False, True]):
        with pytest.raises(
            InvalidInputError, match=r"f must return one bool per state, shape \(2,\)"
        ):
            as_flags("f", bad, 2)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.integers(0, 4), max_size=4).map(tuple), st.integers(1, 6))
def test_a_state_array_is_accepted_iff_its_shape_is_documented(
    shape: tuple[int, ...], dim: int
) -> None:
    Q = np.zeros(shape)
    documented = (len(shape) == 2 and shape[1] == dim) or shape == (dim,)
    try:
        out = as_states("Q", Q, dim, single=True)
    except InvalidInputError as exc:
        assert not documented and str(shape) in str(exc)
    else:
        assert documented and out.shape == ((shape[0] if len(shape) == 2 else 1), dim)
