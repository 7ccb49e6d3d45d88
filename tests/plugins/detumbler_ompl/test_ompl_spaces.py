"""BiFMTstar on OMPL's spaces, objectives and motion validators, next to og.BFMT.

In the style of OMPL's own Python tests: each problem is solved by og.BFMT and
by BiFMTstar at equal N and equal neighbour count (both radius multipliers
1.1, so both use k = ceil((2.2)^d e/d ln n)), at one explicitly set
motion-check resolution; both must succeed and our median cost over a few
runs must be within 5 % of BFMT's (BFMT draws from OMPL's process-wide RNG,
so single runs are compared only through medians).
"""

from __future__ import annotations

import logging
import math
import time
from typing import Any

import numpy as np
import ompl.base as ob
import ompl.geometric as og
import pytest
from detumbler_ompl import BatchMotionValidator, BiFMTstar, FMTstar
from detumbler_ompl._spaces import SpaceLayout

from detumbler.planning import bifmt
from tests.plugins.detumbler_ompl.spaces import PROBLEMS

RUNS = 5


def _bfmt(si: Any, samples: int) -> Any:
    planner = og.BFMT(si)
    planner.setNumSamples(samples)
    planner.setRadiusMultiplier(1.1)
    return planner


def _costs(name: str, make: Any, samples: int, batch: bool, goal_states: bool) -> list[float]:
    costs = []
    for run in range(RUNS):
        ss = PROBLEMS[name].setup(batch, goal_states)
        planner = make(ss.getSpaceInformation(), samples, run)
        ss.setPlanner(planner)
        assert ss.solve(60.0) == ob.PlannerStatus.EXACT_SOLUTION, (name, type(planner))
        path = ss.getSolutionPath()
        assert path.check()  # every state and motion valid, as OMPL judges it
        costs.append(path.length())
    return costs


@pytest.mark.parametrize(
    ("name", "samples", "batch", "goal_states"),
    [
        ("so2", 300, False, False),
        ("so2", 300, True, True),
        ("so3", 400, False, False),
        ("so3", 400, True, True),
        ("se2", 500, False, False),
        ("se2", 500, True, True),
        ("base_arm", 500, True, False),
    ],
)
def test_cost_within_5_percent_of_bfmt(
    name: str, samples: int, batch: bool, goal_states: bool
) -> None:
    ours = _costs(
        name, lambda si, n, run: BiFMTstar(si, samples=n, seed=run), samples, batch, goal_states
    )
    theirs = _costs(name, lambda si, n, run: _bfmt(si, n), samples, batch, goal_states)
    assert np.median(ours) <= 1.05 * np.median(theirs), (ours, theirs)


@pytest.mark.parametrize("name", ["se3", "arm7"])
def test_same_samples_as_bfmt_give_bfmt_s_cost(name: str, monkeypatch: Any) -> None:
    """Cross-check on SE3 and a 7-joint SO2 arm: our planner on og.BFMT's own samples.

    Medians of a few runs are too noisy here for a 5 % test (BFMT's cost
    spreads over +-15 % between runs; benchmarks/bench_ompl_spaces.py compares
    medians of many). Planning on the states of BFMT's graph instead (its
    ``getPlannerData``: the samples its trees reached) at BFMT's k must give
    BFMT's cost: same metric, same neighbours, same lazy FMT* decisions.
    """
    p = PROBLEMS[name]
    ss = p.setup(batch=True)
    si = ss.getSpaceInformation()
    bfmt = _bfmt(si, 400)
    ss.setPlanner(bfmt)
    assert ss.solve(60.0) == ob.PlannerStatus.EXACT_SOLUTION
    bfmt_cost = ss.getSolutionPath().length()
    data = ob.PlannerData(si)
    bfmt.getPlannerData(data)
    layout = SpaceLayout(si.getStateSpace())
    X = np.array([layout.to_array(data.getVertex(i).getState()) for i in range(data.numVertices())])
    ends = np.array([p.start, p.goals[0]])
    samples = X[~np.any(np.all(np.isclose(X[:, None, :], ends[None]), axis=2), axis=1)]
    assert samples.shape[0] > 300  # the trees reached most samples
    monkeypatch.setattr(
        bifmt, "sample_free", lambda problem, n, seed, **kw: (samples, samples.shape[0])
    )
    ours = p.setup(batch=True)
    # k = ceil((2 rm)^d e/d ln n): BFMT's n counts its 400 samples, ours the
    # reached ones; scale rm so that the two k agree
    d = si.getStateDimension()
    rm = 1.1 * (math.log(402) / math.log(samples.shape[0] + 2)) ** (1 / d)
    planner = BiFMTstar(ours.getSpaceInformation(), samples=samples.shape[0])
    planner.setRadiusMultiplier(rm)
    ours.setPlanner(planner)
    assert ours.solve(60.0) == ob.PlannerStatus.EXACT_SOLUTION
    assert ours.getSolutionPath().length() == pytest.approx(bfmt_cost, rel=1e-9)


