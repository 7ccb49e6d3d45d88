"""Bi-FMT* and FMT*: optimality on the paper query, validity, statuses, settings."""

from __future__ import annotations

import math
from dataclasses import FrozenInstanceError, replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from detumbler.errors import InvalidInputError
from detumbler.model.segments import segments_at_resolution
from detumbler.planning.bifmt import BiFMTOptions, BiFMTStar, FMTStar, nearest_count, radius
from detumbler.planning.objectives import JacobianTrace
from detumbler.planning.problem import DeploymentProblem
from detumbler.protocol import PlanningProblem, PlanStatus

OPTIMUM = math.pi * math.sqrt(21) / 4  # the straight segment; the valid set is convex
FINE = 0.005  # [rad] step for judging paths, 10x finer than the planner's checks


class BoxProblem:
    """A protocol problem on [0, 1]^d with optional spherical obstacles."""

    def __init__(
        self,
        start: np.ndarray,
        goal: np.ndarray,
        spheres: tuple[tuple[np.ndarray, float], ...] = (),
        wall: tuple[float, float] | None = None,
    ) -> None:
        self.start, self.goal = np.asarray(start, float), np.asarray(goal, float)
        d = self.start.shape[0]
        self.lower, self.upper = np.zeros(d), np.ones(d)
        self.spheres, self.wall = spheres, wall

    def states_free(self, Q: np.ndarray) -> np.ndarray:
        Q = np.asarray(Q, float)
        ok = np.all((Q >= self.lower) & (Q <= self.upper), axis=1)
        for c, r in self.spheres:
            ok &= np.linalg.norm(Q - c, axis=1) > r
        if self.wall is not None:
            ok &= ~((Q[:, 0] > self.wall[0]) & (Q[:, 0] < self.wall[1]))
        return ok

    def segments_free(self, A: np.ndarray, B: np.ndarray) -> np.ndarray:
        return segments_at_resolution(self.states_free, A, B, 0.01)


def edges_valid(problem: PlanningProblem, path: np.ndarray) -> bool:
    return bool(segments_at_resolution(problem.states_free, path[:-1], path[1:], FINE).all())


@pytest.fixture(scope="module")
def paper() -> DeploymentProblem:
    return DeploymentProblem.paper()


@pytest.mark.parametrize("heuristic", [True, False])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_paper_query_near_the_straight_line(
    paper: DeploymentProblem, seed: int, heuristic: bool
) -> None:
    """At N = 1000 the cost is within 4 % of pi sqrt(21)/4, never below it, and
    no worse than FMT* on the same samples (measured over seeds 0-7: 1.1-3.6 %,
    median 2.3 %, without the heuristic; 1.0-3.5 %, median 2.2 %, with it).

    With the bidirectional-Dijkstra termination rule the two trees pick the same
    best path as the single tree here (measured: equal costs on seeds 0-7), so
    the margin over FMT* is only round-off.
    """
    bi = BiFMTStar(samples=1000, seed=seed, heuristic=heuristic).plan(paper)
    fmt = FMTStar(samples=1000, seed=seed, heuristic=heuristic).plan(paper)
    assert bi.status is PlanStatus.EXACT_SOLUTION and fmt.solved
    assert OPTIMUM - 1e-9 <= bi.cost <= 1.04 * OPTIMUM
    assert bi.cost <= fmt.cost + 1e-9
    if not heuristic:
        # in Dijkstra order the bidirectional search expands fewer nodes for the
        # same answer; in A* order it does not (13 vs 13 on seed 0)
        assert bi.stats.iterations < fmt.stats.iterations
    np.testing.assert_array_equal(bi.path[0], paper.start)
    np.testing.assert_array_equal(bi.path[-1], paper.goal)
    assert edges_valid(paper, bi.path)
    assert bi.cost == pytest.approx(float(np.sum(np.linalg.norm(np.diff(bi.path, axis=0), axis=1))))


@pytest.mark.parametrize("heuristic", [True, False])
def test_same_seed_same_answer(paper: DeploymentProblem, heuristic: bool) -> None:
    a = BiFMTStar(samples=500, seed=7, heuristic=heuristic).plan(paper)
    b = BiFMTStar(samples=500, seed=7, heuristic=heuristic).plan(paper)
    c = BiFMTStar(samples=500, seed=8, heuristic=heuristic).plan(paper)
    np.testing.assert_array_equal(a.path, b.path)
    assert a.cost == b.cost and a.stats.collision_checks == b.stats.collision_checks
    assert a.trees is not None and c.trees is not None
    assert not np.array_equal(a.trees.samples, c.trees.samples)


