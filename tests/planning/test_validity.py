"""Validity strategies: eqs. (27)-(29), coal collision checking, a user's function."""

from __future__ import annotations

import math
import re
import subprocess
import sys
import types

import numpy as np
import pytest

from detumbler.errors import InvalidInputError, InvalidStateError
from detumbler.params import PAPER_GOAL, PAPER_START, lock_wrist
from detumbler.planning.problem import DeploymentProblem
from detumbler.planning.validity import (
    DEFAULT_TOLERANCE,
    AnalyticValidity,
    CollisionValidity,
    CustomValidity,
    Validity,
    Violation,
    make_validity,
)

PI = math.pi
#: Folded back over the deck: the forearm lies on the platform (invalid under both).
DECK_CONTACT = np.array([PI / 4, 2.88, PI])


@pytest.fixture(scope="module")
def collision() -> CollisionValidity:
    return CollisionValidity()


# --- analytic, eqs. (27)-(29) -----------------------------------------------------------


def test_analytic_agrees_with_the_inequality_on_random_states() -> None:
    rng = np.random.default_rng(7)
    Q = rng.uniform(-1.5 * PI, 1.5 * PI, (20000, 3))  # rows out of the box too
    Q[::97, 1] = np.nan
    tol = 1e-3
    s = Q[:, 1] + Q[:, 2]
    expected = (-tol <= s) & (s <= PI + tol)
    np.testing.assert_array_equal(AnalyticValidity(tol).is_valid(Q), expected)
    assert not AnalyticValidity(tol).is_valid(Q[::97]).any()  # NaN rows are invalid


def test_analytic_explains_eq_28_with_the_sum() -> None:
    v = AnalyticValidity()
    assert v.name == "analytic" and v.cheap and v.tolerance == DEFAULT_TOLERANCE
    assert v.explain(np.array(PAPER_START)) is None  # on the boundary, within tolerance
    assert v.explain([0.0, 0.2, 3.0]) == Violation("0 <= q2+q3 <= pi (eq. 28)", "q2+q3 = 3.2")
    assert v.explain([0.0, 1.0, -1.5]) == Violation("0 <= q2+q3 <= pi (eq. 28)", "q2+q3 = -0.5")
    with pytest.raises(InvalidInputError, match="tolerance"):
        AnalyticValidity(-1.0)


@pytest.mark.parametrize("shape", [(2, 6), (3, 2), (2, 3, 1), (2, 2), (3,)])
def test_analytic_refuses_other_shapes(shape: tuple[int, ...]) -> None:
    """Before: reshaped to (-1, 3), so (2, 6) gave 4 answers and (3,) one."""
    with pytest.raises(
        InvalidInputError, match=rf"\(n, 3\) array, got shape {re.escape(str(shape))}"
    ):
        AnalyticValidity().is_valid(np.zeros(shape))
    with pytest.raises(InvalidInputError, match=r"q must be one \(3,\) state"):
        AnalyticValidity().explain(np.zeros((1, 3)))


# --- a user's function --------------------------------------------------------------------


def test_custom_wraps_a_batch_function() -> None:
    calls: list[tuple[int, ...]] = []

    def q1_small(Q: np.ndarray) -> list[bool]:
        calls.append(Q.shape)
        return list(Q[:, 0] <= 0.5)

    v = CustomValidity(q1_small)
    assert v.name == "custom" and not v.cheap and v.fn is q1_small
    out = v.is_valid(np.array([[0.0, 1.0, 1.0], [1.0, 1.0, 1.0]]))
    assert out.dtype == bool
    np.testing.assert_array_equal(out, [True, False])
    assert calls == [(2, 3)]
    assert v.explain([0.0, 0.5, 0.5]) is None
    assert v.explain([1.0, 0.5, 0.5]) == Violation(
        "the validity function", "q = [1.0, 0.5, 0.5] is invalid"
    )
    with pytest.raises(InvalidInputError, match="callable"):
        CustomValidity("magic")  # type: ignore[arg-type]


