"""The compiled wavefront makes lazy FMT*'s decisions: a cross-check on cluttered problems.

The reference (:mod:`reference_lazy_fmt`, plain Python, one edge check when
the algorithm asks for it) runs on the planner's own nodes with a
brute-force neighbour graph and the same heuristic. Trees, meeting node,
cost, expansions and priced edges must be equal; the edges checked equal
the reference's when the problem checks one motion at a time
(``check_motion``, the immediate mode), and include them (a failing chunk's
later expansions) when it has ``motions_valid`` only (windows).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from detumbler.model.segments import segments_at_resolution
from detumbler.planning.bifmt import BiFMTStar, FMTStar
from detumbler.planning.objectives import PathLength
from detumbler.protocol import MotionChecks
from tests.planning.reference_lazy_fmt import knn_rows, lazy_fmt

RESOLUTION = 0.004


class Clutter:
    """[0, 1]^d with axis-aligned walls ``(lo, hi)`` and balls ``(centre, radius)``.

    Records every motion it checks, as node index pairs of ``nodes`` once set.
    """

    def __init__(self, start: Any, goal: Any, walls=(), balls=(), goals=None) -> None:  # type: ignore[no-untyped-def]
        self.start, self.goal = np.asarray(start, float), np.asarray(goal, float)
        d = self.start.shape[0]
        self.lower, self.upper = np.zeros(d), np.ones(d)
        self.walls = [(np.asarray(a, float), np.asarray(b, float)) for a, b in walls]
        self.balls = [(np.asarray(c, float), r) for c, r in balls]
        if goals is not None:
            self.goals = np.asarray(goals, float)
        self.ids: dict[bytes, int] = {}
        self.checked: list[frozenset[int]] = []

    def states_free(self, Q: np.ndarray) -> np.ndarray:
        Q = np.asarray(Q, float)
        ok = np.all((Q >= self.lower) & (Q <= self.upper), axis=1)
        for lo, hi in self.walls:
            ok &= ~np.all((Q >= lo) & (Q <= hi), axis=1)
        for c, r in self.balls:
            ok &= np.linalg.norm(Q - c, axis=1) > r
        return ok

    def segments_free(self, A: np.ndarray, B: np.ndarray) -> np.ndarray:
        self._record(A, B)
        return segments_at_resolution(self.states_free, A, B, RESOLUTION)

    def _record(self, A: np.ndarray, B: np.ndarray) -> None:
        if self.ids:
            for a, b in zip(A, B, strict=True):
                self.checked.append(frozenset((self.ids[a.tobytes()], self.ids[b.tobytes()])))


class OneAtATime(Clutter):
    """The problem with ``check_motion``: the planner checks each edge when it needs it."""

    motion_checks = MotionChecks.ONE_AT_A_TIME

    def check_motion(self, a: np.ndarray, b: np.ndarray) -> bool:
        self._record(a[None, :], b[None, :])
        return bool(segments_at_resolution(self.states_free, a[None, :], b[None, :], RESOLUTION)[0])


def floor_plan(cls: type[Clutter]) -> Clutter:
    """Three walls with alternate gaps: a zig-zag corridor (the issue's floor plan, scaled)."""
    walls = [((0.23, 0.0), (0.25, 0.85)), ((0.46, 0.15), (0.48, 1.0)), ((0.69, 0.0), (0.71, 0.85))]
    return cls((0.04, 0.06), (0.96, 0.94), walls=walls)


def clutter(cls: type[Clutter], d: int, count: int, seed: int, **kw: Any) -> Clutter:
    """``count`` random balls in [0, 1]^d, none covering the corners' start and goal."""
    rng = np.random.default_rng(seed)
    start, goal = np.full(d, 0.05), np.full(d, 0.95)
    balls = []
    while len(balls) < count:
        c, r = rng.uniform(0.1, 0.9, d), rng.uniform(0.04, 0.1)
        if min(np.linalg.norm(c - start), np.linalg.norm(c - goal)) > r + 0.05:
            balls.append((c, r))
    return cls(start, goal, balls=balls, **kw)


PROBLEMS = {
    "floor-plan": lambda cls: floor_plan(cls),
    "clutter-2d": lambda cls: clutter(cls, 2, 30, 0),
    "clutter-3d": lambda cls: clutter(cls, 3, 20, 1),
    "clutter-2d-goals": lambda cls: clutter(
        cls, 2, 30, 2, goals=[(0.95, 0.95), (0.95, 0.5), (0.5, 0.95)]
    ),
}

CASES = [
    # problem, planner, samples, settings
    ("floor-plan", BiFMTStar, 700, {}),
    ("floor-plan", FMTStar, 700, {}),
    ("floor-plan", BiFMTStar, 500, {"ordering": "cost", "termination": "first-meeting"}),
    ("clutter-2d", BiFMTStar, 600, {"balanced": True}),
    ("clutter-2d", BiFMTStar, 500, {"neighbourhood": "ball"}),
    ("floor-plan", BiFMTStar, 700, {"termination": "starek"}),
    ("clutter-2d", BiFMTStar, 600, {"termination": "starek", "ordering": "cost"}),
    ("clutter-3d", BiFMTStar, 600, {"epsilon": 0.1}),
    ("clutter-3d", BiFMTStar, 600, {}),
    ("clutter-3d", FMTStar, 600, {"ordering": "cost"}),
    ("clutter-2d-goals", BiFMTStar, 500, {}),
    ("clutter-2d-goals", FMTStar, 500, {}),
]


def _reference(planner: BiFMTStar, problem: Clutter, result: Any) -> Any:
    """The reference run on the planner's nodes, graph rebuilt by brute force."""
    trees = result.trees
    X, ngoals = trees.samples, trees.goal_count
    if trees.neighbours is not None:
        rows, wrows = knn_rows(X, trees.neighbours)
    else:
        D = np.linalg.norm(X[:, None, :] - X[None, :, :], axis=2)
        np.fill_diagonal(D, np.inf)
        rows = [np.flatnonzero(D[p] <= trees.radius).tolist() for p in range(X.shape[0])]
        wrows = [
            PathLength().edge_costs(X[np.full(len(r), p)], X[r]).tolist()
            for p, r in enumerate(rows)
        ]
    h, astar = planner._cost_to_go(X, 2 if planner.bidirectional else 1, PathLength(), None, ngoals)

    def motion_valid(x: int, y: int) -> bool:
        return bool(segments_at_resolution(problem.states_free, X[[x]], X[[y]], RESOLUTION)[0])

    return lazy_fmt(
        rows, wrows, h, ngoals, motion_valid,
        bidirectional=planner.bidirectional, astar=astar,
        termination=planner.termination, epsilon=planner.epsilon, balanced=planner.balanced,
    )  # fmt: skip


def _plan(name: str, cls: type[BiFMTStar], n: int, settings: dict[str, Any], kind: type[Clutter]):  # type: ignore[no-untyped-def]
    planner = cls(samples=n, seed=3, **settings)
    first = planner.plan(PROBLEMS[name](kind))  # to learn the nodes
    problem = PROBLEMS[name](kind)
    problem.ids = {x.tobytes(): i for i, x in enumerate(first.trees.samples)}
    result = planner.plan(problem)
    np.testing.assert_array_equal(result.trees.samples, first.trees.samples)
    return planner, problem, result


@pytest.mark.parametrize(("name", "cls", "n", "settings"), CASES)
def test_compiled_wavefront_is_lazy_fmt(
    name: str, cls: type[BiFMTStar], n: int, settings: dict[str, Any]
) -> None:
    """Same trees, answer, expansions and edge checks as the reference; no edge checked twice."""
    planner, problem, result = _plan(name, cls, n, settings, OneAtATime)
    ref = _reference(planner, problem, result)
    assert result.solved and ref.meeting >= 0
    assert result.trees.meeting == ref.meeting
    assert result.trees.tree_cost == ref.best  # same sums in the same order: equal floats
    np.testing.assert_array_equal(result.trees.parents, np.array(ref.parent))
    assert result.stats.iterations == ref.expansions
    assert result.stats.edge_evaluations == ref.examined
    assert len(problem.checked) == len(set(problem.checked)) == result.stats.collision_checks
    assert set(problem.checked) == set(ref.checked)
    assert result.trees.rounds == 0 and result.trees.discarded == 0  # no window, nothing undone
    assert result.cost == pytest.approx(ref.best, rel=1e-12)


@pytest.mark.parametrize(("name", "cls", "n", "settings"), CASES[:3] + CASES[5:6])
def test_chunked_checks_include_lazy_fmts(
    name: str, cls: type[BiFMTStar], n: int, settings: dict[str, Any]
) -> None:
    """With ``motions_valid`` only: the same trees; the edges checked hold the reference's."""
    planner, problem, result = _plan(name, cls, n, settings, Clutter)
    ref = _reference(planner, problem, result)
    np.testing.assert_array_equal(result.trees.parents, np.array(ref.parent))
    assert result.stats.iterations == ref.expansions
    assert len(problem.checked) == len(set(problem.checked))
    assert set(ref.checked) <= set(problem.checked)
    assert result.trees.discarded > 0  # invalid edges were met and expansions undone


def test_walls_make_the_wavefront_undo_not_restart() -> None:
    """On the floor plan the windows undo a few expansions each, never all of them."""
    _, _, result = _plan("floor-plan", BiFMTStar, 700, {}, Clutter)
    trees = result.trees
    assert trees.rounds > 10 and trees.discarded > 0
    # a restart per invalid edge would redo every kept expansion each time
    assert trees.discarded < result.stats.iterations * trees.rounds / 4
    assert math.isfinite(result.cost)
