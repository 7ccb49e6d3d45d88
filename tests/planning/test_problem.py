"""DeploymentProblem: eqs. (26)-(29), bounds, motions, bad input, collision validity."""

from __future__ import annotations

import math

import numpy as np
import pytest

from detumbler.errors import InvalidInputError, InvalidStateError
from detumbler.model.segments import segments_at_resolution
from detumbler.params import PAPER_GOAL, PAPER_START
from detumbler.planning.problem import DEFAULT_TOLERANCE, DeploymentProblem, segments_valid
from detumbler.protocol import PlanningProblem

PI = math.pi
START = np.array(PAPER_START)
GOAL = np.array(PAPER_GOAL)


def test_paper_problem_satisfies_protocol() -> None:
    p = DeploymentProblem.paper()
    assert isinstance(p, PlanningProblem)
    assert p.dim == 3
    np.testing.assert_array_equal(p.start, [PI / 4, 0.0, PI])
    np.testing.assert_array_equal(p.goal, [0.0, PI / 2, 0.0])
    np.testing.assert_array_equal(p.lower, [-PI, 0.0, -PI])
    np.testing.assert_array_equal(p.upper, [PI, PI, PI])
    assert p.tolerance == DEFAULT_TOLERANCE == 1e-9


def test_start_lies_on_the_boundary_and_tolerance_decides() -> None:
    # start has q2 = 0 and q2 + q3 = pi: valid exactly, and within 1e-9 of it
    p = DeploymentProblem.paper()
    eps = np.array([0.0, -0.5e-9, 0.0])
    assert p.states_free(np.vstack([PAPER_START, START + eps])).all()
    assert not p.states_free(START - [0.0, 2e-9, 0.0])[0]
    assert not p.states_free(START + [0.0, 0.0, 2e-9])[0]


def test_analytic_validity_eqs_27_to_29() -> None:
    p = DeploymentProblem.paper()
    Q = np.array(
        [
            [0.0, 1.0, 0.5],  # inside
            [0.0, 1.0, -1.0],  # q2 + q3 = 0: boundary
            [0.0, 1.0, -1.1],  # q2 + q3 < 0
            [0.0, 2.0, 1.2],  # q2 + q3 > pi
            [0.0, -0.1, 0.5],  # q2 < 0
            [3.2, 1.0, 0.5],  # q1 > pi
            [0.0, np.nan, 0.0],  # NaN is invalid, not an error
        ]
    )
    np.testing.assert_array_equal(p.states_free(Q), [1, 1, 0, 0, 0, 0, 0])
    # eq. (27)'s -2 q2 <= q3 is implied by the others on the whole box
    rng = np.random.default_rng(0)
    R = p.lower + rng.random((5000, 3)) * (p.upper - p.lower)
    ok = p.states_free(R)
    assert np.all(R[ok, 2] >= -2 * R[ok, 1] - 1e-12)


def test_to_full_appends_locked_wrist_eq_26() -> None:
    p = DeploymentProblem.paper()
    F = p.to_full(np.array([[0.1, 0.2, 0.3], [0.4, 0.5, 0.6]]))
    np.testing.assert_array_equal(F[:, 3:], [[0.0, PI / 2, 0.0]] * 2)
    np.testing.assert_array_equal(F[:, :3], [[0.1, 0.2, 0.3], [0.4, 0.5, 0.6]])


def test_motions_interpolate_at_resolution() -> None:
    p = DeploymentProblem.paper()
    A = np.array([[0.0, 0.2, 0.2], [0.0, 0.2, 0.2], [0.0, 1.0, 0.1]])
    B = np.array([[0.0, 2.0, 0.2], [0.0, 3.0, 0.2], [0.0, 1.0, 0.1]])
    np.testing.assert_array_equal(p.segments_free(A, B), [True, False, True])
    assert p.segment_free(A[0], B[0]) and not p.segment_free(A[1], B[1])


