"""The paper's variant and its ingredients: first-meeting stop, ball vs k nearest, exact volume."""

from __future__ import annotations

import math

import numpy as np
import pytest

from detumbler.errors import InvalidInputError
from detumbler.model.segments import segments_at_resolution
from detumbler.planning._search import Wavefront
from detumbler.planning.bifmt import BiFMTStar, FMTStar, nearest_count, radius
from detumbler.planning.objectives import OBJECTIVES, JacobianTrace, PathLength, make_objective
from detumbler.planning.options import VARIANTS, BiFMTOptions
from detumbler.planning.problem import DeploymentProblem
from detumbler.planning.sampling import sample_free
from detumbler.protocol import PlanningProblem

FINE = 0.005  # [rad] step for judging paths, 10x finer than the planner's checks


class BoxProblem:
    """A protocol problem on [0, 1]^d (as in test_bifmt.py)."""

    def __init__(self, start: np.ndarray, goal: np.ndarray) -> None:
        self.start, self.goal = np.asarray(start, float), np.asarray(goal, float)
        d = self.start.shape[0]
        self.lower, self.upper = np.zeros(d), np.ones(d)

    def states_free(self, Q: np.ndarray) -> np.ndarray:
        Q = np.asarray(Q, float)
        return np.all((Q >= self.lower) & (Q <= self.upper), axis=1)

    def segments_free(self, A: np.ndarray, B: np.ndarray) -> np.ndarray:
        return segments_at_resolution(self.states_free, A, B, 0.01)


def edges_valid(problem: PlanningProblem, path: np.ndarray) -> bool:
    return bool(segments_at_resolution(problem.states_free, path[:-1], path[1:], FINE).all())


def _tree_cost(X: np.ndarray, parent: np.ndarray, node: int, root: int) -> float:
    """Length of the tree path from ``node`` to ``root``, walked along ``parent``."""
    total = 0.0
    while node != root:
        up = int(parent[node])
        total += float(np.linalg.norm(X[node] - X[up]))
        node = up
    return total


@pytest.fixture(scope="module")
def free_2d() -> BoxProblem:
    return BoxProblem(np.array([0.1, 0.5]), np.array([0.9, 0.5]))


class TwoGaps(BoxProblem):
    """A wall at 0.45 < x < 0.55 with a gap near the start and one near the goal.

    In the continuum two fronts first touch on a shortest path whatever their
    speeds (they touch when their radii sum to the shortest distance), so the
    first-meeting and optimal stops differ by the graph's granularity only:
    on these samples by 0.1 %, with several meeting nodes to choose from.
    """

    def __init__(self) -> None:
        super().__init__(np.array([0.35, 0.05]), np.array([0.9, 0.95]))

    def states_free(self, Q: np.ndarray) -> np.ndarray:
        Q = np.asarray(Q, float)
        ok = super().states_free(Q)
        in_wall = (Q[:, 0] > 0.45) & (Q[:, 0] < 0.55)
        in_gap = ((Q[:, 1] > 0.0) & (Q[:, 1] < 0.1)) | ((Q[:, 1] > 0.85) & (Q[:, 1] < 0.95))
        return ok & ~(in_wall & ~in_gap)


@pytest.mark.parametrize(
    ("ordering", "samples", "seed"), [("cost", 1000, 0), ("cost-to-go", 2000, 1)]
)
def test_first_meeting_takes_the_cheapest_node_of_the_first_meeting_set(
    ordering: str, samples: int, seed: int
) -> None:
    """The trees stop at their first meeting; the answer is the meeting node of least
    total cost, computed here by walking both trees, and it differs from (costs more
    than) the optimal stop's (:class:`TwoGaps`; measured 1.14094 vs 1.13984 in cost
    order with 2 meeting nodes, 1.13949 vs 1.13848 in cost-to-go order with 14).
    """
    problem = TwoGaps()
    first = BiFMTStar(samples, seed=seed, ordering=ordering, termination="first-meeting")
    best = BiFMTStar(samples, seed=seed, ordering=ordering, termination="optimal")
    rf, ro = first.plan(problem), best.plan(problem)
    assert rf.solved and ro.solved and edges_valid(problem, rf.path)
    assert rf.trees is not None and rf.trees.parents is not None
    X, parents = rf.trees.samples, rf.trees.parents
    in_start = (parents[0] >= 0) | (np.arange(X.shape[0]) == 0)
    in_goal = (parents[1] >= 0) | (np.arange(X.shape[0]) == 1)
    meeting = np.flatnonzero(in_start & in_goal)
    assert meeting.size >= 2  # a choice to make
    totals = {
        int(m): _tree_cost(X, parents[0], int(m), 0) + _tree_cost(X, parents[1], int(m), 1)
        for m in meeting
    }
    cheapest = min(totals, key=totals.__getitem__)
    assert rf.trees.meeting == cheapest
    assert rf.cost == pytest.approx(totals[cheapest], rel=1e-12)
    # the first meeting is not the best meeting: the stops differ
    assert rf.cost > ro.cost + 5e-4


