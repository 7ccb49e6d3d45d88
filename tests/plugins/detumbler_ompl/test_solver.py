"""solve() and the planner registry: any problem, any planner, by name."""

from __future__ import annotations

import numpy as np
import pytest
from detumbler_ompl import BiFMTstar, available_planners, make_planner, setup_for, solve
from detumbler_ompl.registry import plugin_planners

from detumbler.errors import InvalidInputError
from detumbler.protocol import PlanStatus


def test_registry_lists_ompl_and_entry_point_planners() -> None:
    names = available_planners()
    for name in ("FMT", "BFMT", "RRTstar", "RRTConnect", "BITstar", "PRMstar", "InformedRRTstar"):
        assert name in names
    assert {"BiFMTstar", "FMTstar"} <= set(plugin_planners())
    assert plugin_planners()["BiFMTstar"].load() is BiFMTstar


def test_unknown_planner_lists_the_known_ones(disc_problem) -> None:
    with pytest.raises(InvalidInputError, match="valid: FMT, BFMT, .*BiFMTstar"):
        solve(disc_problem(), planner="NoSuchPlanner")


def test_make_planner_sets_samples_and_settings(disc_problem) -> None:
    si = setup_for(disc_problem()).getSpaceInformation()
    fmt = make_planner("FMT", si, samples=321, heuristics=True)
    assert fmt.getNumSamples() == 321 and fmt.getHeuristics()
    ours = make_planner("BiFMTstar", si, samples=222, seed=5)
    assert (ours.samples, ours.seed) == (222, 5)
    with pytest.raises(InvalidInputError, match="no setting"):
        make_planner("BFMT", si, warp_speed=True)


@pytest.mark.parametrize("name", ["BiFMTstar", "FMTstar", "BFMT", "RRTConnect"])
def test_solve_returns_a_valid_path(name: str, disc_problem) -> None:
    problem = disc_problem()
    # seed=3 also seeds OMPL's RNG for its planners: the same path in any test order.
    result = solve(problem, planner=name, samples=300, seed=3, time_limit=2.0)
    assert result.status is PlanStatus.EXACT_SOLUTION
    np.testing.assert_allclose(result.path[0], problem.start)
    np.testing.assert_allclose(result.path[-1], problem.goal)
    # OMPL checks motions at discrete states s apart (1 % of the extent here):
    # a segment between two valid states may cut into the disc by the sagitta
    # of a chord of length s, and no more.
    s = 0.01 * np.linalg.norm(problem.upper - problem.lower)
    sagitta = problem.r - np.sqrt(problem.r**2 - (s / 2) ** 2)
    dense = np.vstack(
        [np.linspace(a, b, 500) for a, b in zip(result.path[:-1], result.path[1:], strict=True)]
    )
    assert np.linalg.norm(dense, axis=1).min() > problem.r - sagitta
    length = np.linalg.norm(np.diff(result.path, axis=0), axis=1).sum()
    assert result.cost == pytest.approx(length)
    assert result.extra["planner"] == name
    assert result.stats.state_checks > 0
    # the planner thread's CPU time: no more than the wall time (1 ms clock slack)
    assert 0.0 <= result.extra["cpu_seconds"] <= result.stats.seconds + 1e-3


@pytest.mark.parametrize("name", ["RRTConnect", "BFMT", "BiFMTstar"])
def test_same_seed_same_path(name: str, disc_problem) -> None:
    first = solve(disc_problem(), planner=name, samples=200, seed=5, time_limit=2.0)
    solve(disc_problem(), planner=name, samples=200, seed=6, time_limit=2.0)
    again = solve(disc_problem(), planner=name, samples=200, seed=5, time_limit=2.0)
    np.testing.assert_array_equal(first.path, again.path)


def test_solve_reports_invalid_start(disc_problem) -> None:
    problem = disc_problem()
    problem.start = np.zeros(2)
    result = solve(problem, planner="BiFMTstar", samples=50)
    assert result.status is PlanStatus.INVALID_START
    assert result.path.shape == (0, 2) and result.cost == np.inf


def test_solve_rejects_bad_numbers(disc_problem) -> None:
    with pytest.raises(InvalidInputError, match="samples"):
        solve(disc_problem(), samples=1)
    with pytest.raises(InvalidInputError, match="time_limit"):
        solve(disc_problem(), time_limit=0.0)


def test_problem_resolution_sets_the_motion_check_resolution(disc_problem) -> None:
    problem = disc_problem()
    problem.resolution = 0.01
    si = setup_for(problem).getSpaceInformation()
    assert si.getStateSpace().getLongestValidSegmentLength() == pytest.approx(0.01)


@pytest.mark.parametrize("name", ["BiFMTstar", "FMTstar", "FMT"])
def test_a_problem_with_goals_gives_goal_states(name: str, disc_problem) -> None:
    """``problem.goals`` becomes an ``ob.GoalStates``: behind a disc of radius
    0.5, (0.6, 0) is the nearest goal state but (0.3, 0.98) the cheapest to reach.
    """
    problem = disc_problem(r=0.5)
    problem.goals = np.array([[0.6, 0.0], [0.3, 0.98], [0.9, -0.9]])
    ss = setup_for(problem)
    goal = ss.getProblemDefinition().getGoal()
    assert goal.getStateCount() == 3
    result = solve(problem, planner=name, samples=1000, seed=1, time_limit=10.0)
    assert result.status is PlanStatus.EXACT_SOLUTION
    np.testing.assert_allclose(result.path[-1], [0.3, 0.98])
    problem.goals = np.zeros((0, 2))
    with pytest.raises(InvalidInputError, match="goals"):
        setup_for(problem)


@pytest.mark.parametrize("name", ["BiFMTstar", "FMTstar"])
def test_both_paths_report_the_samples_drawn(name: str, disc_problem) -> None:
    """solve() reports the samples the core drew, as the native planner does."""
    from detumbler.planning.bifmt import BiFMTStar, FMTStar

    core = {"BiFMTstar": BiFMTStar, "FMTstar": FMTStar}[name]
    problem = disc_problem()
    native = core(samples=300, seed=3).plan(problem)
    through_ompl = solve(problem, planner=name, samples=300, seed=3, time_limit=5.0)
    assert through_ompl.stats.samples == native.stats.samples == 300
    problem.start = np.zeros(2)  # inside the disc: nothing is sampled
    native = core(samples=300, seed=3).plan(problem)
    through_ompl = solve(problem, planner=name, samples=300, seed=3, time_limit=5.0)
    assert native.status is through_ompl.status is PlanStatus.INVALID_START
    assert through_ompl.stats.samples == native.stats.samples == 0


def test_samples_are_checked_by_the_one_rule(disc_problem) -> None:
    """OMPL's FMT and our planners refuse a bad N with the same message."""
    for name in ("FMT", "BiFMTstar"):
        with pytest.raises(InvalidInputError, match=r"samples must be an integer in \[2, 10+\]"):
            solve(disc_problem(), planner=name, samples=1)