def test_segments_valid_catches_an_obstacle_between_valid_ends() -> None:
    # a thin slab at x in [0.49, 0.51]: endpoints valid, middle not
    def free(Q: np.ndarray) -> np.ndarray:
        return np.abs(Q[:, 0] - 0.5) > 0.01

    A, B = np.array([[0.0, 0.0]]), np.array([[1.0, 0.0]])
    assert not segments_at_resolution(free, A, B, 0.01)[0]
    assert segments_at_resolution(free, A, B, 0.4)[0]  # too coarse to see it: resolution matters
    assert segments_at_resolution(free, np.zeros((0, 2)), np.zeros((0, 2)), 0.01).shape == (0,)


# --- shapes: (n, dim) or one (dim,) state, never reshaped (issue 9, item 5) ----------------


@pytest.mark.parametrize("shape", [(2, 6), (3, 2), (2, 3, 1), (2, 2), (6,), (), (1, 1, 3)])
@pytest.mark.parametrize("method", ["is_valid", "in_bounds", "to_full"])
def test_wrong_state_shapes_are_errors_naming_both_shapes(
    method: str, shape: tuple[int, ...]
) -> None:
    """Before: (2, 6) gave 4 answers, (3, 2) gave 2, (2, 3, 1) passed, (2, 2) a raw ValueError."""
    p = DeploymentProblem.paper()
    with pytest.raises(InvalidInputError) as info:
        getattr(p, method)(np.zeros(shape))
    assert str(info.value) == f"Q must be an (n, 3) array or one (3,) state, got shape {shape}"


def test_one_state_is_one_row() -> None:
    p = DeploymentProblem.paper()
    assert p.states_free(GOAL).shape == (1,) and p.states_free(GOAL)[0]
    assert p.in_bounds(GOAL).shape == (1,)
    np.testing.assert_array_equal(p.to_full(GOAL), p.to_full(GOAL[None, :]))
    assert p.states_free(np.zeros((0, 3))).shape == (0,)
    assert p.to_full(np.zeros((0, 3))).shape == (0, 6)


def test_wrong_segment_shapes_are_errors() -> None:
    p = DeploymentProblem.paper()
    A = np.zeros((2, 3))
    with pytest.raises(InvalidInputError, match=r"A must be an \(n, 3\) array, got shape \(2, 6\)"):
        p.segments_free(np.zeros((2, 6)), A)
    with pytest.raises(InvalidInputError, match=r"B must be an \(n, 3\) array, got shape \(3,\)"):
        p.segments_free(A[:1], GOAL)  # one segment is motion_valid's
    with pytest.raises(
        InvalidInputError, match=r"equal shapes \(m, 3\), got \(2, 3\) and \(1, 3\)"
    ):
        p.segments_free(A, A[:1])
    with pytest.raises(InvalidInputError, match=r"a must be one \(3,\) state, got shape \(1, 3\)"):
        p.segment_free(A[:1], GOAL)
    with pytest.raises(InvalidInputError, match=r"b must be one \(3,\) state, got shape \(6,\)"):
        p.segment_free(GOAL, np.zeros(6))
    assert p.segments_free(np.zeros((0, 3)), np.zeros((0, 3))).shape == (0,)


def test_segments_valid_checks_its_arrays_and_the_answer() -> None:
    free = lambda Q: np.ones(len(Q), dtype=bool)  # noqa: E731
    A = np.zeros((2, 2))
    with pytest.raises(InvalidInputError, match=r"A must be an \(n, d\) array, got shape \(2,\)"):
        segments_at_resolution(free, np.zeros(2), np.zeros(2), 0.1)
    with pytest.raises(InvalidInputError, match=r"B must be an \(n, 2\) array, got shape \(2, 3\)"):
        segments_at_resolution(free, A, np.zeros((2, 3)), 0.1)
    with pytest.raises(InvalidInputError, match="resolution"):
        segments_at_resolution(free, A, A, 0.0)
    with pytest.raises(InvalidInputError, match=r"is_valid must return one bool per state"):
        segments_at_resolution(lambda Q: np.ones((len(Q), 1), bool), A, A + 1.0, 0.1)


