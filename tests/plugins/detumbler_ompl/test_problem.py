"""OMPLProblem: an OMPL problem seen through the PlanningProblem protocol."""

from __future__ import annotations

import re

import numpy as np
import pytest
from detumbler_ompl import OMPLProblem

from detumbler.errors import InvalidInputError, PlanningError
from detumbler.protocol import PlanningProblem


@pytest.fixture
def problems(disc_problem, simple_setup):
    """``problems(checker)``: the fast-path and the per-state OMPLProblem of one setup."""

    def make(checker: str = "batch") -> tuple[OMPLProblem, OMPLProblem]:
        return _problems(simple_setup(disc_problem(), checker))

    return make


def _problems(ss) -> tuple[OMPLProblem, OMPLProblem]:
    ss.setup()
    si, pdef = ss.getSpaceInformation(), ss.getProblemDefinition()
    return OMPLProblem(si, pdef), OMPLProblem(si, pdef, batch=False)


def test_reads_bounds_start_goal_and_satisfies_protocol(problems) -> None:
    fast, slow = problems()
    assert isinstance(fast, PlanningProblem)
    np.testing.assert_array_equal(fast.lower, [-1.0, -1.0])
    np.testing.assert_array_equal(fast.upper, [1.0, 1.0])
    np.testing.assert_array_equal(fast.start, [-0.8, 0.0])
    np.testing.assert_array_equal(fast.goal, [0.8, 0.0])
    assert fast.fast and not slow.fast
    # OMPL's default: 1 % of the extent 2 sqrt(2).
    assert fast.resolution == pytest.approx(0.02 * np.sqrt(2.0))


def test_plain_callback_checker_has_no_fast_path(problems) -> None:
    problem, _ = problems("callback")
    assert not problem.fast


def test_fast_path_matches_ompl_state_by_state(problems) -> None:
    fast, slow = problems()
    rng = np.random.default_rng(3)
    Q = rng.uniform(-1.2, 1.2, (400, 2))  # some outside the bounds
    np.testing.assert_array_equal(fast.states_free(Q), slow.states_free(Q))


@pytest.mark.parametrize("lo, hi", [(-1.0, 1.0), (-1.2, 1.2), (1.1, 1.5)])
def test_states_outside_the_bounds_are_invalid(problems, disc_problem, lo, hi) -> None:
    Q = np.random.default_rng(5).uniform(lo, hi, (60, 2))  # all, some, none inside
    want = np.all(np.abs(Q) <= 1.0, axis=1) & disc_problem().states_free(Q)
    for problem in problems():
        got = problem.states_free(Q)
        assert got.dtype == bool and got.shape == (60,)
        np.testing.assert_array_equal(got, want)


def test_fast_motion_checks_match_ompl_check_motion(problems) -> None:
    fast, slow = problems()
    rng = np.random.default_rng(4)
    A = rng.uniform(-1.0, 1.0, (300, 2))
    B = rng.uniform(-1.0, 1.0, (300, 2))
    # Grazing segments: tangent lines to the disc, where discretisation matters.
    B[:50] = A[:50] + rng.normal(0.0, 0.05, (50, 2))
    got, want = fast.segments_free(A, B), slow.segments_free(A, B)
    assert 0 < want.sum() < len(want)
    np.testing.assert_array_equal(got, want)


def test_segment_counts_match_ompl(disc_problem, simple_setup) -> None:
    ss = simple_setup(disc_problem())
    ss.setup()
    problem = OMPLProblem(ss.getSpaceInformation(), ss.getProblemDefinition())
    space = ss.getStateSpace()
    rng = np.random.default_rng(5)
    A, B = rng.uniform(-1, 1, (50, 2)), rng.uniform(-1, 1, (50, 2))
    a, b = space.allocState(), space.allocState()
    want = []
    for x, y in zip(A, B, strict=True):
        a[0], a[1], b[0], b[1] = *x, *y
        want.append(space.validSegmentCount(a, b))
    np.testing.assert_array_equal(problem.segment_counts(A, B), want)


def test_missing_start_is_reported(disc_problem, simple_setup) -> None:
    ss = simple_setup(disc_problem())
    ss.setup()
    pdef = ss.getProblemDefinition()
    pdef.clearStartStates()
    with pytest.raises(PlanningError, match="no start state"):
        OMPLProblem(ss.getSpaceInformation(), pdef)


@pytest.mark.parametrize("batch", [True, False])
def test_wrong_shapes_are_errors(problems, batch: bool) -> None:
    """Before: reshaped to (-1, 2): (2, 4) gave 4 answers, (3, 3) raised numpy's ValueError."""
    problem = problems()[0 if batch else 1]
    for shape in [(2, 4), (3, 3), (2, 2, 1), (3,)]:
        with pytest.raises(InvalidInputError, match=rf"got shape {re.escape(str(shape))}"):
            problem.states_free(np.zeros(shape))
    A = np.zeros((2, 2))
    with pytest.raises(InvalidInputError, match=r"A must be an \(n, 2\) array, got shape \(2,\)"):
        problem.segments_free(np.zeros(2), np.ones(2))
    with pytest.raises(
        InvalidInputError, match=r"B must be an \(n, 2\) array, got shape \(2, 1, 2\)"
    ):
        problem.segments_free(A, A[:, None, :])
    with pytest.raises(
        InvalidInputError, match=r"equal shapes \(m, 2\), got \(2, 2\) and \(1, 2\)"
    ):
        problem.segments_free(A, A[:1])
    with pytest.raises(InvalidInputError, match="equal shapes"):
        problem.segment_counts(A, A[:1])


def test_one_state_is_one_row(problems) -> None:
    fast, slow = problems()
    for problem in (fast, slow):
        np.testing.assert_array_equal(problem.states_free(problem.start), [True])
        np.testing.assert_array_equal(problem.states_free(np.zeros(2)), [False])  # in the disc
        assert problem.segments_free(np.zeros((0, 2)), np.zeros((0, 2))).shape == (0,)


def test_segment_twin_gives_ompl_motion_checks() -> None:
    """A collision problem's motions_valid_at (early exit) against OMPL's per-state checks."""
    from detumbler_ompl import setup_for

    from detumbler.planning.problem import DeploymentProblem

    problem = DeploymentProblem.paper(validity="collision")
    ss = setup_for(problem)
    ss.setup()
    si, pdef = ss.getSpaceInformation(), ss.getProblemDefinition()
    checker = si.getStateValidityChecker()
    assert checker.segments_valid is not None
    fast, slow = OMPLProblem(si, pdef), OMPLProblem(si, pdef, batch=False)
    rng = np.random.default_rng(5)
    A = rng.uniform(problem.lower, problem.upper, (200, 3))
    B = A + rng.normal(0.0, 0.4, (200, 3))
    got = fast.segments_free(A, B)
    want = slow.segments_free(A, B)
    assert 0.1 < want.mean() < 0.9
    np.testing.assert_array_equal(got, want)
    checker.segments_valid = None  # the interpolating fast path
    np.testing.assert_array_equal(fast.segments_free(A, B), want)