def test_so2_wraps_around_the_blocked_arc() -> None:
    """SO2, start 1, goal -1, |angle| < 0.5 blocked: the path goes round through pi."""
    ss = PROBLEMS["so2"].setup(batch=True)
    ss.setPlanner(BiFMTstar(ss.getSpaceInformation(), samples=300, seed=0))
    assert ss.solve(10.0)
    assert ss.getSolutionPath().length() == pytest.approx(2 * math.pi - 2.0, rel=1e-9)


def test_goal_states_path_ends_at_a_goal_state() -> None:
    ss = PROBLEMS["se2"].setup(batch=True, goal_states=True)
    ss.setPlanner(BiFMTstar(ss.getSpaceInformation(), samples=500, seed=2))
    assert ss.solve(10.0)
    layout = SpaceLayout(ss.getStateSpace())
    end = layout.to_array(ss.getSolutionPath().getState(ss.getSolutionPath().getStateCount() - 1))
    np.testing.assert_allclose(end, PROBLEMS["se2"].goals[0], atol=1e-12)


@pytest.mark.parametrize("cls", [BiFMTstar, FMTstar])
def test_goal_states_under_the_space_metric_end_at_the_best(cls: Any) -> None:
    """SO2, start 1, |angle| < 0.5 blocked; goal states 3.0 (2.0 away, free),
    -0.6 (the nearest, 1.6 away, but blocked: 2 pi - 1.6 round through pi) and
    -2.5 (2 pi - 3.5 through pi): the path goes to 3.0, cost exactly 2.0.
    """
    ss = PROBLEMS["so2"].setup(batch=True)
    si = ss.getSpaceInformation()
    goal = ob.GoalStates(si)
    for angle in (3.0, -0.6, -2.5):
        state = si.allocState()
        state.value = angle
        goal.addState(state)
    ss.setGoal(goal)
    planner = cls(si, samples=300, seed=0)
    ss.setPlanner(planner)
    assert ss.solve(10.0) == ob.PlannerStatus.EXACT_SOLUTION
    path = ss.getSolutionPath()
    assert path.getState(path.getStateCount() - 1).value == pytest.approx(3.0, abs=1e-12)
    assert path.length() == pytest.approx(2.0, rel=1e-9)
    assert planner.last_result.trees.goal_count == 3


# --- objectives -------------------------------------------------------------


class _WeightedY(ob.OptimizationObjective):
    """Additive: a motion's (x, y) length, 31 times over where y < 0 (at its midpoint).

    Path length goes through the gap below the upper disc (y < 0); this
    objective prefers the detour over the top.
    """

    def __init__(self, si: Any) -> None:
        super().__init__(si)

    def stateCost(self, s: Any) -> Any:  # noqa: N802 - OMPL's name
        return self.identityCost()

    def motionCost(self, s1: Any, s2: Any) -> Any:  # noqa: N802 - OMPL's name
        step = math.hypot(s2.getX() - s1.getX(), s2.getY() - s1.getY())
        return ob.Cost(step * (1.0 + 30.0 * max(0.0, -0.5 * (s1.getY() + s2.getY()))))


class _Bottleneck(_WeightedY):
    """Not additive: a path costs its costliest motion (combineCosts = max)."""

    def combineCosts(self, c1: Any, c2: Any) -> Any:  # noqa: N802 - OMPL's name
        return ob.Cost(max(c1.value(), c2.value()))


class _Maximised(_WeightedY):
    """Maximised: a larger cost is better."""

    def isCostBetterThan(self, c1: Any, c2: Any) -> bool:  # noqa: N802 - OMPL's name
        return c1.value() > c2.value()


def _solve_with(objective: Any, planner: Any, ss: Any) -> Any:
    ss.setOptimizationObjective(objective)
    ss.setPlanner(planner)
    return ss.solve(30.0)


@pytest.mark.parametrize("multi", [False, True])
def test_additive_objectives_are_optimised(multi: bool) -> None:
    """A custom motionCost (alone or in a MultiOptimizationObjective) changes the answer."""
    results = {}
    for which in ("length", "objective"):
        ss = PROBLEMS["se2"].setup(batch=True)
        si = ss.getSpaceInformation()
        objective: Any = _WeightedY(si)
        if multi:
            multi_objective = ob.MultiOptimizationObjective(si)
            multi_objective.addObjective(ob.PathLengthOptimizationObjective(si), 0.1)
            multi_objective.addObjective(objective, 1.0)
            objective = multi_objective
        scored = objective
        if which == "length":
            objective = ob.PathLengthOptimizationObjective(si)
        status = _solve_with(objective, BiFMTstar(si, samples=500, seed=4), ss)
        assert status == ob.PlannerStatus.EXACT_SOLUTION
        results[which] = ss.getSolutionPath().cost(scored).value()
    # optimising the objective itself gives a clearly cheaper path under it
    assert results["objective"] < 0.8 * results["length"], results


