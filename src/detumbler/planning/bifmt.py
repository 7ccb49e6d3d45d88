"""Bidirectional fast marching tree, Bi-FMT* (paper table 3; Starek et al. 2015).

One code path serves both planners: :class:`BiFMTStar` grows a tree from the
start and one from the goal; :class:`FMTStar` (Janson et al. 2015) grows the
start tree only. The steps of table 3:

3. Halton samples over the box, kept when valid (:func:`sample_free`);
   nodes are ``[start, goal_1 .. goal_g, samples...]``: a problem with a
   ``goals`` array (``(g, d)``, several goal states, OMPL's ``GoalStates``)
   gives all its valid goal states, otherwise ``goal`` is the one goal node.
4. Each tree holds S_tree (open), S_check (unvisited) and S_cut (closed);
   the neighbour graph is the eq. (20) ball or its k-nearest analogue.
   Tree 0 grows from the start; tree 1 from every goal node at once (all
   open at cost 0, as OMPL's BFMT's goal tree), so the path ends at whichever
   goal state is best. FMT*'s targets are the goal nodes.
5-9. A node in both trees is a meeting point with total cost
   ``cost_from_start + cost_to_goal``; the answer is the meeting point of
   least total cost. Termination rule (bidirectional Dijkstra's): stop once a
   meeting point exists and the smallest open costs of the two trees sum to
   at least the best total cost, since every meeting found later would cost
   at least that sum. This costs more expansions than Starek's "first
   meeting" rule (OMPL's BFMT) and gives better paths at equal N. FMT*
   stops when a goal node reached is no costlier than the smallest open key.
   With ``ordering="cost-to-go"``, each tree's open set is ordered A*-like on cost +
   the straight-line distance to its target (the start tree's is the nearest
   goal node, the goal tree's the start), as OMPL's FMT/BFMT ``heuristics``. The sum
   rule above assumes Dijkstra order, so Bi-FMT* then stops once a meeting
   point exists and the larger of the two trees' smallest keys reaches the
   best total cost (bidirectional A* with a consistent heuristic: each
   tree's smallest key bounds any path through its open set from below).
11. Otherwise the trees expand in turn (strictly alternating, or the one with
   the smaller open cost when ``balanced``), each expansion an FMT* step:
   for every unvisited neighbour x of the cheapest open node z, connect x to
   its locally best open neighbour, checking only that edge (lazy collision
   checking); a blocked x stays unvisited.

The wavefront runs compiled (:mod:`detumbler.planning._wavefront`) and
checks edges as lazy FMT* does, in windows of assumed edges (explained once,
in :mod:`detumbler.planning._search`); ``tests/planning/test_lazy_reference.py``
cross-checks its expansions, trees and edge checks against a plain Python
lazy FMT*. Neighbour rows are computed as the wavefront reaches nodes and
stored in a pool, so memory grows with the nodes reached, not with n k.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable
from dataclasses import replace
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from detumbler.checks import as_states
from detumbler.errors import InvalidInputError, PlanningInterrupted
from detumbler.planning import _neighbours as nb
from detumbler.planning import _wavefront as wf
from detumbler.planning._search import Graph, Wavefront
from detumbler.planning.budget import check_memory
from detumbler.planning.metric import MetricLength, SpaceMetric
from detumbler.planning.objectives import Objective, PathLength, make_objective
from detumbler.planning.options import BiFMTOptions, OptionAttributes
from detumbler.planning.sampling import sample_free
from detumbler.protocol import (
    HasFreeVolume,
    HasGoals,
    HasMetric,
    PlannerTrees,
    PlanningProblem,
    PlanResult,
    PlanStats,
    PlanStatus,
    as_planning_problem,
)

logger = logging.getLogger(__name__)

#: Heuristic targets (goal nodes, start) whose distances are computed at once.
_TARGET_CHUNK = 64


def ball_volume(d: int) -> float:
    """Volume of the unit ball in R^d, V_d of eq. (20)."""
    return math.pi ** (d / 2) / math.gamma(d / 2 + 1)


def radius(n: int, d: int, mu_free: float, eta: float) -> float:
    """Neighbourhood radius, eq. (20) [rad].

    ``r_n = (2 + eta) (1/d)^(1/d) (mu(X_free) / V_d)^(1/d) (log n / n)^(1/d)``.

    Args:
        n: number of graph nodes (samples, start and goal).
        d: dimension.
        mu_free: Lebesgue measure of the free space [rad^d].
        eta: radius coefficient, > 0.
    """
    return (
        (2.0 + eta)
        * (1.0 / d) ** (1.0 / d)
        * (mu_free / ball_volume(d)) ** (1.0 / d)
        * (math.log(n) / n) ** (1.0 / d)
    )


def nearest_count(n: int, d: int, eta: float) -> int:
    """Neighbour count of the k-nearest variant: ``ceil(e (2 + eta)^d / d ln n)``.

    That is e times the expected number of samples in the eq. (20) ball; with
    ``eta = 2 (rm - 1)`` it is OMPL's FMT/BFMT ``k = ceil((2 rm)^d e / d ln n)``.
    """
    return math.ceil(math.e * (2.0 + eta) ** d / d * math.log(n))


#: The kernel's stop rules by ``termination`` name.
_TERMINATION_CODES = {
    "optimal": wf.OPTIMAL, "first-meeting": wf.FIRST_MEETING, "starek": wf.STAREK,
}  # fmt: skip

_DEFAULT = BiFMTOptions()


class BiFMTStar(OptionAttributes):
    """Bi-FMT* planner (table 3) on any :class:`~detumbler.protocol.PlanningProblem`.

    The settings are one :class:`BiFMTOptions`, ``planner.options``. Each is
    also an attribute with the option's name, readable and settable
    (:class:`~detumbler.planning.options.OptionAttributes`:
    ``planner.samples = 2000`` stands for
    ``planner.options = dataclasses.replace(planner.options, samples=2000)``).

    Attributes:
        options: the :class:`BiFMTOptions`.
        samples, eta, seed, neighbourhood, objective, balanced, ordering,
            termination, free_volume, epsilon: the fields of ``options``.
        k_nearest, heuristic: the former switches, read and set through
            ``neighbourhood`` and ``ordering``
            (:data:`~detumbler.planning.options.ALIASES`).
        variant: ``"default"``, ``"paper"`` or ``"custom"``, from the options.
    """

    bidirectional: ClassVar[bool] = True
    name: ClassVar[str] = "BiFMTstar"

    def __init__(
        self,
        samples: int = _DEFAULT.samples,
        eta: float = _DEFAULT.eta,
        seed: int | None = _DEFAULT.seed,
        *,
        variant: str = "default",
        objective: Objective | str | None = None,
        options: BiFMTOptions | None = None,
        **settings: Any,
    ) -> None:
        """Set up a planner from a variant and settings, or from ``options`` alone.

        Args:
            samples: number of valid samples N, >= 2 (:class:`BiFMTOptions`).
            eta: neighbourhood coefficient, > 0 (:class:`BiFMTOptions`).
            seed: sampling seed, >= 0, or ``None`` (:class:`BiFMTOptions`).
            variant: ``"default"`` (k nearest, cost-to-go order, optimal stop,
                path length) or ``"paper"`` (table 3 as written:
                :data:`~detumbler.planning.options.VARIANTS`). The paper
                variant refuses an ingredient that departs from it.
            objective: the edge cost, an objective or a name in
                :data:`~detumbler.planning.objectives.OBJECTIVES`; ``None``:
                the variant's (path length; J for the paper).
            options: all settings at once; the other arguments must then be
                left out. Settings left out take the variant's values.
            **settings: the other fields of :class:`BiFMTOptions` by name:
                ``neighbourhood`` (``"knn"`` or ``"ball"``, eq. 20),
                ``ordering`` (``"cost-to-go"``, A*-like, or ``"cost"``,
                Dijkstra), ``termination`` (``"optimal"``,
                ``"first-meeting"``: table 3, steps 5-9, or ``"starek"``: OMPL
                BFMT's ``OPTIMALITY``), ``epsilon`` (with ``"optimal"``, stop
                once no later path can be cheaper by more than a factor
                ``1 + epsilon``), ``free_volume`` (mu(X_free) of eq. (20):
                ``"estimate"``, ``"exact"`` or a number [rad^d]), ``balanced``
                (expand the cheaper tree instead of alternating); and the
                former switches ``k_nearest`` and ``heuristic``
                (:data:`~detumbler.planning.options.ALIASES`).

        Raises:
            InvalidInputError: a setting out of range (see
                :class:`BiFMTOptions`), an alias contradicting its field,
                an ingredient contradicting ``variant``, or ``options``
                together with settings.
            TypeError: a keyword that is not a setting.
        """
        if objective is not None:
            settings["objective"] = objective
        if options is None:
            options = BiFMTOptions.variant_options(
                variant, samples=samples, eta=eta, seed=seed, **settings
            )
        elif settings or (samples, eta, seed, variant) != (
            _DEFAULT.samples, _DEFAULT.eta, _DEFAULT.seed, "default",
        ):  # fmt: skip
            raise InvalidInputError("give the settings as keywords or as options=, not both")
        elif not isinstance(options, BiFMTOptions):
            raise InvalidInputError(f"options must be a BiFMTOptions, got {options!r}")
        self.options: BiFMTOptions = options

    def plan(
        self,
        problem: PlanningProblem,
        should_stop: Callable[[], bool] | None = None,
    ) -> PlanResult:
        """Solve one query.

        Args:
            problem: start, goal, box and batch validity; an optional
                ``goals`` attribute ``(g, d)`` gives several goal states (all
                roots of the goal tree; the path ends at the best one), else
                ``goal`` is the only one.
            should_stop: polled between batches of expansions and between
                rounds; when it returns True the run ends with TIMEOUT.

        Returns:
            A :class:`~detumbler.protocol.PlanResult`: ``path`` ``(k, d)`` from
            start to the best goal state, its ``cost``, ``status``
            (EXACT_SOLUTION, TIMEOUT, INVALID_START, INVALID_GOAL: no goal
            state is valid, FAILURE), ``stats`` and ``trees``
            (:class:`~detumbler.protocol.PlannerTrees`: the nodes, the parents
            in each tree, the meeting node, rounds, ``neighbours`` or
            ``radius``; ``None`` for an invalid start or goal).
        """
        t0 = time.perf_counter()
        problem = as_planning_problem(problem)
        start = np.asarray(problem.start, dtype=float)
        d = start.shape[0]
        all_goals = _goal_rows(problem, d)
        stop = should_stop if should_stop is not None else _never
        ends_ok = np.asarray(problem.states_free(np.vstack([start, all_goals])), dtype=bool)
        ends_checks = ends_ok.shape[0]
        goals = all_goals[ends_ok[1:]]
        if not ends_ok[0] or goals.shape[0] == 0:
            status = PlanStatus.INVALID_START if not ends_ok[0] else PlanStatus.INVALID_GOAL
            stats = PlanStats(state_checks=ends_checks, seconds=time.perf_counter() - t0)
            return PlanResult(np.zeros((0, d)), math.inf, status, stats)
        ngoals = goals.shape[0]

        ntrees = 2 if self.bidirectional else 1
        # a non-Euclidean space's metric (detumbler.planning.metric.SpaceMetric), if any
        metric = problem.metric if isinstance(problem, HasMetric) else None
        dim = d if metric is None else metric.dimension
        objective = make_objective(self.objective, problem)
        pooled = self.neighbourhood == "knn" and metric is None and type(objective) is PathLength
        check_memory(self.samples, d, self._neighbour_count(dim, pooled), ntrees)
        logger.info("%s: sampling %d states in %d-D", type(self).__name__, self.samples, d)
        samples, drawn = sample_free(problem, self.samples, self.seed, should_stop=stop)
        X = np.vstack([start, goals, samples])
        if samples.shape[0] < self.samples and stop():  # stopped while sampling
            return _stopped(X, samples.shape[0], drawn + ends_checks, ngoals, t0)
        n = X.shape[0]
        lower = np.asarray(problem.lower, dtype=float)
        upper = np.asarray(problem.upper, dtype=float)
        mu_free, volume_source = self._free_volume(
            problem, lower, upper, samples.shape[0], drawn, metric
        )
        try:
            graph = self._graph(X, lower, upper, mu_free, objective, metric, stop)
        except PlanningInterrupted:  # stopped while finding a metric's neighbours
            return _stopped(X, samples.shape[0], drawn + ends_checks, ngoals, t0)
        h, astar = self._cost_to_go(X, ntrees, objective, metric, ngoals)
        front = Wavefront(graph, X, lower, h, ngoals)
        timed_out = stop()
        code = wf.PAUSED
        if not timed_out:
            code, timed_out = front.grow(
                problem,
                stop,
                bidirectional=self.bidirectional,
                balanced=self.balanced,
                astar=astar,
                termination=_TERMINATION_CODES[self.termination],
                epsilon=self.epsilon,
            )
        checks, iterations = front.checks, int(front.run[wf.ITERATIONS])
        examined = int(front.run[wf.EXAMINED])
        stats = PlanStats(
            samples=samples.shape[0],
            collision_checks=checks,
            state_checks=drawn + ends_checks,
            iterations=iterations,
            seconds=0.0,
            edge_evaluations=examined,
        )
        solved = not timed_out and code == wf.SOLVED
        grown = PlannerTrees(
            samples=X,
            # stopped trees may hold unchecked or invalid edges: give only final ones
            parents=None if timed_out else front.parent.copy(),
            meeting=int(front.run[wf.MEETING]) if solved else None,
            tree_cost=float(front.best_cost[0]) if solved else None,
            rounds=front.windows,
            discarded=int(front.run[wf.DISCARDED]),
            neighbours=graph.k if self.neighbourhood == "knn" else None,
            radius=graph.radius,
            free_volume=mu_free,
            free_volume_source=volume_source,
            goal_count=ngoals,
        )
        if not solved:
            status = PlanStatus.TIMEOUT if timed_out else PlanStatus.FAILURE
            return _result(np.zeros((0, d)), math.inf, status, stats, grown, t0)
        path = _trace_path(X, front.parent, int(front.run[wf.MEETING]))
        cost_value = float(objective.path_cost(path))
        logger.debug(
            "%s: n=%d, cost=%.6g, windows=%d, checks=%d", self.name, n, cost_value,
            front.windows, checks,
        )  # fmt: skip
        return _result(path, cost_value, PlanStatus.EXACT_SOLUTION, stats, grown, t0)

    def _neighbour_count(self, d: int, pooled: bool = False) -> Callable[[int], int]:
        """``n -> k``: neighbour slots per node allocated up front, for ``n`` nodes.

        ``k`` for a graph built whole (an estimate in ball mode); a ``pooled``
        graph (rows computed as reached, :meth:`Graph.lazy`) starts with one
        row per 32 nodes and grows with the nodes the wavefront reaches.
        """
        if self.neighbourhood == "knn":
            if pooled:
                return lambda n: -(-min(nearest_count(n, d, self.eta), n - 1) // 32)
            return lambda n: min(nearest_count(n, d, self.eta), n - 1)
        return lambda n: nearest_count(n, d, self.eta)

    def _free_volume(
        self,
        problem: PlanningProblem,
        lower: NDArray[np.float64],
        upper: NDArray[np.float64],
        valid: int,
        drawn: int,
        metric: SpaceMetric | None = None,
    ) -> tuple[float, str]:
        """mu(X_free) of eq. (20) [rad^d] and where it came from: given, exact or estimate.

        The estimate is the box volume times the valid fraction of the drawn
        samples (one sample's share when none was valid, so that the graph of
        start and goal alone is still built). ``"exact"`` asks the problem's
        ``free_volume()`` and falls back to the estimate when it gives ``None``.
        A non-Euclidean space's box volume is its ``metric``'s measure.
        """
        if not isinstance(self.free_volume, str):
            return float(self.free_volume), "given"
        if self.free_volume == "exact":
            value = problem.free_volume() if isinstance(problem, HasFreeVolume) else None
            if value is not None:
                return float(value), "exact"
        measure = float(np.prod(upper - lower))
        if metric is not None and metric.measure is not None:
            measure = metric.measure
        return measure * max(valid, 1) / max(drawn, 1), "estimate"

    def _cost_to_go(
        self,
        X: NDArray[np.float64],
        trees: int,
        objective: Objective,
        metric: SpaceMetric | None = None,
        ngoals: int = 1,
    ) -> tuple[NDArray[np.float64], bool]:
        """Heap-key estimates ``(trees, n)`` and whether they are on (A* order).

        Tree 0 heads for the nearest goal node (nodes ``1 .. ngoals``), tree 1
        for the start (node 0). The Euclidean distance (the ``metric``'s, when
        given) times a lower bound on the objective's cost per unit length is
        consistent, and so is its minimum over the goal nodes, so A* order and
        its stopping rule hold.
        """
        rate = getattr(objective, "cost_per_length", None)
        if self.ordering != "cost-to-go" or rate is None or not float(rate) > 0.0:
            return np.zeros((trees, X.shape[0])), False
        if ngoals == 1:
            targets = X[[1, 0][:trees]]
            if metric is not None:
                return np.ascontiguousarray(float(rate) * metric.to_rows(targets, X)), True
            return float(rate) * nb.distances_to(X, targets), True
        # targets: the goal nodes, then (goal tree) the start; in chunks of rows
        targets = np.r_[1 : ngoals + 1, 0][: ngoals + trees - 1]
        dist = np.full((trees, X.shape[0]), np.inf)
        for lo in range(0, targets.shape[0], _TARGET_CHUNK):
            rows = targets[lo : lo + _TARGET_CHUNK]
            T = X[rows]
            if metric is not None:
                part = metric.to_rows(T, X)
            else:
                part = nb.distances_to(X, T)
            is_goal = rows > 0
            if is_goal.any():
                dist[0] = np.minimum(dist[0], part[is_goal].min(axis=0))
            if not is_goal.all():
                dist[1] = part[~is_goal][0]
        return np.ascontiguousarray(float(rate) * dist), True

    def _graph(
        self,
        X: NDArray[np.float64],
        lower: NDArray[np.float64],
        upper: NDArray[np.float64],
        mu_free: float,
        objective: Objective,
        metric: SpaceMetric | None = None,
        stop: Callable[[], bool] | None = None,
    ) -> Graph:
        """Neighbour lists (table 3, step 4): k nearest or the eq. (20) ball.

        With k nearest and the path-length objective, rows are left for the
        wavefront to fill on first use; otherwise all rows are built and
        priced with the objective here. Under a ``metric`` (a non-Euclidean
        space), neighbours are exact under that metric and all built here,
        polling ``stop`` (PlanningInterrupted when it fires); ``d`` is then the
        space's dimension, not the row width.
        """
        n, d = X.shape[0], (X.shape[1] if metric is None else metric.dimension)
        knn = self.neighbourhood == "knn"
        k = min(nearest_count(n, d, self.eta), n - 1) if knn else 0
        # first search radius: 1.2 x the k-nearest distance at the mean density
        R0 = 1.2 * (max(k, 1) * mu_free / (n * ball_volume(d))) ** (1.0 / d)
        grid = nb.build_grid(X, lower, upper, R0, R0 / 2.0)
        if metric is not None:
            r_ball = None if knn else radius(n, d, mu_free, self.eta)
            indptr, indices, dist = _metric_neighbours(metric, X, k, r_ball, stop)
            obj = objective
            if dist is None or not (isinstance(obj, MetricLength) and obj.metric == metric):
                src = np.repeat(np.arange(n), np.diff(indptr))
                dist = np.ascontiguousarray(obj.edge_costs(X[src], X[indices]), dtype=float)
            return Graph.from_csr(indptr, indices, dist, k, grid, r_ball)
        if knn:
            if type(objective) is PathLength:
                return Graph.lazy(n, k, grid)
            indptr = np.arange(0, n * k + 1, k, dtype=np.int64)
            indices = np.empty(n * k, dtype=np.int32)
            w = np.empty(n * k)
            nb.knn_all(k, X, lower, grid, indices, w)
            r = None
        else:
            r = radius(n, d, mu_free, self.eta)
            from scipy.spatial import cKDTree  # the ball alone needs it (slow to import)

            pairs = cKDTree(X).query_pairs(r, output_type="ndarray")
            rows = np.concatenate([pairs[:, 0], pairs[:, 1]])
            cols = np.concatenate([pairs[:, 1], pairs[:, 0]])
            order = np.lexsort((cols, rows))
            indices = np.ascontiguousarray(cols[order], dtype=np.int64)
            indptr = np.zeros(n + 1, dtype=np.int64)
            np.cumsum(np.bincount(rows, minlength=n), out=indptr[1:])
        src = np.repeat(np.arange(n), np.diff(indptr))
        w = np.ascontiguousarray(objective.edge_costs(X[src], X[indices]), dtype=float)
        return Graph.from_csr(indptr, indices, w, k, grid, r)

    def __repr__(self) -> str:
        return (
            f"{type(self).__name__}(samples={self.samples}, eta={self.eta}, seed={self.seed}, "
            f"neighbourhood={self.neighbourhood!r}, objective={self.objective!r}, "
            f"balanced={self.balanced}, ordering={self.ordering!r}, "
            f"termination={self.termination!r}, free_volume={self.free_volume!r}, "
            f"epsilon={self.epsilon!r})"
        )


class FMTStar(BiFMTStar):
    """Single-tree FMT* (Janson et al. 2015) from the same code, for ablations.

    Same settings as :class:`BiFMTStar`; ``balanced`` has no effect.
    """

    bidirectional: ClassVar[bool] = False
    name: ClassVar[str] = "FMTstar"


#: Samples of a warm-up plan: enough to run every step of a plan once.
WARM_UP_SAMPLES = 20


def warm_up(planner: BiFMTStar | None = None, problem: PlanningProblem | None = None) -> None:
    """Load the compiled kernels a plan of ``planner`` on ``problem`` uses.

    Plans a :data:`WARM_UP_SAMPLES`-sample copy of ``planner`` (default
    ``BiFMTStar()``) on ``problem`` (default the paper's query), so that a
    timed plan after it excludes loading numba's cache or, on a fresh
    install, compiling what that plan needs: only the
    kernels of the planner's settings are touched (the eq. (20) ball's, for
    instance, only with ``neighbourhood="ball"``).
    """
    if problem is None:
        from detumbler.planning.problem import DeploymentProblem

        problem = DeploymentProblem.paper()
    planner = BiFMTStar() if planner is None else planner
    small = type(planner)(options=replace(planner.options, samples=WARM_UP_SAMPLES))
    small.plan(problem)


class OpenBox:
    """An empty box (every state and motion valid): a space's warm-up, no checker called.

    Args:
        lower, upper: the rows' bounds ``(d,)``.
        metric: the space's :class:`~detumbler.planning.metric.SpaceMetric`,
            ``None`` for Euclidean rows.

    Attributes:
        start, goal: states a quarter and three quarters into the box (of the
            metric's unit cube).
    """

    def __init__(
        self,
        lower: NDArray[np.float64],
        upper: NDArray[np.float64],
        metric: SpaceMetric | None = None,
    ) -> None:
        self.lower, self.upper, self.metric = lower, upper, metric
        self.start, self.goal = self._at(0.25), self._at(0.75)

    def _at(self, u: float) -> NDArray[np.float64]:
        if self.metric is None:
            row: NDArray[np.float64] = self.lower + u * (self.upper - self.lower)
            return row
        at: NDArray[np.float64] = self.metric.from_unit(np.full((1, self.metric.dimension), u))
        return at[0]

    def states_free(self, Q: NDArray[np.float64]) -> NDArray[np.bool_]:
        """All valid: ``(n,)`` True."""
        return np.ones(np.asarray(Q).shape[0], dtype=bool)

    def segments_free(self, A: NDArray[np.float64], B: NDArray[np.float64]) -> NDArray[np.bool_]:
        """All valid: ``(m,)`` True."""
        return np.ones(np.asarray(A).shape[0], dtype=bool)


def _metric_neighbours(
    metric: SpaceMetric,
    X: NDArray[np.float64],
    k: int,
    r: float | None,
    stop: Callable[[], bool] | None,
) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.float64] | None]:
    """CSR neighbour rows under ``metric``: the ``k`` nearest, or the ball of radius ``r``.

    Returns ``(indptr, indices, dist)``; ``dist`` (the edges' metric lengths)
    is ``None`` for the ball.
    """
    if r is not None:
        return (*metric.ball(X, r, stop), None)
    n = X.shape[0]
    indices, dist = metric.knn(X, k, stop)
    return np.arange(0, n * k + 1, k, dtype=np.int64), indices, dist


def _never() -> bool:
    return False


def _goal_rows(problem: PlanningProblem, d: int) -> NDArray[np.float64]:
    """The problem's goal states ``(g, d)``: its ``goals`` array if it has one, else ``goal``.

    Raises:
        InvalidInputError: ``goals`` is not a non-empty ``(g, d)`` array
            (without ``goals``: ``goal`` is not a ``(d,)`` state).
    """
    goals = problem.goals if isinstance(problem, HasGoals) else None
    if goals is None:
        return as_states("problem.goal", problem.goal, d, single=True)
    rows = as_states("problem.goals", goals, d)
    if rows.shape[0] == 0:
        raise InvalidInputError(f"problem.goals must hold at least one ({d},) goal state, got none")
    return rows


def _trace_path(
    X: NDArray[np.float64], parent: NDArray[np.int64], meet: int
) -> NDArray[np.float64]:
    """Trace the path through the trees from the meeting node, table 3 step 9.

    Start -> ``meet`` along tree 0's parents (reversed), then ``meet`` -> a
    goal node (a root of tree 1, no parent) along tree 1's (OMPL BFMT's
    ``traceSolutionPathThroughTree``). FMT*'s meeting node is the goal node
    itself.

    Returns:
        ``(k, d)`` waypoints.
    """
    head = [meet]
    while head[-1] != 0:
        head.append(int(parent[0, head[-1]]))
    head.reverse()
    if parent.shape[0] > 1:
        node = meet
        while parent[1, node] >= 0:
            node = int(parent[1, node])
            head.append(node)
    return X[np.asarray(head)]


def _stopped(
    X: NDArray[np.float64], samples: int, checks: int, goals: int, t0: float
) -> PlanResult:
    """TIMEOUT before the trees grew: no path, the nodes so far, the checks made."""
    stats = PlanStats(samples=samples, state_checks=checks)
    return _result(
        np.zeros((0, X.shape[1])), math.inf, PlanStatus.TIMEOUT, stats,
        PlannerTrees(X, goal_count=goals), t0,
    )  # fmt: skip


def _result(
    path: NDArray[np.float64],
    cost: float,
    status: PlanStatus,
    stats: PlanStats,
    trees: PlannerTrees,
    t0: float,
) -> PlanResult:
    """The result, its ``stats.seconds`` the wall time since ``t0``."""
    stats = replace(stats, seconds=time.perf_counter() - t0)
    return PlanResult(path, cost, status, stats, trees=trees)
