"""Several goal states: every one a root of the goal tree (Bi-FMT*) or a target
(FMT*); the path ends at the best one.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra
from scipy.spatial import cKDTree

from detumbler.errors import InvalidInputError
from detumbler.model.segments import segments_at_resolution
from detumbler.planning.bifmt import BiFMTStar, FMTStar
from detumbler.protocol import PlanResult, PlanStatus

FINE = 0.005  # [rad] motion check step
NEAR = (0.5, 0.5)  # nearest the start, behind the wall: ~0.87 to reach
BEST = (0.1, 0.0)  # farther in a straight line, but free: ~0.50
FAR = (0.9, 0.9)  # ~1.02
IN_WALL = (0.32, 0.5)  # invalid


class WallProblem:
    """[0, 1]^2 with a wall x in (0.3, 0.35), y < 0.85, between the start and ``NEAR``."""

    def __init__(self, goals: list[tuple[float, float]] | None, goal: tuple[float, float] = NEAR):
        self.start = np.array([0.1, 0.5])
        self.goal = np.array(goal, dtype=float)
        if goals is not None:
            self.goals = np.array(goals, dtype=float)
        self.lower, self.upper = np.zeros(2), np.ones(2)

    def states_free(self, Q: np.ndarray) -> np.ndarray:
        Q = np.atleast_2d(np.asarray(Q, dtype=float))
        inside = np.all((Q >= self.lower) & (Q <= self.upper), axis=1)
        wall = (Q[:, 0] > 0.3) & (Q[:, 0] < 0.35) & (Q[:, 1] < 0.85)
        return inside & ~wall

    def segments_free(self, A: np.ndarray, B: np.ndarray) -> np.ndarray:
        return segments_at_resolution(self.states_free, A, B, FINE)


def graph_optimum(problem: WallProblem, result: PlanResult) -> np.ndarray:
    """Shortest valid-path length from the start to each goal node, by Dijkstra.

    The graph: the result's nodes, each joined to its ``k`` nearest (both
    directions, a superset of the edges FMT* may use), edges kept when valid.
    """
    assert result.trees is not None and result.trees.neighbours is not None
    X, k, n = result.trees.samples, result.trees.neighbours, result.trees.samples.shape[0]
    _, idx = cKDTree(X).query(X, k + 1)
    src, dst = np.repeat(np.arange(n), k), idx[:, 1:].ravel()
    ok = problem.segments_free(X[src], X[dst])
    w = np.linalg.norm(X[src] - X[dst], axis=1)
    graph = csr_matrix((w[ok], (src[ok], dst[ok])), shape=(n, n))
    dist: np.ndarray = dijkstra(graph.maximum(graph.T), indices=0)
    return dist[1 : result.trees.goal_count + 1]


@pytest.mark.parametrize("cls", [BiFMTStar, FMTStar])
@pytest.mark.parametrize("ordering", ["cost-to-go", "cost"])
def test_path_ends_at_the_cheapest_goal_not_the_nearest(cls: type[BiFMTStar], ordering: str):
    goals = [NEAR, FAR, BEST]
    problem = WallProblem(goals)  # problem.goal (the protocol's one goal) is NEAR
    result = cls(samples=1000, seed=1, ordering=ordering).plan(problem)
    assert result.status is PlanStatus.EXACT_SOLUTION
    np.testing.assert_array_equal(result.path[0], problem.start)
    np.testing.assert_array_equal(result.path[-1], BEST)
    assert segments_at_resolution(
        problem.states_free, result.path[:-1], result.path[1:], FINE
    ).all()
    trees = result.trees
    assert trees is not None and trees.parents is not None and trees.goal_count == 3
    np.testing.assert_array_equal(trees.samples[1:4], goals)
    if cls is BiFMTStar:  # every goal node is a root of the goal tree
        assert (trees.parents[1, 1:4] == -1).all()
    else:
        assert trees.meeting == 3
    # cross-check 1: the same planner to each goal alone, on the same samples
    # and neighbour count: the multi-goal cost is no more than the best of them
    singles = [cls(samples=1000, seed=1, ordering=ordering).plan(WallProblem([g])) for g in goals]
    assert all(s.trees is not None and s.trees.neighbours == trees.neighbours for s in singles)
    assert result.cost <= min(s.cost for s in singles) + 1e-9
    assert singles[0].cost > 1.5 * singles[2].cost  # the nearest goal really is dearer
    # cross-check 2: Dijkstra on the k-nearest graph of the same nodes
    optimum = graph_optimum(problem, result)
    assert int(np.argmin(optimum)) == 2
    assert optimum.min() - 1e-9 <= result.cost <= 1.02 * optimum.min()


@pytest.mark.parametrize("cls", [BiFMTStar, FMTStar])
def test_first_meeting_stop_with_several_goals(cls: type[BiFMTStar]) -> None:
    problem = WallProblem([NEAR, BEST])
    result = cls(samples=500, seed=2, termination="first-meeting").plan(problem)
    assert result.solved
    assert any(np.array_equal(result.path[-1], g) for g in (NEAR, BEST))
    assert segments_at_resolution(
        problem.states_free, result.path[:-1], result.path[1:], FINE
    ).all()


@pytest.mark.parametrize("cls", [BiFMTStar, FMTStar])
def test_invalid_goal_states_are_dropped(cls: type[BiFMTStar]) -> None:
    result = cls(samples=300, seed=3).plan(WallProblem([IN_WALL, NEAR, (1.5, 0.5), BEST]))
    assert result.solved
    np.testing.assert_array_equal(result.path[-1], BEST)
    assert result.trees is not None and result.trees.goal_count == 2
    assert result.stats.state_checks >= 5  # start and all four goal states checked
    none_valid = cls(samples=300, seed=3).plan(WallProblem([IN_WALL, (1.5, 0.5)]))
    assert none_valid.status is PlanStatus.INVALID_GOAL
    assert none_valid.stats.state_checks == 3 and none_valid.path.shape == (0, 2)


def test_one_goal_state_in_goals_is_the_single_goal_plan() -> None:
    for cls in (BiFMTStar, FMTStar):
        with_goals = cls(samples=400, seed=4).plan(WallProblem([BEST]))
        plain = cls(samples=400, seed=4).plan(WallProblem(None, goal=BEST))
        np.testing.assert_array_equal(with_goals.path, plain.path)
        assert with_goals.cost == plain.cost
        assert with_goals.stats == plain.stats.__class__(
            **{**plain.stats.__dict__, "seconds": with_goals.stats.seconds}
        )


@pytest.mark.parametrize("goals", [np.zeros((0, 2)), np.zeros((2, 3)), np.zeros(2), [["a", "b"]]])
def test_malformed_goals_are_refused(goals: object) -> None:
    problem = WallProblem(None)
    problem.goals = goals  # type: ignore[attr-defined]
    with pytest.raises(InvalidInputError, match="goals"):
        BiFMTStar(samples=50).plan(problem)


def test_a_goal_of_the_wrong_shape_is_refused() -> None:
    problem = WallProblem(None)
    problem.goal = np.zeros(3)
    with pytest.raises(InvalidInputError, match=r"problem\.goal"):
        BiFMTStar(samples=50).plan(problem)
