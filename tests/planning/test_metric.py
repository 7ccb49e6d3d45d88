"""Tests of detumbler.planning.metric: distances, neighbours, geodesics, sampling."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from detumbler.errors import InvalidInputError
from detumbler.planning import sampling
from detumbler.planning.bifmt import BiFMTStar
from detumbler.planning.metric import MetricLength, MetricPart, SpaceMetric
from detumbler.planning.problem import DeploymentProblem
from detumbler.planning.sampling import HaltonSampler, sample_free

SE3 = SpaceMetric(
    (MetricPart("real", 1.0, (-1.0,) * 3, (1.0,) * 3), MetricPart("so3", 1.0)),
)
ARM = SpaceMetric(
    (
        MetricPart("real", 1.0, (-1.0, -2.0), (1.0, 2.0)),
        MetricPart("so2", 0.5),
        MetricPart("so2", 2.0),
        MetricPart("so3", 0.7),
    )
)


def _quat_z(angle: float) -> np.ndarray:
    return np.array([0.0, 0.0, math.sin(angle / 2), math.cos(angle / 2)])


def test_so2_distance_wraps_through_pi() -> None:
    m = SpaceMetric((MetricPart("so2"),))
    d = m.distances(np.array([[3.0], [0.5]]), np.array([[-3.0], [-0.5]]))
    np.testing.assert_allclose(d, [2 * math.pi - 6.0, 1.0], rtol=1e-12)


def test_so3_distance_is_half_the_rotation_angle_and_sign_blind() -> None:
    m = SpaceMetric((MetricPart("so3"),))
    a = np.array([_quat_z(0.0), _quat_z(0.0), _quat_z(0.3)])
    b = np.array([_quat_z(1.2), -_quat_z(1.2), _quat_z(0.3)])
    np.testing.assert_allclose(m.distances(a, b), [0.6, 0.6, 0.0], atol=1e-12)


def test_compound_distance_is_the_weighted_sum() -> None:
    rng = np.random.default_rng(0)
    X = ARM.from_unit(rng.random((50, ARM.dimension)))
    Y = ARM.from_unit(rng.random((50, ARM.dimension)))
    real = np.linalg.norm(X[:, :2] - Y[:, :2], axis=1)
    a1 = np.abs(X[:, 2] - Y[:, 2])
    a2 = np.abs(X[:, 3] - Y[:, 3])
    so2 = 0.5 * np.minimum(a1, 2 * math.pi - a1) + 2.0 * np.minimum(a2, 2 * math.pi - a2)
    so3 = 0.7 * np.arccos(np.clip(np.abs(np.sum(X[:, 4:] * Y[:, 4:], axis=1)), 0, 1))
    np.testing.assert_allclose(ARM.distances(X, Y), real + so2 + so3, rtol=1e-12)
    np.testing.assert_allclose(np.diag(ARM.to_rows(X, Y)), ARM.distances(X, Y), rtol=1e-12)


def test_dimension_measure_and_box() -> None:
    assert (SE3.columns, SE3.dimension) == (7, 6)
    assert SE3.measure == pytest.approx(8.0 * math.pi**2)
    assert (ARM.columns, ARM.dimension) == (8, 7)
    assert ARM.measure == pytest.approx(
        2.0 * 4.0 * 0.5 * 2.0 * (2 * math.pi) ** 2 * 0.7 * math.pi**2
    )
    np.testing.assert_array_equal(ARM.lower[:4], [-1.0, -2.0, -math.pi, -math.pi])


def test_knn_is_exact_under_the_metric() -> None:
    rng = np.random.default_rng(1)
    X = ARM.from_unit(rng.random((300, ARM.dimension)))
    k = 17
    indices, dist = ARM.knn(X, k)
    for p in (0, 123, 299):
        d = ARM.distances(X, np.broadcast_to(X[p], X.shape))
        d[p] = np.inf
        assert set(indices[p * k : (p + 1) * k]) == set(np.argsort(d)[:k])
        np.testing.assert_allclose(np.sort(dist[p * k : (p + 1) * k]), np.sort(d)[:k])


def test_ball_holds_exactly_the_rows_within_r() -> None:
    rng = np.random.default_rng(2)
    X = SE3.from_unit(rng.random((200, 6)))
    indptr, indices = SE3.ball(X, 1.0)
    for p in (0, 77, 199):
        d = SE3.distances(X, np.broadcast_to(X[p], X.shape))
        d[p] = np.inf
        np.testing.assert_array_equal(indices[indptr[p] : indptr[p + 1]], np.flatnonzero(d <= 1.0))


def test_interpolation_ends_and_splits_the_distance() -> None:
    rng = np.random.default_rng(3)
    A = ARM.from_unit(rng.random((40, ARM.dimension)))
    B = ARM.from_unit(rng.random((40, ARM.dimension)))
    t = rng.random(40)
    M = ARM.interpolate(A, B, t)
    assert np.all(ARM.inside(M))
    np.testing.assert_allclose(ARM.distances(A, ARM.interpolate(A, B, 0.0)), 0.0, atol=1e-7)
    np.testing.assert_allclose(ARM.distances(B, ARM.interpolate(A, B, 1.0)), 0.0, atol=1e-7)
    # along a geodesic of each part: d(A, M) + d(M, B) = d(A, B), d(A, M) = t d(A, B)
    np.testing.assert_allclose(ARM.distances(A, M) + ARM.distances(M, B), ARM.distances(A, B))
    np.testing.assert_allclose(ARM.distances(A, M), t * ARM.distances(A, B), atol=1e-9)


def test_so2_interpolation_goes_through_pi() -> None:
    m = SpaceMetric((MetricPart("so2"),))
    mid = m.interpolate(np.array([[3.0]]), np.array([[-3.0]]), np.array([0.5]))
    assert abs(abs(mid[0, 0]) - math.pi) < 1e-12


def test_samples_are_states_and_quaternions_uniform() -> None:
    rng = np.random.default_rng(4)
    X = SE3.from_unit(rng.random((20000, 6)))
    assert np.all(SE3.inside(X))
    # a uniform rotation's angle theta = 2 acos|w| has mean pi/2 + 2/pi
    theta = 2.0 * np.arccos(np.abs(X[:, 6]))
    assert theta.mean() == pytest.approx(math.pi / 2 + 2 / math.pi, abs=0.02)


def test_invalid_parts_are_refused() -> None:
    with pytest.raises(InvalidInputError, match="kind"):
        MetricPart("dubins")
    with pytest.raises(InvalidInputError, match="weight"):
        MetricPart("so2", 0.0)
    with pytest.raises(InvalidInputError, match="upper"):
        MetricPart("real", 1.0, (1.0,), (0.0,))
    with pytest.raises(InvalidInputError, match="no bounds"):
        MetricPart("so3", 1.0, (0.0,), (1.0,))
    with pytest.raises(InvalidInputError, match="unit-cube"):
        SE3.from_unit(np.zeros((3, 7)))


class _WithMetric:
    """The paper's problem carrying a Euclidean metric: the core's metric path."""

    def __init__(self, problem: DeploymentProblem) -> None:
        self.problem = problem
        self.start, self.goal = problem.start, problem.goal
        self.lower, self.upper = problem.lower, problem.upper
        self.metric = SpaceMetric.euclidean(problem.lower, problem.upper)

    def states_free(self, Q: np.ndarray) -> np.ndarray:
        return self.problem.states_free(Q)

    def segments_free(self, A: np.ndarray, B: np.ndarray) -> np.ndarray:
        return self.problem.segments_free(A, B)


@pytest.mark.parametrize("k_nearest", [True, False])
def test_metric_path_matches_the_euclidean_grid_path(k_nearest: bool, monkeypatch: Any) -> None:
    """Cross-check: brute-force metric neighbours give the grid's plan on a Euclidean space.

    The metric path samples uniformly; here it draws the grid path's Halton
    points instead (of the unit cube, which ``from_unit`` maps to the box by
    the same formula), so that both plan on the same samples.
    """
    monkeypatch.setattr(
        sampling, "UniformSampler", lambda d, seed: HaltonSampler(np.zeros(d), np.ones(d), seed)
    )
    problem = DeploymentProblem.paper()
    grid = BiFMTStar(samples=600, seed=5, k_nearest=k_nearest).plan(problem)
    wrapped = _WithMetric(problem)
    metric = BiFMTStar(
        samples=600, seed=5, k_nearest=k_nearest, objective=MetricLength(wrapped.metric)
    ).plan(wrapped)
    assert grid.solved and metric.solved
    assert metric.cost == pytest.approx(grid.cost, rel=1e-12)
    np.testing.assert_allclose(metric.path, grid.path)


def test_sample_free_draws_uniform_states_of_a_metric_space() -> None:
    class Space:
        metric = SE3
        lower, upper = SE3.lower, SE3.upper

        @staticmethod
        def states_free(Q: np.ndarray) -> np.ndarray:
            return Q[:, 0] > 0.0  # half the box

    S, drawn = sample_free(Space(), 500, seed=3)
    assert S.shape == (500, 7) and np.all(SE3.inside(S)) and np.all(S[:, 0] > 0.0)
    assert 800 < drawn < 1300  # about twice as many drawn as kept
    again, _ = sample_free(Space(), 500, seed=3)
    np.testing.assert_array_equal(S, again)  # the seed fixes the samples


@pytest.mark.parametrize(
    "parts",
    [
        (MetricPart("so2"),),
        (MetricPart("so3", 0.8),),
        (MetricPart("real", 1.0, (-1.0, -1.0), (1.0, 1.0)), MetricPart("so2", 0.5)),  # SE2
    ],
)
def test_embedded_knn_is_exact(parts: tuple[MetricPart, ...]) -> None:
    """The k-d tree search on the lower-bounding embedding against brute force."""
    m = SpaceMetric(parts)
    X = m.from_unit(np.random.default_rng(5).random((2500, m.dimension)))
    E = m.embed(X[:200])
    lower = np.linalg.norm(E[:100] - E[100:], axis=1)
    assert np.all(lower <= m.distances(X[:100], X[100:200]) + 1e-12)  # a lower bound
    k = 40
    indices, dist = m.knn(X, k)
    for p in (0, 999, 2499):
        d = m.distances(X, np.broadcast_to(X[p], X.shape))
        d[p] = np.inf
        assert set(indices[p * k : (p + 1) * k]) == set(np.argsort(d)[:k])
        np.testing.assert_allclose(np.sort(dist[p * k : (p + 1) * k]), np.sort(d)[:k])