def test_first_meeting_waits_for_both_trees_of_an_iteration(free_2d: BoxProblem) -> None:
    """Table 3 step 11 grows both trees each iteration: alternating, the stop comes
    after an even number of expansions; with ``balanced`` any expansion may end it.
    """
    for n in (200, 300, 400, 500):
        r = BiFMTStar(samples=n, seed=1, termination="first-meeting").plan(free_2d)
        assert r.solved and r.stats.iterations % 2 == 0


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_epsilon_and_starek_stops_keep_their_guarantees(seed: int) -> None:
    """Same samples: epsilon's path costs at most 1 + epsilon times the exact stop's,
    with no more expansions; Starek's rule never beats the exact stop (whose
    path no later meeting point can beat).
    """
    problem = TwoGaps()
    exact = BiFMTStar(samples=1500, seed=seed).plan(problem)
    for eps in (0.02, 0.1, 0.5):
        r = BiFMTStar(samples=1500, seed=seed, epsilon=eps).plan(problem)
        assert r.solved and r.trees.tree_cost <= (1 + eps) * exact.trees.tree_cost
        assert r.stats.iterations <= exact.stats.iterations
    starek = BiFMTStar(samples=1500, seed=seed, termination="starek").plan(problem)
    assert starek.solved and starek.trees.tree_cost >= exact.trees.tree_cost
    assert BiFMTStar(epsilon=0.5).variant == "custom"


def test_single_tree_first_meeting_is_the_optimal_stop(free_2d: BoxProblem) -> None:
    """FMT* fixes the goal's cost when the goal joins the tree: both stops agree."""
    a = FMTStar(samples=400, seed=0, ordering="cost", termination="first-meeting").plan(free_2d)
    b = FMTStar(samples=400, seed=0, ordering="cost", termination="optimal").plan(free_2d)
    np.testing.assert_array_equal(a.path, b.path)
    assert a.stats.iterations <= b.stats.iterations


def _graph_rows(
    planner: BiFMTStar, problem: BoxProblem, n: int
) -> tuple[np.ndarray, list[set[int]], float | None]:
    """The planner's neighbour sets on its own nodes, every row filled."""
    samples, _ = sample_free(problem, n, 0)
    X = np.vstack([problem.start, problem.goal, samples])
    objective = JacobianTrace(
        batch_jacobian=lambda Q: np.ones((Q.shape[0], 6, 6)),
        lift=lambda Q: np.zeros((Q.shape[0], 6)),
    )
    graph = planner._graph(X, problem.lower, problem.upper, 1.0, objective)
    rows = [set(graph.row(p).tolist()) for p in range(X.shape[0])]
    return X, rows, graph.radius


@pytest.mark.parametrize("d", [2, 3])
def test_ball_neighbours_are_the_eq_20_ball(d: int) -> None:
    """Ball rows equal a brute-force search of all pairs within r_n of eq. (20)."""
    problem = BoxProblem(np.full(d, 0.2), np.full(d, 0.8))
    X, rows, r = _graph_rows(BiFMTStar(neighbourhood="ball"), problem, 600)
    n = X.shape[0]
    assert r == pytest.approx(radius(n, d, 1.0, 0.2))
    D = np.linalg.norm(X[:, None, :] - X[None, :, :], axis=2)
    for p in range(n):
        assert rows[p] == set(np.flatnonzero((D[p] <= r) & (np.arange(n) != p)).tolist())
    sizes = {len(row) for row in rows}
    assert len(sizes) > 1  # a ball holds a varying number of nodes


@pytest.mark.parametrize("d", [2, 3])
def test_knn_neighbours_are_the_k_nearest(d: int) -> None:
    """k-nearest rows equal a brute-force argsort, k of :func:`nearest_count` per node."""
    problem = BoxProblem(np.full(d, 0.2), np.full(d, 0.8))
    X, rows, r = _graph_rows(BiFMTStar(neighbourhood="knn"), problem, 600)
    n = X.shape[0]
    k = nearest_count(n, d, 0.2)
    assert r is None
    D = np.linalg.norm(X[:, None, :] - X[None, :, :], axis=2)
    np.fill_diagonal(D, np.inf)
    for p in range(n):
        assert rows[p] == set(np.argsort(D[p], kind="stable")[:k].tolist())