def test_custom_checks_the_array_and_the_answer() -> None:
    v = CustomValidity(lambda Q: Q[:, 0] > 0)
    with pytest.raises(InvalidInputError, match=r"Q must be an \(n, d\) array, got shape \(3,\)"):
        v.is_valid(np.zeros(3))
    with pytest.raises(InvalidInputError, match=r"q must be one \(d,\) state, got shape \(1, 3\)"):
        v.explain(np.zeros((1, 3)))
    for answer in (True, np.ones((2, 1)), np.ones(3)):
        bad = CustomValidity(lambda Q, a=answer: a)
        with pytest.raises(InvalidInputError, match=r"the validity function must return one bool"):
            bad.is_valid(np.zeros((2, 3)))


def test_problem_wraps_a_callable_and_skips_out_of_bounds_rows() -> None:
    seen: list[np.ndarray] = []

    def everything(Q: np.ndarray) -> np.ndarray:
        seen.append(Q.copy())
        return np.ones(len(Q), dtype=bool)

    p = DeploymentProblem(PAPER_START, PAPER_GOAL, validity=everything)
    assert isinstance(p.validity_checker, CustomValidity) and p.validity == "custom"
    seen.clear()
    np.testing.assert_array_equal(p.states_free([[0.0, 1.0, 1.0], [4.0, 1.0, 1.0]]), [1, 0])
    np.testing.assert_array_equal(seen[0], [[0.0, 1.0, 1.0]])


# --- coal ---------------------------------------------------------------------------------


def test_collision_explains_a_deck_contact(collision: CollisionValidity) -> None:
    assert collision.name == "collision" and collision.dim == 3
    np.testing.assert_array_equal(
        collision.is_valid(np.vstack([PAPER_START, DECK_CONTACT, PAPER_GOAL])), [1, 0, 1]
    )
    assert collision.explain(np.array(PAPER_GOAL)) is None
    assert collision.explain(DECK_CONTACT) == Violation(
        "collision-free", f"q = {np.round(DECK_CONTACT, 6).tolist()} is invalid"
    )
    # the locked wrist (eq. 26) is appended before the coal query
    assert not collision.checker.is_valid(lock_wrist(DECK_CONTACT))[0]


def test_collision_with_the_wrist_free_takes_six_joints(collision: CollisionValidity) -> None:
    free = CollisionValidity(collision.robot, wrist="free")
    assert free.dim == 6
    Q = lock_wrist(np.vstack([PAPER_START, DECK_CONTACT]))
    np.testing.assert_array_equal(free.is_valid(Q), [1, 0])


def test_collision_refuses_other_shapes(collision: CollisionValidity) -> None:
    with pytest.raises(InvalidInputError, match=r"\(n, 3\) array, got shape \(2, 6\)"):
        collision.is_valid(lock_wrist(np.vstack([PAPER_START, PAPER_GOAL])))
    with pytest.raises(InvalidInputError, match=r"\(n, 3\) array, got shape \(3,\)"):
        collision.is_valid(np.array(PAPER_GOAL))


def test_problem_adopts_a_collision_instance(collision: CollisionValidity) -> None:
    p = DeploymentProblem.paper(validity=collision)
    assert p.validity_checker is collision and p.validity == "collision"
    assert p.obstacles == collision.obstacles == ()
    with pytest.raises(InvalidStateError, match="start violates collision-free"):
        DeploymentProblem(DECK_CONTACT, PAPER_GOAL, validity=collision)
    with pytest.raises(InvalidInputError, match="wrist"):
        DeploymentProblem.paper(validity=collision, wrist="free")
    with pytest.raises(InvalidInputError, match="not to DeploymentProblem"):
        DeploymentProblem.paper(validity=collision, robot=collision.robot)