def test_stats_and_trees(paper: DeploymentProblem) -> None:
    r = BiFMTStar(samples=300, seed=0).plan(paper)
    s = r.stats
    assert s.samples == 300 and s.state_checks > 300 and s.collision_checks > 0
    assert s.iterations > 0 and s.seconds > 0
    assert r.trees is not None and r.trees.parents is not None and r.trees.meeting is not None
    X, parents, meet = r.trees.samples, r.trees.parents, r.trees.meeting
    assert X.shape == (302, 3) and parents.shape == (2, 302)
    assert r.trees.neighbours == nearest_count(302, 3, 0.2) and r.trees.radius is None
    # walking the trees from the meeting node rebuilds the path
    head = [meet]
    while head[-1] != 0:
        head.append(parents[0, head[-1]])
    tail = [meet]
    while tail[-1] != 1:
        tail.append(parents[1, tail[-1]])
    np.testing.assert_array_equal(X[head[::-1] + tail[1:]], r.path)
    assert r.trees.tree_cost == pytest.approx(r.cost)
    assert r.extra == {}  # the graph facts are typed, in ``trees``


def ball_problem() -> BoxProblem:
    start, goal = np.array([0.1, 0.5, 0.5]), np.array([0.9, 0.5, 0.5])
    return BoxProblem(start, goal, spheres=((np.array([0.5, 0.5, 0.5]), 0.2),))


@pytest.mark.parametrize("heuristic", [True, False])
def test_obstacle_blocking_the_straight_segment(heuristic: bool) -> None:
    problem = ball_problem()
    for cls in (BiFMTStar, FMTStar):
        r = cls(samples=1500, seed=0, heuristic=heuristic).plan(problem)
        assert r.solved
        assert edges_valid(problem, r.path)
        # around the ball: longer than the straight 0.8, no longer than the box detour
        assert 0.8 < r.cost < 1.2
        assert r.trees is not None
        assert r.trees.rounds > 1  # speculation met invalid edges and was redone


@pytest.mark.parametrize("cls", [BiFMTStar, FMTStar])
def test_heuristic_expands_fewer_nodes(paper: DeploymentProblem, cls: type[BiFMTStar]) -> None:
    """A*-ordered open sets reach the answer after fewer expansions and edge
    checks, on the paper query and around an obstacle (measured at seed 0:
    BiFMTStar 13 vs 225 and 452 vs 2983 expansions), at no higher cost there.
    """
    for problem, n in ((paper, 1000), (ball_problem(), 1500)):
        on = cls(samples=n, seed=0, heuristic=True).plan(problem)
        off = cls(samples=n, seed=0, heuristic=False).plan(problem)
        assert on.solved and off.solved
        assert edges_valid(problem, on.path)
        assert on.stats.iterations < off.stats.iterations / 3
        assert on.stats.collision_checks < off.stats.collision_checks
        assert on.cost <= off.cost + 1e-9


def test_heuristic_ignored_without_cost_per_length(paper: DeploymentProblem) -> None:
    """An objective with no ``cost_per_length`` bound gets Dijkstra order."""
    obj = JacobianTrace.for_problem(paper)
    on = BiFMTStar(samples=300, seed=0, objective=obj, heuristic=True).plan(paper)
    off = BiFMTStar(samples=300, seed=0, objective=obj, heuristic=False).plan(paper)
    np.testing.assert_array_equal(on.path, off.path)
    assert on.stats.iterations == off.stats.iterations


def test_six_dimensions() -> None:
    start, goal = np.full(6, 0.1), np.full(6, 0.9)
    problem = BoxProblem(start, goal, spheres=((np.full(6, 0.5), 0.25),))
    r = BiFMTStar(samples=2000, seed=1).plan(problem)
    assert r.solved and r.path.shape[1] == 6
    assert edges_valid(problem, r.path)
    assert np.linalg.norm(goal - start) < r.cost < 1.5 * np.linalg.norm(goal - start)


def test_radius_mode_eq_20() -> None:
    problem = BoxProblem(np.array([0.1, 0.1, 0.1]), np.array([0.9, 0.8, 0.7]))
    r = BiFMTStar(samples=1000, seed=0, k_nearest=False).plan(problem)
    assert r.solved and r.trees is not None and r.trees.neighbours is None
    assert r.trees.radius == pytest.approx(radius(1002, 3, 1.0, 0.2))
    assert r.cost < 1.05 * np.linalg.norm(problem.goal - problem.start)


def test_neighbourhood_formulas() -> None:
    # eq. (20) with d = 1, mu = 2, eta = 0: r = 2 * 1 * (2 / 2) * log n / n
    assert radius(100, 1, 2.0, 1e-300) == pytest.approx(2 * math.log(100) / 100)
    # eta = 2 (rm - 1) reproduces OMPL's k: FMT's rm = 1.1 gives 67 at 1000 samples + 1
    assert nearest_count(1001, 3, 0.2) == 67