def test_knn_rows_filled_on_demand_match_the_full_fill() -> None:
    """The wavefront's lazy rows (path length, pooled as reached) are the k nearest."""
    problem = BoxProblem(np.full(3, 0.2), np.full(3, 0.8))
    samples, _ = sample_free(problem, 500, 0)
    X = np.vstack([problem.start, problem.goal, samples])
    lazy = BiFMTStar()._graph(X, problem.lower, problem.upper, 1.0, PathLength())
    assert lazy.lazy_k == lazy.k > 0 and (lazy.row_lo == -1).all()
    h = np.zeros((2, X.shape[0]))
    front = Wavefront(lazy, X, problem.lower, h, 1)
    front.grow(problem, lambda: False, bidirectional=True, balanced=False, astar=False,
               termination=0)  # fmt: skip
    reached = np.flatnonzero(lazy.row_lo >= 0)
    assert 0 < reached.size < X.shape[0]  # rows only for the nodes the wavefront touched
    D = np.linalg.norm(X[:, None, :] - X[None, :, :], axis=2)
    np.fill_diagonal(D, np.inf)
    for p in reached:
        assert set(lazy.row(p).tolist()) == set(np.argsort(D[p], kind="stable")[: lazy.k].tolist())


def test_exact_free_volume_matches_monte_carlo() -> None:
    """mu(X_free) of the analytic set, exactly 2 pi^3 at zero tolerance, against the
    valid fraction of 400 000 uniform states (4 standard errors, about 0.6 %).
    """
    rng = np.random.default_rng(0)
    for tol in (1e-9, 0.3):
        problem = DeploymentProblem.paper(tolerance=tol)
        exact = problem.free_volume()
        assert exact is not None
        # independent closed form: q3 spans pi + 2 tol on [0, pi], less two tol^2/2 corners
        assert exact == pytest.approx(2 * math.pi * (math.pi**2 + 2 * math.pi * tol - tol**2))
        n = 400_000
        Q = problem.lower + rng.random((n, 3)) * (problem.upper - problem.lower)
        box = float(np.prod(problem.upper - problem.lower))
        p = float(np.mean(problem.states_free(Q)))
        assert abs(box * p - exact) <= 4 * box * math.sqrt(p * (1 - p) / n)
    assert DeploymentProblem.paper().free_volume() == pytest.approx(2 * math.pi**3, rel=1e-8)


def test_custom_validity_has_no_exact_volume() -> None:
    problem = DeploymentProblem.paper(validity=lambda Q: np.ones(len(Q), bool))
    assert problem.free_volume() is None
    r = BiFMTStar(samples=100, neighbourhood="ball", free_volume="exact").plan(problem)
    assert r.trees is not None and r.trees.free_volume_source == "estimate"


def test_ball_radius_uses_the_exact_volume() -> None:
    problem = DeploymentProblem.paper()
    r = BiFMTStar(samples=500, neighbourhood="ball", free_volume="exact").plan(problem)
    assert r.solved and r.trees is not None and r.trees.free_volume_source == "exact"
    assert r.trees.radius == pytest.approx(radius(502, 3, 2 * math.pi**3, 0.2))
    est = BiFMTStar(samples=500, neighbourhood="ball").plan(problem)
    assert est.trees is not None and est.trees.free_volume_source == "estimate"
    assert est.trees.free_volume != pytest.approx(2 * math.pi**3, rel=1e-6)
    given = BiFMTStar(samples=500, neighbourhood="ball", free_volume=10.0).plan(problem)
    assert given.trees is not None and given.trees.radius == pytest.approx(
        radius(502, 3, 10.0, 0.2)
    )