def test_a_validity_function_must_answer_once_per_state() -> None:
    """Before: an (n, 1) answer was taken for n answers, or raised numpy's ValueError."""
    columns = lambda Q: np.ones((len(Q), 1), bool)  # noqa: E731
    with pytest.raises(
        InvalidInputError, match=r"one bool per state, shape \(1,\), got shape \(1, 1\)"
    ):
        DeploymentProblem(PAPER_START, GOAL, validity=columns)  # checking the start

    def late(Q: np.ndarray) -> np.ndarray:
        return np.ones(len(Q) if len(Q) == 1 else (len(Q), 1), dtype=bool)

    p = DeploymentProblem(PAPER_START, GOAL, validity=late)
    with pytest.raises(InvalidInputError, match=r"shape \(2,\), got shape \(2, 1\)"):
        p.states_free(np.vstack([GOAL, GOAL]))


@pytest.mark.parametrize(
    ("start", "message"),
    [
        ([0.0, 0.2, 3.0], "start violates 0 <= q2+q3 <= pi (eq. 28): q2+q3 = 3.2"),
        ([0.0, -0.5, 0.6], "start violates 0 <= q2 <= pi: q2 = -0.5"),
        ([4.0, 0.5, 0.0], "start violates -pi <= q1 <= pi: q1 = 4"),
        ([0.0, 1.0, -1.5], "start violates 0 <= q2+q3 <= pi (eq. 28): q2+q3 = -0.5"),
    ],
)
def test_invalid_start_names_the_constraint(start: list[float], message: str) -> None:
    with pytest.raises(InvalidStateError) as info:
        DeploymentProblem(start, GOAL)
    assert str(info.value) == message
    assert info.value.name == "start"


def test_invalid_goal_and_bad_input() -> None:
    with pytest.raises(InvalidStateError, match="goal violates"):
        DeploymentProblem(PAPER_START, [0.0, 2.0, 2.0])
    with pytest.raises(InvalidInputError, match="finite"):
        DeploymentProblem([np.nan, 0.0, 0.0], GOAL)
    with pytest.raises(InvalidInputError, match="length 3"):
        DeploymentProblem([0.0, 0.0], GOAL)
    with pytest.raises(InvalidInputError, match="validity"):
        DeploymentProblem.paper(validity="magic")
    with pytest.raises(InvalidInputError, match="wrist='locked'"):
        DeploymentProblem.paper(wrist="free")
    with pytest.raises(InvalidInputError, match="resolution"):
        DeploymentProblem.paper(resolution=0.0)
    with pytest.raises(InvalidInputError, match="tolerance"):
        DeploymentProblem.paper(tolerance=-1.0)


def test_custom_validity_callable() -> None:
    def no_q1_positive(Q: np.ndarray) -> np.ndarray:
        return Q[:, 0] <= 0.5

    p = DeploymentProblem([0.0, 0.5, 0.5], [0.3, 1.0, 0.0], validity=no_q1_positive)
    assert p.validity == "custom"
    np.testing.assert_array_equal(p.states_free([[0.0, 1.0, 1.0], [1.0, 1.0, 1.0]]), [1, 0])
    with pytest.raises(InvalidStateError, match="validity function"):
        DeploymentProblem([1.0, 0.5, 0.5], [0.3, 1.0, 0.0], validity=no_q1_positive)


# --- collision validity (coal through Pinocchio, detumbler.model.collision) ---------------


@pytest.fixture(scope="module")
def collision_problem() -> DeploymentProblem:
    return DeploymentProblem.paper(validity="collision")


def grid() -> np.ndarray:
    q1 = np.linspace(-PI, PI, 5)
    q2 = np.linspace(0.0, PI, 9)
    q3 = np.linspace(-PI, PI, 17)
    return np.array(np.meshgrid(q1, q2, q3, indexing="ij")).reshape(3, -1).T


def test_analytic_set_is_collision_free(collision_problem: DeploymentProblem) -> None:
    """The paper's set (27)-(29) is a conservative simplification of the geometry.

    Measured on this 5 x 9 x 17 grid: 75 % agreement; every analytically valid
    point is collision-free, and the disagreements are all collision-free
    points the analytic set rejects (the arm folded below the deck plane,
    q2 + q3 < 0, or past vertical, q2 + q3 > pi, yet clear of the platform and
    panels). So we assert what is physically necessary: analytic-valid implies
    collision-free, and agreement stays near the measured fraction.
    """
    Q = grid()
    va = DeploymentProblem.paper().states_free(Q)
    vc = collision_problem.states_free(Q)
    assert not np.any(va & ~vc)
    assert (va == vc).mean() > 0.65
    s = Q[vc & ~va, 1] + Q[vc & ~va, 2]
    assert np.all((s < 0) | (s > PI))


