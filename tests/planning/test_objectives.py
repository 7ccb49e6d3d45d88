"""Objectives: path length and the integrated tr(J J^T) of the paper (section 3.2)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from detumbler.errors import InvalidInputError
from detumbler.model.dh import DHChain
from detumbler.params import lock_wrist
from detumbler.planning.objectives import JacobianTrace, Objective, PathLength, paper_jacobians
from detumbler.planning.problem import DeploymentProblem


def test_path_length() -> None:
    pl = PathLength()
    assert isinstance(pl, Objective)
    np.testing.assert_allclose(pl.edge_costs(np.zeros((2, 3)), np.eye(3)[:2] * 2), [2, 2])
    assert pl.path_cost([[0, 0], [3, 4], [3, 5]]) == pytest.approx(6.0)
    assert pl.path_cost([[0, 0]]) == 0.0


def test_path_length_path_cost_is_the_sum_of_its_edge_costs_bit_for_bit() -> None:
    rng = np.random.default_rng(4)
    pl = PathLength()
    for k in (2, 3, 17, 200):
        P = rng.normal(size=(k, 6))
        assert pl.path_cost(P) == float(np.sum(pl.edge_costs(P[:-1], P[1:])))
    with pytest.raises(InvalidInputError, match="path"):
        pl.path_cost(np.zeros((2, 3, 1)))

    class Doubled(PathLength):
        def edge_costs(self, A: np.ndarray, B: np.ndarray) -> np.ndarray:
            return 2.0 * super().edge_costs(A, B)

    assert Doubled().path_cost([[0, 0], [3, 4]]) == pytest.approx(10.0)


def test_jacobian_trace_constant_integrand_is_exact() -> None:
    # J = 2 I everywhere: tr(J J^T) = 24, so a segment costs 24 L
    obj = JacobianTrace(lambda q: 2 * np.eye(6))
    A = np.zeros((1, 6))
    B = np.full((1, 6), 0.5)
    np.testing.assert_allclose(obj.edge_costs(A, B), 24 * np.linalg.norm(B - A))


def test_jacobian_trace_matches_fine_quadrature_on_the_paper_chain() -> None:
    chain = DHChain.paper()
    p = DeploymentProblem.paper()
    obj = JacobianTrace(chain.jacobian, lift=p.to_full, nodes=3)
    fine = JacobianTrace(chain.jacobian, lift=p.to_full, nodes=24)
    A = np.array([[0.1, 0.2, 0.3], [0.5, 1.2, -0.5]])
    B = np.array([[0.2, 0.4, 0.5], [0.4, 1.0, 0.2]])
    # tr(J J^T) is smooth: 3 Gauss points are within 1e-4 relative on these short edges
    np.testing.assert_allclose(obj.edge_costs(A, B), fine.edge_costs(A, B), rtol=1e-4)
    # symmetric, additive
    np.testing.assert_allclose(obj.edge_costs(A, B), obj.edge_costs(B, A))
    path = np.vstack([A[0], B[0], B[1]])
    assert obj.path_cost(path) == pytest.approx(float(np.sum(obj.edge_costs(path[:-1], path[1:]))))


def test_jacobian_trace_batch_equals_single() -> None:
    chain = DHChain.paper()
    p = DeploymentProblem.paper()

    def batch(Q6: np.ndarray) -> np.ndarray:
        return np.array([chain.jacobian(q) for q in Q6])

    a = JacobianTrace(chain.jacobian, lift=p.to_full)
    b = JacobianTrace(batch_jacobian=batch, lift=p.to_full)
    Q = np.array([[0.0, 0.5, 0.5], [1.0, 1.0, -0.5]])
    np.testing.assert_allclose(a.trace(Q), b.trace(Q))
    # q1 turns the whole arm about joint 1's axis: tr(J J^T) does not depend on it
    np.testing.assert_allclose(a.trace(Q + [[math.pi / 3, 0, 0]] * 2), a.trace(Q), rtol=1e-12)


def test_paper_batch_jacobian_matches_pinocchio() -> None:
    # Independent computation: Pinocchio's frame Jacobian on the generated URDF (1e-12).
    import pinocchio as pin

    from detumbler.model.robot import TIP_FRAME, load_robot

    robot = load_robot()
    fid = robot.model.getFrameId(TIP_FRAME)
    Q = np.random.default_rng(2).uniform(-np.pi, np.pi, (20, 6))
    want = [
        pin.computeFrameJacobian(robot.model, robot.data, q, fid, pin.LOCAL_WORLD_ALIGNED)
        for q in Q
    ]
    np.testing.assert_allclose(paper_jacobians(Q), want, atol=1e-12)
    # The problem's objective lifts (q1, q2, q3) with the locked wrist, eq. (26).
    default = JacobianTrace.for_problem(DeploymentProblem.paper())
    locked = lock_wrist(Q[:, :3])
    want_trace = [
        np.sum(
            pin.computeFrameJacobian(robot.model, robot.data, q, fid, pin.LOCAL_WORLD_ALIGNED) ** 2
        )
        for q in locked
    ]
    np.testing.assert_allclose(default.trace(Q[:, :3]), want_trace, rtol=1e-12)


def test_bad_arguments() -> None:
    with pytest.raises(InvalidInputError, match="at most one"):
        JacobianTrace(lambda q: np.eye(6), batch_jacobian=lambda Q: np.eye(6)[None])
    with pytest.raises(InvalidInputError, match="nodes"):
        JacobianTrace(lambda q: np.eye(6), nodes=0)
    with pytest.raises(InvalidInputError, match="path"):
        PathLength().path_cost([1.0, 2.0])


@pytest.mark.parametrize("objective", [PathLength(), JacobianTrace()])
def test_segments_must_be_two_arrays_of_one_shape(objective: Objective) -> None:
    A = np.zeros((2, 6))
    with pytest.raises(InvalidInputError, match=r"A must be an \(n, d\) array, got shape \(6,\)"):
        objective.edge_costs(np.zeros(6), np.zeros(6))
    with pytest.raises(InvalidInputError, match=r"B must be an \(n, 6\) array, got shape \(2, 3\)"):
        objective.edge_costs(A, np.zeros((2, 3)))
    with pytest.raises(
        InvalidInputError, match=r"equal shapes \(m, 6\), got \(2, 6\) and \(1, 6\)"
    ):
        objective.edge_costs(A, A[:1])
    with pytest.raises(
        InvalidInputError, match=r"path must be an \(n, d\) array, got shape \(2, 6, 1\)"
    ):
        objective.path_cost(np.zeros((2, 6, 1)))
    assert objective.edge_costs(A[:0], A[:0]).shape == (0,)


def test_jacobian_trace_checks_states_lift_and_jacobian() -> None:
    """Before: (n, 3) states without a lift, a (6,) state or a (36,) Jacobian were reshaped."""
    with pytest.raises(InvalidInputError, match=r"Q6 must be an \(n, 6\) array, got shape \(6,\)"):
        paper_jacobians(np.zeros(6))
    with pytest.raises(
        InvalidInputError, match=r"Q must be an \(n, 6\) array .* got shape \(2, 3\)"
    ):
        JacobianTrace().trace(np.zeros((2, 3)))
    with pytest.raises(
        InvalidInputError, match=r"lift must map \(2, d\) to \(2, 6\), got shape \(4, 3\)"
    ):
        JacobianTrace(lift=lambda Q: Q.reshape(-1, 3)).trace(np.zeros((2, 6)))
    flat = JacobianTrace(lambda q: np.eye(6).ravel())
    with pytest.raises(
        InvalidInputError, match=r"\(6, 6\) per state, \(2, 6, 6\) in all, got shape \(2, 36\)"
    ):
        flat.trace(np.zeros((2, 6)))
    assert JacobianTrace(lambda q: np.eye(6)).trace(np.zeros((0, 6))).shape == (0,)


def test_eq10_columns_price_three_more_per_unit_length() -> None:
    problem = DeploymentProblem.paper()
    arm = JacobianTrace.for_problem(problem)
    eq10 = JacobianTrace.for_problem(problem, columns="eq10")
    rng = np.random.default_rng(7)
    A, B = rng.uniform(-1, 1, (40, 3)), rng.uniform(-1, 1, (40, 3))
    L = np.linalg.norm(B - A, axis=1)
    np.testing.assert_allclose(eq10.edge_costs(A, B), arm.edge_costs(A, B) + 3.0 * L, rtol=1e-12)
    assert eq10.columns == "eq10" and arm.columns == "arm"
    assert "columns='eq10'" in repr(eq10) and repr(arm) == "JacobianTrace(nodes=3)"
    from detumbler.planning.objectives import make_objective

    named = make_objective("jacobian-trace-eq10", problem)
    np.testing.assert_array_equal(named.edge_costs(A, B), eq10.edge_costs(A, B))


def test_eq10_columns_are_validated() -> None:
    with pytest.raises(InvalidInputError, match="columns must be one of arm, eq10, got 'all'"):
        JacobianTrace(columns="all")
    with pytest.raises(InvalidInputError, match="paper chain's Jacobian"):
        JacobianTrace(batch_jacobian=paper_jacobians, columns="eq10")