def test_paper_variant_is_table_3() -> None:
    p = BiFMTStar(variant="paper", samples=600)
    o = p.options
    assert (o.neighbourhood, o.ordering, o.termination, o.free_volume) == (
        "ball", "cost", "first-meeting", "exact",
    )  # fmt: skip
    assert o.objective == "jacobian-trace-eq10" and not o.balanced and p.variant == "paper"
    assert BiFMTStar().variant == "default" and BiFMTStar(ordering="cost").variant == "custom"
    problem = DeploymentProblem.paper()
    r = p.plan(problem)
    assert r.solved and edges_valid(problem, r.path)
    J = JacobianTrace.for_problem(problem, columns="eq10")
    assert r.cost == pytest.approx(J.path_cost(r.path))
    assert r.trees is not None and r.trees.free_volume_source == "exact"
    # the same settings by hand give the same answer
    q = BiFMTStar(
        samples=600,
        neighbourhood="ball",
        ordering="cost",
        termination="first-meeting",
        free_volume="exact",
        objective=J,
    )
    assert q.variant == "paper"
    np.testing.assert_array_equal(q.plan(problem).path, r.path)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"variant": "paper", "neighbourhood": "knn"}, "variant 'paper' uses neighbourhood='ball'"),
        ({"variant": "paper", "heuristic": True}, "ordering"),
        ({"variant": "paper", "objective": "length"}, "objective"),
        ({"variant": "pape"}, "variant must be one of default, paper"),
        ({"neighbourhood": "radius"}, "neighbourhood must be one of knn, ball"),
        ({"ordering": "astar"}, "ordering must be one of"),
        ({"termination": "first"}, "termination must be one of optimal, first-meeting, starek"),
        ({"epsilon": -0.1}, "epsilon must be a number in"),
        ({"epsilon": math.nan}, "epsilon must be a number in"),
        ({"epsilon": "0.1"}, "epsilon must be a number in"),
        ({"epsilon": 0.1, "termination": "starek"}, "bounds the 'optimal' stop"),
        ({"variant": "paper", "epsilon": 0.1}, "variant 'paper' uses epsilon=0.0"),
        ({"free_volume": -1.0}, "free_volume"),
        ({"free_volume": "known"}, "free_volume"),
        ({"free_volume": math.nan}, "free_volume"),
        ({"k_nearest": True, "neighbourhood": "ball"}, "contradicts"),
        ({"heuristic": False, "ordering": "cost-to-go"}, "contradicts"),
    ],
)
def test_bad_variant_settings_are_refused(kwargs: dict[str, object], match: str) -> None:
    with pytest.raises(InvalidInputError, match=match):
        BiFMTStar(**kwargs)  # type: ignore[arg-type]


def test_aliases_read_and_write_the_new_fields() -> None:
    p = BiFMTStar(k_nearest=False, heuristic=False)
    assert (p.neighbourhood, p.ordering) == ("ball", "cost")
    p.k_nearest = True
    p.heuristic = True
    assert (p.options.neighbourhood, p.options.ordering) == ("knn", "cost-to-go")
    assert p.k_nearest and p.heuristic
    assert BiFMTOptions().k_nearest and BiFMTOptions().heuristic
    assert set(VARIANTS) == {"default", "paper"}


def test_objective_registry() -> None:
    problem = DeploymentProblem.paper()
    assert {"length", "jacobian-trace"} <= set(OBJECTIVES)
    assert isinstance(make_objective("length", problem), PathLength)
    J = make_objective("jacobian-trace", problem)
    assert isinstance(J, JacobianTrace)
    q = np.array([[0.1, 0.5, 0.2]])
    assert J.edge_costs(q, q + 0.01)[0] == pytest.approx(
        JacobianTrace.for_problem(problem).edge_costs(q, q + 0.01)[0]
    )
    with pytest.raises(InvalidInputError, match="objective must be one of"):
        make_objective("nope", problem)


def test_options_map_the_former_switches_and_keep_a_variant() -> None:
    o = BiFMTOptions().with_settings(k_nearest=False, heuristic=False)
    assert (o.neighbourhood, o.ordering) == ("ball", "cost")
    with pytest.raises(InvalidInputError, match="contradicts"):
        BiFMTOptions().with_settings(k_nearest=True, neighbourhood="ball")
    with pytest.raises(InvalidInputError, match="k_nearest must be True or False"):
        BiFMTOptions().with_settings(k_nearest="yes")
    paper = BiFMTOptions.variant_options("paper")
    assert paper.with_objective(JacobianTrace(columns="eq10")).variant == "paper"
    for other in (PathLength(), JacobianTrace()):  # J of six columns is not eq. (10)'s
        with pytest.raises(InvalidInputError, match="variant 'paper' uses objective"):
            paper.with_objective(other)
    assert BiFMTOptions().with_objective("jacobian-trace").variant == "custom"
    settings = BiFMTOptions().settings()
    assert settings["k_nearest"] is True and settings["neighbourhood"] == "knn"
    assert settings["heuristic"] is True and "objective" not in settings
