"""The per-state path: OMPL's own checks, each state and edge at most once."""

from __future__ import annotations

from collections import Counter
from typing import Any

import numpy as np
import ompl.base as ob
import ompl.geometric as og
import pytest
from detumbler_ompl import BiFMTstar, FMTstar, OMPLProblem


def _recording_setup(space: Any, read: Any, start: list[float], goal: list[float], fill: Any):
    """A SimpleSetup on ``space`` whose plain checker (disc of radius 0.3) records each state."""
    ss = og.SimpleSetup(space)
    seen: list[tuple[float, ...]] = []

    def check(state: Any) -> bool:
        q = read(state)
        seen.append(tuple(q))
        return bool(np.hypot(q[0], q[1]) > 0.3)

    ss.setStateValidityChecker(check)
    s, g = space.allocState(), space.allocState()
    fill(s, start)
    fill(g, goal)
    ss.setStartAndGoalStates(s, g)
    ss._keep = (space, s, g, check)
    ss.getSpaceInformation().setup()
    return ss, seen


def _real2() -> tuple[Any, Any, Any]:
    space = ob.RealVectorStateSpace(2)
    space.setBounds(-1.0, 1.0)

    def fill(s: Any, x: list[float]) -> None:
        s[0], s[1] = x

    return space, lambda s: [s[0], s[1]], fill


def _se2() -> tuple[Any, Any, Any]:
    space = ob.SE2StateSpace()
    bounds = ob.RealVectorBounds(2)
    bounds.setLow(-1.0)
    bounds.setHigh(1.0)
    space.setBounds(bounds)

    def fill(s: Any, x: list[float]) -> None:
        s.setXY(x[0], x[1])
        s.setYaw(x[2])

    return space, lambda s: [s.getX(), s.getY(), s.getYaw()], fill


@pytest.mark.parametrize("make", [_real2, _se2], ids=["real", "se2"])
def test_motion_checks_are_ompl_check_motion_state_for_state(make) -> None:
    """Same verdicts and, for an unknown end state, the same states in the same order."""
    space, read, fill = make()
    d = 2 if isinstance(space, ob.RealVectorStateSpace) else 3
    start, goal = [-0.8, 0.0, 0.0][:d], [0.8, 0.0, 0.0][:d]
    ss, seen = _recording_setup(space, read, start, goal, fill)
    si = ss.getSpaceInformation()
    problem = OMPLProblem(si, ss.getProblemDefinition(), batch=False)
    rng = np.random.default_rng(5)
    A = rng.uniform(-1.0, 1.0, (60, d))
    B = rng.uniform(-1.0, 1.0, (60, d))
    B[:10, 1] = 0.3 + 1e-9  # grazing the disc
    a, b = space.allocState(), space.allocState()
    for i in range(A.shape[0]):
        seen.clear()
        fill(a, A[i].tolist())
        fill(b, B[i].tolist())
        expected = si.checkMotion(a, b)
        ompl_states = list(seen)
        seen.clear()
        got = problem.segments_free(A[i : i + 1], B[i : i + 1])[0]
        assert got == expected
        assert seen == ompl_states


def test_no_state_or_edge_is_checked_twice() -> None:
    """Start, goals, samples and edges (also reversed, also asked again) go to OMPL once."""
    space, read, fill = _real2()
    ss, seen = _recording_setup(space, read, [-0.8, 0.0], [0.8, 0.0], fill)
    problem = OMPLProblem(ss.getSpaceInformation(), ss.getProblemDefinition(), batch=False)
    seen.clear()  # PlannerInputStates checked the start and goal once
    assert problem.states_free(np.array([[-0.8, 0.0], [0.8, 0.0]])).all()
    assert seen == []
    A = np.array([[-0.8, 0.0], [-0.8, 0.0], [0.5, 0.5]])
    B = np.array([[-0.5, 0.5], [0.8, 0.0], [-0.5, 0.5]])
    first = problem.segments_free(A, B)
    np.testing.assert_array_equal(first, [True, False, True])
    count = len(seen)
    again = problem.segments_free(B[::-1], A[::-1])  # reversed and repeated
    np.testing.assert_array_equal(again, first[::-1])
    assert len(seen) == count
    assert len(set(seen)) == len(seen)


@pytest.mark.parametrize("planner", [BiFMTstar, FMTstar])
def test_per_state_plan_is_the_batch_plan_and_checks_as_ompl(
    planner, disc_problem, simple_setup
) -> None:
    """Fixed seed: the per-state path gives the batch path's path. Its motions go to
    OMPL's ``checkMotion`` (C++), which checks the end state again: the only repeats
    are those ends, at most one per motion, and no motion is checked twice.
    """
    space, read, fill = _real2()
    ss, seen = _recording_setup(space, read, [-0.8, 0.0], [0.8, 0.0], fill)
    si = ss.getSpaceInformation()
    slow = planner(si, samples=300, seed=7, batch=False)
    ss.setPlanner(slow)
    ss.setup()
    assert slow.solve(10.0) == ob.PlannerStatus.EXACT_SOLUTION
    assert len(seen) > 300 and slow.last_result is not None
    sampled = set(map(tuple, slow.last_result.trees.samples.tolist()))
    repeats = Counter(seen)
    assert all(q in sampled for q, times in repeats.items() if times > 1)  # ends only
    assert sum(times - 1 for times in repeats.values()) <= slow.last_result.stats.collision_checks
    fast_ss = simple_setup(disc_problem())
    fast = planner(fast_ss.getSpaceInformation(), samples=300, seed=7)
    fast_ss.setPlanner(fast)
    fast_ss.setup()
    assert fast.solve(10.0) == ob.PlannerStatus.EXACT_SOLUTION
    assert slow.last_result is not None and fast.last_result is not None
    np.testing.assert_array_equal(slow.last_result.path, fast.last_result.path)
    assert slow.last_result.cost == fast.last_result.cost