@pytest.mark.parametrize(
    ("cls", "match"), [(_Bottleneck, "not additive"), (_Maximised, "maximises")]
)
def test_non_additive_objectives_are_refused(cls: Any, match: str, caplog: Any) -> None:
    ss = PROBLEMS["se2"].setup(batch=True)
    si = ss.getSpaceInformation()
    with caplog.at_level(logging.ERROR, logger="detumbler_ompl.planners"):
        status = _solve_with(cls(si), BiFMTstar(si, samples=200, seed=0), ss)
    assert status == ob.PlannerStatus.ABORT
    assert not ss.getProblemDefinition().hasSolution()
    assert match in caplog.text and cls.__name__ in caplog.text


def test_cost_threshold_is_reported(caplog: Any) -> None:
    for threshold, met in ((100.0, True), (0.5, False)):
        ss = PROBLEMS["se2"].setup(batch=True)
        si = ss.getSpaceInformation()
        objective = ob.PathLengthOptimizationObjective(si)
        objective.setCostThreshold(ob.Cost(threshold))
        planner = BiFMTstar(si, samples=300, seed=0)
        with caplog.at_level(logging.INFO, logger="detumbler_ompl.planners"):
            assert _solve_with(objective, planner, ss)
        assert planner.cost_threshold_met is met
        assert ("meets the objective's" if met else "does not meet") in caplog.text
        caplog.clear()
        ss.clear()
        assert planner.cost_threshold_met is None


# --- motion validators ------------------------------------------------------

_LONGEST = 0.25  # the validators below refuse motions longer than this (in x, y)


def _short(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.linalg.norm(b[:, :2] - a[:, :2], axis=1) <= _LONGEST


class _ShortMotions(ob.MotionValidator):
    """A user's own motion validator: valid end state and a short (x, y) step."""

    def __init__(self, si: Any) -> None:
        super().__init__(si)
        self.si = si
        self.calls = 0

    def checkMotion(self, s1: Any, s2: Any, *last_valid: Any) -> bool:  # noqa: N802
        self.calls += 1
        step = math.hypot(s2.getX() - s1.getX(), s2.getY() - s1.getY())
        return step <= _LONGEST and self.si.isValid(s2)


def _steps(ss: Any) -> np.ndarray:
    layout = SpaceLayout(ss.getStateSpace())
    path = layout.path_to_array(ss.getSolutionPath())
    return np.linalg.norm(np.diff(path[:, :2], axis=0), axis=1)


@pytest.mark.parametrize("batch", [False, True])
def test_users_motion_validator_sees_every_motion_check(batch: bool) -> None:
    ss = PROBLEMS["se2"].setup(batch=batch)
    si = ss.getSpaceInformation()
    validator = _ShortMotions(si)
    si.setMotionValidator(validator)
    planner = BiFMTstar(si, samples=800, seed=1)
    ss.setPlanner(planner)
    assert ss.solve(30.0)
    assert validator.calls == planner.last_result.stats.collision_checks > 0
    assert np.all(_steps(ss) <= _LONGEST)


def test_batch_motion_validator_on_the_fast_path_and_for_ompl() -> None:
    p = PROBLEMS["se2"]
    calls: list[int] = []
    failing: list[int] = []

    def segments_free(A: np.ndarray, B: np.ndarray) -> np.ndarray:
        calls.append(A.shape[0])
        ok = _short(A, B) & p.valid_rows(B)
        failing.append(int(not ok.all()))
        return ok

    for planner_class in ("ours", "BFMT"):
        calls.clear()
        ss = p.setup(batch=True)
        si = ss.getSpaceInformation()
        validator = BatchMotionValidator(si, segments_free)
        si.setMotionValidator(validator)
        if planner_class == "ours":
            planner: Any = BiFMTstar(si, samples=800, seed=1)
        else:
            planner = _bfmt(si, 800)
        ss.setPlanner(planner)
        assert ss.solve(30.0)
        assert np.all(_steps(ss) <= _LONGEST)
        assert validator.motion_checks == sum(calls) > 0
        if planner_class == "ours":
            trees = planner.last_result.trees
            assert validator.motion_checks == planner.last_result.stats.collision_checks
            # batches, not one motion per call: a check goes in lazy FMT*'s order in
            # chunks that double while they pass (at most 13 per window, 8 .. 2^15
            # motions), and a chunk with an invalid motion ends its window
            passing = len(calls) - sum(failing)
            assert sum(failing) <= trees.rounds and passing <= 13 * trees.rounds
            assert len(calls) < validator.motion_checks / 4
        else:
            assert max(calls) == 1


def test_deadline_holds_while_finding_metric_neighbours() -> None:
    """SE3 at N = 20000: the brute-force k-nearest search (tens of seconds) polls the condition."""
    SpaceLayout(PROBLEMS["se3"].make_space()).metric.knn(
        np.zeros((3, 7)) + [0, 0, 0, 0, 0, 0, 1], 1
    )
    ss = PROBLEMS["se3"].setup(batch=True)
    planner = BiFMTstar(ss.getSpaceInformation(), samples=20000, seed=0)
    ss.setPlanner(planner)
    ss.setup()
    t0 = time.perf_counter()
    status = planner.solve(0.5)
    elapsed = time.perf_counter() - t0
    assert status == ob.PlannerStatus.TIMEOUT
    assert elapsed < 3.0, elapsed  # unpolled, the search alone takes > 30 s here