def test_collision_backends_agree_and_are_reported() -> None:
    kernel = DeploymentProblem.paper(validity="collision", wrist="free")
    coal = DeploymentProblem.paper(validity="collision", wrist="free", collision_backend="coal")
    assert kernel.collision_backend == "kernel" and coal.collision_backend == "coal"
    assert DeploymentProblem.paper().collision_backend is None
    assert "collision_backend='coal'" in repr(coal.validity_checker)
    rng = np.random.default_rng(11)
    Q = rng.uniform(-PI, PI, (2000, 6))
    np.testing.assert_array_equal(kernel.states_free(Q), coal.states_free(Q))
    # Motion checks: every interpolated state of all edges in one kernel call.
    A, B = rng.uniform(-PI, PI, (2, 300, 6)) * 0.3 + np.array(kernel.start)
    np.testing.assert_array_equal(kernel.segments_free(A, B), coal.segments_free(A, B))


def test_collision_backend_needs_collision_validity(collision: CollisionValidity) -> None:
    with pytest.raises(InvalidInputError, match="unknown collision_backend 'gpu'"):
        DeploymentProblem.paper(validity="collision", collision_backend="gpu")
    with pytest.raises(InvalidInputError, match="needs validity='collision'"):
        DeploymentProblem.paper(collision_backend="kernel")
    with pytest.raises(InvalidInputError, match="not to DeploymentProblem"):
        DeploymentProblem.paper(validity=collision, collision_backend="coal")


# --- choosing a strategy ------------------------------------------------------------------


def test_make_validity_by_name_function_or_instance() -> None:
    assert isinstance(make_validity("analytic"), AnalyticValidity)
    assert make_validity("analytic", tolerance=0.01).tolerance == 0.01  # type: ignore[attr-defined]
    assert isinstance(make_validity(lambda Q: Q[:, 0] > 0), CustomValidity)
    v = AnalyticValidity()
    assert make_validity(v) is v
    with pytest.raises(InvalidInputError, match="unknown validity 'magic'"):
        make_validity("magic")
    with pytest.raises(InvalidInputError, match="wrist='locked'"):
        make_validity(v, wrist="free")
    with pytest.raises(InvalidInputError, match="obstacles need"):
        make_validity(v, obstacles=[object()])  # type: ignore[list-item]
    with pytest.raises(InvalidInputError, match="tolerance"):
        make_validity(v, tolerance=0.1)


def test_problem_with_an_analytic_instance_equals_the_named_one() -> None:
    rng = np.random.default_rng(3)
    Q = rng.uniform(-PI, PI, (2000, 3))
    named = DeploymentProblem.paper()
    given = DeploymentProblem.paper(validity=AnalyticValidity())
    assert isinstance(named.validity_checker, AnalyticValidity) and given.validity == "analytic"
    np.testing.assert_array_equal(named.states_free(Q), given.states_free(Q))


@pytest.mark.parametrize("method", ["states_free", "is_valid"])
def test_a_subclass_is_a_strategy(method: str) -> None:
    # ``is_valid``: a strategy written for the old name.
    def check(self: Validity, Q: object) -> np.ndarray:
        return np.asarray(Q, dtype=float)[:, 0] <= 0.0

    body = {"name": "half-space", "constraint": "q1 <= 0", method: check}
    HalfSpace = types.new_class("HalfSpace", (Validity,), exec_body=lambda ns: ns.update(body))

    p = DeploymentProblem([-0.5, 0.5, 0.5], [0.0, 1.0, 0.0], validity=HalfSpace())
    assert p.validity == "half-space"
    with pytest.raises(InvalidStateError, match="start violates q1 <= 0: q = "):
        DeploymentProblem([0.5, 0.5, 0.5], [0.0, 1.0, 0.0], validity=HalfSpace())


def test_analytic_problems_do_not_import_coal() -> None:
    code = (
        "import sys\n"
        "from detumbler.planning.problem import DeploymentProblem\n"
        "DeploymentProblem.paper().states_free([[0.0, 1.0, 1.0]])\n"
        "print(sorted({'coal', 'pinocchio'} & set(sys.modules)))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=120
    )
    assert out.stdout.strip() == "[]"