def test_statuses() -> None:
    start, goal = np.array([0.1, 0.5]), np.array([0.9, 0.5])
    walled = BoxProblem(start, goal, wall=(0.45, 0.55))
    r = BiFMTStar(samples=300).plan(walled)
    assert r.status is PlanStatus.FAILURE and r.path.shape == (0, 2) and r.cost == math.inf
    # a failed run still gives its final trees, without a meeting node
    assert r.trees is not None and r.trees.parents is not None and r.trees.meeting is None
    bad_start = BoxProblem(np.array([1.5, 0.5]), goal)
    invalid = BiFMTStar(samples=50).plan(bad_start)
    assert invalid.status is PlanStatus.INVALID_START and invalid.trees is None
    bad_goal = BoxProblem(start, np.array([0.5, -1.0]))
    assert FMTStar(samples=50).plan(bad_goal).status is PlanStatus.INVALID_GOAL
    free = BoxProblem(start, goal)
    timed = BiFMTStar(samples=300).plan(free, should_stop=lambda: True)
    assert timed.status is PlanStatus.TIMEOUT and not timed.solved
    # stopped trees are not final: samples without parents
    assert timed.trees is not None and timed.trees.parents is None


@pytest.mark.slow
def test_jacobian_trace_objective(paper: DeploymentProblem) -> None:
    obj = JacobianTrace.for_problem(paper)
    r = BiFMTStar(samples=1000, seed=0, objective=obj).plan(paper)
    assert r.solved
    assert r.cost == pytest.approx(obj.path_cost(r.path))
    assert edges_valid(paper, r.path)


def test_settings_are_validated_properties() -> None:
    p = BiFMTStar()
    p.samples = 2000
    p.eta = 0.5
    p.seed = 3
    p.heuristic = False
    assert (p.samples, p.eta, p.seed, p.heuristic) == (2000, 0.5, 3, False)
    assert BiFMTStar().heuristic and FMTStar().heuristic
    for kwargs, match in [
        ({"samples": 1}, "samples"),
        ({"samples": 2.5}, "samples"),
        ({"eta": 0.0}, "eta"),
        ({"eta": -1.0}, "eta"),
        ({"eta": float("nan")}, "eta"),
        ({"seed": -1}, "seed"),
        ({"objective": "lenght"}, "objective"),  # not a registered name
        ({"objective": 3}, "objective"),
        ({"heuristic": 1}, "heuristic"),
        ({"heuristic": "yes"}, "heuristic"),
    ]:
        with pytest.raises(InvalidInputError, match=match):
            BiFMTStar(**kwargs)  # type: ignore[arg-type]
    with pytest.raises(InvalidInputError):
        p.samples = 0


def test_settings_are_one_options_dataclass() -> None:
    p = BiFMTStar(samples=500, seed=4, heuristic=False)
    assert (p.options.samples, p.options.seed, p.options.heuristic) == (500, 4, False)
    p.eta = 0.5  # a setting rebuilds the options
    assert p.options.eta == 0.5 and p.options.samples == 500
    opts = BiFMTOptions(samples=300, balanced=True)
    for cls in (BiFMTStar, FMTStar):
        q = cls(options=opts)
        assert q.options is opts and (q.samples, q.balanced) == (300, True)
    # the constructor's defaults are the options' defaults
    assert repr(BiFMTStar()) == repr(BiFMTStar(options=BiFMTOptions()))
    with pytest.raises(InvalidInputError, match="not both"):
        BiFMTStar(samples=300, options=opts)
    with pytest.raises(InvalidInputError, match="samples"):
        replace(opts, samples=1)
    with pytest.raises(FrozenInstanceError):
        opts.samples = 10  # type: ignore[misc]


@settings(max_examples=15, deadline=None)
@given(
    q=st.lists(st.floats(0.0, 1.0), min_size=6, max_size=6),
    seed=st.integers(0, 1000),
)
def test_random_valid_queries(q: list[float], seed: int) -> None:
    """Random queries in the paper's set: solved, valid, between the straight
    line and 1.25 x it (the set is convex, so the straight line is optimal).
    """
    pi = math.pi

    def point(u: list[float]) -> np.ndarray:
        q2 = pi * u[1]
        return np.array([pi * (2 * u[0] - 1), q2, -q2 + pi * u[2]])

    start, goal = point(q[:3]), point(q[3:])
    problem = DeploymentProblem(start, goal)
    r = BiFMTStar(samples=400, seed=seed).plan(problem)
    assert r.solved
    assert edges_valid(problem, r.path)
    line = float(np.linalg.norm(goal - start))
    assert line - 1e-9 <= r.cost <= 1.25 * line + 0.05


def test_six_dof_collision_problem() -> None:
    """The free-wrist problem with coal collision validity (few samples: ~1 % of
    the 6-D box is collision-free, so sampling draws ~100 states per sample).
    """
    problem = DeploymentProblem.paper(validity="collision", wrist="free")
    r = BiFMTStar(samples=60, seed=0).plan(problem)
    assert r.solved and r.path.shape[1] == 6
    assert bool(segments_at_resolution(problem.states_free, r.path[:-1], r.path[1:], 0.01).all())
