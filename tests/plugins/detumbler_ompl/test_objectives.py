"""OMPL objectives that agree with detumbler's objectives."""

from __future__ import annotations

import numpy as np
import ompl.base as ob
import pytest
from detumbler_ompl import CoreObjective, ompl_objective, setup_for, solve
from detumbler_ompl.objectives import OMPLObjectiveAsCore, core_for_pdef

from detumbler.errors import InvalidInputError
from detumbler.model.dh import DHChain
from detumbler.planning.objectives import JacobianTrace, PlatformDisturbance
from detumbler.planning.problem import DeploymentProblem


class _Weighted:
    """A core-style objective: weighted Euclidean edge cost."""

    def __init__(self) -> None:
        self.w = np.array([1.0, 3.0])

    def edge_costs(self, A: np.ndarray, B: np.ndarray) -> np.ndarray:
        return np.linalg.norm((B - A) * self.w, axis=1)


def _states(ss: object, X: np.ndarray) -> list:
    out = []
    for x in X:
        s = ss.getStateSpace().allocState()
        s[0], s[1] = x
        out.append(s)
    return out


def test_core_objective_motion_cost_is_the_core_edge_cost(disc_problem, simple_setup) -> None:
    ss = simple_setup(disc_problem())
    si = ss.getSpaceInformation()
    core = _Weighted()
    objective = CoreObjective(si, core, "weighted")
    rng = np.random.default_rng(0)
    A, B = rng.uniform(-1, 1, (20, 2)), rng.uniform(-1, 1, (20, 2))
    got = [
        objective.motionCost(a, b).value()
        for a, b in zip(_states(ss, A), _states(ss, B), strict=True)
    ]
    np.testing.assert_allclose(got, core.edge_costs(A, B), rtol=0, atol=1e-12)
    assert objective.stateCost(_states(ss, A[:1])[0]).value() == 0.0


def test_pdef_objective_maps_back_to_the_core(disc_problem, simple_setup) -> None:
    ss = simple_setup(disc_problem())
    si, pdef = ss.getSpaceInformation(), ss.getProblemDefinition()
    assert core_for_pdef(si, pdef) is None
    ss.setOptimizationObjective(ob.PathLengthOptimizationObjective(si))
    assert core_for_pdef(si, pdef) is None
    core = _Weighted()
    ss.setOptimizationObjective(CoreObjective(si, core))
    assert core_for_pdef(si, pdef) is core


def test_foreign_ompl_objective_becomes_a_core_objective(disc_problem, simple_setup) -> None:
    ss = simple_setup(disc_problem())
    si = ss.getSpaceInformation()
    wrapped = OMPLObjectiveAsCore(si, ob.PathLengthOptimizationObjective(si))
    path = np.array([[0.0, 0.0], [0.3, 0.4], [0.3, 1.0]])
    assert wrapped.path_cost(path) == pytest.approx(1.1)


def test_unknown_objective_lists_the_valid_ones(disc_problem, simple_setup) -> None:
    ss = simple_setup(disc_problem())
    with pytest.raises(InvalidInputError, match="length, jacobian-trace"):
        ompl_objective(ss.getSpaceInformation(), "energy")


def test_jacobian_trace_objective_matches_core() -> None:
    problem = DeploymentProblem.paper(validity="analytic")
    ss = setup_for(problem, objective="jacobian-trace")
    objective = ss.getOptimizationObjective()
    assert isinstance(objective, CoreObjective)
    assert isinstance(objective.core, JacobianTrace)
    # The same numbers as the core objective built from DHChain.jacobian directly.
    reference = JacobianTrace(DHChain.paper().jacobian, lift=problem.to_full)
    rng = np.random.default_rng(1)
    A = rng.uniform(problem.lower, problem.upper, (10, 3))
    B = rng.uniform(problem.lower, problem.upper, (10, 3))
    space = ss.getStateSpace()
    got = []
    for a, b in zip(A, B, strict=True):
        sa, sb = space.allocState(), space.allocState()
        for i in range(3):
            sa[i], sb[i] = a[i], b[i]
        got.append(objective.motionCost(sa, sb).value())
    np.testing.assert_allclose(got, reference.edge_costs(A, B), rtol=1e-12)
    np.testing.assert_allclose(got, objective.core.edge_costs(A, B), rtol=1e-12)


def test_our_planner_optimises_the_ompl_objective() -> None:
    problem = DeploymentProblem.paper(validity="analytic")
    result = solve(problem, planner="BiFMTstar", samples=200, seed=0, objective="jacobian-trace")
    assert result.solved
    reference = JacobianTrace(DHChain.paper().jacobian, lift=problem.to_full)
    # OMPL's cost of the returned path is the core objective's cost of it.
    assert result.cost == pytest.approx(reference.path_cost(result.path), rel=1e-12)


def test_jacobian_trace_needs_the_arm_dimension(disc_problem, simple_setup) -> None:
    ss = simple_setup(disc_problem())
    with pytest.raises(InvalidInputError, match="6-D states or a to_full"):
        ompl_objective(ss.getSpaceInformation(), "jacobian-trace", disc_problem())


def test_platform_disturbance_objective_for_ompl_planners() -> None:
    problem = DeploymentProblem.paper(validity="analytic")
    ss = setup_for(problem, objective="platform-disturbance", objective_options={"weight": 5.0})
    objective = ss.getOptimizationObjective()
    assert isinstance(objective, CoreObjective)
    assert isinstance(objective.core, PlatformDisturbance)
    assert objective.core.weight == 5.0
    # An OMPL planner (FMT) and ours optimise the same numbers.
    for planner in ("FMT", "BiFMTstar"):
        result = solve(
            problem,
            planner=planner,
            samples=200,
            seed=0,
            time_limit=600.0,  # a safety net: the plan takes well under a second
            objective="platform-disturbance",
            objective_options={"weight": 5.0},
        )
        assert result.solved
        reference = PlatformDisturbance.for_problem(problem, weight=5.0)
        assert result.cost == pytest.approx(reference.path_cost(result.path), rel=1e-9)


def test_setup_takes_the_objective_of_a_benchmark_query() -> None:
    problem = DeploymentProblem.paper(validity="analytic")

    class Query:
        lower, upper, start, goal = problem.lower, problem.upper, problem.start, problem.goal
        states_free, to_full = problem.states_free, problem.to_full
        objective, objective_options = "platform-disturbance", {"weight": 2.0}

    objective = setup_for(Query()).getOptimizationObjective()
    assert isinstance(objective, CoreObjective)
    assert objective.core.weight == 2.0


def test_length_objective_takes_no_options(disc_problem, simple_setup) -> None:
    ss = simple_setup(disc_problem())
    with pytest.raises(InvalidInputError, match="no options"):
        ompl_objective(ss.getSpaceInformation(), "length", None, weight=1.0)
