"""PlatformDisturbance: the platform rotation travelled along a path (beyond the paper).

Tolerances: 1e-5 relative between 3-point Gauss-Legendre and a 4001-point
trapezoid of |omega_b| computed with Pinocchio's crba Jacobian (an independent
route; edges of at most 0.3 rad, smooth integrand); 1e-12 for exact identities
(symmetry, the weighted sum, the two Jacobian back-ends).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from detumbler.dynamics.generalized_jacobian import (
    pinocchio_base_jacobian,
    pinocchio_base_jacobians,
)
from detumbler.errors import InvalidInputError
from detumbler.model.robot import load_robot
from detumbler.planning.bifmt import BiFMTStar
from detumbler.planning.objectives import (
    OBJECTIVES,
    JacobianTrace,
    PathLength,
    PlatformDisturbance,
    make_objective,
)
from detumbler.planning.problem import DeploymentProblem

PROBLEM = DeploymentProblem.paper()
A = np.array([[0.1, 0.2, 0.3], [0.5, 1.2, -0.5], [-0.4, 2.0, 0.6]])
B = np.array([[0.2, 0.4, 0.5], [0.4, 1.0, -0.3], [-0.2, 1.8, 0.8]])


def test_disturbance_equals_a_fine_trapezoid_with_pinocchio() -> None:
    obj = PlatformDisturbance.for_problem(PROBLEM)
    robot = load_robot("floating")
    q = robot.neutral()
    t = np.linspace(0.0, 1.0, 4001)
    for a, b, got in zip(A, B, obj.disturbance(A, B), strict=True):
        rates = []
        for s in t:
            q[7:] = PROBLEM.to_full(a + s * (b - a))
            Jw = pinocchio_base_jacobian(robot.model, robot.data, q)[3:]
            rates.append(np.linalg.norm(Jw[:, :3] @ (b - a)))
        expected = np.trapezoid(rates, t)
        assert got == pytest.approx(expected, rel=1e-5)
        assert got > 1e-3  # these motions do turn the platform


def test_weighted_sum_symmetry_and_heuristic_bound() -> None:
    pure = PlatformDisturbance.for_problem(PROBLEM)
    mixed = PlatformDisturbance.for_problem(PROBLEM, weight=7.0)
    D = pure.edge_costs(A, B)
    L = np.linalg.norm(B - A, axis=1)
    np.testing.assert_allclose(mixed.edge_costs(A, B), L + 7.0 * D, rtol=1e-12)
    np.testing.assert_allclose(pure.edge_costs(B, A), D, rtol=1e-12)
    assert pure.cost_per_length == 0.0  # disturbance alone: no length bound
    assert mixed.cost_per_length == 1.0
    assert np.all(mixed.edge_costs(A, B) >= L)  # so length is an admissible heuristic
    zero = PlatformDisturbance.for_problem(PROBLEM, weight=0.0)
    np.testing.assert_allclose(zero.edge_costs(A, B), L, rtol=1e-12)


def test_pinocchio_backend_gives_the_same_costs() -> None:
    robot = load_robot("floating")
    default = PlatformDisturbance.for_problem(PROBLEM)
    pin_obj = PlatformDisturbance.for_problem(
        PROBLEM, batch_jacobian=pinocchio_base_jacobians(robot.model)
    )
    np.testing.assert_allclose(pin_obj.edge_costs(A, B), default.edge_costs(A, B), rtol=1e-12)


def test_other_platform_parameters_reach_the_objective() -> None:
    from detumbler.params import PAPER

    params = PAPER.with_platform(inertia_scale=0.8, panel_offset=2.2)
    ours = PlatformDisturbance.for_problem(PROBLEM, params=params)
    robot = load_robot("floating", params=params)
    pin_obj = PlatformDisturbance.for_problem(
        PROBLEM, batch_jacobian=pinocchio_base_jacobians(robot.model)
    )
    np.testing.assert_allclose(ours.edge_costs(A, B), pin_obj.edge_costs(A, B), rtol=1e-10)
    default = PlatformDisturbance.for_problem(PROBLEM)
    assert np.abs(ours.edge_costs(A, B) - default.edge_costs(A, B)).max() > 1e-6
    with pytest.raises(InvalidInputError, match="params= or batch_jacobian="):
        PlatformDisturbance(params=params, batch_jacobian=pinocchio_base_jacobians(robot.model))


def test_six_joint_states_without_lift() -> None:
    obj = PlatformDisturbance()
    a6 = PROBLEM.to_full(A)
    b6 = PROBLEM.to_full(B)
    lifted = PlatformDisturbance.for_problem(PROBLEM)
    np.testing.assert_allclose(obj.edge_costs(a6, b6), lifted.edge_costs(A, B), rtol=1e-12)


def test_planner_trades_length_for_less_platform_rotation() -> None:
    length = BiFMTStar(samples=300, seed=0).plan(PROBLEM)
    dist = BiFMTStar(samples=300, seed=0, objective=make_objective("platform-disturbance", PROBLEM))
    quiet = dist.plan(PROBLEM)
    assert length.solved and quiet.solved
    pure = PlatformDisturbance.for_problem(PROBLEM)
    assert pure.path_cost(quiet.path) < pure.path_cost(length.path)
    assert PathLength().path_cost(quiet.path) >= PathLength().path_cost(length.path) - 1e-9


def test_registry_names_and_options() -> None:
    assert set(OBJECTIVES) == {
        "length",
        "jacobian-trace",
        "jacobian-trace-eq10",
        "platform-disturbance",
    }
    assert isinstance(make_objective("length"), PathLength)
    assert isinstance(make_objective("jacobian-trace", PROBLEM), JacobianTrace)
    obj = make_objective("platform-disturbance", PROBLEM, weight=math.inf)
    assert isinstance(obj, PlatformDisturbance) and math.isinf(obj.weight)
    with pytest.raises(InvalidInputError, match="valid: length, jacobian-trace"):
        make_objective("energy", PROBLEM)
    with pytest.raises(InvalidInputError, match="bad options"):
        make_objective("length", PROBLEM, weight=3.0)


@pytest.mark.parametrize("weight", [-1.0, math.nan])
def test_bad_weight_is_refused(weight: float) -> None:
    with pytest.raises(InvalidInputError, match="weight must be >= 0"):
        PlatformDisturbance(weight)


def test_bad_nodes_and_shapes_are_refused() -> None:
    with pytest.raises(InvalidInputError, match="nodes"):
        PlatformDisturbance(nodes=0)
    with pytest.raises(InvalidInputError):
        PlatformDisturbance.for_problem(PROBLEM).edge_costs(A, B[:2])


def test_cli_names_match_the_registry() -> None:
    from detumbler.planning.objective_names import OBJECTIVE_NAMES

    assert tuple(OBJECTIVES) == OBJECTIVE_NAMES