def test_known_platform_and_panel_hits_are_invalid_under_both(
    collision_problem: DeploymentProblem,
) -> None:
    hits = np.array(
        [
            [0.0, PI / 4, -5 * PI / 6],  # forearm folded down into the platform
            [PI / 4, 2.88, PI],  # folded back over the deck
            [0.0, PI, 1.05],  # reaches down onto the left panel
        ]
    )
    assert not collision_problem.states_free(hits).any()
    assert not DeploymentProblem.paper().states_free(hits).any()
    assert collision_problem.states_free(np.vstack([PAPER_START, GOAL])).all()


def test_free_wrist_and_obstacles() -> None:
    from detumbler.model.collision import Sphere

    p = DeploymentProblem.paper(validity="collision", wrist="free")
    assert p.dim == 6 and p.start.shape == (6,)
    np.testing.assert_array_equal(p.lower, [-PI] * 6)
    # a sphere on the goal pose's brush (tip at (0.75, 0, 2.95) m) makes the goal invalid
    mast = Sphere(radius=0.2, position=(0.4, 0.0, 2.95))
    with pytest.raises(InvalidStateError, match="goal violates collision-free"):
        DeploymentProblem.paper(validity="collision", obstacles=[mast])
    with pytest.raises(InvalidInputError, match="obstacles need"):
        DeploymentProblem.paper(obstacles=[mast])


@pytest.mark.parametrize(
    "kwargs",
    [
        {},
        {"validity": "collision"},
        {"validity": "collision", "wrist": "free"},
        {"validity": "collision", "wrist": "free", "collision_backend": "coal"},
        {"validity": lambda Q: Q[:, 2] > -1.0},
    ],
)
def test_scalar_twin_agrees_with_the_batch(kwargs: dict[str, object]) -> None:
    p = DeploymentProblem.paper(**kwargs)  # type: ignore[arg-type]
    rng = np.random.default_rng(12)
    Q = rng.uniform(p.lower - 0.2, p.upper + 0.2, (600, p.dim))
    Q[:5, 0] = np.nan
    Q[5:10, 1] = p.lower[1] - 0.5 * p.tolerance  # inside the bound's slack
    want = p.states_free(Q)
    assert 0 < want.sum() < len(want)
    np.testing.assert_array_equal([p.state_free(list(q)) for q in Q], want)


def test_long_segments_are_checked_coarse_to_fine() -> None:
    """Same verdicts as checking every state; blocked segments cost fewer states."""
    rng = np.random.default_rng(3)
    walls = rng.uniform(0.0, 1.0, (40, 2))
    checked = []

    def free(Q: np.ndarray) -> np.ndarray:
        checked.append(Q.shape[0])
        hit = np.any(np.linalg.norm(Q[:, None, :] - walls[None, :, :], axis=2) < 0.03, axis=1)
        return ~hit

    A, B = rng.uniform(0.0, 1.0, (300, 2)), rng.uniform(0.0, 1.0, (300, 2))
    steps = np.maximum(np.ceil(np.linalg.norm(B - A, axis=1) / 0.005), 1).astype(int)
    every = np.array(
        [
            free(a + np.linspace(0.0, 1.0, n + 1)[:, None] * (b - a)).all()
            for a, b, n in zip(A, B, steps, strict=True)
        ]
    )
    assert 0 < every.sum() < every.size  # some blocked, some free
    checked.clear()
    np.testing.assert_array_equal(segments_at_resolution(free, A, B, 0.005), every)
    assert len(checked) == 2 and sum(checked) < (steps + 1).sum()


