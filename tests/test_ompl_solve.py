"""solve() and the planner registry: any problem, any planner, by name."""

from __future__ import annotations

import numpy as np
import pytest
from _ompl_fixtures import DiscProblem, ensure_core
from detumbler_ompl import BiFMTstar, available_planners, make_planner, setup_for, solve
from detumbler_ompl.registry import plugin_planners

from detumbler.errors import InvalidInputError
from detumbler.protocol import PlanStatus

ensure_core()


def test_registry_lists_ompl_and_entry_point_planners() -> None:
    names = available_planners()
    for name in ("FMT", "BFMT", "RRTstar", "RRTConnect", "BITstar", "PRMstar", "InformedRRTstar"):
        assert name in names
    assert {"BiFMTstar", "FMTstar"} <= set(plugin_planners())
    assert plugin_planners()["BiFMTstar"].load() is BiFMTstar


def test_unknown_planner_lists_the_known_ones() -> None:
    with pytest.raises(InvalidInputError, match="valid: FMT, BFMT, .*BiFMTstar"):
        solve(DiscProblem(), planner="NoSuchPlanner")


def test_make_planner_sets_samples_and_settings() -> None:
    si = setup_for(DiscProblem()).getSpaceInformation()
    fmt = make_planner("FMT", si, samples=321, heuristics=True)
    assert fmt.getNumSamples() == 321 and fmt.getHeuristics()
    ours = make_planner("BiFMTstar", si, samples=222, seed=5)
    assert (ours.samples, ours.seed) == (222, 5)
    with pytest.raises(InvalidInputError, match="no setting"):
        make_planner("BFMT", si, warp_speed=True)


@pytest.mark.parametrize("name", ["BiFMTstar", "FMTstar", "BFMT", "RRTConnect"])
def test_solve_returns_a_valid_path(name: str) -> None:
    problem = DiscProblem()
    result = solve(problem, planner=name, samples=300, seed=3, time_limit=2.0)
    assert result.status is PlanStatus.EXACT_SOLUTION
    np.testing.assert_allclose(result.path[0], problem.start)
    np.testing.assert_allclose(result.path[-1], problem.goal)
    dense = np.vstack(
        [np.linspace(a, b, 200) for a, b in zip(result.path[:-1], result.path[1:], strict=True)]
    )
    assert problem.is_valid(dense).all()
    length = np.linalg.norm(np.diff(result.path, axis=0), axis=1).sum()
    assert result.cost == pytest.approx(length)
    assert result.extra["planner"] == name
    assert result.stats.state_checks > 0


def test_solve_reports_invalid_start() -> None:
    problem = DiscProblem()
    problem.start = np.zeros(2)
    result = solve(problem, planner="BiFMTstar", samples=50)
    assert result.status is PlanStatus.INVALID_START
    assert result.path.shape == (0, 2) and result.cost == np.inf


def test_solve_rejects_bad_numbers() -> None:
    with pytest.raises(InvalidInputError, match="samples"):
        solve(DiscProblem(), samples=1)
    with pytest.raises(InvalidInputError, match="time_limit"):
        solve(DiscProblem(), time_limit=0.0)


def test_problem_resolution_sets_the_motion_check_resolution() -> None:
    problem = DiscProblem()
    problem.resolution = 0.01
    si = setup_for(problem).getSpaceInformation()
    assert si.getStateSpace().getLongestValidSegmentLength() == pytest.approx(0.01)
