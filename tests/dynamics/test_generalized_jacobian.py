"""The generalized Jacobian J_b(q): three computations and the simulated platform.

Tolerances: 1e-12 between the hand-derived batch, the hand-derived single
configuration and Pinocchio's crba and ccrba routes (all exact linear algebra,
entries of J_b are below 0.3); 1e-7 [m/s, rad/s] between J_b qd and central
finite differences (step 1e-4 s, error O(h^2) ~ 1e-9) of the platform pose
from Pinocchio's free-flyer ABA simulation, which integrates the platform
twist from the dynamics instead of the momentum condition.
"""

import numpy as np
import pinocchio as pin
import pytest

from detumbler.dynamics.generalized_jacobian import (
    centroidal_base_jacobian,
    check_free_flyer,
    paper_base_jacobians,
    pinocchio_base_jacobian,
    pinocchio_base_jacobians,
)
from detumbler.dynamics.lagrangian_floating import FloatingLagrangianArm
from detumbler.dynamics.simulation import simulate
from detumbler.errors import InvalidInputError, ModelError
from detumbler.model.robot import load_robot

ROBOT = load_robot("floating")
Q = np.random.default_rng(13).uniform(-np.pi, np.pi, (40, 6))


def test_hand_batch_equals_single_and_pinocchio_crba_and_ccrba() -> None:
    J = paper_base_jacobians(Q)
    assert J.shape == (40, 6, 6)
    arm = FloatingLagrangianArm()
    q = ROBOT.neutral()
    for i, row in enumerate(Q):
        q[7:] = row
        assert np.abs(J[i] - arm.base_jacobian(row)).max() < 1e-12
        assert np.abs(J[i] - pinocchio_base_jacobian(ROBOT.model, ROBOT.data, q)).max() < 1e-12
        assert np.abs(J[i] - centroidal_base_jacobian(ROBOT.model, ROBOT.data, q)).max() < 1e-12
    assert np.abs(pinocchio_base_jacobians(ROBOT.model)(Q[:5]) - J[:5]).max() < 1e-12


def test_numpy_batch_equals_the_compiled_kernel_and_pinocchio() -> None:
    # the attitude report's route (no compiling) against the planners' (numba)
    J = paper_base_jacobians(Q, compiled=False)
    assert J.shape == (40, 6, 6)
    assert np.abs(J - paper_base_jacobians(Q)).max() < 1e-12
    assert np.abs(J[:5] - pinocchio_base_jacobians(ROBOT.model)(Q[:5])).max() < 1e-12
    assert np.abs(paper_base_jacobians(Q[:1], compiled=False) - J[:1]).max() < 1e-12  # batch of 1


def test_jacobian_does_not_depend_on_the_platform_pose() -> None:
    q = ROBOT.neutral()
    q[7:] = Q[0]
    J0 = pinocchio_base_jacobian(ROBOT.model, ROBOT.data, q)
    quat = np.array([0.3, -0.5, 0.1, 0.8])
    q[:7] = np.concatenate([[1.0, -2.0, 0.5], quat / np.linalg.norm(quat)])
    assert np.abs(pinocchio_base_jacobian(ROBOT.model, ROBOT.data, q) - J0).max() < 1e-12


def test_zero_momentum_with_the_jacobian_twist() -> None:
    q = ROBOT.neutral()
    q[7:] = Q[1]
    qd = np.array([0.3, -0.2, 0.5, 0.1, -0.4, 0.2])
    v = np.concatenate([paper_base_jacobians(Q[1:2])[0] @ qd, qd])
    h = pin.computeCentroidalMomentum(ROBOT.model, ROBOT.data, q, v)
    assert np.abs(h.vector).max() < 1e-12


def test_jacobian_twist_equals_finite_differences_of_the_simulated_platform() -> None:
    h = 1e-4
    t = np.arange(0.0, 1.0 + h / 2, h)
    sim = simulate(
        [0.2, 0.7, 1.1, 0.3, 1.4, -0.2],
        [0.05, -0.1, 0.2, 0.1, -0.05, 0.15],
        [0.5, -0.3, 0.4, 0.1, 0.2, -0.1],
        1.0,
        model="pinocchio",
        base="floating",
        t_eval=t,
    )
    assert sim.base_q is not None
    pose = sim.base_q
    idx = np.arange(1, t.shape[0] - 1, 500)
    J = paper_base_jacobians(sim.q[idx])
    for k, i in enumerate(idx):
        x, y, z, w = pose[i, 3:7]
        dquat = (pose[i + 1, 3:7] - pose[i - 1, 3:7]) / (2 * h)
        # body angular velocity: omega = 2 vec(conj(quat) * dquat)
        conj = np.array([-x, -y, -z, w])
        omega = 2 * _quat_mul(conj, dquat)[:3]
        R = pin.Quaternion(w, x, y, z).toRotationMatrix()
        v_lin = R.T @ (pose[i + 1, :3] - pose[i - 1, :3]) / (2 * h)
        twist = J[k] @ sim.v[i]
        assert np.abs(twist[3:] - omega).max() < 1e-7
        assert np.abs(twist[:3] - v_lin).max() < 1e-7
        assert np.abs(twist[3:]).max() > 1e-4  # the platform does turn


def _quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product of (x, y, z, w) quaternions."""
    av, aw, bv, bw = a[:3], a[3], b[:3], b[3]
    return np.concatenate([aw * bv + bw * av + np.cross(av, bv), [aw * bw - av @ bv]])


def test_fixed_base_model_is_refused() -> None:
    fixed = load_robot("fixed")
    with pytest.raises(ModelError, match="free flyer"):
        check_free_flyer(fixed.model)
    with pytest.raises(ModelError, match="free flyer"):
        pinocchio_base_jacobians(fixed.model)


def test_bad_configurations_are_refused() -> None:
    with pytest.raises(InvalidInputError):
        paper_base_jacobians(np.zeros((3, 5)))
    with pytest.raises(InvalidInputError):
        pinocchio_base_jacobian(ROBOT.model, ROBOT.data, np.zeros(6))


def test_any_free_flyer_urdf_ur5_on_a_floating_base() -> None:
    """A robot detumbler did not design (example-robot-data's UR5) on a free-flyer root."""
    from detumbler.planning.robot_problem import RobotProblem

    model = RobotProblem.from_robot_data("ur5_limited").floating_model()
    data = model.createData()
    batch = pinocchio_base_jacobians(model)
    Qa = np.random.default_rng(2).uniform(-np.pi, np.pi, (10, model.nv - 6))
    J = batch(Qa)
    q = pin.neutral(model)
    for i, row in enumerate(Qa):
        q[7:] = row
        assert np.abs(J[i] - centroidal_base_jacobian(model, data, q)).max() < 1e-10
        qd = np.linspace(-0.5, 0.5, model.nv - 6)
        h = pin.computeCentroidalMomentum(model, data, q, np.concatenate([J[i] @ qd, qd]))
        assert np.abs(h.vector).max() < 1e-10
    assert np.abs(J[:, 3:]).max() > 1e-3  # the base does turn
    from detumbler.planning.objectives import PlatformDisturbance

    objective = PlatformDisturbance(batch_jacobian=batch)
    cost = objective.edge_costs(Qa[:5], Qa[5:])
    assert np.all(cost > 0)
    np.testing.assert_allclose(objective.edge_costs(Qa[5:], Qa[:5]), cost, rtol=1e-12)