@pytest.mark.parametrize(
    "kwargs",
    [
        {},
        {"validity": "collision"},
        {"validity": "collision", "wrist": "free"},
        {"validity": "collision", "collision_backend": "coal"},
    ],
)
def test_motions_at_step_counts_check_every_state(kwargs: dict[str, object]) -> None:
    """motions_valid_at (early exit for collision validity) against each state's is_valid."""
    p = DeploymentProblem.paper(**kwargs)  # type: ignore[arg-type]
    rng = np.random.default_rng(13)
    m = 80
    A = rng.uniform(p.lower, p.upper, (m, p.dim))
    B = np.clip(A + rng.normal(0.0, 0.5, (m, p.dim)), p.lower - 0.3, p.upper + 0.3)
    counts = rng.integers(1, 20, m)
    for start, exact in ((True, False), (False, True)):
        got = p.segments_free_at(A, B, counts, include_start=start, exact_end=exact)
        want = []
        for a, b, n in zip(A, B, counts, strict=True):
            j = np.arange(0 if start else 1, n + 1)
            S = a + (j / n)[:, None] * (b - a)
            if exact:
                S[-1] = b
            want.append(bool(p.states_free(S).all()))
        assert 0.1 < np.mean(want) < 0.9
        np.testing.assert_array_equal(got, want)
    steps = np.maximum(np.ceil(np.linalg.norm(B - A, axis=1) / p.resolution), 1).astype(int)
    np.testing.assert_array_equal(p.segments_free(A, B), p.segments_free_at(A, B, steps))
    np.testing.assert_array_equal(
        p.segments_free(A, B), segments_at_resolution(p.states_free, A, B, p.resolution)
    )


def test_motions_at_step_counts_check_the_counts() -> None:
    p = DeploymentProblem.paper()
    A = np.zeros((2, 3)) + [0.0, 1.0, 0.0]
    for bad in ([1, 0], [1], [1.0, 2.0]):
        with pytest.raises(InvalidInputError, match="counts"):
            p.segments_free_at(A, A, np.array(bad))


def test_old_names_still_answer_and_plan_alike() -> None:
    from detumbler.planning.bifmt import BiFMTStar

    p = DeploymentProblem.paper()
    rng = np.random.default_rng(2)
    Q = rng.uniform(p.lower, p.upper, (200, 3))
    A, B = Q[:100], Q[100:]
    np.testing.assert_array_equal(p.is_valid(Q), p.states_free(Q))
    np.testing.assert_array_equal(p.motions_valid(A, B), p.segments_free(A, B))
    np.testing.assert_array_equal(
        p.motions_valid_at(A, B, np.full(100, 7), False, True),
        p.segments_free_at(A, B, np.full(100, 7), False, True),
    )
    assert [p.is_valid_state(list(q)) for q in Q] == [p.state_free(list(q)) for q in Q]
    assert p.motion_valid(A[0], B[0]) == p.segment_free(A[0], B[0])
    assert segments_valid is segments_at_resolution

    class OldNames:  # a user's problem written for the protocol before the rename
        start, goal, lower, upper = p.start, p.goal, p.lower, p.upper

        def is_valid(self, Q: np.ndarray) -> np.ndarray:
            return p.states_free(Q)

        def motions_valid(self, A: np.ndarray, B: np.ndarray) -> np.ndarray:
            return p.segments_free(A, B)

    old = BiFMTStar(samples=300, seed=3).plan(OldNames())  # type: ignore[arg-type]
    new = BiFMTStar(samples=300, seed=3).plan(p)
    assert old.solved and new.solved
    np.testing.assert_array_equal(old.path, new.path)


def test_with_query_keeps_the_space_and_checks_the_query() -> None:
    p = DeploymentProblem.paper()
    q = p.with_query([0.0, 1.0, 0.5], [0.5, 0.5, 0.5])
    assert q.validity_checker is p.validity_checker and q.resolution == p.resolution
    np.testing.assert_array_equal(q.start, [0.0, 1.0, 0.5])
    np.testing.assert_array_equal(p.start, DeploymentProblem.paper().start)
    with pytest.raises(InvalidStateError, match="goal violates 0 <= q2\\+q3 <= pi"):
        p.with_query([0.0, 1.0, 0.5], [0.0, 0.5, 3.0])
